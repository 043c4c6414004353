"""Design specifications of the curvature preview controller (Sec. II-B, eq. 6-11)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from swerve.errors import DesignError, check_range


@dataclass(frozen=True)
class CPCSpecs:
    """What the CPC design must meet; defaults follow the paper (Sec. II-B) where it says."""

    phase_margin_deg: float = 45.0  # yaw-rate loop phase margin (lower bound)
    gain_margin_db: float = 6.0  # yaw-rate loop gain margin (lower bound)
    preview_error: float = 0.20  # |e^{sT_r} G_rho^CL - G_rho| / |G_rho| limit defining f_bw (eq. 9)
    lateral_crossover_hz: float = 0.3  # lateral-error loop crossover (eq. 10, Sec. II-B-3)
    lateral_phase_margin_deg: float = 60.0  # lateral-error loop phase margin
    # R_r = kp + ki/(s + leak) with leak = leak_ratio * w_c (yaw crossover parameter): the yaw
    # loop's DC gain is then about 1/leak_ratio (50 = 34 dB, 2 % DC error of the yaw loop alone).
    leak_ratio: float = 0.02
    lead: bool = False  # add a lead (s/z + 1)/(s/p + 1) in series with R_r
    lag: bool = True  # also try a low-frequency boost (lag, p < z) in series (see design_cpc)
    # tracking a curvature sine at 0.5 f_bw with the preview must leave less than this fraction
    # of the error without preview (the preview's quality bar; a boost is chosen to meet it)
    half_band_error_ratio: float = 0.10
    fit_band_hz: tuple[float, float | None] = (0.05, None)  # T_r fit band; None = f_bw (iterated)
    # f_bw may not exceed this yaw-loop frequency: "crossover" (default), "bandwidth" (-3 dB of
    # r/r_ref) or "none" (the preview-error criterion alone)
    f_bw_cap: str = "crossover"
    input_phase_margin_deg: float = 45.0  # loop broken at the steering command: PM lower bound
    input_gain_margin_db: float = 6.0  # ... and GM lower bound (met by relaxing the lateral loop)
    min_crossover_hz: float = 0.1  # lowest yaw crossover searched; below it DesignError
    max_crossover_hz: float = 10.0  # highest yaw crossover searched
    max_lead_ratio: float = 20.0  # f_p / f_z (and f_z / f_p) cap of R_e: <= 2 x 65 deg of lead
    relax_step: float = 0.05  # lateral crossover lowered by this fraction per step if needed
    relax_floor: float = 0.25  # ... down to this fraction of lateral_crossover_hz

    def __post_init__(self) -> None:
        e = DesignError
        check_range("specs.phase_margin_deg", self.phase_margin_deg, 0.0, 90.0, lo_open=True,
                    hi_open=True, unit="deg", err=e)
        check_range("specs.gain_margin_db", self.gain_margin_db, 0.0, 60.0, lo_open=True,
                    unit="dB", err=e)
        check_range("specs.preview_error", self.preview_error, 0.0, 1.0, lo_open=True,
                    hi_open=True, err=e)
        check_range("specs.lateral_crossover_hz", self.lateral_crossover_hz, 0.0, 5.0,
                    lo_open=True, unit="Hz", err=e)
        check_range("specs.lateral_phase_margin_deg", self.lateral_phase_margin_deg, 0.0, 90.0,
                    lo_open=True, hi_open=True, unit="deg", err=e)
        if self.f_bw_cap not in ("crossover", "bandwidth", "none"):
            raise e(f"specs.f_bw_cap must be 'crossover', 'bandwidth' or 'none', got "
                    f"{self.f_bw_cap!r}")
        check_range("specs.input_phase_margin_deg", self.input_phase_margin_deg, 0.0, 90.0,
                    hi_open=True, unit="deg", err=e)
        check_range("specs.input_gain_margin_db", self.input_gain_margin_db, 0.0, 60.0,
                    unit="dB", err=e)
        check_range("specs.half_band_error_ratio", self.half_band_error_ratio, 0.0, 1.0,
                    lo_open=True, err=e)
        check_range("specs.leak_ratio", self.leak_ratio, 0.0, 0.5, lo_open=True, err=e)
        if not isinstance(self.lag, bool):
            raise e(f"specs.lag must be a bool, got {self.lag!r}")
        if not isinstance(self.lead, bool):
            raise e(f"specs.lead must be a bool, got {self.lead!r}")
        try:
            lo, hi = self.fit_band_hz
        except (TypeError, ValueError):
            raise e(f"specs.fit_band_hz must be (lo, hi or None) in Hz, got "
                    f"{self.fit_band_hz!r}") from None
        check_range("specs.fit_band_hz[0]", lo, 0.01, 5.0, unit="Hz", err=e)
        if hi is not None:
            check_range("specs.fit_band_hz[1]", hi, lo, 20.0, lo_open=True, unit="Hz", err=e)
        check_range("specs.min_crossover_hz", self.min_crossover_hz, 0.01, 5.0, unit="Hz", err=e)
        check_range("specs.max_crossover_hz", self.max_crossover_hz, self.min_crossover_hz, 20.0,
                    lo_open=True, unit="Hz", err=e)
        check_range("specs.max_lead_ratio", self.max_lead_ratio, 1.0, 1000.0, lo_open=True,
                    err=e)
        check_range("specs.relax_step", self.relax_step, 0.0, 0.5, lo_open=True, err=e)
        check_range("specs.relax_floor", self.relax_floor, 0.0, 1.0, lo_open=True, err=e)

    def to_dict(self) -> dict:
        """All fields as a JSON-serialisable dict."""
        d = asdict(self)
        d["fit_band_hz"] = list(self.fit_band_hz)
        return d
