"""Curves of poses through waypoints, and tracking the closest point on one by arc length.

Pure math (numpy + Drake's trajectory types), no systems. A ``Path`` interpolates its
waypoint poses with ``PiecewisePose`` (cubic positions with continuous first and second
derivatives, orientations by slerp), over a chord-length parameter u, and samples it densely
once (every ``resolution`` metres of chord) into a polyline with its arc lengths s and unit
tangents. ``Path.closest(p_W, s_last)`` then finds the closest point of the curve to p_W
among the samples within ``window`` of arc length of ``s_last``: a curve that comes back near
itself (a loop, a figure-eight) never makes the target jump to the other branch. Positions
in W, m; arc lengths m.
"""

import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePose

from vfdrake.core.checks import require

PATH_ENDS = ("stop", "wrap")
"""What happens at a path's ends: ``stop`` (an open curve; beyond an end the target is the
end point) or ``wrap`` (a closed curve, the last waypoint joined back to the first)."""

MIN_WAYPOINT_SPACING = 1e-4
"""m: consecutive waypoints closer than this are repeated."""

MIN_TURN_RADIUS = 1e-3
"""m: a curve turning more tightly than this anywhere (a tangent that turns by an angle a
within an arc length below a * this) has a cusp: its tangent is undefined there."""

DEFAULT_RESOLUTION = 5e-4
"""m: the chord between two samples of the curve."""


@dataclasses.dataclass(frozen=True)
class PathPoint:
    """A point of a path. Attributes: ``s`` arc length (m, in [0, length]); ``p_W`` (3,)
    position in W (m); ``tangent_W`` (3,) unit tangent in W; ``R_WP`` the path's
    orientation there (RotationMatrix); ``beyond_end`` whether the query point lies beyond
    an end of an open path (its projection falls off the curve there)."""

    s: float
    p_W: np.ndarray
    tangent_W: np.ndarray
    R_WP: RotationMatrix
    beyond_end: bool


