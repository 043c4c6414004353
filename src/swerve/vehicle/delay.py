"""The exact dead time of the actuators: a ring buffer at the plant step.

One implementation, used by all: :func:`delay_push` is plain Python that numba compiles as it
is (the plants' kernels inline it through :mod:`swerve.vehicle.kernels`); :class:`DelayLine`
wraps it for Python callers. The delay must be a whole number of samples
(:func:`delay_steps`), so that it is exact: a plant at 1 kHz delays by exactly 0.06 s or 0.16 s.
"""

from __future__ import annotations

import numpy as np

from swerve.errors import ParameterError


def delay_steps(delay_s: float, dt: float) -> int:
    """The delay ``delay_s`` in samples of ``dt``; ParameterError unless a whole number (1e-6)."""
    n = delay_s / dt
    if abs(n - round(n)) > 1e-6:
        raise ParameterError(
            f"actuator.delay_s ({delay_s:g} s) must be a whole number of plant steps "
            f"({dt:g} s)"
        )
    return int(round(n))


def delay_push(buf, i, u):
    """Insert ``u`` into the ring buffer ``buf`` at index ``i``; returns (the sample from
    ``len(buf)`` pushes ago, the next index). An empty buffer is no delay: ``u`` comes back.

    Plain Python that numba compiles unchanged (``buf`` a float64 array, ``i`` an int).
    """
    n = buf.shape[0]
    if n == 0:
        return u, i
    out = buf[i]
    buf[i] = u
    i += 1
    if i == n:
        i = 0
    return out, i


class DelayLine:
    """A pure delay of ``delay_s`` on a signal sampled every ``dt`` (a ring buffer).

    The delay must be a whole number of samples (to 1e-6), so that it is exact. The output
    before the line fills is ``initial``.
    """

    __slots__ = ("_buf", "_i", "n")

    def __init__(self, delay_s: float, dt: float, initial: float = 0.0) -> None:
        self.n = delay_steps(delay_s, dt)
        self._buf = np.full(self.n, float(initial))
        self._i = 0

    def reset(self, value: float = 0.0) -> None:
        """Fill the line with ``value``."""
        self._buf[:] = value
        self._i = 0

    def push(self, u: float) -> float:
        """Insert the sample for this step and return the one from ``n`` steps ago."""
        out, self._i = delay_push(self._buf, self._i, u)
        return float(out)


__all__ = ["DelayLine", "delay_push", "delay_steps"]
