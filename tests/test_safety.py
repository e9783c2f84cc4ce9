"""Unit tests of vfdrake.core.safety: configs, wall geometry and profile, fault rules."""

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

from vfdrake.config import BoxWall, PlaneWall, SafetyParams
from vfdrake.core.safety import (
    FAULT_REASONS,
    STATUS_FAULTS,
    ControllerFault,
    SafetyGovernor,
    WallSet,
    approach_speed_limit,
    cap_correction,
    latch_message,
    limit_twist,
    status_fault,
    wrench_fault,
)
from vfdrake.core.status import WrenchStatus

PERIOD = 0.005


def test_params_load_from_yaml_with_walls():
    params = yaml_load_typed(schema=SafetyParams, data="""
max_linear_speed: 0.1
planes: [{point: [0, 0, 0.1], normal: [0, 0, -1]}]
boxes: [{lower: [0.3, -0.1, 0], upper: [0.5, 0.1, 0.2], keep: outside}]
stale_cycles: 4
""")
    assert params.max_linear_speed == 0.1 and params.stale_cycles == 4
    assert params.planes[0].point == [0.0, 0.0, 0.1] and params.boxes[0].keep == "outside"


@pytest.mark.parametrize("kwargs, field", [
    (dict(max_linear_speed=-1.0), "max_linear_speed"),
    (dict(max_force=float("nan")), "max_force"),
    (dict(correction_max_linear_speed=0.0), "correction_max_linear_speed"),
    (dict(stale_cycles=-2), "stale_cycles"),
    (dict(wall_slow_zone=0.001), "wall_slow_zone"),
    (dict(planes=[{"point": [0, 0, 0]}]), "planes"),
])
def test_params_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=f"SafetyParams.{field}"):
        SafetyParams(**kwargs)


