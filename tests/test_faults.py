"""Fault injection in a running simulation of the controller on an ideal kinematic robot
(q integrates v_command exactly): each fault stops the robot at the first controller tick
after it appears and keeps it stopped, with its reason, until re-armed.

The second half repeats the main ones on the simulated station (PA10 plant, servo, F/T
chain, surgeon).
"""

import logging

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_dump_typed
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from vfdrake.config import AdmittanceParams, PlaneWall, SafetyParams
from vfdrake.config.faults import SensorFaultParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.safety import FAULT_REASONS, ControllerFault
from vfdrake.core.status import WrenchStatus
from vfdrake.sim.scenario import ParseScenario, Scenario
from vfdrake.sim.station import MakePA10Station
from vfdrake.testing import ALONG_Y_SCENARIO, CONTROLLER_PERIOD, ControllerLoop

PERIOD = CONTROLLER_PERIOD
PUSH = np.array([0, 0, 0, 0, 10.0, 0])  # 10 N along the fixture's y
ALONG_Y = VirtualFixture(linear=[[0, 1, 0]])


def FaultRig(compensation="autonomous", fixture=ALONG_Y, params=None,
             target_offset=RigidTransform(), dof=6):
    """Test arm + ideal robot + controller, every controller input fixed by the test."""
    return ControllerLoop(dof, fixture, compensation, params, target_offset)


def moving_rig(params=None):
    rig = FaultRig(params=params)
    rig.set("wrench", PUSH)
    rig.run_for(0.2 + 0.0023)  # moving, and between two ticks
    assert np.abs(rig.output("v_command")).max() > 1e-3
    return rig


def assert_stops_and_stays_stopped(rig, expected, restore):
    """After the fault was injected between ticks: zero at the next tick; still zero with
    good inputs restored; moving again only after a re-arm."""
    rig.to_next_tick()
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == expected
    restore()
    q_stopped = rig.q()
    rig.run_for(0.3)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    np.testing.assert_array_equal(rig.q(), q_stopped)
    assert rig.output("fault")[0] == expected
    rig.set("rearm", [1.0])
    rig.to_next_tick()
    rig.set("rearm", [0.0])
    rig.run_for(0.1)
    assert rig.output("fault")[0] == ControllerFault.OK
    assert np.abs(rig.output("v_command")).max() > 1e-4


def restore_all(rig):
    def restore():
        rig.set("wrench", PUSH)
        rig.set("status", [float(WrenchStatus.OK)])
        rig.set("X_WT", rig.X_WT)
    return restore


@pytest.mark.parametrize("code", [WrenchStatus.SATURATED, WrenchStatus.NON_FINITE,
                                  WrenchStatus.STALE])
def test_ft_chain_status_fault_stops_within_one_tick_and_latches(code):
    rig = moving_rig()
    rig.set("status", [float(code)])
    assert_stops_and_stays_stopped(rig, int(code), restore_all(rig))


@pytest.mark.parametrize("status", [9.0, np.nan, 0.5])
def test_unknown_status_code_stops(status):
    rig = moving_rig()
    rig.set("status", [status])
    assert_stops_and_stays_stopped(rig, ControllerFault.UNKNOWN_STATUS, restore_all(rig))


@pytest.mark.parametrize("wrench, expected", [
    (np.r_[0, 0, 0, 0, np.nan, 0], ControllerFault.NON_FINITE),
    (np.r_[np.inf, 0, 0, 0, 10.0, 0], ControllerFault.NON_FINITE),
    (np.r_[0, 0, 0, 0, 150.0, 0], ControllerFault.SATURATED),  # beyond the mini45's 145 N
    (np.r_[0, 0, 0, 0, 40.0, 0], ControllerFault.IMPLAUSIBLE_JUMP),  # +30 N in one tick
])
def test_bad_wrench_stops_within_one_tick_and_latches(wrench, expected):
    rig = moving_rig()
    rig.set("wrench", wrench)
    assert_stops_and_stays_stopped(rig, expected, restore_all(rig))


