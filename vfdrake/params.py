"""Configuration of the cooperative controller, loadable with ``yaml_load_typed``.

Example::

    from pydrake.common.yaml import yaml_load_typed
    params = yaml_load_typed(schema=AdmittanceParams, data="{c_V: 0.2, k_V: 5.0}")
"""

import dataclasses
import math
import typing

import numpy as np

# A gain is a scalar or 6 per-component values in Drake order [rx, ry, rz, x, y, z], TCP frame.
Gain = typing.Union[typing.List[float], float]


def _require(condition, field, expected, value):
    if not condition:
        raise ValueError(f"{field}: expected {expected}, got {value!r}")


def _require_positive(owner, name, value, allow_zero=False):
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (
        value >= 0 if allow_zero else value > 0)
    _require(ok, f"{owner}.{name}", "a finite number >= 0" if allow_zero else
             "a finite number > 0", value)


def gain_vector(value, field, low=0.0, high=math.inf):
    """A gain (scalar or 6 values) as a 6-vector, ValueError naming ``field`` if out of form."""
    array = np.asarray(value, dtype=float).reshape(-1)
    ok = array.size in (1, 6) and np.all(np.isfinite(array)) and np.all(
        (array >= low) & (array <= high))
    _require(ok, field, f"a number or a list of 6 numbers, each in [{low}, {high}]", value)
    return np.broadcast_to(array, (6,)).copy()


@dataclasses.dataclass
class DifferentialIKParams:
    """Twist-to-joint-velocity stage (DifferentialIK): damping and limits.

    Args:
        singular_value_threshold: below this smallest singular value of J_WC (SI, mixed rad
            and m rows) damping starts rising; above it the solution is the exact
            (pseudo-)inverse. (est: about 3 deg of elbow bend from straight on a 1 m arm.)
        max_damping: the damping factor lambda reached at an exact singularity (est).
        joint_limit_margin: rad (or m) from a position limit inside which a joint that would
            move further toward the limit is frozen and the others take over (est).
        velocity_limit_scale: fraction of the plant's joint velocity limits to command, in
            (0, 1]; joint speeds are scaled together so the direction of motion is kept.
    """

    singular_value_threshold: float = 0.05
    max_damping: float = 0.05
    joint_limit_margin: float = 0.05
    velocity_limit_scale: float = 1.0

    def __post_init__(self):
        owner = "DifferentialIKParams"
        _require_positive(owner, "singular_value_threshold", self.singular_value_threshold)
        _require_positive(owner, "max_damping", self.max_damping, allow_zero=True)
        _require_positive(owner, "joint_limit_margin", self.joint_limit_margin, allow_zero=True)
        _require_positive(owner, "velocity_limit_scale", self.velocity_limit_scale)
        _require(self.velocity_limit_scale <= 1.0, f"{owner}.velocity_limit_scale",
                 "a number in (0, 1]", self.velocity_limit_scale)


@dataclasses.dataclass
class AdmittanceParams:
    """Gains of the virtual-fixture admittance law ``V = A C_U (P_U + C_V P_V) gamma + k_V e_V``.

    All twists are at the TCP C in W, Drake order ``[w; v]``.

    Args:
        c_U: compliance along the preferred subspace U, in [0, 1] (eq. 6); a number, or 6
            per-component values [rx, ry, rz, x, y, z] in the TCP frame (eq. 7).
        c_V: compliance along V, in [0, 1]: 0 hard guidance (the paper's choice, sec. 5),
            1 no guidance; scalar or 6 per-component values as c_U.
        k_d: manual compensation weight in [0, 1] (eq. 15); the paper's 0.9 (sec. 5.1).
        k_V: autonomous compensation gain, 1/s (eq. 18), >= 0; 0 is the paper's "no
            compensation" (eq. 6). The paper's 5 (sec. 5.2.1). Scalar or 6 components.
        linear_admittance: A for forces, m/s per N (est: 10 N -> 50 mm/s, a comfortable
            hands-on speed for 2-20 N guiding forces).
        angular_admittance: A for torques, rad/s per N*m (est: 1 N*m -> 11 deg/s).
        manual_error_length: m of deviation that counts as one unit of force direction in the
            manual law (eq. 15), see below (est).
        manual_error_angle: rad of deviation that counts as one unit, likewise (est).
        hybrid_manual_above: HybridCompensator switches to manual when the weighted error
            norm |W e_V| (units as above) rises above this.
        hybrid_autonomous_below: ... and back to autonomous when it falls below this; must
            be smaller (the gap is the hysteresis that stops chattering).
        diff_ik: DifferentialIKParams.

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
    rotational and translational deviations shrink together at one rate; W sets that rate.
    (So, unlike the paper's sec. 5.2.1, manual compensation here also corrects orientation
    during a translational push: the paper's decoupling came from its units and gains.)
    """

    c_U: Gain = 1.0
    c_V: Gain = 0.0
    k_d: float = 0.9
    k_V: Gain = 5.0
    linear_admittance: float = 0.005
    angular_admittance: float = 0.2
    manual_error_length: float = 0.01
    manual_error_angle: float = 0.1
    hybrid_manual_above: float = 1.0
    hybrid_autonomous_below: float = 0.5
    diff_ik: DifferentialIKParams = dataclasses.field(default_factory=DifferentialIKParams)

    def __post_init__(self):
        owner = "AdmittanceParams"
        gain_vector(self.c_U, f"{owner}.c_U", high=1.0)
        gain_vector(self.c_V, f"{owner}.c_V", high=1.0)
        gain_vector(self.k_V, f"{owner}.k_V")
        _require(isinstance(self.k_d, (int, float)) and 0.0 <= self.k_d <= 1.0,
                 f"{owner}.k_d", "a number in [0, 1]", self.k_d)
        for name in ("linear_admittance", "angular_admittance", "manual_error_length",
                     "manual_error_angle", "hybrid_manual_above", "hybrid_autonomous_below"):
            _require_positive(owner, name, getattr(self, name))
        _require(self.hybrid_autonomous_below < self.hybrid_manual_above,
                 f"{owner}.hybrid_autonomous_below", "a number < hybrid_manual_above",
                 self.hybrid_autonomous_below)
        _require(isinstance(self.diff_ik, DifferentialIKParams), f"{owner}.diff_ik",
                 "a DifferentialIKParams", self.diff_ik)

    def admittance(self):
        """A as a 6-vector (rotation first): rad/s per N*m, then m/s per N."""
        return np.repeat([self.angular_admittance, self.linear_admittance], 3)

    def error_weights(self):
        """The diagonal of W (rotation first), 1/rad then 1/m: see the class docstring."""
        return np.repeat([1.0 / self.manual_error_angle, 1.0 / self.manual_error_length], 3)