@pytest.mark.parametrize("make, message", [
    (lambda: PlaneWall(point=[0, 0]), "PlaneWall.point: expected a list of 3"),
    (lambda: PlaneWall(normal=[0, 0, 0]), "PlaneWall.normal: expected a non-zero"),
    (lambda: BoxWall(lower=[0, 0, 1], upper=[1, 1, 1]), "BoxWall.upper: expected each"),
    (lambda: BoxWall(keep="around"), "BoxWall.keep: expected one of \\('inside', 'outside'\\)"),
    (lambda: BoxWall(lower=["a", 0, 0]), "BoxWall.lower: expected a list of 3"),
])
def test_wall_validation_names_the_field(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_check_period_rejects_a_slow_zone_crossable_in_one_tick():
    params = SafetyParams(max_linear_speed=1.0, max_linear_acceleration=100.0,
                          wall_slow_zone=0.01)
    params.check_period(0.005)
    with pytest.raises(ValueError, match="wall_slow_zone"):
        params.check_period(0.02)
    with pytest.raises(ValueError, match="joint_limit_time_constant"):
        SafetyParams(joint_limit_time_constant=0.001).check_period(0.005)


def test_approach_speed_is_zero_at_and_beyond_the_wall_and_ramps_continuously():
    s = [-0.01, 0.0, 0.005, 0.01, 0.03, 0.1]
    np.testing.assert_allclose([approach_speed_limit(d, 0.25, 0.1) for d in s],
                               [0.0, 0.0, 0.05, 0.1, 0.25, 0.25])


def test_plane_wall_passes_sliding_motion_and_stops_approach_at_the_wall():
    walls = WallSet(SafetyParams(planes=[PlaneWall(point=[0, 0, 0], normal=[0, 0, -1])]))
    on_wall = np.zeros(3)
    np.testing.assert_allclose(walls.limit(on_wall, [0.1, 0.0, -0.2]), [0.1, 0.0, 0.0])
    np.testing.assert_allclose(walls.limit(on_wall, [0.0, 0.0, 0.2]), [0.0, 0.0, 0.2])
    far = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(walls.limit(far, [0.0, 0.0, -0.2]), [0.0, 0.0, -0.2])


def test_box_outside_geometry_outside_and_inside():
    walls = WallSet(SafetyParams(boxes=[BoxWall(lower=[0, 0, 0], upper=[1, 1, 1],
                                                keep="outside")]))
    normals, distances = walls.constraints(np.array([1.5, 0.5, 0.5]))
    np.testing.assert_allclose(normals, [[-1, 0, 0]])
    np.testing.assert_allclose(distances, [0.5])
    normals, distances = walls.constraints(np.array([0.9, 0.5, 0.5]))  # 0.1 deep, +x face
    np.testing.assert_allclose(normals, [[-1, 0, 0]])
    np.testing.assert_allclose(distances, [-0.1])
    retreat = SafetyParams().correction_max_linear_speed  # 0.1 deep: back out at this speed
    np.testing.assert_allclose(walls.limit([0.9, 0.5, 0.5], [-0.1, 0.0, 0.0]), [retreat, 0, 0])
    np.testing.assert_allclose(walls.limit([0.9, 0.5, 0.5], [0.1, 0.0, 0.0]), [0.1, 0, 0])


def test_a_tcp_slightly_beyond_a_wall_is_moved_back_gently():
    walls = WallSet(SafetyParams(planes=[PlaneWall(point=[0, 0, 0], normal=[0, 0, -1])]))
    time_constant = SafetyParams().wall_slow_zone / SafetyParams().max_linear_speed
    np.testing.assert_allclose(walls.limit([0, 0, -0.0003], [0.1, 0, -0.2]),
                               [0.1, 0, 0.0003 / time_constant])


def test_box_inside_is_six_walls():
    walls = WallSet(SafetyParams(boxes=[BoxWall(lower=[-1, -2, -3], upper=[1, 2, 3])]))
    np.testing.assert_allclose(walls.signed_distances([0, 0, 0]), [1, 1, 2, 2, 3, 3])


def test_straight_approach_at_full_speed_brakes_within_the_acceleration_cap():
    """limit_twist then the wall, as the controller applies them: the TCP stops short of the
    wall without crossing it, and the commanded acceleration never exceeds the cap."""
    params = SafetyParams(planes=[PlaneWall(point=[0, 0, -0.1], normal=[0, 0, -1])])
    walls = WallSet(params)
    p, V = np.zeros(3), np.zeros(6)
    accelerations = []
    for _ in range(600):
        V_new = limit_twist([0, 0, 0, 0, 0, -1.0], V, params, PERIOD)
        V_new[3:] = walls.limit(p, V_new[3:])
        accelerations.append(np.linalg.norm(V_new - V) / PERIOD)
        V = V_new
        p = p + PERIOD * V[3:]
        assert p[2] >= -0.1
    assert max(accelerations) <= params.max_linear_acceleration * (1 + 1e-9)
    assert -0.1 < p[2] < -0.0999  # it got to the wall


def test_far_target_correction_ramps_up_and_is_capped():
    params = SafetyParams()
    V, speeds = np.zeros(6), []
    for _ in range(100):
        V = cap_correction([0, 0, 0, 10.0, 0, 0], V, params, PERIOD)  # k_V e_V of a far target
        speeds.append(V[3])
    assert speeds[0] == pytest.approx(params.correction_max_linear_acceleration * PERIOD)
    assert max(speeds) == pytest.approx(params.correction_max_linear_speed)
    assert np.all(np.diff(speeds) >= 0)


@pytest.mark.parametrize("wrench, previous, repeats, expected", [
    ([0, 0, 0, 1, 2, 3], None, 0, ControllerFault.OK),
    ([0, 0, np.nan, 1, 2, 3], None, 0, ControllerFault.NON_FINITE),
    ([0, 0, 0, np.inf, 2, 3], None, 0, ControllerFault.NON_FINITE),
    ([0, 0, 0, 150, 0, 0], None, 0, ControllerFault.SATURATED),
    ([6, 0, 0, 0, 0, 0], None, 0, ControllerFault.SATURATED),
    ([0, 0, 0, 30, 0, 0], [0, 0, 0, 0, 0, 0], 0, ControllerFault.IMPLAUSIBLE_JUMP),
    ([0, 0, 0, 20, 0, 0], [0, 0, 0, 0, 0, 0], 0, ControllerFault.OK),
    ([2, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], 0, ControllerFault.IMPLAUSIBLE_JUMP),
    ([0, 0, 0, 1, 2, 3], [0, 0, 0, 1, 2, 3], 5, ControllerFault.STALE),
    ([0, 0, 0, 1, 2, 3], [0, 0, 0, 1, 2, 3], 4, ControllerFault.OK),
])
def test_wrench_fault_rules(wrench, previous, repeats, expected):
    params = SafetyParams(stale_cycles=4)
    assert wrench_fault(wrench, previous, repeats, params, PERIOD) == expected


def test_stale_check_is_off_by_default():
    assert wrench_fault(np.ones(6), np.ones(6), 10**6, SafetyParams(), PERIOD) == 0


@pytest.mark.parametrize("status, expected", [
    (0.0, ControllerFault.OK), (float(WrenchStatus.STALE), ControllerFault.STALE),
    (4.0, ControllerFault.UNKNOWN_STATUS),  # no source reports a jump (the controller checks)
    (9.0, ControllerFault.UNKNOWN_STATUS),
    (np.nan, ControllerFault.UNKNOWN_STATUS), (1.5, ControllerFault.UNKNOWN_STATUS),
])
def test_status_fault(status, expected):
    assert status_fault(status) == expected


# The mapping written out once more: a WrenchStatus added without a ControllerFault fails here.
EXPECTED_STATUS_FAULTS = {
    "OK": ControllerFault.OK,
    "SATURATED": ControllerFault.SATURATED,
    "NON_FINITE": ControllerFault.NON_FINITE,
    "STALE": ControllerFault.STALE,
    "SENSOR_FAULT": ControllerFault.SENSOR_FAULT,
    "RECORDS_LOST": ControllerFault.RECORDS_LOST,
}


def test_every_wrench_status_has_an_explicit_controller_fault():
    assert set(STATUS_FAULTS) == set(WrenchStatus)
    assert {status.name: fault for status, fault in STATUS_FAULTS.items()} == \
        EXPECTED_STATUS_FAULTS
    assert set(EXPECTED_STATUS_FAULTS) == {status.name for status in WrenchStatus}


@pytest.mark.parametrize("status", list(WrenchStatus), ids=lambda status: status.name)
def test_status_fault_maps_every_wrench_status_code(status):
    assert status_fault(float(status)) is EXPECTED_STATUS_FAULTS[status.name]
    assert status_fault(np.float64(status)) is EXPECTED_STATUS_FAULTS[status.name]


def test_every_controller_fault_has_a_one_line_reason():
    assert set(FAULT_REASONS) == set(ControllerFault)
    for reason in FAULT_REASONS.values():
        assert isinstance(reason, str) and reason and "\n" not in reason


def test_latch_message_names_source_time_code_name_and_reason():
    assert latch_message("controller", ControllerFault.SATURATED, 1.2349) == (
        "controller: fault latched at t = 1.235 s: SATURATED (1): "
        + FAULT_REASONS[ControllerFault.SATURATED])
    assert latch_message("x", 8, 0.0).startswith("x: fault latched at t = 0.000 s: "
                                                 "NON_FINITE_COMMAND (8): ")


def make_governor(**kwargs):
    return SafetyGovernor(SafetyParams(**kwargs), PERIOD, -np.ones(6), np.ones(6),
                          np.full(6, 2.0))


GOOD = dict(status=0.0, wrench=np.zeros(6), pose_error=np.zeros(6), robot_state=np.zeros(12))


@pytest.mark.parametrize("bad, expected", [
    (dict(status=float(WrenchStatus.STALE)), ControllerFault.STALE),
    (dict(status=42.0), ControllerFault.UNKNOWN_STATUS),
    (dict(wrench=np.full(6, np.nan)), ControllerFault.NON_FINITE),
    (dict(wrench=np.array([0, 0, 0, 0, 0, 200.0])), ControllerFault.SATURATED),
    (dict(wrench=np.array([0, 0, 0, 0, 0, 100.0])), ControllerFault.IMPLAUSIBLE_JUMP),
    (dict(pose_error=np.full(6, np.inf)), ControllerFault.NON_FINITE_TARGET),
    (dict(robot_state=np.r_[np.zeros(11), np.nan]), ControllerFault.NON_FINITE_STATE),
])
def test_governor_latches_each_fault_until_rearmed(bad, expected):
    governor = make_governor()
    memory = governor.initial_memory()
    assert governor.detect(memory, **GOOD) == ControllerFault.OK
    governor.limit_twist(memory, np.zeros(3), np.r_[0, 0, 0, 0.1, 0, 0], np.zeros(6))
    assert governor.detect(memory, **{**GOOD, **bad}) == expected
    np.testing.assert_array_equal(memory[1:13], 0.0)  # the rate-limiter history is cleared
    assert governor.detect(memory, **GOOD) == expected  # good input again: still latched
    SafetyGovernor.rearm(memory)
    assert governor.detect(memory, **GOOD) == ControllerFault.OK


def test_rearm_input_acts_once_on_a_rising_edge_with_status_ok():
    governor = make_governor()
    memory = governor.initial_memory()
    latch = {**GOOD, "status": float(WrenchStatus.STALE)}
    assert not governor.rearm_input(memory, 1.0, 0.0)  # an edge while armed: nothing
    governor.detect(memory, **latch)
    assert not governor.rearm_input(memory, 1.0, 0.0)  # still held: no new edge
    assert not governor.rearm_input(memory, 0.0, 0.0)
    assert not governor.rearm_input(memory, 1.0, float(WrenchStatus.STALE))  # status bad
    assert not governor.rearm_input(memory, 1.0, 0.0)  # that edge is spent
    assert SafetyGovernor.fault(memory) == ControllerFault.STALE
    assert not governor.rearm_input(memory, np.nan, 0.0)  # NaN is low
    assert governor.rearm_input(memory, 0.7, 0.0)  # a new edge, status OK: re-armed
    assert SafetyGovernor.fault(memory) == ControllerFault.OK


def test_rearm_keeps_the_wrench_checks_history():
    governor = make_governor(stale_cycles=3)
    memory = governor.initial_memory()
    for _ in range(5):  # frozen: STALE at the 5th
        governor.detect(memory, **{**GOOD, "wrench": np.ones(6)})
    assert SafetyGovernor.fault(memory) == ControllerFault.STALE
    SafetyGovernor.rearm(memory)
    assert governor.detect(memory, **{**GOOD, "wrench": np.ones(6)}) == ControllerFault.STALE
    SafetyGovernor.rearm(memory)
    jump = np.r_[0, 0, 0, 0, 0, 100.0]  # 1 N -> 100 N: a jump from the remembered wrench
    assert governor.detect(memory, **{**GOOD, "wrench": jump}) == ControllerFault.IMPLAUSIBLE_JUMP


def test_latch_keeps_the_first_reason():
    governor = make_governor()
    memory = governor.initial_memory()
    for status in (WrenchStatus.OK, WrenchStatus.STALE, WrenchStatus.NON_FINITE, WrenchStatus.OK):
        latched = governor.detect(memory, **{**GOOD, "status": float(status)})
    assert latched == ControllerFault.STALE


def test_governor_counts_repeated_wrenches_as_stale():
    governor = make_governor(stale_cycles=3)
    memory = governor.initial_memory()
    faults = [governor.detect(memory, **{**GOOD, "wrench": np.ones(6)}) for _ in range(6)]
    assert faults == [0, 0, 0, 0, ControllerFault.STALE, ControllerFault.STALE]


def test_governor_twist_caps_correction_then_limits_then_walls():
    governor = make_governor(planes=[PlaneWall(point=[0, 0, 0], normal=[0, 0, -1])])
    memory = governor.initial_memory()
    V = governor.limit_twist(memory, np.zeros(3), np.zeros(6), np.r_[0, 0, 0, 1.0, 0, -1.0])
    rise = SafetyParams().correction_max_linear_acceleration * PERIOD
    np.testing.assert_allclose(V, [0, 0, 0, rise / np.sqrt(2), 0, 0])  # at the wall: no -z


def test_governor_joints_accelerate_within_the_cap_scale_into_limits_and_guard_nan():
    governor = make_governor(max_joint_acceleration=100.0)  # 0.5 rad/s per tick
    memory = governor.initial_memory()
    J = np.eye(6)
    v = governor.limit_joint_velocity(memory, np.r_[4.0, 1.0, 0, 0, 0, 0], np.zeros(6), J)
    np.testing.assert_allclose(v, [0.5, 0.125, 0, 0, 0, 0])  # the segment toward the request
    for _ in range(10):
        v = governor.limit_joint_velocity(memory, np.r_[4.0, 1.0, 0, 0, 0, 0], np.zeros(6), J)
    np.testing.assert_allclose(v, [2.0, 0.5, 0, 0, 0, 0])  # then scaled to the 2 rad/s limit
    np.testing.assert_allclose(memory[1:7], J @ v)  # the twist it makes, for the next tick
    v = governor.limit_joint_velocity(memory, np.r_[np.nan, 0, 0, 0, 0, 0], np.zeros(6), J)
    np.testing.assert_array_equal(v, 0.0)
    assert SafetyGovernor.fault(memory) == ControllerFault.NON_FINITE_COMMAND


@pytest.mark.parametrize("text, message", [
    ("controller: {safety: {planes: [{point: [0, 1]}]}}",
     r"controller\.safety\.planes\[0\]\.point: expected a list"),
    ("controller: {safety: {max_linear_speed: fast}}", "max_linear_speed: expected a number"),
    ("controller: {safety: {boxes: [{keep: around}]}}",
     r"controller\.safety\.boxes\[0\]\.keep: expected one of \('inside'"),
    ("controller: {safety: {wall_slow_zone: 0.001}}", "controller.safety.wall_slow_zone: expected"),
    ("name: [x\n  :: bad", "not valid YAML"),
])
def test_scenario_safety_errors_are_one_line_and_name_the_field(text, message):
    from vfdrake.sim.scenario import ParseScenario
    with pytest.raises(ValueError, match=message) as error:
        ParseScenario(text)
    assert "\n" not in str(error.value)


# --- The final check of the sent command (SentCommandCheck) ---

def test_final_check_keeps_a_passing_command_and_moves_back_toward_the_previous_one():
    governor = make_governor(max_joint_acceleration=100.0)
    check = governor.final_check
    J = 0.01 * np.eye(6)  # twist = 0.01 v: within every cap for these v
    v = [0.5, 0.2, 0, 0, 0, 0]
    assert check.admissible(v, [0.0] * 6, [0.0] * 6, None, [0.0] * 6, J, None) == v
    # The linear speed may rise by 2.5 m/s^2 * 5 ms = 12.5 mm/s per tick: from a previous
    # 2 mm/s twist along x, a jump to 18 mm/s is cut to 14.5 mm/s on the segment from it.
    previous = [0, 0, 0, 0.2, 0, 0]
    out = check.admissible([0, 0, 0, 1.8, 0, 0], previous, (J @ previous).tolist(), None,
                           [0.0] * 6, J, None)
    np.testing.assert_allclose(out, [0, 0, 0, 1.45, 0, 0], rtol=1e-12)


def test_final_check_scales_toward_rest_when_the_previous_command_no_longer_passes():
    # A plane 0.1 mm ahead along +x: the rule allows 0.1 mm / 0.12 s = 0.83 mm/s toward it.
    governor = make_governor(planes=[PlaneWall(point=[1e-4, 0, 0], normal=[1, 0, 0])])
    J = np.eye(6)
    previous = [0, 0, 0, 0.002, 0, 0]  # 2 mm/s toward the wall: too fast here
    out = governor.final_check.admissible([0, 0, 0, 0.004, 0.0, 0], previous,
                                          previous, None, [0.0] * 6, J, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(out, [0, 0, 0, 1e-4 / 0.12, 0, 0], rtol=1e-12)


def test_final_check_projects_onto_a_wall_keeping_the_slide_and_moves_back_from_behind():
    governor = make_governor(planes=[PlaneWall(point=[0, 0, 0], normal=[1, 0, 0])])
    J = np.eye(6)
    # 1 mm behind the plane (x = 1 mm), pushing on into it and sliding along y.
    out = governor.final_check.admissible([0, 0, 0, 0.001, 0.001, 0], [0.0] * 6,
                                          [0, 0, 0, 0, 0.001, 0], None, [0.0] * 6, J,
                                          [0.001, 0.0, 0.0])
    np.testing.assert_allclose(out, [0, 0, 0, -0.001 / 0.12, 0.001, 0], rtol=1e-12)


def test_the_issue_25_case_the_sent_command_respects_the_wall_at_a_near_singularity():
    """s_min = 0.01, the TCP 0.1 mm from a plane, a twist into and along the wall: the
    command the governor sends (damped least squares of the limited twist, then the joint
    stage) approaches at most the 0.83 mm/s the wall allows; the stages alone gave up to
    36.7 mm/s more over these 50 cases."""
    from vfdrake.config import DifferentialIKParams
    from vfdrake.core.velocity_solver import JointVelocitySolver
    rng = np.random.default_rng(0)
    limits = (-np.full(6, 10.0), np.full(6, 10.0), np.full(6, 10.0))
    for _ in range(50):
        U, _, Vt = np.linalg.svd(rng.normal(size=(6, 6)))
        J = (U * np.r_[np.sort(rng.uniform(0.3, 1.5, 5))[::-1], 0.01]) @ Vt
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        tangent = np.cross(n, rng.normal(size=3))
        tangent /= np.linalg.norm(tangent)
        governor = SafetyGovernor(SafetyParams(planes=[PlaneWall(point=list(1e-4 * n),
                                                                 normal=list(n))]),
                                  PERIOD, *limits)
        solver = JointVelocitySolver(*limits, DifferentialIKParams(), PERIOD)
        memory = governor.initial_memory()
        V = np.r_[rng.normal(size=3) * 0.1, 0.05 * n + 0.15 * tangent]
        for _ in range(40):
            v = governor.command(memory, np.zeros(3), V, np.zeros(6), np.zeros(6), J,
                                 lambda V_safe: solver.solve(J, np.array(V_safe), np.zeros(6)))
            assert n @ (J @ v)[3:] <= 1e-4 / 0.12 + 1e-15
