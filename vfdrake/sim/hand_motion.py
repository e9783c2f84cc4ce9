"""What the simulated surgeon's hand intends: voluntary motion, tremor and imprecision.

Pure math (numpy + RigidTransform), no systems; ``vfdrake.sim.surgeon`` turns it into
a wrench. Every function of time here is deterministic once constructed from a seed, so a
simulation can be re-run from any context and gives the same numbers.

Spatial vectors in Drake order, rotational first: twist ``[w; v]``, wrench ``[tau; f]``.
"""

import numpy as np
from pydrake.math import RigidTransform

from vfdrake.core.spatial import cross3

MOTION_KINDS = ("hold", "linear", "pivot")


def back_and_forth(t, amplitude, period):
    """Smooth out-and-back profile s(t) = amplitude * (1 - cos(2 pi t / period)) / 2.

    Starts and ends each period at rest at 0, reaching ``amplitude`` at half period.

    Returns:
        (s, s_dot) at time t (s).
    """
    phase = 2.0 * np.pi * t / period
    return (0.5 * amplitude * (1.0 - np.cos(phase)),
            0.5 * amplitude * (2.0 * np.pi / period) * np.sin(phase))


class VoluntaryMotion:
    """The hand target's rigid motion X_WH(t) = M(t) * X_WH0 about a fixed axis in W.

    ``kind`` is "hold" (no motion), "linear" (translation by s(t) along ``axis_W``) or
    "pivot" (rotation by s(t) about the line through ``point_W`` along ``axis_W``), with s(t)
    the back-and-forth profile of ``amplitude`` (m, or rad for a pivot) and ``period`` (s).
    """

    def __init__(self, kind, X_WH0, axis_W=(0.0, 0.0, 1.0), point_W=(0.0, 0.0, 0.0),
                 amplitude=0.0, period=1.0):
        if kind not in MOTION_KINDS:
            raise ValueError(f"motion kind must be one of {MOTION_KINDS}, got {kind!r}")
        axis_W = np.asarray(axis_W, dtype=float)
        norm = np.linalg.norm(axis_W)
        if axis_W.shape != (3,) or not norm > 0.0:
            raise ValueError(f"motion axis must be a non-zero 3-vector, got {axis_W!r}")
        if not period > 0.0:
            raise ValueError(f"motion period must be > 0 s, got {period!r}")
        self.kind = kind
        self.axis_W = axis_W / norm
        self.point_W = np.asarray(point_W, dtype=float).reshape(3)
        self.amplitude = float(amplitude)
        self.period = float(period)
        self._R_WH0 = RigidTransform(X_WH0).rotation().matrix()
        self._p_WH0 = RigidTransform(X_WH0).translation()
        x, y, z = self.axis_W
        self._K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])  # [axis]x
        self._K2 = self._K @ self._K

    def pose_and_twist(self, t):
        """Returns (R_WH (3, 3), p_WH (3,), V_WH (6,)) at time t: the target's rotation
        matrix and position in W, and its twist [w; v] in W."""
        if self.kind == "hold":
            return self._R_WH0, self._p_WH0, np.zeros(6)
        s, s_dot = back_and_forth(t, self.amplitude, self.period)
        if self.kind == "linear":
            return (self._R_WH0, self._p_WH0 + s * self.axis_W,
                    np.concatenate([np.zeros(3), s_dot * self.axis_W]))
        R_M = np.eye(3) + np.sin(s) * self._K + (1.0 - np.cos(s)) * self._K2  # Rodrigues
        p_PH = R_M @ (self._p_WH0 - self.point_W)
        w_WH = s_dot * self.axis_W
        return R_M @ self._R_WH0, self.point_W + p_PH, np.concatenate([w_WH, cross3(w_WH, p_PH)])


class BandLimitedNoise:
    """A seeded, band-limited random signal in R^n as a deterministic function of time.

    A sum of ``components`` sinusoids per channel, frequencies drawn uniformly in
    ``band_hz`` and phases uniformly in [0, 2 pi), amplitudes scaled so that each channel's
    rms is ``rms`` (a scalar or an n-vector, in the signal's units). Its spectrum lies in
    the band, as physiological tremor (8-12 Hz) or the slow drift of a hand's off-axis push.
    """

    def __init__(self, rms, band_hz, size, rng, components=12):
        band_hz = np.asarray(band_hz, dtype=float)
        if band_hz.shape != (2,) or not 0.0 <= band_hz[0] <= band_hz[1]:
            raise ValueError(f"band_hz must be [low, high] with 0 <= low <= high, got {band_hz!r}")
        rms = np.broadcast_to(np.asarray(rms, dtype=float), (size,))
        if np.any(rms < 0.0):
            raise ValueError(f"rms must be >= 0, got {rms!r}")
        self._omega = 2.0 * np.pi * rng.uniform(band_hz[0], band_hz[1], (size, components))
        self._phase = rng.uniform(0.0, 2.0 * np.pi, (size, components))
        # Each sinusoid of amplitude a has mean square a^2 / 2.
        self._amplitude = (rms * np.sqrt(2.0 / components))[:, np.newaxis]

    def __add__(self, other):
        """The sum of two signals of the same size, evaluated in one call."""
        total = object.__new__(BandLimitedNoise)
        total._omega = np.hstack([self._omega, other._omega])
        total._phase = np.hstack([self._phase, other._phase])
        total._amplitude = np.hstack([
            np.broadcast_to(self._amplitude, self._omega.shape),
            np.broadcast_to(other._amplitude, other._omega.shape)])
        return total

    def __call__(self, t):
        """Returns the signal (size,) at time t (s)."""
        return np.sum(self._amplitude * np.sin(self._omega * t + self._phase), axis=1)
