"""FTPreprocessor: unit tests on synthetic samples, the chain on a small plant and on the PA10.

Bounds asserted (deadband off unless stated):
- synthetic, noiseless samples: the hand wrench at C in W recovered within 1e-6.
- plant + FTSensor (default noise, drift, seeded), nobody touching, six orientations:
  |f| < 0.1 N and |tau| < 5 mN*m (the averaged noise: 0.016 N Fz slow noise, sheet);
  with the default deadband the output is exactly zero.
- a wrench applied at C through the plant: within 0.1 N and 10 mN*m.
- a bias drifting at 0.2 N/min for 1 min: residual < 0.03 N (0.2 N without compensation).

On the PA10 model (vfdrake.robots.pa10, joints locked, the chain into the controller):
- nobody touching, six orientations across the workspace: |f| < 0.1 N, |tau| < 10 mN*m
  (the averaged noise: 0.016 N slow Fz noise; 10 mN*m covers |p_SC| = 0.14 m times it);
- a wrench applied at the TCP through the plant, recovered at C in W within 0.1 N and
  15 mN*m, including the 140 mm shift from S to C (1.7 N*m for this push if omitted);
- saturation and NaN set the status, and the controller's v_command goes to zero.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.value import AbstractValue
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from test_ft_sensor import make_test_plant

from vfdrake.config import ToolParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.spatial import cross3, deadband3
from vfdrake.core.spatial import deadband as numpy_deadband
from vfdrake.core.status import WrenchStatus
from vfdrake.robots import mini45
from vfdrake.robots.pa10 import PA10_NOMINAL_Q, TOOL_TIP_X_EC, MakePA10Plant
from vfdrake.robots.tool_identification import gravity_wrench_S, gravity_wrench_S_of_rows
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.sensing.ft_preprocessing import (
    FTPreprocessor,
    FTPreprocessorParams,
)
from vfdrake.systems.sensing.ft_sensor import FTSensor

NO_DEADBAND = dict(deadband_force=0.0, deadband_torque=0.0)
GAUGE_FROM_WRENCH = np.linalg.inv(mini45.CALIBRATION)
SIX_POSTURES = [(0.0, 0.0), (0.0, np.pi / 2), (np.pi / 2, np.pi / 2), (0.0, np.pi),
                (1.0, -2.0), (-2.0, 0.7)]
BIAS = np.array([0.02, -0.03, 0.01, 1.5, -2.0, 0.8])
HAND_C_W = np.array([0.3, -0.5, 0.8, 5.0, -12.0, 8.0])  # [tau; f] at C in W


class PreprocessorBench:
    """An FTPreprocessor fed with synthetic cumulative samples, ticked by hand."""

    def __init__(self, tool=None, **params):
        self.plant, _, self.S, self.C, _ = make_test_plant()
        self.tool = tool if tool is not None else ToolParams()
        self.block = FTPreprocessor(self.plant, self.S, self.C, FTPreprocessorParams(**params),
                                    self.tool)
        self.context = self.block.CreateDefaultContext()
        self.plant_context = self.plant.CreateDefaultContext()
        self.samples = np.zeros(9)
        self.state = np.zeros(4)
        self.block.GetInputPort("robot_state").FixValue(self.context, self.state)

    def set_robot_state(self, q, v=(0.0, 0.0)):
        self.state = np.concatenate([q, v])
        self.plant.SetPositionsAndVelocities(self.plant_context, self.state)
        self.block.GetInputPort("robot_state").FixValue(self.context, self.state)

    def reading_S(self, hand_C_W=np.zeros(6), bias=BIAS):
        """The tool-on-sensor wrench at S in S for the hand's wrench at C in W."""
        R_SW = self.S.CalcPoseInWorld(self.plant_context).rotation().inverse().matrix()
        p_SC = self.C.CalcPose(self.plant_context, self.S).translation()
        force_S = R_SW @ hand_C_W[3:]
        torque_S = R_SW @ hand_C_W[:3] + cross3(p_SC, force_S)
        return bias + gravity_wrench_S(self.tool, R_SW) + np.concatenate([torque_S, force_S])

    def feed(self, wrench_S, count=8, saturated=0, non_finite=0):
        self.samples[:6] += count * (GAUGE_FROM_WRENCH @ wrench_S)
        self.samples[6:] += [count, saturated, non_finite]

    def tick(self, count=1, hand_C_W=np.zeros(6), bias=BIAS):
        for _ in range(count):
            self.feed(self.reading_S(hand_C_W, bias))
            self.tick_without_feed()
        return self.output()

    def tick_without_feed(self):
        self.block.GetInputPort("ft_samples").FixValue(self.context, self.samples)
        self.context.SetDiscreteState(self.block.EvalUniquePeriodicDiscreteUpdate(self.context))
        self.context.SetTime(self.context.get_time() + 0.005)

    def output(self):
        return (self.block.GetOutputPort("wrench").Eval(self.context).copy(),
                WrenchStatus(int(self.block.GetOutputPort("status").Eval(self.context)[0])))


