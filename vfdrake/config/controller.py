"""Configuration of the cooperative controller, loadable with ``yaml_load_typed``.

Example::

    from pydrake.common.yaml import yaml_load_typed
    params = yaml_load_typed(schema=AdmittanceParams, data="{c_V: 0.2, k_V: 5.0}")
"""

import dataclasses
import math
import typing

import numpy as np

from vfdrake.config.checked import Checked, check_ranges, field_path
from vfdrake.config.limits import MAX_POSITION
from vfdrake.core.checks import (
    MIN_PERIOD,
    gain_vector,
    require,
    require_choice,
    require_int,
    require_number,
    require_period,
    require_vector,
)
from vfdrake.core.fixtures import MAX_UNIT_COMPONENT

# A gain is a scalar or 6 per-component values in Drake order [rx, ry, rz, x, y, z], TCP frame.
Gain = typing.Union[list[float], float]

# AdmittanceParams.manual_coupling: eq. 15 on the whole 6-vector, or on each 3-D block.
MANUAL_COUPLINGS = ("joint", "per_type")


@dataclasses.dataclass
class DifferentialIKParams(Checked):
    """Twist-to-joint-velocity stage (DifferentialIK): damping and limits.

    Args:
        singular_value_threshold: below this smallest singular value of J_WC (SI, mixed rad
            and m rows) damping starts rising; above it the solution is the exact
            (pseudo-)inverse. (est: about 3 deg of elbow bend from straight on a 1 m arm.)
            In [1e-4, 1]: a 1 m arm's singular values are O(0.1-1), and a zone thinner than
            1e-4 is no damping at all.
        max_damping: the damping factor lambda reached at an exact singularity (est), in
            [0, 1] (more than 1 would out-weigh every singular value of a 1 m arm).
        joint_limit_margin: rad (or m) from a position limit inside which a joint that would
            move further toward the limit is frozen and the others take over (est), in
            [0, 0.5] (a wider margin would freeze most of a joint's range).
        velocity_limit_scale: fraction of the plant's joint velocity limits to command, in
            [0.01, 1]; joint speeds are scaled together so the direction of motion is kept.
    """

    singular_value_threshold: float = 0.05
    max_damping: float = 0.05
    joint_limit_margin: float = 0.05
    velocity_limit_scale: float = 1.0

    def check(self, path):
        require_number(f"{path}.singular_value_threshold", self.singular_value_threshold,
                       1e-4, 1.0)
        require_number(f"{path}.max_damping", self.max_damping, 0.0, 1.0)
        require_number(f"{path}.joint_limit_margin", self.joint_limit_margin, 0.0, 0.5,
                       "rad (or m)")
        require_number(f"{path}.velocity_limit_scale", self.velocity_limit_scale, 0.01, 1.0)


@dataclasses.dataclass
class PlaneWall(Checked):
    """A plane in W that the TCP may not cross.

    Args:
        point: a point on the plane, in W (m), ``[x, y, z]``, each in [-10, 10] m
            (``MAX_POSITION``).
        normal: the plane's normal in W, pointing into the forbidden side (any non-zero
            length, each component in [-1e6, 1e6]; it is normalised).
    """

    point: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    normal: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, -1.0])

    def check(self, path):
        require_vector(field_path(path, "point"), self.point, 3, low=-MAX_POSITION,
                       high=MAX_POSITION, unit="m")
        normal = require_vector(field_path(path, "normal"), self.normal, 3,
                                low=-MAX_UNIT_COMPONENT, high=MAX_UNIT_COMPONENT)
        require(np.linalg.norm(normal) > 1e-9, field_path(path, "normal"), "a non-zero 3-vector",
                self.normal)


