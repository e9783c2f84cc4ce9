"""Property tests of vfdrake.core.safety and the controller: no NaN/inf ever leaves, limits
always hold, walls are never crossed, the joint command never jumps, autonomous correction
never increases the deviation (ideal kinematics)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config import BoxWall, PlaneWall, SafetyParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.safety import (
    SafetyGovernor,
    WallSet,
    cap_correction,
    joint_velocity_scale,
    limit_twist,
)
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.testing import MakeTestArm

PERIOD = 0.005
PARAMS = SafetyParams()
TOL = 1e-9

any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
reasonable = st.floats(-10.0, 10.0)
vec3 = st.lists(reasonable, min_size=3, max_size=3).map(np.array)
twist = st.lists(reasonable, min_size=6, max_size=6).map(np.array)
wild_twist = st.lists(any_float, min_size=6, max_size=6).map(np.array)
unit3 = vec3.filter(lambda v: np.linalg.norm(v) > 1e-3).map(lambda v: v / np.linalg.norm(v))


def norms(V):
    return np.linalg.norm(V[:3]), np.linalg.norm(V[3:])


def within_caps(V, angular, linear):
    w, v = norms(V)
    return w <= angular * (1 + TOL) + TOL and v <= linear * (1 + TOL) + TOL


@st.composite
def previous_twists(draw, angular, linear):
    """A twist already within the given caps (what the previous tick commanded)."""
    V = draw(twist)
    w, v = norms(V)
    scale_w = min(1.0, angular / w) if w > 0 else 1.0
    scale_v = min(1.0, linear / v) if v > 0 else 1.0
    return np.concatenate([V[:3] * scale_w, V[3:] * scale_v])


@given(wild_twist, wild_twist)
def test_limit_twist_never_returns_non_finite(V, V_prev):
    assert np.all(np.isfinite(limit_twist(V, V_prev, PARAMS, PERIOD)))


@given(twist, previous_twists(PARAMS.max_angular_speed, PARAMS.max_linear_speed))
def test_limit_twist_holds_speed_and_acceleration(V, V_prev):
    V_out = limit_twist(V, V_prev, PARAMS, PERIOD)
    assert within_caps(V_out, PARAMS.max_angular_speed, PARAMS.max_linear_speed)
    assert within_caps(V_out - V_prev, PARAMS.max_angular_acceleration * PERIOD,
                       PARAMS.max_linear_acceleration * PERIOD)


@given(wild_twist, wild_twist)
def test_cap_correction_never_returns_non_finite(V, V_prev):
    assert np.all(np.isfinite(cap_correction(V, V_prev, PARAMS, PERIOD)))


@given(twist, previous_twists(PARAMS.correction_max_angular_speed,
                              PARAMS.correction_max_linear_speed))
def test_cap_correction_holds_caps_and_keeps_direction(V, V_prev):
    V_out = cap_correction(V, V_prev, PARAMS, PERIOD)
    assert within_caps(V_out, PARAMS.correction_max_angular_speed,
                       PARAMS.correction_max_linear_speed)
    rise_w, rise_v = np.subtract(norms(V_out), norms(V_prev))
    assert rise_w <= PARAMS.correction_max_angular_acceleration * PERIOD + TOL
    assert rise_v <= PARAMS.correction_max_linear_acceleration * PERIOD + TOL
    for part in (slice(0, 3), slice(3, 6)):  # a non-negative multiple of the request
        scale = np.linalg.norm(V_out[part]) / max(np.linalg.norm(V[part]), 1e-300)
        np.testing.assert_allclose(V_out[part], scale * V[part], atol=1e-12)
        assert scale <= 1 + TOL


@st.composite
def wall_sets(draw):
    """Random planes and boxes, all at least 2 cm from the origin (where the TCP starts)."""
    planes = [PlaneWall(point=list(n * draw(st.floats(0.02, 0.5))), normal=list(n))
              for n in draw(st.lists(unit3, max_size=4))]
    boxes = []
    for keep in draw(st.lists(st.sampled_from(["inside", "outside"]), max_size=3)):
        center = draw(vec3) * 0.05
        half = np.array(draw(st.lists(st.floats(0.01, 0.3), min_size=3, max_size=3)))
        if keep == "inside":  # contains the origin with 2 cm to spare
            lower, upper = np.minimum(center - half, -0.02), np.maximum(center + half, 0.02)
        else:  # keeps 2 cm off the origin
            lower = center - half
            if np.all(np.abs(np.clip(0.0, lower, lower + 2 * half)) < 0.02):
                lower = lower + np.sign(center + 1e-9) * (np.abs(lower).max() + 0.02)
            upper = lower + 2 * half
        boxes.append(BoxWall(lower=list(lower), upper=list(upper), keep=keep))
    return SafetyParams(planes=planes, boxes=boxes)


@given(wall_sets(), vec3, wild_twist.map(lambda V: V[3:]))
def test_wall_limit_is_finite_and_never_speeds_up_on_the_allowed_side(params, p, v):
    walls = WallSet(params)
    v_out = walls.limit(p, v)
    assert np.all(np.isfinite(v_out))
    if np.all(np.isfinite(v)) and np.all(walls.signed_distances(p) >= 0):
        assert math.hypot(*v_out) <= math.hypot(*v) * (1 + TOL) + TOL


@given(wall_sets(), st.lists(vec3, min_size=1, max_size=40))
def test_tcp_moving_with_limited_velocity_never_crosses_a_wall(params, pushes):
    """Any push sequence, each held for many ticks, scaled to the speed cap: the TCP
    integrating the limited velocity stays on the allowed side of every wall."""
    walls = WallSet(params)
    p = np.zeros(3)
    assert np.all(walls.signed_distances(p) > 0)
    for push in pushes:
        for _ in range(25):
            v = WallSet.limit(walls, p, push * (params.max_linear_speed / 10.0))
            allowed = walls.signed_distances(p) / (params.wall_slow_zone /
                                                   params.max_linear_speed)
            normals, _ = walls.constraints(p)
            assert np.all(normals @ v <= np.maximum(allowed, 0) + TOL)
            p = p + PERIOD * v
            assert np.all(walls.signed_distances(p) >= -1e-12)


joint_vectors = st.lists(reasonable, min_size=6, max_size=6).map(np.array)


@given(joint_vectors, joint_vectors, st.lists(joint_vectors, min_size=1, max_size=10))
def test_joint_scaling_holds_limits_keeps_direction_never_crosses(v_max_raw, q0_raw, pushes):
    v_max = np.abs(v_max_raw) + 0.1
    q_lower, q_upper = -np.full(6, 2.0), np.full(6, 2.0)
    q = np.clip(q0_raw / 6.0, -1.9, 1.9)
    for push in pushes:
        for _ in range(20):
            v = push * joint_velocity_scale(push, q, q_lower, q_upper, v_max, 0.1)
            assert np.all(np.abs(v) <= v_max * (1 + TOL))
            scale = np.linalg.norm(v) / max(np.linalg.norm(push), 1e-300)
            np.testing.assert_allclose(v, scale * push, atol=1e-12)
            q = q + PERIOD * v
            assert np.all(q <= q_upper + 1e-12) and np.all(q >= q_lower - 1e-12)


@given(st.lists(any_float, min_size=6, max_size=6), st.lists(any_float, min_size=6, max_size=6))
def test_joint_scale_is_in_unit_interval_for_any_input(v, q):
    with np.errstate(over="ignore"):  # q near 1e308: distance / time_constant is inf, fine
        scale = joint_velocity_scale(np.array(v), np.array(q), -np.ones(6), np.ones(6),
                                     np.full(6, np.inf), 0.1)
    assert 0.0 <= scale <= 1.0


@given(st.lists(unit3, min_size=0, max_size=2), vec3, st.floats(0.5, 200.0))
def test_capped_autonomous_correction_never_increases_deviation(preferred, p_T, k_V):
    """Ideal kinematic TCP (p integrates v), no force, linear fixture along `preferred`:
    the deviation |P_V (p_T - p)| never grows, whatever the gain and distance."""
    D = np.array(preferred).reshape(-1, 3).T
    full_rank = D.shape[1] and np.linalg.matrix_rank(D) == D.shape[1]
    P_U = D @ np.linalg.solve(D.T @ D, D.T) if full_rank else np.zeros((3, 3))
    P_V = np.eye(3) - P_U
    k_V = min(k_V, 1.0 / PERIOD)
    p, V_prev = np.zeros(3), np.zeros(6)
    deviation = np.linalg.norm(P_V @ p_T)
    for _ in range(200):
        V_prev = cap_correction(np.concatenate([np.zeros(3), k_V * P_V @ (p_T - p)]), V_prev,
                                PARAMS, PERIOD)
        p = p + PERIOD * V_prev[3:]
        new_deviation = np.linalg.norm(P_V @ (p_T - p))
        assert new_deviation <= deviation + 1e-12
        deviation = new_deviation


matrices = st.lists(reasonable, min_size=36, max_size=36).map(lambda x: np.array(x).reshape(6, 6))


@given(matrices, st.integers(0, 5), st.lists(twist, min_size=1, max_size=8))
def test_joint_command_never_jumps_even_at_a_singularity(J, rank_drop, twists):
    """Whatever the twists and however singular J, the governor's joint command changes by
    at most max_joint_acceleration * period per tick and stays within the limits."""
    U, s, Vt = np.linalg.svd(J)
    s[6 - rank_drop:] = 0.0  # drop rank_drop singular values
    J = (U * s) @ Vt
    governor = SafetyGovernor(PARAMS, PERIOD, -np.full(6, 2.0), np.full(6, 2.0), np.full(6, 1.5))
    memory = governor.initial_memory()
    q, v_previous = np.zeros(6), np.zeros(6)
    for V in twists:
        for _ in range(5):
            V_safe = governor.limit_twist(memory, np.zeros(3), V, np.zeros(6))
            v_solution = np.linalg.lstsq(J, V_safe, rcond=None)[0]  # any solver, wild output
            v = governor.limit_joint_velocity(memory, v_solution, q, J)
            assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= 1.5 * (1 + TOL))
            assert np.all(np.abs(v - v_previous)
                          <= PARAMS.max_joint_acceleration * PERIOD * (1 + TOL) + TOL)
            q, v_previous = q + PERIOD * v, v


def _controller_on_the_test_arm(compensation):
    plant, tcp = MakeTestArm(6)
    fixture = VirtualFixture(linear=[[0, 1, 0]], angular=[[0, 0, 1]], frame="target")
    controller = AddCooperativeController(DiagramBuilder(), plant, tcp, fixture, compensation)
    return plant, controller, controller.CreateDefaultContext()


CONTROLLERS = {}
poses = st.tuples(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
                  st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))


@given(st.sampled_from(["none", "manual", "autonomous", "hybrid"]), wild_twist, poses,
       st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6), st.integers(1, 4))
def test_controller_output_is_finite_and_within_limits_for_any_input(
        compensation, wrench, target, q, ticks):
    """Any wrench (NaN and inf included), target pose and configuration: v_command is
    finite and within the joint limits, the twist within the Cartesian caps."""
    if compensation not in CONTROLLERS:
        CONTROLLERS[compensation] = _controller_on_the_test_arm(compensation)
    plant, controller, context = CONTROLLERS[compensation]
    context.SetTime(0.0)
    context.get_mutable_discrete_state().SetFrom(controller.CreateDefaultContext()
                                                 .get_discrete_state())
    rpy, p = target
    controller.GetInputPort("X_WT").FixValue(context, RigidTransform(RollPitchYaw(rpy), p))
    controller.GetInputPort("estimated_state").FixValue(context, np.r_[q, np.zeros(6)])
    controller.GetInputPort("status").FixValue(context, [0.0])
    for _ in range(ticks):
        controller.GetInputPort("wrench").FixValue(context, wrench / ticks)
        context.get_mutable_discrete_state().SetFrom(
            controller.EvalUniquePeriodicDiscreteUpdate(context))
        v = controller.GetOutputPort("v_command").Eval(context)
        V = controller.GetOutputPort("V_WC_limited").Eval(context)
        assert np.all(np.isfinite(v)) and np.all(np.isfinite(V))
        assert np.all(np.abs(v) <= plant.GetVelocityUpperLimits() * (1 + TOL))
        assert within_caps(V, PARAMS.max_angular_speed, PARAMS.max_linear_speed)