def test_frozen_wrench_is_stale_after_the_configured_cycles():
    rig = FaultRig(params=AdmittanceParams(safety=SafetyParams(stale_cycles=3)))
    for tick in range(40):  # a live sensor: the reading changes every tick
        rig.set("wrench", PUSH + 0.01 * np.sin(tick))
        rig.to_next_tick()
    assert rig.output("fault")[0] == ControllerFault.OK
    assert np.abs(rig.output("v_command")).max() > 1e-3
    for _ in range(3):  # then the same bits for ever: a frozen sensor
        rig.to_next_tick()
        assert rig.output("fault")[0] == ControllerFault.OK
    rig.to_next_tick()  # the 4th repeat
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.STALE


# --- Re-arm is edge-triggered: holding it high never disables a check ---

def test_a_wrench_jump_latches_while_rearm_is_held_high():
    rig = moving_rig()
    rig.set("rearm", [1.0])  # held from now on
    rig.run_for(0.1)
    assert rig.output("fault")[0] == ControllerFault.OK
    rig.set("wrench", np.r_[0, 0, 0, 0, 100.0, 0])  # 10 -> 100 N in one tick
    rig.to_next_tick()
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.IMPLAUSIBLE_JUMP
    rig.set("wrench", PUSH)  # good inputs, rearm still held: stays latched
    rig.run_for(0.2)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.IMPLAUSIBLE_JUMP


def test_a_frozen_wrench_becomes_stale_while_rearm_is_held_high():
    rig = FaultRig(params=AdmittanceParams(safety=SafetyParams(stale_cycles=3)))
    rig.set("rearm", [1.0])
    for tick in range(40):  # a live sensor
        rig.set("wrench", PUSH + 0.01 * np.sin(tick))
        rig.to_next_tick()
    assert rig.output("fault")[0] == ControllerFault.OK
    for _ in range(3):  # frozen: OK for stale_cycles repeats
        rig.to_next_tick()
        assert rig.output("fault")[0] == ControllerFault.OK
    rig.to_next_tick()
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.STALE


def latch_by_status(rig, code=WrenchStatus.SATURATED):
    rig.set("status", [float(code)])
    rig.to_next_tick()
    assert rig.output("fault")[0] == code
    rig.set("status", [float(WrenchStatus.OK)])
    rig.to_next_tick()


def test_a_rising_edge_rearms_exactly_once():
    rig = moving_rig()
    latch_by_status(rig)
    rig.set("rearm", [1.0])  # the rising edge
    rig.run_for(0.1)
    assert rig.output("fault")[0] == ControllerFault.OK
    assert np.abs(rig.output("v_command")).max() > 1e-4
    latch_by_status(rig, WrenchStatus.STALE)  # a new fault, rearm still held high
    rig.run_for(0.3)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.STALE
    rig.set("rearm", [0.0])
    rig.to_next_tick()
    assert rig.output("fault")[0] == ControllerFault.STALE  # a falling edge does nothing
    rig.set("rearm", [1.0])
    rig.to_next_tick()
    assert rig.output("fault")[0] == ControllerFault.OK


def test_rearm_while_the_status_is_not_ok_does_nothing():
    rig = moving_rig()
    rig.set("status", [float(WrenchStatus.STALE)])
    rig.to_next_tick()
    rig.set("rearm", [1.0])  # pressed while the F/T chain is unhealthy
    rig.run_for(0.1)
    assert rig.output("fault")[0] == ControllerFault.STALE
    rig.set("status", [float(WrenchStatus.OK)])  # healthy again, rearm still held
    rig.run_for(0.1)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.STALE
    rig.set("rearm", [0.0])  # release and press again
    rig.to_next_tick()
    rig.set("rearm", [1.0])
    rig.to_next_tick()
    assert rig.output("fault")[0] == ControllerFault.OK


