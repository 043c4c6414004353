"""Figures of one closed-loop run: the path, the tracking error and the actuator."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swerve.sim.result import SimResult  # noqa: E402
from swerve.units import G  # noqa: E402


def plot_tracking(result: SimResult, path, out_png: str | Path, title: str = "") -> Path:
    """One figure: top view, e_cg, yaw rate, steering, lateral acceleration, side slip."""
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    r = result.arrays
    t = r["t"]
    fig, ax = plt.subplots(3, 2, figsize=(12, 10), constrained_layout=True)
    a = ax[0, 0]
    s_end = min(path.length, float(r["s"].max()) + 20.0)
    ss = np.linspace(0.0, s_end, 800)
    px, py, _ = path.pose(ss)
    a.plot(px, py, "k--", lw=1, label="reference path")
    a.plot(r["x"], r["y"], "C0", lw=1.5, label=f"executed ({result.controller})")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title("Top view (CoG)")
    a.legend(loc="best")
    a.set_aspect("auto")
    a = ax[0, 1]
    a.plot(t, 100 * r["e_cg"], "C3")
    a.axhline(0.0, color="k", lw=0.5)
    m = result.metrics()
    a.set_title(f"Lateral error e_cg (max {100 * m.max_error_m:.1f} cm, "
                f"RMS {100 * m.rms_error_m:.1f} cm)")
    a.set_xlabel("t [s]")
    a.set_ylabel("e_cg [cm]")
    a = ax[1, 0]
    a.plot(t, r["r_ref"], "C1--", label="previewed reference r_ref")
    a.plot(t, r["kappa"] * r["v"], "k:", label="needed rho v (at the CoG)")
    a.plot(t, r["r"], "C0", label="actual r")
    a.set_xlabel("t [s]")
    a.set_ylabel("yaw rate [rad/s]")
    a.set_title("Yaw rate")
    a.legend(loc="best")
    a = ax[1, 1]
    a.plot(t, np.degrees(r["delta_cmd"]), "C1--", label="commanded")
    a.plot(t, np.degrees(r["delta"]), "C0", label="actual (road wheel)")
    a.set_xlabel("t [s]")
    a.set_ylabel("road-wheel angle [deg]")
    a.set_title(f"Steering (peak rate {m.peak_steer_rate_radps:.2f} rad/s)")
    a.legend(loc="best")
    a = ax[2, 0]
    a.plot(t, r["a_y"] / G, "C2")
    a.set_xlabel("t [s]")
    a.set_ylabel("a_y [g]")
    a.set_title(f"Lateral acceleration (peak {m.peak_ay_g:.2f} g)")
    a = ax[2, 1]
    a.plot(t, np.degrees(r["beta"]), "C4")
    a.set_xlabel("t [s]")
    a.set_ylabel("beta [deg]")
    a.set_title(f"Side slip at the CoG (peak {m.peak_beta_deg:.2f} deg)")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png
