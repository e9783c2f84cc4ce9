"""What the simulated surgeon's hand intends: voluntary motion, tremor and imprecision.

Pure math (numpy + RigidTransform), no systems; ``vfdrake.sim.surgeon`` turns it into
a wrench. Every function of time here is deterministic once constructed from a seed, so a
simulation can be re-run from any context and gives the same numbers.

Spatial vectors in Drake order, rotational first: twist ``[w; v]``, wrench ``[tau; f]``.
"""

import numpy as np
from pydrake.math import RigidTransform

from vfdrake.config import MotionParams, validated
from vfdrake.core.spatial import cross3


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

    ``motion.kind`` is "hold" (no motion), "linear" (translation by s(t) along
    ``motion.axis``) or "pivot" (rotation by s(t) about the line through ``point_W`` along
    ``motion.axis``), with s(t) the back-and-forth profile of ``motion.amplitude`` (m, or rad
    for a pivot) and ``motion.period`` (s).

    Args:
        motion: MotionParams (axis in W).
        X_WH0: the hand target's pose at t = 0 (RigidTransform).
        point_W: a point of the pivot's axis, in W (m); unused by the other kinds.
    """

    def __init__(self, motion: MotionParams, X_WH0: RigidTransform, point_W=(0.0, 0.0, 0.0)):
        validated(motion, MotionParams, "VoluntaryMotion.motion")
        self.kind = motion.kind
        axis_W = np.asarray(motion.axis, dtype=float)
        self.axis_W = axis_W / np.linalg.norm(axis_W)
        self.point_W = np.asarray(point_W, dtype=float).reshape(3)
        self.amplitude = float(motion.amplitude)
        self.period = float(motion.period)
        self._R_WH0 = RigidTransform(X_WH0).rotation().matrix()
        self._p_WH0 = RigidTransform(X_WH0).translation()
        self._p_WH0_floats = tuple(self._p_WH0.tolist())
        self._axis_floats = self.axis_W.tolist()
        x, y, z = self.axis_W
        self._K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])  # [axis]x
        self._K2 = self._K @ self._K

    def pose_and_twist(self, t):
        """Returns (R_WH (3, 3), p_WH (3,), V_WH (6,)) at time t: the target's rotation
        matrix and position in W, and its twist [w; v] in W."""
        R_WH, p_WH, V_WH = self.pose_and_twist_floats(t)
        return R_WH, np.array(p_WH), np.array(V_WH)

    def pose_and_twist_floats(self, t) -> tuple[np.ndarray, list[float], list[float]]:
        """``pose_and_twist`` with p_WH and V_WH as lists of floats (the same numbers,
        cheaper for a caller that works on floats)."""
        if self.kind == "hold":
            return self._R_WH0, self._p_WH0_floats, [0.0] * 6
        s, s_dot = (float(x) for x in back_and_forth(t, self.amplitude, self.period))
        if self.kind == "linear":
            return (self._R_WH0, [p + s * a for p, a in zip(self._p_WH0_floats, self._axis_floats)],
                    [0.0, 0.0, 0.0] + [s_dot * a for a in self._axis_floats])
        R_M = np.eye(3) + np.sin(s) * self._K + (1.0 - np.cos(s)) * self._K2  # Rodrigues
        p_PH = R_M @ (self._p_WH0 - self.point_W)
        w_WH = s_dot * self.axis_W
        return (R_M @ self._R_WH0, (self.point_W + p_PH).tolist(),
                w_WH.tolist() + cross3(w_WH, p_PH).tolist())


class PathMotion:
    """The hand target's motion along a Path: translated by c(s0 + s(t)) - c(s0), c the
    curve and s(t) the back-and-forth profile of ``motion.amplitude`` (m of arc length) and
    ``motion.period`` (s); its rotation stays X_WH0's. The hand's own spring pushes the tool
    along the curve's tangent (a surgeon following a curved path).

    Args:
        motion: MotionParams (kind "path").
        X_WH0: the hand target's pose at t = 0 (RigidTransform).
        path: the vfdrake.core.paths.Path followed.
        s0: m, the arc length the motion starts from (the start's closest point).
    """

    def __init__(self, motion: MotionParams, X_WH0: RigidTransform, path, s0: float):
        validated(motion, MotionParams, "PathMotion.motion")
        self.amplitude, self.period = float(motion.amplitude), float(motion.period)
        self._path, self._s0 = path, float(s0)
        self._R_WH0 = RigidTransform(X_WH0).rotation().matrix()
        self._offset = RigidTransform(X_WH0).translation() - path.point_at(s0).p_W

    def pose_and_twist_floats(self, t) -> tuple[np.ndarray, list[float], list[float]]:
        """(R_WH (3, 3), p_WH as 3 floats, V_WH as 6 floats [w; v]) at time t, as
        VoluntaryMotion's."""
        s, s_dot = (float(x) for x in back_and_forth(t, self.amplitude, self.period))
        point = self._path.point_at(self._s0 + s)
        velocity = s_dot * point.tangent_W
        if not self._path.closed and point.s in (0.0, self._path.length):
            velocity = 0.0 * velocity  # held at an end
        return (self._R_WH0, (point.p_W + self._offset).tolist(),
                [0.0, 0.0, 0.0] + velocity.tolist())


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
        # np.add.reduce is np.sum without its Python wrapper (the same sums, 2 us less).
        return np.add.reduce(self._amplitude * np.sin(self._omega * t + self._phase), axis=1)
