"""Every limit holds on the joint velocity DifferentialIK sends (issue 25).

The property tests drive DifferentialIK itself (the command sent, not an intermediate twist)
with random Jacobians: singular values down to 1e-4, joints near their limits, the TCP on,
near or behind a plane, the inside of a box or a keep-out box, a twist into the wall and
along it that changes every tick (so the acceleration limit is active from the previous
command), split into guidance and correction as each compensation makes it. The TCP
integrates the realised twist, p += period (J v)_v, exactly as a kinematic arm to first
order; the joint positions q += period v. Each tick: no wall approached faster than the
rule, none crossed, behind a wall no motion deeper; speed caps and speed rise; the speed
beyond the guidance within the correction's cap; joint speed and position limits.

The end-to-end test is the issue's: AddCooperativeController on the test arms, the ideal
robot, a plane wall 1 mm ahead, the hand pushing into it and three times harder along it.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config import BoxWall, PlaneWall, SafetyParams
from vfdrake.core.safety import ControllerFault
from vfdrake.core.status import WrenchStatus
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.controller.diff_ik import DifferentialIK
from vfdrake.testing import FREE_TRANSLATION, Q_START, MakeTestArm, push_into_a_wall

PERIOD = 0.005
DEFAULTS = SafetyParams()
TIME_CONSTANT = DEFAULTS.wall_slow_zone / DEFAULTS.max_linear_speed  # 0.12 s
TOL = 1e-12  # rounding of a few dozen float operations on mm-sized numbers
TICKS = 6
PROPERTY = settings(max_examples=300, derandomize=True, deadline=None)
ARMS = {dof: MakeTestArm(dof) for dof in (6, 7)}
COMPENSATIONS = ("none", "manual", "autonomous", "hybrid")


def wall_rule(distance):
    """The fastest allowed approach toward a wall at ``distance`` (docs/safety.md), written
    out again here: distance / time constant, at most the speed cap; 0 at or behind it."""
    return min(max(distance, 0.0) / TIME_CONSTANT, DEFAULTS.max_linear_speed)


def plane_distance(normal, point, p):
    return float(normal @ (point - p))


def box_inside_constraints(lower, upper, p):
    """(normal, distance) of each face of a box the TCP must stay in."""
    constraints = []
    for axis in range(3):
        e = np.eye(3)[axis]
        constraints += [(e, upper[axis] - p[axis]), (-e, p[axis] - lower[axis])]
    return constraints


def box_outside_constraint(lower, upper, p):
    """(normal toward the box, signed distance: negative inside) of a keep-out box."""
    offset = np.clip(p, lower, upper) - p
    distance = np.linalg.norm(offset)
    if distance > 0:
        return offset / distance, distance
    depths = np.r_[p - lower, upper - p]
    face = int(np.argmin(depths))
    normal = np.zeros(3)
    normal[face % 3] = 1.0 if face < 3 else -1.0
    return normal, -depths[face]


class Scene:
    """One wall around the start position p0 (m) and its constraints at any p."""

    def __init__(self, kind, p0, normal, distance):
        self.kind = kind
        axis = int(np.argmax(np.abs(normal)))
        sign = 1.0 if normal[axis] > 0 else -1.0
        if kind == "plane":
            self.normal, self.point = normal, p0 + distance * normal
            self.params = SafetyParams(planes=[PlaneWall(point=list(self.point),
                                                         normal=list(normal))])
            return
        lower, upper = p0 - 0.3, p0 + 0.3
        if kind == "box_inside":  # a face `distance` ahead along +-axis
            (upper if sign > 0 else lower)[axis] = p0[axis] + sign * distance
        else:  # a keep-out box whose near face is `distance` ahead
            near = p0[axis] + sign * distance
            lower[axis], upper[axis] = sorted((near, near + sign * 0.3))
        self.lower, self.upper = lower, upper
        keep = "inside" if kind == "box_inside" else "outside"
        self.params = SafetyParams(boxes=[BoxWall(lower=list(lower), upper=list(upper),
                                                  keep=keep)])

    def constraints(self, p):
        if self.kind == "plane":
            return [(self.normal, plane_distance(self.normal, self.point, p))]
        if self.kind == "box_inside":
            return box_inside_constraints(self.lower, self.upper, p)
        return [box_outside_constraint(self.lower, self.upper, p)]


def random_jacobian(rng, dof, smallest):
    """A 6 x dof Jacobian with singular values in [0.2, 1.5] and the smallest = smallest."""
    U, _, Vt = np.linalg.svd(rng.normal(size=(6, dof)), full_matrices=True)
    s = np.sort(rng.uniform(0.2, 1.5, 6))[::-1]
    s[-1] = smallest
    return (U * s) @ Vt[:6]


def near_limit_positions(rng, plant, how_many):
    """Joint positions inside the limits, ``how_many`` joints within 0.06 rad of one."""
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    q = rng.uniform(lower + 0.3, upper - 0.3)
    for joint in rng.choice(len(q), size=how_many, replace=False):
        q[joint] = (upper[joint] - rng.uniform(0, 0.06) if rng.random() < 0.5
                    else lower[joint] + rng.uniform(0, 0.06))
    return q


def split(rng, compensation, V):
    """(V_WC_command, V_WC_correction) as the compensation would make them from the hand's
    twist V: none and manual (a redirected push) have no correction; autonomous adds one;
    hybrid is either, tick by tick."""
    if compensation == "hybrid":
        compensation = "manual" if rng.random() < 0.5 else "autonomous"
    if compensation == "manual":
        V = V + np.r_[rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.05]
    if compensation != "autonomous":
        return V, np.zeros(6)
    correction = np.r_[rng.normal(size=3) * 0.2, rng.normal(size=3) * 0.05]
    return V + correction, correction


def diff_ik(dof, params):
    plant, _ = ARMS[dof]
    system = DifferentialIK(plant, period=PERIOD, safety=params)
    return plant, system, system.CreateDefaultContext()


def check_tick(scene, p, u, u_previous, guidance):
    """The limits on the realised twist u = J v of one tick from p; returns the new p."""
    p_next = p + PERIOD * u[3:]
    for (normal, distance), (_, distance_next) in zip(scene.constraints(p),
                                                      scene.constraints(p_next)):
        assert normal @ u[3:] <= wall_rule(distance) + TOL, (distance, normal @ u[3:])
        assert distance_next >= min(distance, 0.0) - TOL  # never crossed, never deeper
    caps = ((slice(0, 3), DEFAULTS.max_angular_speed, DEFAULTS.max_angular_acceleration,
             DEFAULTS.correction_max_angular_speed),
            (slice(3, 6), DEFAULTS.max_linear_speed, DEFAULTS.max_linear_acceleration,
             DEFAULTS.correction_max_linear_speed))
    for part, max_speed, acceleration, correction in caps:
        speed, before = np.linalg.norm(u[part]), np.linalg.norm(u_previous[part])
        assert speed <= max_speed + TOL
        assert speed <= before + acceleration * PERIOD + TOL
        assert speed <= max(np.linalg.norm(guidance[part]) + correction, before) + TOL
    return p_next


@PROPERTY
@given(st.sampled_from([6, 7]), st.sampled_from(COMPENSATIONS),
       st.sampled_from(["plane", "box_inside", "box_outside"]),
       st.sampled_from(["on", "near", "behind"]), st.floats(-4.0, 0.0),
       st.integers(0, 2), st.integers(0, 2**32 - 1))
def test_the_sent_command_never_crosses_a_wall_nor_breaks_a_limit(
        dof, compensation, kind, placement, log_smallest, near_limits, seed):
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=3)
    if kind != "plane":  # a box's face: along an axis
        normal = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
    normal /= np.linalg.norm(normal)
    distance = {"on": 0.0, "near": rng.uniform(0.0, DEFAULTS.wall_slow_zone),
                "behind": -rng.uniform(1e-6, 2e-3)}[placement]
    p = rng.uniform(-0.5, 0.5, 3)
    scene = Scene(kind, p, normal, distance)
    plant, system, context = diff_ik(dof, scene.params)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    v_max = plant.GetVelocityUpperLimits()
    J = random_jacobian(rng, dof, 10.0 ** log_smallest)
    q = near_limit_positions(rng, plant, near_limits)
    tangent = np.cross(normal, rng.normal(size=3))
    tangent /= np.linalg.norm(tangent)
    u_previous = np.zeros(6)
    system.GetInputPort("J_WC").FixValue(context, J.ravel())
    system.GetInputPort("status").FixValue(context, [float(WrenchStatus.OK)])
    for _ in range(TICKS):
        hand = np.r_[rng.normal(size=3) * 0.5,
                     rng.uniform(0, 0.3) * normal + rng.uniform(0, 0.9) * tangent]
        V, correction = split(rng, compensation, hand)
        system.GetInputPort("V_WC_command").FixValue(context, V)
        system.GetInputPort("V_WC_correction").FixValue(context, correction)
        system.GetInputPort("robot_state").FixValue(context, np.concatenate((q, 0 * q)))
        system.GetInputPort("X_WC").FixValue(context, RigidTransform(p))
        context.get_mutable_discrete_state().SetFrom(
            system.EvalUniquePeriodicDiscreteUpdate(context))
        assert system.GetOutputPort("fault").Eval(context)[0] == ControllerFault.OK
        v = system.GetOutputPort("v_command").Eval(context)
        assert np.all(np.isfinite(v)) and np.all(np.abs(v) <= v_max + TOL)
        u = J @ v
        assert np.abs(system.GetOutputPort("V_WC_limited").Eval(context) - u).max() <= 1e-15
        p = check_tick(scene, p, u, u_previous, V - correction)
        q_next = q + PERIOD * v
        assert np.all(q_next <= np.maximum(q, upper) + TOL)  # no joint pushed past a limit
        assert np.all(q_next >= np.minimum(q, lower) - TOL)
        q, u_previous = q_next, u


# --- End to end, as the issue tried it ---

# The test arms' regular start (s_min 0.15 / 0.18) and two near-singular ones (elbow nearly
# straight: 3.2e-3; wrist: 6.5e-3 on the 6-DOF, elbow closer still: 8.0e-4 on the 7-DOF), as
# in benchmarks/wall_overshoot.py (which runs all 108 cases and prints the figures).
STARTS = {6: [Q_START[6], np.array([0.1, 0.5, 0.02, 0.2, 0.8, 0.1]),
              np.array([0.1, 0.5, 1.0, 0.2, 0.02, 0.1])],
          7: [Q_START[7], np.array([0.1, 0.5, 0.1, 0.02, 0.1, 0.9, 0.1]),
              np.array([0.1, 0.5, 0.1, 0.005, 0.1, 0.9, 0.1])]}
ONE_TICK_OF_BEND = 1e-5
"""m: the ideal robot integrates q, and the TCP's path over a tick bends away from the
straight step period * J v the walls are checked on, by about period^2 |v|^2 r / 2 for joint
speeds |v| at a radius r: (5 ms * 1.7 rad/s)^2 * 0.25 m / 2 = 9 um at the fastest of these
runs. The rule takes off the last tick's bend toward the wall (the drift), leaving only its
change from one tick to the next: 2.6 um at most over the 108 runs of the benchmark. A whole
tick's bend is allowed."""