def test_ports():
    block = PreprocessorBench().block
    assert block.GetInputPort("ft_samples").size() == 9
    assert block.GetInputPort("robot_state").size() == 4
    assert block.GetOutputPort("wrench").size() == 6
    assert block.GetOutputPort("status").size() == 1


def test_output_is_zero_during_bias_time_then_the_hand_wrench():
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.set_robot_state([0.4, 1.1])
    for _ in range(50):  # bias_time 0.25 s
        wrench, status = bench.tick()
        assert status == WrenchStatus.OK and not np.any(wrench)
    wrench, status = bench.tick(60, hand_C_W=HAND_C_W)  # 0.3 s: the 10 Hz filter settles
    assert status == WrenchStatus.OK
    np.testing.assert_allclose(wrench, HAND_C_W, atol=1e-6)


@pytest.mark.parametrize("q", SIX_POSTURES)
def test_tool_gravity_is_compensated_after_reorientation(q):
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.tick(50)  # bias at q = 0
    bench.set_robot_state(q)
    wrench, _ = bench.tick(60)
    np.testing.assert_allclose(wrench, 0.0, atol=1e-9)
    wrench, _ = bench.tick(60, hand_C_W=HAND_C_W)
    np.testing.assert_allclose(wrench, HAND_C_W, atol=1e-6)


def test_without_tool_model_the_weight_shows_up():
    """The gravity test above can fail: a zero-mass tool model leaves ~4.4 N after tilting."""
    bench = PreprocessorBench(tool=ToolParams(mass=0.0), **NO_DEADBAND)
    bench.tool = ToolParams()  # the readings keep the real tool's weight
    bench.tick(50)
    bench.set_robot_state([0.0, np.pi / 2])
    wrench, _ = bench.tick(60)
    assert np.linalg.norm(wrench[3:]) > 4.0


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_torque_lands_on_its_own_axis(axis):
    """Regression for a peer that wrote the y and z torque offsets both into x."""
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.set_robot_state([0.3, 0.5])
    bench.tick(50)
    hand = np.zeros(6)
    hand[axis] = 0.4
    wrench, _ = bench.tick(60, hand_C_W=hand)
    np.testing.assert_allclose(wrench, hand, atol=1e-6)


def test_deadband_is_continuous():
    bench = PreprocessorBench(deadband_force=0.3, deadband_torque=0.02)
    bench.tick(50)
    wrench, _ = bench.tick(60, hand_C_W=np.array([0.0, 0.015, 0.0, 0.0, 0.0, 0.2]))
    np.testing.assert_array_equal(wrench, np.zeros(6))
    wrench, _ = bench.tick(60, hand_C_W=np.array([0.0, 0.0, 0.05, 0.6, 0.0, 0.8]))
    np.testing.assert_allclose(wrench, [0, 0, 0.03, 0.42, 0, 0.56], atol=1e-6)


