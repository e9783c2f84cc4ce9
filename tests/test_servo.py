"""JointVelocityServo: parameters, ports, gains, step/sine bandwidth, hold under gravity,
torque limits and anti-windup, integral leak and joint friction, on the PA10 plant at 1538 Hz;
gains from another arm's own pose and a subset of joints, on the test arms."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, Sine

from vfdrake.robots.arm import AddRobot
from vfdrake.robots.pa10 import PA10_NOMINAL_Q, PA10_SERVO_PERIOD, MakePA10Plant
from vfdrake.systems.drivers.joint_velocity_servo import (
    JointVelocityServo,
    JointVelocityServoParams,
)
from vfdrake.testing import TestArmParams

N = 6


@pytest.fixture(scope="module")
def plant():
    return MakePA10Plant()[0]


def _simulate(v_command_source, duration, params=None, hold_gravity=True):
    """A new plant + servo from rest at PA10_NOMINAL_Q, v_command from a new source system;
    returns (t, [q; v], torque, servo)."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MakePA10Plant()[0])
    servo = builder.AddSystem(JointVelocityServo(plant, params))
    source = builder.AddSystem(v_command_source)
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    builder.Connect(source.get_output_port(0), servo.GetInputPort("v_command"))
    state_log = LogVectorOutput(plant.get_state_output_port(), builder, PA10_SERVO_PERIOD)
    torque_log = LogVectorOutput(servo.GetOutputPort("actuation"), builder, PA10_SERVO_PERIOD)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, PA10_NOMINAL_Q)
    if hold_gravity:
        servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))
    simulator.AdvanceTo(duration)
    states = state_log.FindLog(context)
    return states.sample_times(), states.data(), torque_log.FindLog(context).data(), servo


def _one_joint(joint, value):
    vector = np.zeros(N)
    vector[joint] = value
    return vector


def _sine_gain(joint, frequency_hz, amplitude=0.02):
    """|v / v_command| of one joint at frequency_hz, fitted over the last 0.3 s of 0.6 s."""
    omega = 2 * np.pi * frequency_hz
    source = Sine(_one_joint(joint, amplitude), np.full(N, omega), np.zeros(N))
    t, x, _, _ = _simulate(source, 0.6)
    window = t > 0.3
    basis = np.vstack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)]).T[window]
    sin_part, cos_part, _ = np.linalg.lstsq(basis, x[N + joint, window], rcond=None)[0]
    return np.hypot(sin_part, cos_part) / amplitude


def test_params_load_from_yaml():
    params = yaml_load_typed(schema=JointVelocityServoParams, data="""
        bandwidth_hz: 25.0
        dead_time_cycles: 2
        nominal_positions: [0.0, 0.3, 1.6, 0.0, -0.4, -1.5]
    """)
    assert params.bandwidth_hz == 25.0 and params.dead_time_cycles == 2
    assert params.nominal_positions[2] == 1.6 and params.period == PA10_SERVO_PERIOD
    assert params.integral_leak_time_constant == math.inf  # default: a pure PI
    assert params.coulomb_friction_fraction == 0.0  # default: no friction
    leaky = yaml_load_typed(schema=JointVelocityServoParams, data="""
        integral_leak_time_constant: 3.0
        coulomb_friction_fraction: 0.04
    """)
    assert leaky.integral_leak_time_constant == 3.0 and leaky.coulomb_friction_fraction == 0.04


@pytest.mark.parametrize("field, value, message", [
    ("dead_time_cycles", 3, r"dead_time_cycles: expected one of \(0, 1, 2\), got 3"),
    ("bandwidth_hz", 0.0, r"bandwidth_hz: expected a number in \[0.1, 192\) Hz"),
    ("bandwidth_hz", 300.0, r"bandwidth_hz: expected a number in \[0.1, 192\) Hz"),
    ("tracking_time_constant", 1e-4, "tracking_time_constant: expected at least one period"),
    ("period", -1.0, r"period: expected a period in \[1e-05, 1\] s, got -1.0"),
    ("nominal_positions", [0.0, float("nan")], "nominal_positions: expected a list of 2 finite"),
    ("integral_leak_time_constant", 1e-4, "integral_leak_time_constant: expected at least one"),
    ("integral_leak_time_constant", float("nan"), "integral_leak_time_constant: expected at"),
    ("coulomb_friction_fraction", -0.01, r"coulomb_friction_fraction: expected .* in \[0, 1\)"),
    ("friction_velocity_scale", 0.0,
     r"friction_velocity_scale: expected a number in \[0.0001, 10\] rad/s"),
])
def test_params_reject_bad_values(field, value, message):
    with pytest.raises(ValueError, match=message):
        JointVelocityServoParams(**{field: value})