def test_a_rising_edge_while_armed_changes_nothing():
    rig, same = moving_rig(), moving_rig()
    rig.set("rearm", [1.0])
    rig.run_for(0.1)
    same.run_for(0.1)
    np.testing.assert_array_equal(rig.output("v_command"), same.output("v_command"))


# --- One log line per latch, through Drake's logger ---

def drake_records(caplog):
    return [record for record in caplog.records if record.name == "drake"]


def test_a_latch_is_logged_once_with_code_name_reason_and_time(caplog):
    caplog.set_level(logging.INFO, logger="drake")
    rig = moving_rig()  # armed for 0.2 s: nothing logged
    assert drake_records(caplog) == []
    rig.set("status", [float(WrenchStatus.SATURATED)])  # from t = 0.2023
    rig.run_for(0.3)  # latched at the tick at 0.205, then held for 60 ticks
    records = drake_records(caplog)
    assert len(records) == 1 and records[0].levelno == logging.WARNING
    assert records[0].getMessage() == (
        "controller::diff_ik: fault latched at t = 0.205 s: SATURATED (1): "
        + FAULT_REASONS[ControllerFault.SATURATED])
    rig.set("status", [float(WrenchStatus.OK)])
    rig.set("rearm", [1.0])
    rig.run_for(0.1)  # re-armed: nothing more
    assert len(drake_records(caplog)) == 1
    rig.set("X_WT", RigidTransform(np.array([0.3, np.nan, 0.5])))  # a second latch
    rig.run_for(0.1)
    records = drake_records(caplog)
    assert len(records) == 2
    assert "NON_FINITE_TARGET (5)" in records[1].getMessage()


def test_non_finite_target_stops_within_one_tick_and_latches():
    rig = moving_rig()
    rig.set("X_WT", RigidTransform(np.array([0.3, np.nan, 0.5])))
    assert_stops_and_stays_stopped(rig, ControllerFault.NON_FINITE_TARGET, restore_all(rig))


def test_non_finite_robot_state_stops_and_latches_without_crashing():
    rig = moving_rig()
    q = rig.q()
    rig.context.get_mutable_discrete_state(0).SetFromVector(np.r_[q[:-1], np.nan])
    rig.to_next_tick()
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == ControllerFault.NON_FINITE_STATE
    assert np.isnan(rig.output("e")).all()  # the errors say "unknown", not a crash
    rig.run_for(0.2)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)


def test_far_target_autonomous_correction_never_exceeds_the_caps():
    """The paper's Discussion: a target defined by mistake 30 cm and 0.5 rad away, with
    autonomous compensation on. The robot creeps toward it within the caps, no jump."""
    safety = SafetyParams()
    rig = FaultRig(target_offset=RigidTransform(RollPitchYaw(0.5, 0, 0), [0.3, 0, 0]),
                   fixture=ALONG_Y, params=AdmittanceParams(k_V=5.0, safety=safety))
    rig.run_for(1e-4)  # the tick at t = 0
    previous = rig.output("V_WC_limited")
    for _ in range(200):  # 1 s
        rig.to_next_tick()
        V = rig.output("V_WC_limited")
        assert np.linalg.norm(V[3:]) <= safety.correction_max_linear_speed * (1 + 1e-9)
        assert np.linalg.norm(V[:3]) <= safety.correction_max_angular_speed * (1 + 1e-9)
        rise = np.linalg.norm(V[3:]) - np.linalg.norm(previous[3:])
        assert rise <= safety.correction_max_linear_acceleration * PERIOD + 1e-9
        previous = V
    assert np.linalg.norm(V[3:]) == pytest.approx(safety.correction_max_linear_speed, rel=1e-3)


def test_hybrid_does_not_move_on_its_own_toward_a_far_target():
    rig = FaultRig(compensation="hybrid",
                   target_offset=RigidTransform(RollPitchYaw(0.5, 0, 0), [0.3, 0, 0]))
    q0 = rig.q()
    rig.run_for(0.5)
    np.testing.assert_array_equal(rig.q(), q0)