@pytest.mark.parametrize("flags, status", [
    (dict(saturated=1), WrenchStatus.SATURATED),
    (dict(non_finite=1), WrenchStatus.NON_FINITE),
    (dict(saturated=1, non_finite=1), WrenchStatus.NON_FINITE),
])
def test_bad_samples_set_status_and_zero_the_wrench(flags, status):
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.tick(50)
    assert np.any(bench.tick(20, hand_C_W=HAND_C_W)[0])
    bench.feed(bench.reading_S(HAND_C_W), **flags)
    bench.tick_without_feed()
    wrench, found = bench.output()
    assert found == status and not np.any(wrench)
    wrench, found = bench.tick(hand_C_W=HAND_C_W)  # the next clean cycle is OK again
    assert found == WrenchStatus.OK and np.any(wrench)


def test_nan_in_samples_or_state_is_non_finite():
    bench = PreprocessorBench()
    bench.tick(5)
    bench.block.GetInputPort("robot_state").FixValue(bench.context, [np.nan, 0.0, 0.0, 0.0])
    assert bench.tick()[1] == WrenchStatus.NON_FINITE
    bench.set_robot_state([0.0, 0.0])
    bench.samples[2] = np.nan
    bench.tick_without_feed()
    assert bench.output()[1] == WrenchStatus.NON_FINITE


def test_no_new_samples_for_stale_cycles_is_stale():
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.tick(80, hand_C_W=HAND_C_W)
    bench.tick_without_feed()
    wrench, status = bench.output()
    assert status == WrenchStatus.OK and np.any(wrench)  # one missed cycle is tolerated
    bench.tick_without_feed()
    wrench, status = bench.output()
    assert status == WrenchStatus.STALE and not np.any(wrench)


def drifting_run(drift_time_constant, joint_speed=0.0, minutes=1.0):
    bench = PreprocessorBench(drift_time_constant=drift_time_constant, **NO_DEADBAND)
    bench.set_robot_state([0.0, 0.5], v=[joint_speed, 0.0])
    drift = np.zeros(6)
    for k in range(int(minutes * 60 / 0.005)):
        drift[5] = 0.2 / 60 * k * 0.005  # 0.2 N/min on Fz
        bench.tick(bias=BIAS + drift)
    return np.linalg.norm(bench.output()[0][3:])  # |f|: the drift is along z of S, not W


def test_drift_of_point_two_newton_per_minute_is_removed_while_not_held():
    # Tracking lags a ramp by rate * drift_time_constant = 0.017 N.
    assert drifting_run(5.0) < 0.03
    assert drifting_run(0.0) > 0.18  # without compensation: 0.2 N of drift
    # A moving robot counts as held: no tracking (0.05 N of drift in 0.25 min).
    assert drifting_run(5.0, joint_speed=0.1, minutes=0.25) > 0.045


def test_a_held_push_is_not_absorbed_as_drift():
    bench = PreprocessorBench(**NO_DEADBAND)
    bench.tick(50)
    wrench, _ = bench.tick(2000, hand_C_W=HAND_C_W)  # 10 s of a steady push
    np.testing.assert_allclose(wrench, HAND_C_W, atol=1e-6)


def test_bad_arguments_are_named():
    plant, _, S, C, _ = make_test_plant()
    with pytest.raises(ValueError, match="filter_cutoff"):
        FTPreprocessorParams(filter_cutoff=0.0)
    with pytest.raises(ValueError, match="stale_cycles"):
        FTPreprocessorParams(stale_cycles=0)
    with pytest.raises(ValueError, match="calibration"):
        FTPreprocessor(plant, S, C, calibration=np.eye(3))


# ---- the chain on the plant: MultibodyPlant -> FTSensor -> FTPreprocessor ----

