"""What ``campaign.json`` and ``campaign.html`` say about a campaign, gathered row batch by
row batch so that memory is bounded by the batch and the axes, not by the grid.

Counts (outcomes, the guarantees table, the outcome map's shares, the avoidance boundary's
cells) are exact; the distributions' box plots are drawn from a uniform random sample
(reservoir, seeded) of at most SAMPLE avoided runs per mismatch value, and the last point to
steer per speed is the median of at most SAMPLE of them.
"""

from __future__ import annotations

import random
from collections import Counter, defaultdict

MISMATCH = ("design_mu", "mu", "actuator_delay_s", "actuator_hz", "stiffness_scale",
            "gyro_bias_radps", "position_noise_m", "track_dropout", "track_jitter_m",
            "detection_delay_s", "obstacle_lateral_speed_mps")
"""Axes over which the guarantees table and the distributions are drawn (the world against the
design), in this order."""
SAMPLE = 2000
"""Most values kept per distribution (a reservoir sample beyond)."""


class _Reservoir:
    """A uniform random sample of at most ``cap`` items of a stream (Vitter's algorithm R)."""

    def __init__(self, cap: int, rng: random.Random) -> None:
        self.cap, self.rng, self.n, self.items = cap, rng, 0, []

    def add(self, x) -> None:
        self.n += 1
        if len(self.items) < self.cap:
            self.items.append(x)
        else:
            j = self.rng.randrange(self.n)
            if j < self.cap:
                self.items[j] = x


class CampaignStats:
    """The summary of a campaign's rows over its ``axes`` (name -> values), fed by
    :meth:`add`; ``y_safe`` [m] is the clearance the guarantees are judged against."""

    def __init__(self, axes: dict, y_safe: float = 0.3, sample: int = SAMPLE,
                 seed: int = 0) -> None:
        self.axes, self.y_safe, self.sample = axes, y_safe, sample
        self._rng = random.Random(seed)
        self.counts: Counter = Counter()
        self.done = 0
        self.other_rows = 0  # rows of the folder that are not this campaign's (not counted)
        self.mismatch = [k for k in MISMATCH if len(axes.get(k, ())) > 1]
        varied = [k for k, v in axes.items() if len(v) > 1 and k != "plant"]
        self.map_axes = tuple(varied[:2]) if len(varied) >= 2 else None
        self.other = self.mismatch[0] if self.mismatch else None  # the boundary's colours
        self._g: dict = defaultdict(lambda: [0, 0, 0])
        self._map: dict = defaultdict(Counter)
        self._cells: dict = defaultdict(lambda: [0, 0])  # (speed, group, gap) -> n, avoided
        self._lps: dict = {}
        self._dist: dict = {}

    def add(self, rows) -> None:
        """Count a batch of rows (dicts with the axes' values and the summary columns)."""
        for r in rows:
            self._add(r)

    def _add(self, r: dict) -> None:
        out = r["outcome"]
        self.counts[out] += 1
        self.done += 1
        avoided = out == "avoided"
        bad = r.get("verdict") == "avoid" and out in ("collision", "lost_control", "plant_error")
        below = avoided and (r.get("min_clearance_m") or 0.0) < self.y_safe - 0.01
        for axis in self.mismatch:
            g = self._g[(axis, r.get(axis))]
            g[0] += 1
            g[1] += bad
            g[2] += below
            if avoided:
                key = (axis, r.get(axis))
                if key not in self._dist:
                    self._dist[key] = _Reservoir(self.sample, self._rng)
                self._dist[key].add((r.get("min_clearance_m"), r.get("max_tracking_error_m")))
        if self.map_axes is not None:
            self._map[(r.get(self.map_axes[0]), r.get(self.map_axes[1]))][out] += 1
        grp = r.get(self.other) if self.other else None
        cell = self._cells[(r.get("speed_kmh"), grp, r.get("gap_m"))]
        cell[0] += 1
        cell[1] += avoided
        lps = r.get("last_point_to_steer_m")
        if lps is not None:
            key = (r.get("speed_kmh"), grp)
            if key not in self._lps:
                self._lps[key] = _Reservoir(self.sample, self._rng)
            self._lps[key].add(lps)

    # ----------------------------------------------------------------- what is reported
    def guarantees(self) -> list[dict]:
        """Per varied mismatch axis and value: the points, how many swerves (an ``Avoid``)
        ended in a collision or a plant error, how many avoided runs cleared by less than
        y_safe - 1 cm, and whether both guarantees still hold there."""
        out = []
        for axis in self.mismatch:
            for val in self.axes[axis]:
                n, bad, below = self._g.get((axis, val), (0, 0, 0))
                out.append({"axis": axis, "value": val, "points": n,
                            "avoid_ended_in_collision": bad, "avoided_below_y_safe": below,
                            "holds": bad == 0 and below == 0})
        return out

    def shares(self, x, y) -> dict[str, float]:
        """The share of each outcome at the outcome map's point (x, y)."""
        c = self._map.get((x, y))
        if not c:
            return {}
        n = sum(c.values())
        return {k: v / n for k, v in c.items()}

    def boundary(self, speed: float, group=None) -> float | None:
        """The smallest gap from which every point at ``speed`` (of the boundary's ``group``
        value of :attr:`other`, or all) at that gap and every larger one was avoided."""
        out = None
        groups = [group] if self.other is not None else [None]
        for gap in sorted(self.axes.get("gap_m", ()), reverse=True):
            n = sum(self._cells.get((speed, g, gap), (0, 0))[0] for g in groups)
            a = sum(self._cells.get((speed, g, gap), (0, 0))[1] for g in groups)
            if n == 0 or a < n:
                break
            out = gap
        return out

    def last_point(self, speed: float, group=None) -> float | None:
        """The median last point to steer [m] reported at ``speed`` (and ``group``)."""
        res = self._lps.get((speed, group if self.other is not None else None))
        if res is None or not res.items:
            return None
        xs = sorted(res.items)
        return xs[len(xs) // 2]

    def distribution(self, axis: str, value, key: str) -> list[float]:
        """The (sampled) ``min_clearance_m`` or ``max_tracking_error_m`` of the avoided runs
        at ``axis`` = ``value``."""
        res = self._dist.get((axis, value))
        i = {"min_clearance_m": 0, "max_tracking_error_m": 1}[key]
        return [] if res is None else [p[i] for p in res.items if p[i] is not None]


def stats_of(rows, camp, y_safe: float = 0.3) -> CampaignStats:
    """:class:`CampaignStats` of a list of rows (a test's, or a small campaign's)."""
    s = CampaignStats(camp.axes, y_safe)
    s.add(rows)
    return s


__all__ = ["MISMATCH", "SAMPLE", "CampaignStats", "stats_of"]