@pytest.mark.parametrize("dof, start", [(dof, start) for dof in (6, 7) for start in range(3)])
@pytest.mark.parametrize("normal, compensation", [
    ([0, 0, -1], "autonomous"), ([1, 1, 0], "none"), ([-1, 1, 1], "none")])
def test_a_tcp_pushed_into_and_along_a_wall_never_gets_beyond_it(dof, start, normal,
                                                                 compensation):
    depth, fault = push_into_a_wall(*ARMS[dof], STARTS[dof][start], normal, compensation)
    assert fault == ControllerFault.OK
    assert depth <= ONE_TICK_OF_BEND
    assert depth > -1e-3  # it did reach the wall (the push is into it)


def test_an_unconnected_status_stops_the_first_tick_with_a_one_line_error():
    plant, tcp = ARMS[6]
    builder = DiagramBuilder()
    controller = AddCooperativeController(builder, plant, tcp, FREE_TRANSLATION, "none")
    simulator = Simulator(builder.Build())
    context = controller.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    controller.GetInputPort("X_WT").FixValue(context, RigidTransform())
    controller.GetInputPort("estimated_state").FixValue(context, np.zeros(12))
    controller.GetInputPort("wrench").FixValue(context, np.zeros(6))
    with pytest.raises(ValueError, match="controller::diff_ik: input port 'status' is not "
                                         "connected.*unchecked_status=True") as error:
        simulator.AdvanceTo(0.001)
    assert "\n" not in str(error.value)


def test_unchecked_status_is_an_explicit_choice_that_runs_without_one():
    plant, tcp = ARMS[6]
    builder = DiagramBuilder()
    controller = AddCooperativeController(builder, plant, tcp, FREE_TRANSLATION, "none",
                                          unchecked_status=True)
    simulator = Simulator(builder.Build())
    context = controller.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant_context = plant.CreateDefaultContext()
    q = np.array([0.1, 0.5, 1.0, 0.2, 0.8, 0.1])
    plant.SetPositions(plant_context, q)
    controller.GetInputPort("X_WT").FixValue(context, tcp.CalcPoseInWorld(plant_context))
    controller.GetInputPort("estimated_state").FixValue(context, np.r_[q, np.zeros(6)])
    controller.GetInputPort("wrench").FixValue(context, np.r_[0, 0, 0, 0, 10.0, 0])
    simulator.AdvanceTo(0.011)
    assert controller.GetOutputPort("fault").Eval(context)[0] == ControllerFault.OK
    assert math.hypot(*controller.GetOutputPort("V_WC_limited").Eval(context)[3:]) > 1e-3