def test_bad_plant_or_pose_raise_clear_errors(plant):
    with pytest.raises(ValueError, match="nominal_positions must have 6 entries"):
        JointVelocityServo(plant, JointVelocityServoParams(nominal_positions=[0.0, 1.0]))
    with pytest.raises(ValueError, match="finalized MultibodyPlant"):
        JointVelocityServo("plant")
    with pytest.raises(TypeError, match="JointVelocityServo.params: expected a JointVelocityServo"):
        JointVelocityServo(plant, {"bandwidth_hz": 30.0})
    with pytest.raises(ValueError, match="friction_velocity_scale must be at least"):
        JointVelocityServo(plant, JointVelocityServoParams(coulomb_friction_fraction=0.04,
                                                           friction_velocity_scale=1e-3))
    with pytest.raises(ValueError, match=r"torque must be a finite vector of shape \(6,\)"):
        servo = JointVelocityServo(plant)
        servo.SetInitialTorque(servo.CreateDefaultContext(), np.zeros(5))


def test_ports_and_gains_from_nominal_inertia(plant):
    servo = JointVelocityServo(plant)
    assert servo.GetInputPort("v_command").size() == N
    with pytest.warns(DeprecationWarning, match="'torque' is now 'actuation'"):
        assert servo.GetOutputPort("torque").size() == N  # the old names, for one release
    with pytest.warns(DeprecationWarning, match="'robot_state' is now 'estimated_state'"):
        assert servo.GetInputPort("robot_state").size() == 2 * N
    assert servo.GetInputPort("estimated_state").size() == 2 * N
    assert servo.GetOutputPort("actuation").size() == N
    np.testing.assert_array_equal(servo.torque_limits, [200, 200, 80, 15, 15, 10])
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, PA10_NOMINAL_Q)
    inertia = plant.CalcMassMatrix(context).diagonal()
    a = servo.kp / inertia
    np.testing.assert_allclose(servo.ki, inertia * a**2 / 4)
    # The design loop T(s) = (a s + b) / (s^2 + a s + b) is 3 dB down at 30 Hz.
    s = 2j * np.pi * 30.0
    T = (a * s + a**2 / 4) / (s**2 + a * s + a**2 / 4)
    np.testing.assert_allclose(np.abs(T), np.sqrt(0.5), rtol=1e-9)


def test_torque_is_pi_of_velocity_error_then_saturated(plant):
    servo = JointVelocityServo(plant, JointVelocityServoParams(dead_time_cycles=0))
    context = servo.CreateDefaultContext()
    v_command = np.array([0.01, -0.02, 0.03, 10.0, -0.04, 0.05])
    servo.GetInputPort("v_command").FixValue(context, v_command)
    servo.GetInputPort("estimated_state").FixValue(context, np.zeros(2 * N))
    torque = servo.GetOutputPort("actuation").Eval(context)
    expected = np.clip(servo.kp * v_command, -servo.torque_limits, servo.torque_limits)
    np.testing.assert_allclose(torque, expected)
    assert torque[3] == 15.0  # E2's cap


@pytest.mark.parametrize("joint", range(N))
def test_sine_response_meets_30_hz_bandwidth(joint):
    """Default servo (1 cycle dead time): unity at 2 Hz, >= -3.3 dB at 30 Hz, < -3 dB at 60 Hz."""
    assert 0.98 < _sine_gain(joint, 2.0) < 1.04
    assert 0.68 < _sine_gain(joint, 30.0) < 0.85
    assert _sine_gain(joint, 60.0) < np.sqrt(0.5)


@pytest.mark.parametrize("joint", range(N))
def test_step_response_rises_in_15_ms_overshoots_under_20_percent_settles(joint):
    step = 0.05
    t, x, _, _ = _simulate(ConstantVectorSource(_one_joint(joint, step)), 0.2)
    v = x[N + joint] / step
    assert t[np.argmax(v >= 0.9)] < 0.015
    assert v.max() < 1.2
    np.testing.assert_allclose(v[t > 0.15], 1.0, atol=0.02)