def test_tcp_never_crosses_a_wall_while_pushed_into_it():
    free = VirtualFixture(linear=np.eye(3).tolist())  # every translation preferred
    rig = FaultRig(compensation="none", fixture=free)
    p0 = rig.output("X_WC").translation()
    wall_x = p0[0] + 0.02
    params = AdmittanceParams(safety=SafetyParams(
        planes=[PlaneWall(point=[wall_x, 0, 0], normal=[1, 0, 0])]))
    rig = FaultRig(compensation="none", fixture=free, params=params)
    xs = []
    for tick in range(300):  # 1.5 s: the free motion would go 30 cm
        ramp = min(1.0, tick / 20)  # a hand's push builds up over 0.1 s
        rig.set("wrench", ramp * np.r_[0, 0, 0, 40.0, 8.0, 0])  # 40 N into the wall, 8 along
        rig.run_for(0.005)
        xs.append(rig.output("X_WC").translation()[0])
    assert max(xs) <= wall_x + 1e-6  # DLS tracking is exact to ~1e-9 here
    assert max(xs) > wall_x - 1e-3  # it got there
    assert rig.output("X_WC").translation()[1] - p0[1] > 0.03  # and slides along it


fixtures = st.sampled_from([
    VirtualFixture(linear=[[0, 1, 0]]),
    VirtualFixture(linear=[[1, 0, 0], [0, 0, 1]]),
    VirtualFixture(angular=[[0, 0, 1]]),
    VirtualFixture(linear=[[0, 0, 1]], angular=[[0, 0, 1]], frame="target"),
    VirtualFixture(),
])
offsets = st.tuples(st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3),
                    st.lists(st.floats(-0.03, 0.03), min_size=3, max_size=3))


@settings(max_examples=12)
@given(fixtures, offsets, st.floats(1.0, 20.0))
def test_autonomous_compensation_never_increases_the_deviation(fixture, offset, k_V):
    """No force, ideal kinematic robot: |e_V| (rad and m parts) never grows, tick by tick."""
    rpy, p = offset
    rig = FaultRig(fixture=fixture, params=AdmittanceParams(k_V=k_V),
                   target_offset=RigidTransform(RollPitchYaw(rpy), p))
    e_V = rig.output("e_V")
    for _ in range(60):
        rig.to_next_tick()
        new = rig.output("e_V")
        assert np.all(np.isfinite(new))
        rotation, translation = np.linalg.norm(e_V[:3]), np.linalg.norm(e_V[3:])
        # A tick's joint step follows the Jacobian's tangent, so correcting one part moves the
        # other by a second-order term (~1e-9 here: 1e-4 rad or m steps); a part already at
        # zero may pick that up. First-order growth would be ~1e-4 of the other part.
        assert np.linalg.norm(new[:3]) <= rotation + 1e-9 + 1e-6 * translation
        assert np.linalg.norm(new[3:]) <= translation + 1e-9 + 1e-6 * rotation
        e_V = new


# --- The same on the simulated station: PA10 plant, servo, F/T chain, surgeon (1538 Hz) ---

STATION_BASE = ALONG_Y_SCENARIO + """
name: safety
hand: {grasp_time: 0.3, off_axis_force_rms: 0.0, wrist_torque_rms: 0.0}
"""
PUSHING = "motion: {kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.08, period: 3.0}\n"
DRIVERS = pytest.mark.parametrize("driver", [
    "",  # the servo's defaults: a pure PI velocity loop
    # the PA10 driver of models/scenarios: integral leak and Coulomb friction
    "servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }\n",
], ids=["pure_PI", "scenario_driver"])