def build_chain(sensor_params=None, **params):
    plant, weld, S, C, tool = make_test_plant()
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    sensor = builder.AddSystem(FTSensor(weld, sensor_params))
    block = builder.AddSystem(FTPreprocessor(plant, S, C, FTPreprocessorParams(**params)))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(sensor.GetOutputPort("ft_samples"), block.GetInputPort("ft_samples"))
    builder.Connect(plant.get_state_output_port(), block.GetInputPort("robot_state"))
    simulator = Simulator(builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for name in ("yaw", "pitch"):
        plant.GetJointByName(name).Lock(plant_context)
    block_context = block.GetMyContextFromRoot(simulator.get_context())

    def output():
        return (block.GetOutputPort("wrench").Eval(block_context).copy(),
                block.GetOutputPort("status").Eval(block_context)[0])
    return simulator, plant, plant_context, tool, C, output


def test_chain_untouched_at_six_orientations_stays_near_the_noise():
    for deadband in (NO_DEADBAND, {}):
        simulator, plant, plant_context, _, _, output = build_chain(**deadband)
        simulator.AdvanceTo(0.3)  # start-up bias at q = 0
        for q in SIX_POSTURES:
            plant.SetPositions(plant_context, q)
            time = simulator.get_context().get_time()
            worst = np.zeros(2)
            # 0.15 s per orientation, checked after 0.075 s: the jump of the posture is a
            # step of the reaction force, which the sensor's window (the force interpolated
            # between ticks) spreads over one more tick than 1538 Hz samples would.
            for step in range(1, 31):
                simulator.AdvanceTo(time + 0.005 * step)
                wrench, status = output()
                assert status == WrenchStatus.OK
                if step > 15:
                    worst = np.maximum(worst, [np.linalg.norm(wrench[:3]),
                                               np.linalg.norm(wrench[3:])])
            if deadband is not NO_DEADBAND:
                assert not np.any(worst), q
            else:
                assert worst[0] < 5e-3 and worst[1] < 0.1, (q, worst)


def test_chain_recovers_a_wrench_applied_at_the_tcp_through_the_plant():
    simulator, plant, plant_context, tool, C, output = build_chain(**NO_DEADBAND)
    plant.SetPositions(plant_context, [0.7, -1.2])
    simulator.AdvanceTo(0.3)
    push = ExternallyAppliedSpatialForce()
    push.body_index = tool.index()
    push.p_BoBq_B = C.GetFixedPoseInBodyFrame().translation()
    push.F_Bq_W = SpatialForce(HAND_C_W)
    plant.get_applied_spatial_force_input_port().FixValue(
        plant_context, AbstractValue.Make([push]))
    simulator.AdvanceTo(0.6)
    wrench, status = output()
    assert status == WrenchStatus.OK
    np.testing.assert_allclose(wrench[:3], HAND_C_W[:3], atol=0.01)
    np.testing.assert_allclose(wrench[3:], HAND_C_W[3:], atol=0.1)


def test_chain_overload_sets_saturated_and_zeroes_the_wrench():
    """(The plant refuses NaN forces: NON_FINITE is covered by the unit tests above.)"""
    simulator, plant, plant_context, tool, C, output = build_chain()
    simulator.AdvanceTo(0.3)
    push = ExternallyAppliedSpatialForce()
    push.body_index = tool.index()
    push.F_Bq_W = SpatialForce(np.array([0, 0, 0, 0, 0, 400.0]))  # beyond 290 N
    port = plant.get_applied_spatial_force_input_port()
    port.FixValue(plant_context, AbstractValue.Make([push]))
    simulator.AdvanceTo(0.32)
    wrench, status = output()
    assert status == WrenchStatus.SATURATED and not np.any(wrench)


# ---- the chain on the PA10 model, into the controller ----

PA10_NO_DEADBAND = FTPreprocessorParams(deadband_force=0.0, deadband_torque=0.0)
PA10_POSTURES = [
    PA10_NOMINAL_Q,
    PA10_NOMINAL_Q + [0, 0, 0, 0, 0, np.pi / 2],
    PA10_NOMINAL_Q + [0, 0, 0, 0, 1.4, 0],
    np.array([0.8, 0.5, 1.2, 1.0, 0.8, 0.3]),
    np.array([-1.2, -0.3, 1.9, -1.5, 1.2, 2.0]),
    np.array([2.0, 0.7, 0.9, 2.5, -1.3, -2.5]),
]
PA10_HAND_C_W = np.array([0.4, -0.3, 0.6, 8.0, -5.0, 12.0])  # [tau; f] at C in W


class PA10Chain:
    def __init__(self, params=PA10_NO_DEADBAND, with_controller=False):
        self.plant, self.model = MakePA10Plant(X_EC=TOOL_TIP_X_EC)
        builder = DiagramBuilder()
        builder.AddSystem(self.plant)
        sensor = builder.AddSystem(FTSensor(self.model.sensor_weld))
        self.block = builder.AddSystem(FTPreprocessor(
            self.plant, self.model.S, self.model.C, params,
            ToolParams(mass=0.45, p_SScm=[0.0, 0.0, 0.07])))  # the URDF's tool_handle
        builder.Connect(self.plant.get_reaction_forces_output_port(),
                        sensor.GetInputPort("reaction_forces"))
        builder.Connect(sensor.GetOutputPort("ft_samples"), self.block.GetInputPort("ft_samples"))
        builder.Connect(self.plant.get_state_output_port(), self.block.GetInputPort("robot_state"))
        if with_controller:
            self.controller = AddCooperativeController(
                builder, self.plant, self.model.C, VirtualFixture(linear=[[1.0, 0.0, 0.0]]),
                "autonomous")
            for name in ("wrench", "status"):
                builder.Connect(self.block.GetOutputPort(name),
                                self.controller.GetInputPort(name))
            builder.Connect(self.plant.get_state_output_port(),
                            self.controller.GetInputPort("estimated_state"))
        self.simulator = Simulator(builder.Build())
        root = self.simulator.get_mutable_context()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(root)
        self.pose(PA10_NOMINAL_Q)
        for index in self.plant.GetJointIndices(self.model.instance):
            joint = self.plant.get_joint(index)
            if joint.num_positions() == 1:
                joint.Lock(self.plant_context)
        if with_controller:
            self.controller_context = self.controller.GetMyMutableContextFromRoot(root)
            X_WC = self.model.C.CalcPoseInWorld(self.plant_context)
            self.controller.GetInputPort("X_WT").FixValue(self.controller_context, X_WC)

    def pose(self, q):
        self.plant.SetPositions(self.plant_context, self.model.instance, q)

    def push(self, hand_C_W):
        force = ExternallyAppliedSpatialForce()
        force.body_index = self.model.C.body().index()
        force.p_BoBq_B = self.model.C.GetFixedPoseInBodyFrame().translation()
        force.F_Bq_W = SpatialForce(np.asarray(hand_C_W, dtype=float))
        self.plant.get_applied_spatial_force_input_port().FixValue(
            self.plant_context, AbstractValue.Make([force]))

    def advance(self, duration):
        self.simulator.AdvanceTo(self.simulator.get_context().get_time() + duration)
        context = self.block.GetMyContextFromRoot(self.simulator.get_context())
        return (self.block.GetOutputPort("wrench").Eval(context).copy(),
                WrenchStatus(int(self.block.GetOutputPort("status").Eval(context)[0])))

    def v_command(self):
        return self.controller.GetOutputPort("v_command").Eval(self.controller_context).copy()


def test_pa10_untouched_handle_at_six_orientations_stays_near_the_noise():
    chain = PA10Chain()
    chain.push(np.zeros(6))
    chain.advance(0.3)  # start-up bias at the nominal pose
    for q in PA10_POSTURES:
        chain.pose(q)
        chain.advance(0.075)  # filter settles (the posture's jump: see the test above)
        worst = np.zeros(2)
        for _ in range(20):
            wrench, status = chain.advance(0.005)
            assert status == WrenchStatus.OK
            worst = np.maximum(worst, [np.linalg.norm(wrench[:3]), np.linalg.norm(wrench[3:])])
        assert worst[0] < 0.01 and worst[1] < 0.1, (q, worst)


@pytest.mark.parametrize("q", [PA10_POSTURES[0], PA10_POSTURES[4]])
def test_pa10_wrench_applied_at_the_tcp_is_recovered_in_world(q):
    chain = PA10Chain()
    chain.push(np.zeros(6))
    chain.pose(q)
    chain.advance(0.3)
    chain.push(PA10_HAND_C_W)
    wrench, status = chain.advance(0.2)
    assert status == WrenchStatus.OK
    np.testing.assert_allclose(wrench[:3], PA10_HAND_C_W[:3], atol=0.015)
    np.testing.assert_allclose(wrench[3:], PA10_HAND_C_W[3:], atol=0.1)


def test_pa10_saturation_stops_the_controller():
    chain = PA10Chain(params=FTPreprocessorParams(), with_controller=True)
    chain.push(np.zeros(6))
    chain.advance(0.3)
    chain.push([0, 0, 0, 10.0, 0, 0])  # along the fixture's preferred x axis
    chain.advance(0.1)
    assert np.abs(chain.v_command()).max() > 1e-3
    chain.push([0, 0, 0, 400.0, 0, 0])  # beyond the 145 N Fx range
    _, status = chain.advance(0.02)
    assert status == WrenchStatus.SATURATED
    chain.advance(0.01)
    np.testing.assert_array_equal(chain.v_command(), np.zeros(6))


def test_pa10_nan_stops_the_controller():
    """The plant refuses NaN forces, so NaN enters as a non-finite sensor sample."""
    plant, model = MakePA10Plant(X_EC=TOOL_TIP_X_EC)
    builder = DiagramBuilder()
    block = builder.AddSystem(FTPreprocessor(plant, model.S, model.C))
    controller = AddCooperativeController(
        builder, plant, model.C, VirtualFixture(linear=[[1.0, 0.0, 0.0]]), "autonomous")
    for name in ("wrench", "status"):
        builder.Connect(block.GetOutputPort(name), controller.GetInputPort(name))
    builder.ExportInput(block.GetInputPort("ft_samples"), "ft_samples")
    builder.ExportInput(block.GetInputPort("robot_state"), "robot_state")
    builder.ExportInput(controller.GetInputPort("estimated_state"), "controller_state")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    state = np.concatenate([PA10_NOMINAL_Q, np.zeros(6)])
    diagram.GetInputPort("robot_state").FixValue(context, state)
    diagram.GetInputPort("controller_state").FixValue(context, state)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, PA10_NOMINAL_Q)
    controller.GetInputPort("X_WT").FixValue(
        controller.GetMyMutableContextFromRoot(context),
        model.C.CalcPoseInWorld(plant_context))
    R_SW = model.S.CalcPoseInWorld(plant_context).rotation().inverse().matrix()
    push_S = np.concatenate([np.zeros(3), R_SW @ [10.0, 0.0, 0.0]])  # 10 N along x of W
    samples = np.zeros(9)
    samples_port = diagram.GetInputPort("ft_samples")
    controller_context = controller.GetMyContextFromRoot(context)
    for tick in range(80):  # 0.4 s: bias (a constant reading), then the push
        reading_S = np.array([0.1, 0.2, 0.0, 1.0, -2.0, 4.4]) + (push_S if tick > 60 else 0)
        samples[:6] += 8 * np.linalg.solve(mini45.CALIBRATION, reading_S)
        samples[6] += 8
        samples_port.FixValue(context, samples)
        simulator.AdvanceTo(0.005 * tick + 0.001)
    assert np.abs(controller.GetOutputPort("v_command").Eval(controller_context)).max() > 1e-3
    samples[6] += 8
    samples[8] += 1  # one non-finite sample
    samples_port.FixValue(context, samples)
    simulator.AdvanceTo(0.005 * 81 + 0.001)
    block_context = block.GetMyContextFromRoot(context)
    assert block.GetOutputPort("status").Eval(block_context)[0] == WrenchStatus.NON_FINITE
    np.testing.assert_array_equal(
        controller.GetOutputPort("v_command").Eval(controller_context), np.zeros(6))