@dataclasses.dataclass
class BoxWall(Checked):
    """An axis-aligned box in W: the TCP stays inside it (a workspace) or outside it (an
    obstacle).

    Args:
        lower: the box's minimum corner in W (m), ``[x, y, z]``, each in [-10, 10] m
            (``MAX_POSITION``).
        upper: the box's maximum corner in W (m), each component > lower's, in [-10, 10] m.
        keep: ``"inside"`` (the TCP may not leave the box) or ``"outside"`` (the TCP may
            not enter it).
    """

    lower: list[float] = dataclasses.field(default_factory=lambda: [-1.0, -1.0, -1.0])
    upper: list[float] = dataclasses.field(default_factory=lambda: [1.0, 1.0, 1.0])
    keep: str = "inside"

    def check(self, path):
        lower = require_vector(field_path(path, "lower"), self.lower, 3, low=-MAX_POSITION,
                               high=MAX_POSITION, unit="m")
        upper = require_vector(field_path(path, "upper"), self.upper, 3, low=-MAX_POSITION,
                               high=MAX_POSITION, unit="m")
        require(np.all(upper > lower), field_path(path, "upper"),
                f"each component above lower={self.lower!r}", self.upper)
        require_choice(field_path(path, "keep"), self.keep, ("inside", "outside"))


SAFETY_RANGES = {
    "max_linear_speed": (1e-4, 10.0, "m/s"),
    "max_angular_speed": (1e-4, 50.0, "rad/s"),
    "max_linear_acceleration": (1e-3, 1e4, "m/s^2"),
    "max_angular_acceleration": (1e-3, 1e5, "rad/s^2"),
    "correction_max_linear_speed": (1e-4, 10.0, "m/s"),
    "correction_max_angular_speed": (1e-4, 50.0, "rad/s"),
    "correction_max_linear_acceleration": (1e-3, 1e4, "m/s^2"),
    "correction_max_angular_acceleration": (1e-3, 1e5, "rad/s^2"),
    "wall_slow_zone": (1e-4, 1.0, "m"),
    "joint_limit_time_constant": (MIN_PERIOD, 10.0, "s"),
    "max_joint_acceleration": (1e-3, 1e5, "rad/s^2 (or m/s^2)"),
    "max_force": (0.1, 1e4, "N"),
    "max_torque": (0.01, 1e3, "N*m"),
    "max_force_rate": (1.0, 1e7, "N/s"),
    "max_torque_rate": (0.1, 1e6, "N*m/s"),
}
"""SafetyParams' number fields -> (low, high, unit): the closed range each must lie in."""

MAX_STALE_CYCLES = 10000
"""SafetyParams.stale_cycles' upper bound (50 s at 200 Hz)."""