class StationRun:
    """A PA10 station of STATION_BASE + ``extra`` YAML, simulated step by step."""

    def __init__(self, extra):
        self.station = MakePA10Station(ParseScenario(STATION_BASE + extra))
        self.simulator = Simulator(self.station)
        self.context = self.simulator.get_mutable_context()
        self.controller = self.station.GetSubsystemByName("controller")

    def advance_to(self, t):
        self.simulator.AdvanceTo(t)

    def output(self, name):
        return self.station.GetOutputPort(name).Eval(self.context)

    def controller_output(self, name):
        return self.controller.GetOutputPort(name).Eval(
            self.controller.GetMyContextFromRoot(self.context))

    def p_WC(self):
        return self.station.X_WC(self.output("robot_state")[:6]).translation()


# A scheduled sensor fault per kind (through the scenario's ``faults:``), the WrenchStatus the
# F/T chain reports at its tick at ``flagged`` (s), and the fault the controller latches at its
# next tick. A spike the chain does not flag: the controller's own jump check catches it.
STATION_FAULTS = pytest.mark.parametrize("fault, status, flagged, code", [
    ("{kind: saturation, start: 0.8023, duration: 0.001}", WrenchStatus.SATURATED, 0.805,
     ControllerFault.SATURATED),
    ("{kind: nan, start: 0.8023, duration: 0.001}", WrenchStatus.NON_FINITE, 0.805,
     ControllerFault.NON_FINITE),
    # no samples from 0.8023: the ticks at 0.810 and 0.815 are the stale_cycles = 2
    ("{kind: freeze, start: 0.8023, duration: 0.02}", WrenchStatus.STALE, 0.815,
     ControllerFault.STALE),
    # +200 N along z of S for 5 of the 8 samples before 0.805: +34 N through the 10 Hz filter
    ("{kind: spike, start: 0.8023, duration: 0.0027, wrench: [0, 0, 0, 0, 0, 200.0]}",
     WrenchStatus.OK, 0.805, ControllerFault.IMPLAUSIBLE_JUMP),
], ids=["saturation", "nan", "freeze", "spike"])


@DRIVERS
@STATION_FAULTS
@pytest.mark.slow
def test_station_sensor_fault_stops_at_the_next_tick_and_stays_stopped(
        fault, status, flagged, code, driver, caplog):
    """A mini45 fault on the scenario's schedule: the F/T chain flags it at its next 200 Hz
    tick; the controller stops at its first tick after that (5 ms later: both are discrete
    state updated at the same instants), logs it once and stays stopped while the surgeon
    keeps pushing."""
    caplog.set_level(logging.INFO, logger="drake")
    run = StationRun(PUSHING + "compensation: autonomous\n" + driver + f"faults: [{fault}]\n")
    run.advance_to(0.8023)  # pushed along the fixture, between two ticks
    assert np.abs(run.output("v_command")).max() > 0.01
    run.advance_to(max(0.8023, flagged - PERIOD + 1e-4))  # the chain's tick before
    assert run.output("status")[0] == WrenchStatus.OK
    assert run.output("fault")[0] == ControllerFault.OK
    run.advance_to(flagged + 1e-4)  # the F/T chain's tick
    assert run.output("status")[0] == status
    run.advance_to(flagged + PERIOD + 1e-4)  # the controller's next tick
    np.testing.assert_array_equal(run.output("v_command"), 0.0)
    assert run.output("fault")[0] == code
    messages = [r.getMessage() for r in caplog.records if r.name == "drake"]
    assert messages == [f"controller::diff_ik: fault latched at t = {flagged + PERIOD:.3f} s: "
                        f"{code.name} ({int(code)}): {FAULT_REASONS[code]}"]
    run.advance_to(1.0)  # the servo has brought the arm to rest
    p_stopped = run.p_WC()
    run.advance_to(1.8)  # the hand pushes on (up to ~20 N), the status is OK again
    assert run.output("status")[0] == WrenchStatus.OK
    np.testing.assert_array_equal(run.output("v_command"), 0.0)
    assert run.output("fault")[0] == code
    # Held by the velocity servo at zero command; it yields ~0.7 mm (pure PI) to ~1.1 mm
    # (leaky driver) under the growing push: the loop's integral is its only stiffness.
    assert np.linalg.norm(run.p_WC() - p_stopped) < 1.5e-3


