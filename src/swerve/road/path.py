"""Arc-length parametrised reference paths: :class:`ReferencePath` and :class:`Projection`.

A path is stored as uniformly spaced samples ``s, x, y, psi, kappa`` (float64, C-contiguous,
read-only). Between samples it is the circular arc through both samples (see
:mod:`swerve.road.kernels`), so poses and projections are exact on lines and circles. Beyond
either end it continues as a straight line with the end heading and curvature 0.
Conventions: SI units, heading ``psi`` from the x axis, left / counter-clockwise positive, the
lateral offset ``e`` positive left of the path.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline

from swerve.errors import ParameterError, check_finite, check_range
from swerve.road import kernels as _k
from swerve.road.sampling import (
    integrate_curvature,
    offset_samples,
    resample_parametric,
    uniform_grid,
)

_UNIFORM_RTOL = 1e-9


class Projection(NamedTuple):
    """Closest point on a path: arc length, signed lateral offset (left +), heading, curvature."""

    s: float
    e: float
    psi_path: float
    kappa: float


def _as_1d(name: str, a: object) -> np.ndarray:
    """``a`` as a finite 1-D float64 array, or ParameterError naming ``name``."""
    arr = np.array(a, dtype=np.float64, ndmin=1)
    if arr.ndim != 1:
        raise ParameterError(f"{name} must be 1-D, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} must contain only finite numbers")
    return arr


def _check_ds(ds: float) -> float:
    """Validated sample spacing."""
    return check_range("path.ds", ds, 0.0, 100.0, lo_open=True, unit="m")


class ReferencePath:
    """Immutable reference path sampled uniformly in arc length ``s``.

    Attributes ``s, x, y, psi, kappa`` are read-only contiguous float64 arrays meant to be passed
    to the numba kernels of :mod:`swerve.road.kernels` (e.g. ``project_index``).
    """

    __slots__ = ("_s", "_x", "_y", "_psi", "_kappa", "_ds")

    def __init__(self, s: object, x: object, y: object, psi: object, kappa: object) -> None:
        arrs = {}
        for name, a in (("s", s), ("x", x), ("y", y), ("psi", psi), ("kappa", kappa)):
            arr = np.ascontiguousarray(_as_1d(f"path.{name}", a)).copy()
            arr.setflags(write=False)
            arrs[name] = arr
        n = arrs["s"].shape[0]
        if n < 2:
            raise ParameterError(f"path.s must hold >= 2 samples, got {n}")
        for name, arr in arrs.items():
            if arr.shape[0] != n:
                raise ParameterError(f"path.{name} must have {n} samples like path.s, "
                                     f"got {arr.shape[0]}")
        sa = arrs["s"]
        diff = np.diff(sa)
        if np.any(diff <= 0.0):
            raise ParameterError("path.s must be strictly increasing")
        ds = (sa[-1] - sa[0]) / (n - 1)
        if np.max(np.abs(diff - ds)) > _UNIFORM_RTOL * max(1.0, float(np.max(np.abs(sa)))):
            raise ParameterError("path.s must be uniformly spaced")
        if np.any(np.abs(np.diff(arrs["psi"])) >= math.pi):
            raise ParameterError("path.psi must be continuous (unwrapped, |step| < pi)")
        for name, arr in arrs.items():
            object.__setattr__(self, "_" + name, arr)
        object.__setattr__(self, "_ds", float(ds))

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("ReferencePath is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("ReferencePath is immutable")

    def __reduce__(self):
        return (ReferencePath, (self._s, self._x, self._y, self._psi, self._kappa))

    def __len__(self) -> int:
        return self._s.shape[0]

    def __repr__(self) -> str:
        return (f"ReferencePath(n={len(self)}, s=[{self._s[0]:g}, {self._s[-1]:g}] m, "
                f"ds={self._ds:.4g} m)")

    # ------------------------------------------------------------------ arrays
    @property
    def s(self) -> np.ndarray:
        """Arc length of the samples [m] (uniform)."""
        return self._s

    @property
    def x(self) -> np.ndarray:
        """x of the samples [m]."""
        return self._x

    @property
    def y(self) -> np.ndarray:
        """y of the samples [m]."""
        return self._y

    @property
    def psi(self) -> np.ndarray:
        """Heading of the samples [rad], unwrapped."""
        return self._psi

    @property
    def kappa(self) -> np.ndarray:
        """Curvature of the samples [1/m], left positive."""
        return self._kappa

    @property
    def ds(self) -> float:
        """Sample spacing [m]."""
        return self._ds

    @property
    def length(self) -> float:
        """Arc length from the first to the last sample [m]."""
        return float(self._s[-1] - self._s[0])

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_curvature(cls, s_knots: object, kappa_knots: object, x0: float = 0.0,
                       y0: float = 0.0, psi0: float = 0.0, ds: float = 0.1) -> ReferencePath:
        """ReferencePath whose curvature is piecewise linear in s between knots (exact heading).

        A repeated knot makes a curvature step. The path's ``s`` runs from ``s_knots[0]`` to
        ``s_knots[-1]``; positions are integrated by 8-point Gauss-Legendre on every interval
        between samples and knots (error < 1e-9 m on 500 m).
        """
        sk = _as_1d("s_knots", s_knots)
        kk = _as_1d("kappa_knots", kappa_knots)
        if sk.shape[0] < 2:
            raise ParameterError(f"s_knots must hold >= 2 knots, got {sk.shape[0]}")
        if kk.shape != sk.shape:
            raise ParameterError(f"kappa_knots must have {sk.shape[0]} values like s_knots, "
                                 f"got {kk.shape[0]}")
        dk = np.diff(sk)
        if np.any(dk < 0.0) or dk[0] <= 0.0 or dk[-1] <= 0.0:
            raise ParameterError("s_knots must be non-decreasing (a repeated knot is a "
                                 "curvature step) with distinct first and last two knots")
        arrs = integrate_curvature(sk, kk, check_finite("x0", x0), check_finite("y0", y0),
                                   check_finite("psi0", psi0), _check_ds(ds))
        return cls(*arrs)

    @classmethod
    def from_waypoints(cls, x: object, y: object, ds: float = 0.1,
                       bc_type: str = "not-a-knot") -> ReferencePath:
        """Smooth path through waypoints (cubic spline in chord length, resampled in s)."""
        xa = np.array(x, dtype=np.float64, ndmin=1)
        ya = np.array(y, dtype=np.float64, ndmin=1)
        if xa.ndim != 1 or ya.shape != xa.shape:
            raise ParameterError(f"waypoints x and y must be 1-D of equal length, got shapes "
                                 f"{xa.shape} and {ya.shape}")
        if xa.shape[0] < 2:
            raise ParameterError(f"waypoints must hold >= 2 points, got {xa.shape[0]}")
        if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya))):
            raise ParameterError("waypoints must contain only finite numbers (got NaN or inf)")
        ds = _check_ds(ds)
        chord = np.hypot(np.diff(xa), np.diff(ya))
        scale = 1.0 + float(np.max(np.abs(np.concatenate((xa, ya)))))
        keep = np.concatenate(([True], chord > 1e-12 * scale))
        xa, ya = xa[keep], ya[keep]
        if xa.shape[0] < 2:
            raise ParameterError("waypoints must hold >= 2 distinct points")
        u = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(xa), np.diff(ya)))))
        if xa.shape[0] == 2:  # a straight line, exactly
            cs = CubicSpline(u, np.column_stack((xa, ya)), axis=0, bc_type="natural")
        else:
            cs = CubicSpline(u, np.column_stack((xa, ya)), axis=0, bc_type=bc_type)
        d1, d2 = cs.derivative(1), cs.derivative(2)

        def fn(uq: np.ndarray) -> tuple[np.ndarray, ...]:
            p, v, a = cs(uq), d1(uq), d2(uq)
            return p[..., 0], p[..., 1], v[..., 0], v[..., 1], a[..., 0], a[..., 1]

        return cls(*resample_parametric(fn, u, ds, du_max=ds, derivative=(d1.c, d1.x)))

    @classmethod
    def straight(cls, length: float, x0: float = 0.0, y0: float = 0.0, psi0: float = 0.0,
                 ds: float = 0.1) -> ReferencePath:
        """Straight path of ``length`` from ``(x0, y0)`` with heading ``psi0``."""
        length = check_range("length", length, 0.0, None, lo_open=True, unit="m")
        x0, y0 = check_finite("x0", x0), check_finite("y0", y0)
        psi0 = check_finite("psi0", psi0)
        s = uniform_grid(0.0, length, _check_ds(ds))
        s[-1] = length
        return cls(s, x0 + s * math.cos(psi0), y0 + s * math.sin(psi0), np.full_like(s, psi0),
                   np.zeros_like(s))

    # ---------------------------------------------------------------- queries
    def pose_at(self, s: float) -> tuple[float, float, float]:
        """Pose ``(x, y, psi)`` at arc length ``s``; straight extension beyond the ends."""
        return _k.pose_uniform(self._s, self._x, self._y, self._psi, float(s))

    def curvature_at(self, s: float) -> float:
        """Curvature at ``s`` (linear in the samples); 0 beyond the ends (straight extension)."""
        return _k.curvature_uniform(self._s, self._kappa, float(s))

    def pose(self, s: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`pose_at`: arrays ``(x, y, psi)`` shaped like ``s``."""
        sq = np.asarray(s, dtype=np.float64)
        xo, yo, po = _k.pose_many(self._s, self._x, self._y, self._psi, sq.ravel())
        return xo.reshape(sq.shape), yo.reshape(sq.shape), po.reshape(sq.shape)

    def curvature(self, s: object) -> np.ndarray:
        """Vectorised :meth:`curvature_at`, shaped like ``s``."""
        sq = np.asarray(s, dtype=np.float64)
        return _k.curvature_many(self._s, self._kappa, sq.ravel()).reshape(sq.shape)

    def project(self, x: float, y: float, s_guess: float | None = None) -> Projection:
        """Closest point to ``(x, y)``; local O(1) search from ``s_guess`` or global without."""
        if s_guess is None:
            i = -1
        else:
            g = (s_guess - self._s[0]) / self._ds
            if not -1e15 < g < 1e15:  # also False for NaN
                raise ParameterError(f"s_guess must be a finite number, got {s_guess!r}")
            i = 0 if g < 0.0 else int(g)
        _, sp, e, pp, kp = _k.project_index(self._s, self._x, self._y, self._psi,
                                            self._kappa, float(x), float(y), i)
        return Projection(sp, e, pp, kp)

    def to_frenet(self, x: object, y: object) -> tuple[np.ndarray, np.ndarray]:
        """Frenet coordinates ``(s, e)`` of points (global projection of each, vectorised)."""
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        if xa.shape != ya.shape:
            raise ParameterError(f"x and y must have the same shape, got {xa.shape} and "
                                 f"{ya.shape}")
        sp, e, _, _ = _k.project_many(self._s, self._x, self._y, self._psi, self._kappa,
                                      xa.ravel(), ya.ravel())
        return sp.reshape(xa.shape), e.reshape(xa.shape)

    def from_frenet(self, s: object, e: object) -> tuple[np.ndarray, np.ndarray]:
        """Cartesian points ``x = x(s) - e sin psi(s)``, ``y = y(s) + e cos psi(s)``."""
        sa, ea = np.broadcast_arrays(np.asarray(s, dtype=np.float64),
                                     np.asarray(e, dtype=np.float64))
        xp, yp, pp = self.pose(sa)
        return xp - ea * np.sin(pp), yp + ea * np.cos(pp)

    def mean_curvature(self, s: object, window: float) -> np.ndarray | float:
        """Curvature averaged over ``window`` [m] centred on s: the heading change over it
        divided by its length (a kink between polyline pieces spreads over the window)."""
        h = 0.5 * window
        _, _, pa = self.pose(np.asarray(s, dtype=float) - h)
        _, _, pb = self.pose(np.asarray(s, dtype=float) + h)
        k = (pb - pa) / window
        return float(k) if np.ndim(s) == 0 else k

    def offset(self, d: float, ds: float | None = None) -> ReferencePath:
        """Parallel path at lateral offset ``d`` (left +): curvature kappa / (1 - d kappa)."""
        d = check_finite("offset d", d)
        g = 1.0 - d * self._kappa
        if np.min(g) <= 1e-6:
            k_bad = float(self._kappa[np.argmin(g)])
            raise ParameterError(f"offset d = {d:g} m must satisfy d * kappa < 1 everywhere "
                                 f"(the path has kappa = {k_bad:g} 1/m)")
        s_o, u = offset_samples(self._s, self._kappa, d, self._ds if ds is None
                                else _check_ds(ds))
        xp, yp, pp = self.pose(u)
        kp = np.interp(u, self._s, self._kappa)
        return ReferencePath(self._s[0] + s_o, xp - d * np.sin(pp), yp + d * np.cos(pp), pp,
                    kp / (1.0 - d * kp))
