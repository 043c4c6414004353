"""Tuning of the baselines: one deterministic grid, the same budget for every controller.

Procedure (:func:`tune`): every controller with gains has a grid of exactly 30 candidates
(:data:`GRIDS`, two gains x 6 x 5 values; ``cpc+`` has a 2-candidate structural choice, ``cpc``
none: it is designed by :func:`design_cpc`). Each candidate is built by
:func:`make_controller` at each manoeuvre's speed and run in closed loop on the nonlinear
single-track plant (:func:`simulate`, 100 Hz control, 1 kHz plant) over the *training* set
(:func:`default_training_set`): a sinusoidal-curvature slalom (0.5 g, 0.5 Hz) and a single
lane change (3.5 m, 0.6 g) at 60 and 100 km/h. None of these is in the evaluation set (the
wide bend at 70-90 km/h, the tanh double lane change at 50-90 km/h, ISO 3888-1). Each run
starts from a lateral offset U(-0.3, 0.3) m and a heading offset U(-0.02, 0.02) rad drawn
from ``seed``, so slow, poorly damped or rate-limit-sensitive candidates show.

Cost: the max over the runs of max |e_cg| for t >= ``T_SETTLE``; a candidate that diverges
(|e_cg| > 5 m, a non-finite command or a plant error) costs inf. The first candidate of least
cost wins (grid order, so ties are deterministic); a candidate's runs stop at the first that
is as bad as the best cost so far, the best's worst run first (the max can only grow: the same
winner, fewer runs). One gain set serves all speeds: the speed
dependence is in each controller's structure (look-ahead k(v) schedule with the tuned exponent
p, pure pursuit l_d = k_ld v + ld_min, Stanley's 1/(v + k_soft), LQR/MPC re-designed at each
speed from speed-free weights).
"""

from __future__ import annotations

import hashlib
import itertools
import math
from typing import NamedTuple

import numpy as np

from swerve.control.baselines.factory import check_name, make_controller
from swerve.errors import SwerveError
from swerve.road.path import ReferencePath
from swerve.sim.simulate import simulate
from swerve.units import G
from swerve.vehicle import make_plant
from swerve.vehicle.actuator import ActuatorParams

T_SETTLE = 3.0
"""Cost window starts here [s]: the initial offsets decay first, the manoeuvres start later."""
E_DIVERGED = 5.0
"""|e_cg| [m] above which a run counts as diverged."""
LEAD_IN = 100.0
"""Straight before each training manoeuvre [m] (3.6 s at 100 km/h, after ``T_SETTLE``)."""
LEAD_OUT = 60.0
"""Straight after each training manoeuvre [m]."""


class Manoeuvre(NamedTuple):
    """A training or evaluation run: path, constant speed [m/s], duration [s]."""

    name: str
    path: ReferencePath
    v: float
    duration: float


def slalom(speed_kmh: float, a_lat_g: float = 0.5, freq_hz: float = 0.5, periods: int = 3,
           ds: float = 0.1) -> ReferencePath:
    """Slalom: curvature a g / v^2 sin(2 pi s / lambda), lambda = v / f, ``periods`` periods."""
    v = speed_kmh / 3.6
    k = a_lat_g * G / (v * v)
    lam = v / freq_hz
    s = np.concatenate([[0.0], LEAD_IN + np.linspace(0.0, periods * lam, 24 * periods + 1),
                        [LEAD_IN + periods * lam + LEAD_OUT]])
    kap = np.zeros_like(s)
    kap[1:-1] = k * np.sin(2.0 * np.pi * (s[1:-1] - LEAD_IN) / lam)
    return ReferencePath.from_curvature(s, kap, ds=ds)