@dataclasses.dataclass
class SafetyParams(Checked):
    """Limits, walls and fault thresholds of the cooperative controller (SI units).

    Every number is finite and in the range given in brackets (``SAFETY_RANGES``): generous
    bounds, about 10-100 times any arm's or F/T sensor's capability, whose lower ends keep a
    limit from stopping the robot for good (a speed cap of 1e-9 m/s).

    Args:
        max_linear_speed: cap on the TCP's speed (m/s); 0.25 m/s is the reduced speed of
            ISO 10218-1 for hand guiding. [1e-4, 10]
        max_angular_speed: cap on the TCP's angular speed (rad/s) (est). [1e-4, 50]
        max_linear_acceleration: cap on the commanded TCP acceleration (m/s^2) (est).
            [1e-3, 1e4]
        max_angular_acceleration: cap on the commanded angular acceleration (rad/s^2) (est).
            [1e-3, 1e5]
        correction_max_linear_speed: cap on the speed of the autonomous correction
            ``k_V e_V`` (m/s) (est). [1e-4, 10]
        correction_max_angular_speed: cap on its angular speed (rad/s) (est). [1e-4, 50]
        correction_max_linear_acceleration: how fast the correction's speed may rise
            (m/s^2) (est). [1e-3, 1e4]
        correction_max_angular_acceleration: how fast its angular speed may rise
            (rad/s^2) (est). [1e-3, 1e5]
        wall_slow_zone: distance from a wall (m) within which the speed toward it falls
            linearly to zero at the wall; at least ``max_linear_speed**2 /
            max_linear_acceleration`` so that braking stays within the acceleration cap.
            [1e-4, 1]
        planes: the plane walls.
        boxes: the box walls.
        joint_limit_time_constant: a joint approaches a position limit at most at
            ``distance / joint_limit_time_constant`` (s); at least the controller period.
            [1e-5, 10]
        max_joint_acceleration: cap on any joint's commanded acceleration (rad/s^2 or
            m/s^2) (est: the PA10 wrist's 2 pi rad/s in 0.3 s). [1e-3, 1e5]
        max_force: wrench force magnitude (N) above which the sensor counts as saturated;
            145 N is the mini45 SI-145-5 Fx/Fy range (ATI). [0.1, 1e4]
        max_torque: wrench torque magnitude (N*m) counted as saturated; 5 N*m is the
            SI-145-5 torque range (ATI). [0.01, 1e3]
        max_force_rate: fastest plausible change of the hand's force (N/s); a faster change
            between ticks is an implausible jump (est: 50 N peaks at 5 Hz is ~1600 N/s).
            [1, 1e7]
        max_torque_rate: fastest plausible change of the hand's torque (N*m/s) (est).
            [0.1, 1e6]
        stale_cycles: the controller's own check: a wrench bit-for-bit identical for more
            than this many controller ticks is stale. 0 (default) turns it off: staleness
            is reported by the wrench source's ``status``, which the controller requires
            (the F/T chain after 2 of its ticks without a sample, the observer after 2
            output updates without new inputs while the arm moves), while a bit-identical
            wrench is legitimate (the deadband holds an untouched handle's at exactly zero;
            a noiseless simulated sensor or a held test input repeats). For a source whose
            status cannot see staleness. An integer in [0, 10000] (50 s at 200 Hz).
    """

    max_linear_speed: float = 0.25
    max_angular_speed: float = 1.0
    max_linear_acceleration: float = 2.5
    max_angular_acceleration: float = 10.0
    correction_max_linear_speed: float = 0.02
    correction_max_angular_speed: float = 0.1
    correction_max_linear_acceleration: float = 0.1
    correction_max_angular_acceleration: float = 0.5
    wall_slow_zone: float = 0.03
    planes: list[PlaneWall] = dataclasses.field(default_factory=list)
    boxes: list[BoxWall] = dataclasses.field(default_factory=list)
    joint_limit_time_constant: float = 0.1
    max_joint_acceleration: float = 20.0
    max_force: float = 145.0
    max_torque: float = 5.0
    max_force_rate: float = 5000.0
    max_torque_rate: float = 250.0
    stale_cycles: int = 0

    def check(self, path):
        check_ranges(self, path, SAFETY_RANGES)
        require_int(f"{path}.stale_cycles", self.stale_cycles, 0, MAX_STALE_CYCLES)
        braking_distance = self.max_linear_speed**2 / self.max_linear_acceleration
        require(self.wall_slow_zone >= braking_distance, f"{path}.wall_slow_zone",
                f"at least max_linear_speed**2 / max_linear_acceleration = "
                f"{braking_distance:.4g} m", self.wall_slow_zone)
        for name, kind in (("planes", PlaneWall), ("boxes", BoxWall)):
            walls = getattr(self, name)
            require(isinstance(walls, list) and all(isinstance(w, kind) for w in walls),
                    f"{path}.{name}", f"a list of {kind.__name__}", walls)

    def check_period(self, period, path="SafetyParams"):
        """Raises ValueError unless the limits are consistent with the controller period (s)."""
        require_period("period", period)
        require(self.wall_slow_zone >= self.max_linear_speed * period, f"{path}.wall_slow_zone",
                f"at least max_linear_speed * period = {self.max_linear_speed * period:.4g} m",
                self.wall_slow_zone)
        require(self.joint_limit_time_constant >= period, f"{path}.joint_limit_time_constant",
                f"at least the controller period {period} s", self.joint_limit_time_constant)


MAX_K_V = 1000.0
"""1/s: AdmittanceParams.k_V's upper bound."""