def test_holding_zero_velocity_for_10_s_under_gravity():
    """Started from the gravity torque: drift < 1e-6 rad in 10 s. Started from a zero
    integral: the arm sags < 5 mrad while the integral builds, then stays (< 1e-6 rad)."""
    t, x, _, _ = _simulate(ConstantVectorSource(np.zeros(N)), 10.0)
    assert np.abs(x[:N] - PA10_NOMINAL_Q[:, None]).max() < 1e-6
    t, x, _, _ = _simulate(ConstantVectorSource(np.zeros(N)), 10.0, hold_gravity=False)
    sag = np.abs(x[:N] - PA10_NOMINAL_Q[:, None]).max(axis=1)
    assert sag.max() < 5e-3 and sag[1] > 1e-4  # S2 carries the arm: it does sag
    after_1_s = t.searchsorted(1.0)
    assert np.abs(x[:N, -1] - x[:N, after_1_s]).max() < 1e-6


def test_torque_limits_never_exceeded_and_anti_windup_limits_overshoot():
    v_command = np.array([1.0, 1.0, 2.0, 6.0, 6.0, 6.0])  # the velocity limits, all at once
    overshoot = {}
    for name, tracking in [("anti-windup", 0.005), ("hardly any", 1e3)]:
        params = JointVelocityServoParams(tracking_time_constant=tracking)
        _, x, torque, servo = _simulate(ConstantVectorSource(v_command), 0.25, params)
        assert np.all(np.abs(torque) <= servo.torque_limits[:, None])
        assert np.any(np.abs(torque) == servo.torque_limits[:, None])  # it did saturate
        overshoot[name] = (x[N:] / v_command[:, None]).max(axis=1) - 1
    assert overshoot["anti-windup"].max() < 0.1
    assert overshoot["hardly any"][2] > 2 * overshoot["anti-windup"][2] + 0.05


def _servo_alone(plant, params, v_command, v):
    """A Simulator of the servo alone, its inputs fixed: velocity command and joint speeds v."""
    servo = JointVelocityServo(plant, params)
    simulator = Simulator(servo)
    context = simulator.get_mutable_context()
    servo.GetInputPort("v_command").FixValue(context, v_command)
    servo.GetInputPort("estimated_state").FixValue(context, np.concatenate([np.zeros(N), v]))
    return servo, simulator


def test_leaky_integral_settles_to_torque_kp_plus_ki_tl_times_the_error(plant):
    """A constant velocity error e: the pure PI's torque ramps without end; with a leak T_l
    it settles at (K_p + K_i T_l) e, so a load tau is carried at the error tau / (K_p + K_i T_l)."""
    error = np.array([0.002, -0.001, 0.003, 0.02, -0.02, 0.03])  # rad/s, unsaturated
    leak = 0.05
    params = JointVelocityServoParams(dead_time_cycles=0, integral_leak_time_constant=leak)
    servo, simulator = _servo_alone(plant, params, error, np.zeros(N))
    simulator.AdvanceTo(20 * leak)
    torque = servo.GetOutputPort("actuation").Eval(simulator.get_context())
    np.testing.assert_allclose(torque, (servo.kp + servo.ki * leak) * error, rtol=1e-6)
    pure, simulator = _servo_alone(plant, dataclasses.replace(
        params, integral_leak_time_constant=math.inf), error, np.zeros(N))
    simulator.AdvanceTo(20 * leak)
    torque = pure.GetOutputPort("actuation").Eval(simulator.get_context())
    np.testing.assert_allclose(torque, (pure.kp + pure.ki * 20 * leak) * error, rtol=1e-3)


def test_leaky_servo_lets_the_arm_creep_under_gravity_at_the_stated_speed():
    """Commanded to stand still from the gravity torque, the leaky servo keeps no position:
    S2 (which carries the arm) creeps at |tau_g| / (K_p + K_i T_l), within 10 %."""
    leak = 0.3
    params = JointVelocityServoParams(integral_leak_time_constant=leak)
    t, x, torque, servo = _simulate(ConstantVectorSource(np.zeros(N)), 1.5, params)
    expected = np.abs(torque[1, -1]) / (servo.kp[1] + servo.ki[1] * leak)
    assert expected > 1e-3  # rad/s: a visible creep
    assert abs(x[N + 1, -1]) == pytest.approx(expected, rel=0.1)
    assert np.abs(x[1, -1] - PA10_NOMINAL_Q[1]) > 0.5 * expected  # it moved