def single_lane_change(speed_kmh: float, shift: float = 3.5, a_lat_g: float = 0.6,
                       ds: float = 0.1) -> ReferencePath:
    """Lane change of ``shift`` m: a + and a - curvature triangle of peak a g / v^2 each."""
    # Each triangle spans 2h with h = sqrt(shift / (2 k)) (small-angle: shift = 2 k h^2).
    v = speed_kmh / 3.6
    k = a_lat_g * G / (v * v)
    h = math.sqrt(abs(shift) / (2.0 * k))
    k = math.copysign(k, shift)
    s0 = LEAD_IN
    s = [0.0, s0, s0 + h, s0 + 2 * h, s0 + 3 * h, s0 + 4 * h, s0 + 4 * h + LEAD_OUT]
    kap = [0.0, 0.0, k, 0.0, -k, 0.0, 0.0]
    return ReferencePath.from_curvature(s, kap, ds=ds)


def default_training_set() -> tuple[Manoeuvre, ...]:
    """The default training manoeuvres: slalom and single lane change at 60 and 100 km/h."""
    out = []
    for kmh in (60.0, 100.0):
        v = kmh / 3.6
        for name, path in ((f"slalom-{kmh:.0f}", slalom(kmh)),
                           (f"lane-change-{kmh:.0f}", single_lane_change(kmh))):
            out.append(Manoeuvre(name, path, v, path.length / v))
    return tuple(out)


GRIDS: dict[str, dict[str, tuple]] = {
    # k_ref [rad/m] at V_REF = 20 m/s, schedule exponent p: k(v) = k_ref (20 / v)^p
    "lookahead": {"k_ref": (0.02, 0.03, 0.045, 0.065, 0.09, 0.13),
                  "p": (0.0, 0.5, 1.0, 1.5, 2.0)},
    # l_d = k_ld v + ld_min: k_ld [s], ld_min [m]
    "pure-pursuit": {"k_ld": (0.1, 0.2, 0.3, 0.45, 0.65, 0.9),
                     "ld_min": (1.0, 2.5, 4.0, 6.0, 9.0)},
    # Stanley cross-track gain k [1/s], yaw-rate damping k_yaw [s]
    "stanley": {"k": (0.5, 1.0, 2.0, 4.0, 8.0, 16.0),
                "k_yaw": (0.0, 0.05, 0.1, 0.2, 0.4)},
    # LQ weights on e_cg [1/m^2] and on the command step du [1/rad^2], against 1 [1/rad^2] on
    # the steering deviation u - Us rho; q_psi = 10 [1/rad^2] on dpsi fixed (lqr.py defaults)
    "lqr-preview": {"q_e": (1.0, 3.0, 10.0, 30.0, 100.0, 300.0),
                    "r_du": (0.0, 10.0, 100.0, 1000.0, 10000.0)},
    "mpc": {"q_e": (1.0, 3.0, 10.0, 30.0, 100.0, 300.0),
            "r_du": (0.0, 10.0, 100.0, 1000.0, 10000.0)},
    # structural choice: additive feedforward, or 2-DOF (yaw loop around v kappa(s))
    "cpc+": {"two_dof": (False, True)},
    "cpc": {},
}
"""The candidate grids (full factorial, in this order)."""

_CACHE: dict[tuple, dict] = {}


def clear_cache(name: str | None = None) -> int:
    """Forget the gains :func:`tune` keeps (of controller ``name``, or all); how many were kept.

    The next :func:`tune` of a forgotten case searches its grid again.
    """
    if name is not None:
        name = check_name(name)
    keys = [k for k in _CACHE if name is None or k[0] == name]
    for k in keys:
        del _CACHE[k]
    return len(keys)


def candidates(name: str) -> list[dict]:
    """The grid of ``name`` as a list of gain dicts, in evaluation order."""
    grid = GRIDS[check_name(name)]
    keys = list(grid)
    return [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*grid.values())]


def _offsets(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.02, 0.02, n)])


def evaluate(name: str, gains: dict, vehicle, actuator=None, mu: float = 1.0,
             manoeuvres=None, seed: int = 0, plant: str = "single-track") -> float:
    """Training cost of one candidate: max over runs of max |e_cg| for t >= T_SETTLE."""
    return _cost(name, gains, vehicle, actuator, mu, manoeuvres, seed, plant)[0]