def test_scenario_faults_round_trip_through_yaml():
    scenario = ParseScenario(STATION_BASE + """
faults:
- {kind: freeze, start: 1.0, duration: 0.05}
- {kind: spike, start: 2.5, duration: 0.01, wrench: [0.1, 0, 0, 0, 30.0, 0]}
""")
    assert scenario.faults == [
        SensorFaultParams(kind="freeze", start=1.0, duration=0.05),
        SensorFaultParams(kind="spike", start=2.5, duration=0.01,
                          wrench=[0.1, 0.0, 0.0, 0.0, 30.0, 0.0])]
    again = ParseScenario(yaml_dump_typed(scenario))
    assert again.faults == scenario.faults
    assert Scenario().faults == []


@pytest.mark.parametrize("fault, message", [
    ("{kind: glitch}", r"faults\[0\]\.kind: expected one of \('nan', 'saturation', 'freeze'"),
    ("{kind: nan, start: -1.0}", r"faults\[0\]\.start: expected "),
    ("{kind: nan, duration: 0}", r"faults\[0\]\.duration: expected "),
    ("{kind: spike, wrench: [1, 2]}", r"faults\[0\]\.wrench: expected "),
    ("{kind: nan, when: 1.0}", r"faults\[0\]\.when: unknown key"),
])
def test_scenario_fault_errors_name_the_field(fault, message):
    with pytest.raises(ValueError, match=message):
        ParseScenario(f"faults: [{fault}]\n")


@pytest.mark.slow
def test_station_far_target_with_autonomous_compensation_never_exceeds_the_caps():
    """A target 10 cm off the TCP along V (the paper's Discussion): the correction's speed
    stays within its cap and ramps up at its acceleration cap; the arm follows."""
    safety = SafetyParams()
    run = StationRun("compensation: autonomous\nstart_offset: [0.0, 0.0, 0.10]\n"
                     "motion: {kind: hold}\n")
    run.advance_to(1e-4)  # the tick at t = 0
    p_previous, V_previous = run.p_WC(), run.controller_output("V_WC_limited")
    for tick in range(1, 301):  # 1.5 s
        run.advance_to(tick * PERIOD + 1e-4)
        V = run.controller_output("V_WC_limited")
        v_along_V = V[[3, 5]]  # the fixture is along y: V is x and z (and rotations)
        assert np.linalg.norm(v_along_V) <= safety.correction_max_linear_speed * (1 + 1e-9)
        rise = np.linalg.norm(v_along_V) - np.linalg.norm(V_previous[[3, 5]])
        assert rise <= safety.correction_max_linear_acceleration * PERIOD + 1e-9
        p = run.p_WC()
        actual = np.linalg.norm((p - p_previous)[[0, 2]]) / PERIOD
        assert actual <= 1.1 * safety.correction_max_linear_speed  # the servo's overshoot
        p_previous, V_previous = p, V
    assert 0.02 < 0.10 - (run.p_WC()[2] - 0.548) < 0.04  # crept 2-4 cm toward the target


@pytest.mark.slow
@DRIVERS
def test_station_tcp_never_crosses_a_wall_while_the_surgeon_pushes_into_it(driver):
    wall = "controller: {safety: {planes: [{point: [0, 0.01, 0], normal: [0, 1, 0]}]}}\n"
    run = StationRun(PUSHING + "compensation: none\n" + wall + driver)
    y, force = [], []
    for tick in range(1, 401):  # 2 s: the hand's target goes 8 cm along +y
        run.advance_to(tick * PERIOD)
        y.append(run.p_WC()[1])
        force.append(run.output("F_H_W")[4])
    assert max(force) > 15.0  # N: the surgeon really pushes into the wall
    assert max(y) < 0.01 + 3e-4  # m: the lag carried it 0.12 mm beyond before the drift term
    assert abs(y[-1] - 0.01) < 1e-4  # and the arm settles on the wall
    assert run.output("fault")[0] == ControllerFault.OK