# --- The float fast path against the numpy formulas it replaced ---

class ReferencePreprocessor:
    """FTPreprocessor's tick as it was written in numpy (6-vectors, np.cross-like products,
    R @ v): the reference the Python-float tick must equal."""

    def __init__(self, block):
        self.block, self.memory = block, np.zeros(24)
        self.plant = block._plant
        self.context = self.plant.CreateDefaultContext()
        self.wrench, self.status = np.zeros(6), WrenchStatus.OK

    def gravity_S(self, x):
        """The tool's weight as the sensor reads it at x (so that "nobody touching" is
        under the drift thresholds)."""
        self.plant.SetPositionsAndVelocities(self.context, x)
        R_WS = self.block._frame_S.CalcPoseInWorld(self.context).rotation().matrix()
        return gravity_wrench_S(self.block._tool, R_WS.T, np.array(self.block._gravity_W))

    def tick(self, samples, x):
        b, p, memory = self.block, self.block._params, self.memory
        new = samples - memory[:9]
        memory[:9] = samples
        if new[6] <= 0:
            memory[23] += 1
            if memory[23] >= p.stale_cycles:
                self.wrench, self.status = np.zeros(6), WrenchStatus.STALE
            return
        memory[23] = 0
        mean_volts = new[:6] / new[6]
        if new[8] > 0 or not (np.all(np.isfinite(mean_volts)) and np.all(np.isfinite(x))):
            self.wrench, self.status = np.zeros(6), WrenchStatus.NON_FINITE
            return
        if new[7] > 0:
            self.wrench, self.status = np.zeros(6), WrenchStatus.SATURATED
            return
        self.plant.SetPositionsAndVelocities(self.context, x)
        R_WS = b._frame_S.CalcPoseInWorld(self.context).rotation().matrix()
        hand_S = (b._calibration @ mean_volts
                  - gravity_wrench_S(b._tool, R_WS.T, np.array(b._gravity_W)))
        self.status = WrenchStatus.OK
        if memory[21] < b._bias_ticks:
            memory[21] += 1
            memory[9:15] += (hand_S - memory[9:15]) / memory[21]
            self.wrench = np.zeros(6)
            return
        filtered = memory[15:21]
        filtered += b._filter_gain * (hand_S - memory[9:15] - filtered)
        force, torque = filtered[3:], filtered[:3]
        if (force @ force < p.drift_force_threshold**2
                and torque @ torque < p.drift_torque_threshold**2
                and np.abs(x[b._num_positions:]).max(initial=0.0) < p.drift_velocity_threshold):
            memory[22] += p.period
        else:
            memory[22] = 0.0
        if memory[22] >= p.drift_hold_time:
            step = b._drift_gain * filtered
            memory[9:15] += step
            memory[15:21] -= step
        p_SC = b._frame_C.CalcPose(self.context, b._frame_S).translation()
        torque_C_S = filtered[:3] - cross3(p_SC, filtered[3:])
        self.wrench = np.concatenate([numpy_deadband(R_WS @ torque_C_S, p.deadband_torque),
                                      numpy_deadband(R_WS @ filtered[3:], p.deadband_force)])