ADMITTANCE_RANGES = {
    "linear_admittance": (1e-6, 1.0, "m/(N*s)"),
    "angular_admittance": (1e-6, 10.0, "rad/(N*m*s)"),
    "manual_error_length": (1e-5, 1.0, "m"),
    "manual_error_angle": (1e-5, math.pi, "rad"),
    "hybrid_manual_above": (1e-3, 1e3, ""),
    "hybrid_autonomous_below": (1e-3, 1e3, ""),
}
"""AdmittanceParams' scalar number fields (but k_d) -> (low, high, unit), closed ranges."""


@dataclasses.dataclass
class AdmittanceParams(Checked):
    """Gains of the virtual-fixture admittance law ``V = A C_U (P_U + C_V P_V) gamma + k_V e_V``.

    All twists are at the TCP C in W, Drake order ``[w; v]``.

    Args:
        c_U: compliance along the preferred subspace U, in [0, 1] (eq. 6); a number, or 6
            per-component values [rx, ry, rz, x, y, z] in the TCP frame (eq. 7).
        c_V: compliance along V, in [0, 1]: 0 hard guidance (the paper's choice, sec. 5),
            1 no guidance; scalar or 6 per-component values as c_U.
        k_d: manual compensation weight in [0, 1] (eq. 15); the paper's 0.9 (sec. 5.1).
        k_V: autonomous compensation gain, 1/s (eq. 18), in [0, 1000]; 0 is the paper's "no
            compensation" (eq. 6). The paper's 5 (sec. 5.2.1). Scalar or 6 components. (At
            200 Hz the discrete correction is stable below 2 / period = 400 1/s; 1000 leaves
            room for a faster controller clock.)
        linear_admittance: A for forces, m/s per N (est: 10 N -> 50 mm/s, a comfortable
            hands-on speed for 2-20 N guiding forces), in [1e-6, 1].
        angular_admittance: A for torques, rad/s per N*m (est: 1 N*m -> 11 deg/s), in
            [1e-6, 10].
        manual_error_length: m of deviation that counts as one unit of force direction in the
            manual law (eq. 15), see below (est), in [1e-5, 1] m.
        manual_error_angle: rad of deviation that counts as one unit, likewise (est), in
            [1e-5, pi] rad.
        manual_coupling: "joint" (eq. 15 literally: one 6-D direction D_e, a push of either
            kind corrects both kinds of deviation) or "per_type" (eqs. 15-17 per 3-D block:
            moments correct orientation, forces position, as the paper's text describes);
            see below.
        hybrid_manual_above: HybridCompensator switches to manual when the weighted error
            norm |W e_V| (units as above, dimensionless) rises above this, in [1e-3, 1e3].
        hybrid_autonomous_below: ... and back to autonomous when it falls below this; must
            be smaller (the gap is the hysteresis that stops chattering), in [1e-3, 1e3].
        diff_ik: DifferentialIKParams.
        safety: SafetyParams: limits, walls, caps on the autonomous correction and fault
            thresholds (vfdrake.core.safety).

    Manual compensation's unit weighting. Eq. 15, ``D_e = (1 - k_d) P_U gamma + k_d |gamma|
    e_V``, adds a wrench (N*m; N) to an error (rad; m), and the projection P_Ue it builds is
    orthogonal only in some metric, so the result depends on units. vfdrake makes the metric
    explicit: the manual law works on the dimensionless vectors ``x = W A gamma`` (the free
    admittance twist) and ``W e_V``, with ``W = diag(I/manual_error_angle, I/manual_error_length)``
    (rotation first). So a deviation of ``manual_error_length`` m weighs as much as the whole
    preferred push: with k_d = 0.5 it tilts the motion 45 deg toward the fixture. The defaults
    (10 mm, 0.1 rad; ratio 100 mm, the lever of a hand-held tool) keep the linearised correction
    rate ``|x| k_d / (1 - k_d)`` at about 45/s for a 10 N push with k_d = 0.9: a 20 ms time
    constant, stable at 200 Hz up to ~40 N pushes (the rate times the 5 ms period stays < 2).
    The paper (eq. 15 in mm and N implicitly) would be 1 mm, which chatters at 200 Hz here.
    Because P_U is block diagonal, W changes nothing when k_d = 0 (manual equals none).
    Whatever W, the motion the law adds along V is a non-negative multiple of e_V itself, so
    rotational and translational deviations shrink together at one rate; W sets that rate
    (with manual_coupling "joint", below).

    Manual compensation's coupling (``manual_coupling``). Eq. 15 literally is ONE 6-D
    direction D_e: ``"joint"``. Then a push of either kind corrects both kinds of deviation
    at one relative rate: manual corrects orientation during a translational push and
    position during a pivot, unlike the paper's results (sec. 5.2.1, Table I: manual's
    orientation error ~ none's; sec. 5.2.2, Table II: manual's position error ~ none's). The
    paper's text describes eqs. 15-17 applied per motion type: sec. 6, "the translational
    and rotational movements are not directly coupled with each other... when performing
    one of these two types of movements, any deviation error appearing on the other type of
    movement may not necessarily be compensated for"; sec. 4.2 (pivoting), "the compensation
    effect occurs only after the proper force is applied, though the act of rotating rather
    demands applied moments than forces". ``"per_type"`` is that reading: eqs. 15-17 on each
    3-D block alone (P_U is block diagonal because D is), ``D_e,r = (1 - k_d) P_U,r tau +
    k_d |tau| e_V,r`` (moments correct orientation) and ``D_e,p = (1 - k_d) P_U,p f + k_d |f|
    e_V,p`` (forces correct position), each projected on its own block, eq. 17 per block.
    So a pure force push corrects e_V,p only and a pure moment e_V,r only. Within a block
    the weights still set the rate (``manual_error_length`` for position,
    ``manual_error_angle`` for orientation); their ratio no longer matters.
    """

    c_U: Gain = 1.0
    c_V: Gain = 0.0
    k_d: float = 0.9
    k_V: Gain = 5.0
    linear_admittance: float = 0.005
    angular_admittance: float = 0.2
    manual_error_length: float = 0.01
    manual_error_angle: float = 0.1
    manual_coupling: str = "joint"
    hybrid_manual_above: float = 1.0
    hybrid_autonomous_below: float = 0.5
    diff_ik: DifferentialIKParams = dataclasses.field(default_factory=DifferentialIKParams)
    safety: SafetyParams = dataclasses.field(default_factory=SafetyParams)

    def check(self, path):
        gain_vector(f"{path}.c_U", self.c_U, high=1.0)
        gain_vector(f"{path}.c_V", self.c_V, high=1.0)
        gain_vector(f"{path}.k_V", self.k_V, high=MAX_K_V, unit="1/s")
        require_number(f"{path}.k_d", self.k_d, 0.0, 1.0)
        check_ranges(self, path, ADMITTANCE_RANGES)
        require(self.manual_coupling in MANUAL_COUPLINGS, f"{path}.manual_coupling",
                f"one of {MANUAL_COUPLINGS}", self.manual_coupling)
        require(self.hybrid_autonomous_below < self.hybrid_manual_above,
                f"{path}.hybrid_autonomous_below", "a number < hybrid_manual_above",
                self.hybrid_autonomous_below)
        require(isinstance(self.diff_ik, DifferentialIKParams), f"{path}.diff_ik",
                "a DifferentialIKParams", self.diff_ik)
        require(isinstance(self.safety, SafetyParams), f"{path}.safety", "a SafetyParams",
                self.safety)

    def admittance(self):
        """A as a 6-vector (rotation first): rad/s per N*m, then m/s per N."""
        return np.repeat([self.angular_admittance, self.linear_admittance], 3)

    def error_weights(self):
        """The diagonal of W (rotation first), 1/rad then 1/m: see the class docstring."""
        return np.repeat([1.0 / self.manual_error_angle, 1.0 / self.manual_error_length], 3)