def test_joint_friction_is_coulomb_above_the_velocity_scale_linear_below(plant):
    """Velocity error zero (v = v_command), no dead time: the torque is the friction alone,
    -f_c sign(v) above v_s and -f_c v / v_s below."""
    params = JointVelocityServoParams(dead_time_cycles=0, coulomb_friction_fraction=0.04)
    v = np.array([0.5, -0.5, 0.025, -0.025, 1.0, 0.0])  # v_s = 0.05 rad/s
    servo, simulator = _servo_alone(plant, params, v, v)
    np.testing.assert_allclose(servo.coulomb_friction, 0.04 * servo.torque_limits)
    torque = servo.GetOutputPort("actuation").Eval(simulator.get_context())
    f_c = servo.coulomb_friction
    np.testing.assert_allclose(torque, [-f_c[0], f_c[1], -0.5 * f_c[2], 0.5 * f_c[3], -f_c[4], 0])


def _test_arm_plant(dof):
    """The test arm on a discrete plant (1538 Hz, as the PA10's), home at Q_START[dof]."""
    plant = MultibodyPlant(PA10_SERVO_PERIOD)
    AddRobot(plant, TestArmParams(dof))
    plant.Finalize()
    return plant


@pytest.mark.parametrize("dof", [6, 7])
def test_gains_of_another_arm_come_from_its_own_default_pose_never_the_pa10s(dof):
    """A 6-DOF arm that is not the PA10 gets its gains at its default positions (before,
    any 6-joint plant took PA10_NOMINAL_Q; a 7-joint one failed)."""
    plant = _test_arm_plant(dof)
    servo = JointVelocityServo(plant)
    context = plant.CreateDefaultContext()  # at the default (home) positions Q_START[dof]
    inertia = plant.CalcMassMatrix(context).diagonal()
    np.testing.assert_allclose(servo.kp / inertia, servo.kp[0] / inertia[0])  # one a for all
    plant.SetPositions(context, PA10_NOMINAL_Q if dof == 6 else np.zeros(7))
    assert not np.allclose(servo.kp / plant.CalcMassMatrix(context).diagonal(),
                           servo.kp[0] / inertia[0])


def test_a_subset_of_joints_is_commanded_and_the_others_are_held_still():
    """The 7-DOF test arm with joints 1-6 controlled: v_command has 6 entries, the torque 7;
    the six follow a 0.1 rad/s command (within 5 %), joint 7 (not commanded) stays within
    1e-4 rad."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(_test_arm_plant(7))
    joints = [plant.GetJointByName(f"joint{i}") for i in range(1, 7)]
    servo = builder.AddSystem(JointVelocityServo(plant, joints=joints))
    assert servo.GetInputPort("v_command").size() == 6
    assert servo.GetOutputPort("actuation").size() == 7
    assert [joint.name() for joint in servo.joints] == [f"joint{i}" for i in range(1, 7)]
    command = builder.AddSystem(ConstantVectorSource(np.full(6, 0.1)))
    builder.Connect(command.get_output_port(), servo.GetInputPort("v_command"))
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    q0 = plant.GetPositions(plant_context)
    servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))
    simulator.AdvanceTo(0.5)
    v = plant.GetVelocities(plant_context)
    np.testing.assert_allclose(v[:6], 0.1, atol=5e-3)
    assert abs(plant.GetPositions(plant_context)[6] - q0[6]) < 1e-4


def test_joints_must_be_distinct_actuated_joints_of_the_plant():
    plant = _test_arm_plant(7)
    other = _test_arm_plant(6)
    with pytest.raises(ValueError, match="joints: expected distinct joints"):
        JointVelocityServo(plant, joints=[plant.GetJointByName("joint1")] * 2)
    with pytest.raises(ValueError, match="joints: 'a' is not an actuated joint of the plant"):
        JointVelocityServo(plant, joints=["a"])
    with pytest.raises(ValueError, match="joints: joint7 is not an actuated joint of the plant"):
        JointVelocityServo(other, joints=[plant.GetJointByName("joint7")])  # another plant's