@pytest.mark.parametrize("robot", ["test arm", "PA10"])
def test_the_float_tick_equals_the_numpy_reference(robot):
    """Seeded random samples and states through every path (stale, saturated, non-finite,
    bias, filter, drift, deadband): the same status, outputs and memory within 1e-12
    relative (rounding only: numpy's dot and matmul of short vectors sum in an order that
    depends on the CPU's BLAS kernel; bit-identical on the Intel Xeon where this was
    written, not on an AMD EPYC)."""
    if robot == "PA10":
        plant, model = MakePA10Plant(X_EC=TOOL_TIP_X_EC)
        S, C, q0 = model.S, model.C, PA10_NOMINAL_Q
    else:
        plant, _, S, C, _ = make_test_plant()
        q0 = np.zeros(2)
    params = FTPreprocessorParams(bias_time=0.02, drift_hold_time=0.01, stale_cycles=2)
    block = FTPreprocessor(plant, S, C, params, ToolParams(mass=0.4, p_SScm=[0.01, -0.02, 0.07]))
    context = block.CreateDefaultContext()
    reference = ReferencePreprocessor(block)
    rng = np.random.default_rng(11)
    samples, nq = np.zeros(9), len(q0)
    for k in range(600):
        x = np.concatenate([q0 + rng.normal(size=nq),
                            rng.normal(size=nq) * (0.1 if k % 25 == 0 else 1e-3)])
        if k % 40 not in (7, 8, 9):
            quiet = k % 80 < 40  # under the drift thresholds, or a push above the deadband
            push = rng.normal(size=6) * (0.001 if quiet else 3)
            samples[:6] += 8 * (GAUGE_FROM_WRENCH @ (reference.gravity_S(x) + push))
            samples[6] += 8
        samples[7] += k % 97 == 50
        samples[8] += k % 89 == 60
        block.GetInputPort("ft_samples").FixValue(context, samples)
        block.GetInputPort("robot_state").FixValue(context, x)
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        reference.tick(samples.copy(), x)
        np.testing.assert_allclose(block.GetOutputPort("wrench").Eval(context),
                                   reference.wrench, rtol=1e-12, atol=1e-12)
        assert block.GetOutputPort("status").Eval(context)[0] == reference.status
        np.testing.assert_allclose(context.get_discrete_state(2).value(), reference.memory,
                                   rtol=1e-12, atol=1e-12)


