"""Discrete-time linear filters for the controller runtime (no python-control at run time).

A continuous transfer function num(s)/den(s) is discretised once (Tustin, the bilinear
transform, at the control rate) into a state-space (A, B, C, D); :class:`DiscreteSS` then
steps it on plain Python floats, with no allocation per step.
"""

from __future__ import annotations

import numpy as np
from scipy import signal


class DiscreteSS:
    """A SISO discrete state-space filter x+ = A x + B u, y = C x + D u, on Python floats."""

    __slots__ = ("A", "B", "C", "D", "n", "x", "_xn")

    def __init__(self, num, den, dt: float) -> None:
        num = np.atleast_1d(np.asarray(num, dtype=float))
        den = np.atleast_1d(np.asarray(den, dtype=float))
        if len(den) == 1:  # a pure gain
            self.A, self.B, self.C = [], [], []
            self.D = float(num[-1] / den[0])
            self.n = 0
        else:
            A, B, C, D = signal.tf2ss(num, den)
            Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), dt, method="bilinear")
            self.A = [[float(v) for v in row] for row in Ad]
            self.B = [float(v) for v in Bd[:, 0]]
            self.C = [float(v) for v in Cd[0, :]]
            self.D = float(Dd[0, 0])
            self.n = Ad.shape[0]
        self.x = [0.0] * self.n
        self._xn = [0.0] * self.n

    def reset(self) -> None:
        """Zero the state."""
        for i in range(self.n):
            self.x[i] = 0.0

    def set_steady(self, y: float) -> None:
        """The state x = A x (zero input, held by the filter's pole at z = 1) with output y."""
        if self.n == 0:
            raise ValueError("a pure gain holds no steady state")
        M = np.eye(self.n) - np.asarray(self.A)
        _, sv, vt = np.linalg.svd(M)
        null = vt[-1]
        c = float(np.dot(self.C, null))
        if sv[-1] > 1e-9 * max(sv[0], 1.0) or abs(c) < 1e-12:
            raise ValueError("the filter has no integrator to hold a steady output")
        for i in range(self.n):
            self.x[i] = float(y * null[i] / c)

    def output(self, u: float) -> float:
        """y = C x + D u for the current state."""
        x = self.x
        n = self.n
        if n == 3:  # R_e of eq. (10): unrolled, the hot case
            C = self.C
            return C[0] * x[0] + C[1] * x[1] + C[2] * x[2] + self.D * u
        if n == 1:
            return self.C[0] * x[0] + self.D * u
        y = self.D * u
        C = self.C
        for i in range(n):
            y += C[i] * x[i]
        return y

    def update(self, u: float) -> None:
        """x <- A x + B u."""
        A, B, x = self.A, self.B, self.x
        n = self.n
        if n == 3:
            x0, x1, x2 = x
            a0, a1, a2 = A
            x[0] = a0[0] * x0 + a0[1] * x1 + a0[2] * x2 + B[0] * u
            x[1] = a1[0] * x0 + a1[1] * x1 + a1[2] * x2 + B[1] * u
            x[2] = a2[0] * x0 + a2[1] * x1 + a2[2] * x2 + B[2] * u
            return
        if n == 1:
            x[0] = A[0][0] * x[0] + B[0] * u
            return
        xn = self._xn
        for i in range(n):
            acc = B[i] * u
            Ai = A[i]
            for j in range(n):
                acc += Ai[j] * x[j]
            xn[i] = acc
        for i in range(n):
            x[i] = xn[i]

    def dc_gain(self) -> float:
        """Gain at z = 1 (inf for an integrator)."""
        if self.n == 0:
            return self.D
        A = np.array(self.A)
        M = np.eye(self.n) - A
        if abs(np.linalg.det(M)) < 1e-14:
            return float("inf")
        return float(np.array(self.C) @ np.linalg.solve(M, np.array(self.B)) + self.D)