def _cost(name: str, gains: dict, vehicle, actuator, mu: float, manoeuvres, seed: int,
          plant: str = "single-track", stop_at: float = math.inf, first: int = 0):
    """(cost, the run that gave it) of :func:`evaluate`, run ``first`` first; once a run's
    error reaches ``stop_at`` the rest are not run (the cost returned is then that run's, a
    lower bound >= stop_at: the candidate cannot beat a cost of stop_at)."""
    manoeuvres = default_training_set() if manoeuvres is None else manoeuvres
    off = _offsets(len(manoeuvres), seed)
    order = [first, *(i for i in range(len(manoeuvres)) if i != first)]
    worst, arg = 0.0, first
    for i in order:
        (_, path, v, duration), (e0, h0) = manoeuvres[i], off[i]
        try:
            ctrl = make_controller(name, vehicle, actuator, v, mu, tuned=gains)
            res = simulate(make_plant(plant, vehicle, actuator, mu), ctrl, path, duration, v,
                           lateral_offset=float(e0), heading_offset=float(h0))
        except (SwerveError, np.linalg.LinAlgError, FloatingPointError):
            return math.inf, i
        e = np.abs(res.e_cg)
        if not np.all(np.isfinite(e)) or e.max() > E_DIVERGED:
            return math.inf, i
        run = float(e[res.t >= T_SETTLE].max())
        if run > worst:
            worst, arg = run, i
        if worst >= stop_at:
            break
    return worst, arg


def _fingerprint(manoeuvres) -> str:
    h = hashlib.sha1()
    for m in manoeuvres:
        h.update(m.name.encode())
        h.update(np.asarray([m.v, m.duration, len(m.path)]).tobytes())
        h.update(m.path.kappa.tobytes())
    return h.hexdigest()


def tune(name: str, vehicle, actuator=None, mu: float = 1.0, training_set=None,
         seed: int = 0, verbose: bool = False) -> dict:
    """Grid-search the gains of ``name`` on the training set (see module doc); cached."""
    if check_name(name) == "cpc":
        return {}  # designed by design_cpc: nothing to tune
    actuator = actuator if actuator is not None else ActuatorParams()
    manoeuvres = default_training_set() if training_set is None else tuple(training_set)
    key = (name, vehicle.name, actuator, float(mu), int(seed), _fingerprint(manoeuvres))
    if key in _CACHE:
        return dict(_CACHE[key])
    best, best_cost, hard = {}, math.inf, 0
    for gains in candidates(name):
        # the best candidate's worst run first: a candidate is dropped at its first run as
        # bad as the best's cost (the cost is a max: it can only grow), the same winner
        cost, arg = _cost(name, gains, vehicle, actuator, mu, manoeuvres, seed,
                          stop_at=best_cost, first=hard)
        if verbose:
            print(f"{name} {gains} -> {'>= ' if cost >= best_cost else ''}{cost:.4f} m")
        if cost < best_cost:
            best, best_cost, hard = gains, cost, arg
    _CACHE[key] = dict(best)
    return dict(best)


# Produced by: PYTHONPATH=src python -m swerve.experiments.tuning
# (tune(name, COMPACT_SEDAN, ActuatorParams(), mu=1.0, seed=0) on default_training_set();
# the comments are the training costs it printed).
from swerve.control.baselines.gains import DEFAULT_GAINS  # noqa: E402,F401 (re-export)


def main() -> None:
    from swerve.vehicle import COMPACT_SEDAN

    for name in GRIDS:
        g = tune(name, COMPACT_SEDAN, ActuatorParams(), 1.0, seed=0)
        cost = evaluate(name, g, COMPACT_SEDAN, ActuatorParams(), 1.0, seed=0)
        print(f"    {name!r}: {g!r},  # training cost {cost:.4f} m", flush=True)


if __name__ == "__main__":
    main()