@given(st.tuples(*[st.floats(-3.2, 3.2)] * 3), st.tuples(*[st.floats(-20.0, 20.0)] * 3))
def test_gravity_wrench_of_rows_equals_the_matrix_formula(rpy, gravity_W):
    """Within 1e-12 of |m g| (relative) for any gravity; bit-identical for gravity on z."""
    tool = ToolParams(mass=0.7, p_SScm=[0.02, -0.01, 0.09])
    R_WS = RotationMatrix(RollPitchYaw(rpy)).matrix()
    expected = gravity_wrench_S(tool, R_WS.T, np.array(gravity_W))
    fast = gravity_wrench_S_of_rows(tool, R_WS.tolist(), gravity_W)
    scale = tool.mass * np.linalg.norm(gravity_W)
    np.testing.assert_allclose(fast, expected, rtol=0, atol=1e-12 * max(scale, 1e-300))
    on_z = (0.0, 0.0, gravity_W[2])
    np.testing.assert_array_equal(gravity_wrench_S_of_rows(tool, R_WS.tolist(), on_z),
                                  gravity_wrench_S(tool, R_WS.T, np.array(on_z)))


@given(st.tuples(*[st.floats(-1e3, 1e3)] * 3), st.floats(0.0, 10.0))
def test_deadband3_equals_deadband(vector, width):
    """Within rounding (numpy's v @ v sums in a CPU-dependent order)."""
    np.testing.assert_allclose(deadband3(vector, width), numpy_deadband(np.array(vector), width),
                               rtol=1e-12, atol=1e-12)