class Path:
    """A curve of poses through waypoints, tracked by arc length.

    Args:
        poses: at least two RigidTransforms (the waypoints, in W), consecutive positions at
            least MIN_WAYPOINT_SPACING apart.
        ends: "stop" (open) or "wrap" (closed: the last waypoint joins the first).
        resolution: m, the chord between samples, > 0.
        field: the name errors use (a scenario's ``path.waypoints``).

    Raises ValueError naming ``field`` for fewer than two waypoints, repeated consecutive
    waypoints, or a curve with a cusp (somewhere its tangent turns by more than an angle a
    within a * MIN_TURN_RADIUS of arc length).
    """

    def __init__(self, poses, ends="stop", resolution=DEFAULT_RESOLUTION,
                 field="path.waypoints"):
        poses = [RigidTransform(X) for X in poses]
        require(len(poses) >= 2, field, "at least two waypoints", len(poses))
        require(ends in PATH_ENDS, f"{field} ends", f"one of {PATH_ENDS}", ends)
        self.closed = ends == "wrap"
        if self.closed:
            require(len(poses) >= 3, field, "at least three waypoints for a closed path",
                    len(poses))
            poses.append(poses[0])
        points = np.array([X.translation() for X in poses])
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        short = int(np.argmin(chords))
        require(chords[short] >= MIN_WAYPOINT_SPACING, f"{field}[{short + 1}]",
                f"a waypoint at least {MIN_WAYPOINT_SPACING:g} m from the one before "
                "(no repeated waypoints)", points[short + 1].tolist())
        breaks = np.concatenate([[0.0], np.cumsum(chords)])
        start, end = _end_velocities(points, self.closed)
        self.trajectory = PiecewisePose.MakeCubicLinearWithEndLinearVelocity(
            breaks.tolist(), poses, start, end)
        self._sample(breaks, resolution)
        rotations = [X.rotation().matrix() for X in poses]
        self._R_WP = poses[0].rotation() if all(
            np.array_equal(R, rotations[0]) for R in rotations) else None  # constant: no slerp
        _require_no_cusp(field, self.s, self.tangents)

    def _sample(self, breaks, resolution):
        counts = np.maximum(np.ceil(np.diff(breaks) / resolution).astype(int), 1)
        u = np.concatenate([np.linspace(a, b, n, endpoint=False)
                            for a, b, n in zip(breaks[:-1], breaks[1:], counts)] + [[breaks[-1]]])
        position = self.trajectory.get_position_trajectory()
        self.points = np.array(position.vector_values(u.tolist())).T  # (N, 3)
        velocity = np.array(position.derivative(1).vector_values(u.tolist())).T
        speed = np.linalg.norm(velocity, axis=1)
        self.tangents = velocity / np.maximum(speed, 1e-300)[:, None]
        self.u = u
        self.segments = np.diff(self.points, axis=0)  # (N - 1, 3)
        self.segment_lengths = np.linalg.norm(self.segments, axis=1)
        self.s = np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
        self.length = float(self.s[-1])
        self._squared = np.maximum(self.segment_lengths ** 2, 1e-300).tolist()
        self._samples_per_m = 1.0 / max(float(np.min(self.segment_lengths)), 1e-12)

    def point_at(self, s: float) -> PathPoint:
        """The path's point at arc length s (m; wrapped on a closed path, clamped on an open
        one)."""
        s = s % self.length if self.closed else min(max(s, 0.0), self.length)
        k = int(min(np.searchsorted(self.s, s, side="right") - 1, len(self.segments) - 1))
        t = (s - self.s[k]) / self.segment_lengths[k]
        return self._point(k, t, False)

    def closest(self, p_W, s_last: float, window: float) -> PathPoint:
        """The closest point of the path to p_W (3,) among those within ``window`` (m) of
        arc length of ``s_last`` (m), wrapping on a closed path."""
        k = int(np.searchsorted(self.s, s_last, side="right")) - 1
        reach = int(math.ceil(window * self._samples_per_m)) + 1
        count = len(self.segments)
        if self.closed:
            reach = min(reach, count // 2)
            candidates = np.arange(k - reach, k + reach + 1) % count
        else:
            candidates = np.arange(max(k - reach, 0), min(k + reach + 1, count + 1))
        return self._closest_among(np.asarray(p_W, dtype=float), candidates)

    def closest_global(self, p_W) -> PathPoint:
        """The closest point of the whole path to p_W (3,): where tracking starts."""
        return self._closest_among(np.asarray(p_W, dtype=float), np.arange(len(self.points)))

    def _closest_among(self, p_W, candidates):
        """The closest point on the segments next to the closest of the sample points
        ``candidates`` (indices): the samples lie ``resolution`` apart, so that the closest
        point of the curve is on one of those two segments."""
        offsets = self.points[candidates] - p_W
        k = int(candidates[int(np.argmin(np.einsum("ij,ij->i", offsets, offsets)))])
        last = len(self.segments) - 1
        if self.closed:
            segments = ((k - 1) % (last + 1), k % (last + 1))
        else:
            segments = tuple(sorted({max(k - 1, 0), min(k, last)}))
        best = None
        for j in segments:
            a, ab = self.points[j].tolist(), self.segments[j].tolist()
            d = [p - x for p, x in zip(p_W.tolist(), a)]
            t_raw = sum(u * v for u, v in zip(d, ab)) / self._squared[j]
            t = min(max(t_raw, 0.0), 1.0)
            gap = sum((x - t * v) ** 2 for x, v in zip(d, ab))
            if best is None or gap < best[0]:
                best = (gap, j, t, t_raw)
        _, j, t, t_raw = best
        beyond = not self.closed and ((j == 0 and t_raw < 0.0) or (j == last and t_raw > 1.0))
        return self._point(j, t, beyond)

    def _point(self, k, t, beyond_end):
        tangent = (1.0 - t) * self.tangents[k] + t * self.tangents[k + 1]
        if self._R_WP is None:
            u = (1.0 - t) * self.u[k] + t * self.u[k + 1]
            R_WP = RotationMatrix(self.trajectory.get_orientation_trajectory().orientation(u))
        else:
            R_WP = self._R_WP
        return PathPoint(s=float(self.s[k] + t * self.segment_lengths[k]),
                         p_W=self.points[k] + t * self.segments[k],
                         tangent_W=tangent / np.linalg.norm(tangent), R_WP=R_WP,
                         beyond_end=bool(beyond_end))


def _end_velocities(points, closed):
    """Unit velocities (per m of chord) at the ends: along the end chords, or, closed, along
    the chord through the joined end's neighbours (the same at both ends: no kink)."""
    def unit(v):
        return (v / np.linalg.norm(v)).reshape(3, 1)
    if closed:
        through = unit(points[1] - points[-2])
        return through, through
    return unit(points[1] - points[0]), unit(points[-1] - points[-2])


def _require_no_cusp(field, s, tangents):
    """ValueError naming ``field`` where the sampled tangents turn faster than
    1 / MIN_TURN_RADIUS (or the curve's speed vanishes)."""
    cosines = np.clip(np.einsum("ij,ij->i", tangents[:-1], tangents[1:]), -1.0, 1.0)
    turns = np.arccos(cosines)
    steps = np.diff(s)
    sharp = np.flatnonzero(turns > steps / MIN_TURN_RADIUS)
    require(sharp.size == 0, field, "a curve without cusps (its tangent turns by "
            f"{math.degrees(turns[sharp[0]]) if sharp.size else 0.0:.0f} deg within "
            f"{1e3 * steps[sharp[0]] if sharp.size else 0.0:.2g} mm at s = "
            f"{s[sharp[0]] if sharp.size else 0.0:.3f} m; move or drop waypoints there)",
            "a cusp")
