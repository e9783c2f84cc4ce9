"""vfdrake's blocks in a diagram of someone else's, used the way a Drake user would.

Written as an outside user: their own DiagramBuilder and MultibodyPlant (the 6-DOF test
arm's URDF with a sensor and a tool welded on), only vfdrake's public names, their own
Simulators and MonteCarloSimulation. What it checks (issue 26, part a):

- no state outside the Context: two Contexts of one diagram advanced alternately give
  bit-identical outputs to each advanced alone (the blocks, then the station);
- the default Context is the start state: a plain ``Simulator(station)`` holds q0 exactly
  as the deprecated ``InitializeContext`` did, and warns when that is called;
- randomness through the Context: ``SetRandomContext`` draws new seeds, a default Context
  reproduces the constructor's / scenario's seed, MonteCarloSimulation spreads the seeds;
- any start time: a Context starting at t0 = 5 s gives the outputs of one started at 0,
  shifted by 5 s.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia, WeldJoint
from pydrake.systems.analysis import MonteCarloSimulation, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

from vfdrake import (
    FTPreprocessorParams,
    FTSensorParams,
    HandParams,
    LoadScenario,
    MotionParams,
    VirtualFixture,
)
from vfdrake.resources import MODELS_DIR
from vfdrake.sim.hand_motion import VoluntaryMotion
from vfdrake.sim.station import MakeStation
from vfdrake.systems import (
    ExternalWrenchObserver,
    FTPreprocessor,
    FTSensor,
    JointVelocityServo,
    MakeSeedSource,
    SimulatedSurgeon,
    TcpPose,
    VFProjector,
    seed_of,
)

STEP = 1.0 / 1538.0  # s: the plant's step, the sensor's and the servo's period (defaults)
Q0 = np.array([0.1, 0.5, 1.0, 0.2, 0.8, 0.1])  # rad, away from singularities
SEED = 11
# The hand grasps at 0.05 s and pulls its target 4 cm along y and back within 0.4 s.
HAND = HandParams(grasp_time=0.05)
MOTION = MotionParams(kind="linear", axis=[0.0, 1.0, 0.0], amplitude=0.04, period=0.4)
BLOCK_OUTPUTS = ("x", "ft_samples", "wrench", "observer_wrench", "J_WC", "e_V", "F_H_W")


def make_arm():
    """The user's plant: the 6-DOF test arm, a 0.1 kg sensor and a 0.3 kg tool welded on
    its flange (the tool's weld is the sensor's), the TCP 0.1 m beyond; (plant, weld, S, C,
    tool body)."""
    plant = MultibodyPlant(STEP)
    arm = Parser(plant).AddModels(str(MODELS_DIR / "test_arms" / "test_arm6.urdf"))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    sensor = plant.AddRigidBody("my_sensor", arm, SpatialInertia.SolidCylinderWithMass(
        0.1, 0.02, 0.015, [0, 0, 1]))
    tool = plant.AddRigidBody("my_tool", arm, SpatialInertia.SolidSphereWithMass(0.3, 0.02))
    plant.AddJoint(WeldJoint("flange_sensor", plant.GetFrameByName("link6"),
                             sensor.body_frame(), RigidTransform()))
    weld = plant.AddJoint(WeldJoint("sensor_tool", sensor.body_frame(), tool.body_frame(),
                                    RigidTransform([0.0, 0.0, 0.015])))
    tcp = plant.AddFrame(FixedOffsetFrame("my_tcp", tool.body_frame(),
                                          RigidTransform([0.0, 0.0, 0.1])))
    plant.Finalize()
    plant.SetDefaultPositions(Q0)
    return plant, weld, tool.body_frame(), tcp, tool


def build_blocks(seed_sources=True):
    """The user's diagram: their arm, held by a JointVelocityServo (zero velocity command),
    pushed by a SimulatedSurgeon, measured by FTSensor + FTPreprocessor and by the
    ExternalWrenchObserver, its TCP seen by TcpPose and VFProjector; both seeds from
    MakeSeedSource (or, without ``seed_sources``, the seed inputs unconnected). Exported
    outputs: BLOCK_OUTPUTS."""
    builder = DiagramBuilder()
    plant, weld, S, C, tool = make_arm()
    builder.AddSystem(plant)
    servo = builder.AddSystem(JointVelocityServo(plant))
    servo.SetDefaultHold(plant.CreateDefaultContext())
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    builder.Connect(zero.get_output_port(), servo.GetInputPort("v_command"))
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("robot_state"))
    builder.Connect(servo.GetOutputPort("torque"), plant.get_actuation_input_port())

    context = plant.CreateDefaultContext()
    X_WG0 = tool.EvalPoseInWorld(context)
    surgeon = builder.AddSystem(SimulatedSurgeon(
        tool.index(), [0.0, 0.0, 0.0], VoluntaryMotion(MOTION, X_WG0), HAND, seed=SEED))
    builder.Connect(plant.get_body_poses_output_port(), surgeon.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    surgeon.GetInputPort("body_spatial_velocities"))
    builder.Connect(surgeon.GetOutputPort("applied_spatial_force"),
                    plant.get_applied_spatial_force_input_port())

    sensor = builder.AddSystem(FTSensor(weld, FTSensorParams(seed=SEED)))
    preprocessor = builder.AddSystem(FTPreprocessor(plant, S, C, FTPreprocessorParams(
        bias_time=0.02)))
    observer = builder.AddSystem(ExternalWrenchObserver(plant, C))
    for system in (surgeon, sensor) if seed_sources else ():
        seed = builder.AddSystem(MakeSeedSource(SEED))
        builder.Connect(seed.get_output_port(), system.GetInputPort("seed"))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    sensor.GetInputPort("reaction_forces"))
    builder.Connect(sensor.GetOutputPort("ft_samples"), preprocessor.GetInputPort("ft_samples"))
    for system in (preprocessor, observer):
        builder.Connect(plant.get_state_output_port(), system.GetInputPort("robot_state"))
    builder.Connect(plant.get_net_actuation_output_port(),
                    observer.GetInputPort("torque_measured"))

    tcp = builder.AddSystem(TcpPose(plant, C))
    builder.Connect(plant.get_state_output_port(), tcp.GetInputPort("robot_state"))
    projector = builder.AddSystem(VFProjector(VirtualFixture(linear=[[0.0, 1.0, 0.0]])))
    target = builder.AddSystem(ConstantValueSource(AbstractValue.Make(
        C.CalcPoseInWorld(context))))
    builder.Connect(target.get_output_port(), projector.GetInputPort("X_WT"))
    builder.Connect(tcp.GetOutputPort("X_WC"), projector.GetInputPort("X_WC"))

    for port, name in ((plant.get_state_output_port(), "x"),
                       (sensor.GetOutputPort("ft_samples"), "ft_samples"),
                       (preprocessor.GetOutputPort("wrench"), "wrench"),
                       (observer.GetOutputPort("wrench"), "observer_wrench"),
                       (tcp.GetOutputPort("J_WC"), "J_WC"),
                       (projector.GetOutputPort("e_V"), "e_V"),
                       (surgeon.GetOutputPort("F_H_W"), "F_H_W")):
        builder.ExportOutput(port, name)
    return builder.Build(), plant


def outputs(diagram, context, names):
    """The named output ports' values in ``context``, concatenated."""
    return np.concatenate([diagram.GetOutputPort(name).Eval(context) for name in names])


def trace(simulator, times, names, t0=0.0):
    """Advances ``simulator`` to t0 + each of ``times``, recording the outputs."""
    diagram = simulator.get_system()
    rows = []
    for t in times:
        simulator.AdvanceTo(t0 + t)
        rows.append(outputs(diagram, simulator.get_context(), names))
    return np.array(rows)


def alternate(diagram, contexts, times, names):
    """Simulators of ``contexts`` (one diagram) advanced in turn, step by step."""
    simulators = [Simulator(diagram, context) for context in contexts]
    for simulator in simulators:
        simulator.Initialize()
    rows = [[] for _ in simulators]
    for t in times:
        for simulator, row in zip(simulators, rows):
            simulator.AdvanceTo(t)
            row.append(outputs(diagram, simulator.get_context(), names))
    return [np.array(row) for row in rows]


def two_contexts(diagram, plant):
    """A default Context and one with drawn seeds and the arm 0.02 rad further on each
    joint (so that everything two contexts could share differs)."""
    first = diagram.CreateDefaultContext()
    second = diagram.CreateDefaultContext()
    diagram.SetRandomContext(second, RandomGenerator(7))
    plant.SetPositions(plant.GetMyMutableContextFromRoot(second), Q0 + 0.02)
    return first, second


def check_alternate_equals_alone(diagram, contexts, times, names):
    alone = []
    for context in contexts:
        simulator = Simulator(diagram, context.Clone())
        simulator.Initialize()
        alone.append(trace(simulator, times, names))
    together = alternate(diagram, contexts, times, names)
    assert not np.array_equal(alone[0], alone[1])  # the two runs differ
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)


TIMES = np.arange(1, 31) * 0.005  # s: 0.005 .. 0.15


def test_two_contexts_of_the_blocks_advanced_alternately_equal_each_alone():
    diagram, plant = build_blocks()
    check_alternate_equals_alone(diagram, two_contexts(diagram, plant), TIMES, BLOCK_OUTPUTS)


def test_the_servo_default_context_holds_the_arm_at_q0():
    diagram, plant = build_blocks()
    simulator = Simulator(diagram)  # nothing set by hand
    simulator.AdvanceTo(0.04)  # before the grasp
    q = plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context()))
    assert np.abs(q - Q0).max() < 1e-6  # rad (with the servo's integral at 0: 1e-2)


def test_a_default_context_reproduces_the_constructor_seed_and_random_ones_differ():
    diagram, plant = build_blocks()
    names = ("ft_samples", "F_H_W")
    # The same blocks with their seed inputs unconnected use the constructors' seeds.
    default = trace(Simulator(diagram), TIMES[:20], names)
    unconnected, _ = build_blocks(seed_sources=False)
    np.testing.assert_array_equal(default, trace(Simulator(unconnected), TIMES[:20], names))
    drawn = []
    for seed in (1, 2):
        context = diagram.CreateDefaultContext()
        diagram.SetRandomContext(context, RandomGenerator(seed))
        drawn.append(trace(Simulator(diagram, context), TIMES[:20], names))
    assert not np.array_equal(drawn[0], drawn[1]) and not np.array_equal(drawn[0], default)
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(1))
    diagram.SetDefaultContext(context)  # back to the default: the constructor's seed
    np.testing.assert_array_equal(default, trace(Simulator(diagram, context), TIMES[:20], names))


def test_a_context_starting_at_5_s_is_one_starting_at_0_shifted():
    diagram, _ = build_blocks()
    names = BLOCK_OUTPUTS
    at_zero = trace(Simulator(diagram), TIMES, names)
    context = diagram.CreateDefaultContext()
    context.SetTime(5.0)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    at_five = trace(simulator, TIMES, names, t0=5.0)
    np.testing.assert_allclose(at_five, at_zero, rtol=1e-9, atol=1e-9)


def make_scenario():
    """The paper's translational scenario, the hand grasping at 0.05 s, its preprocessing
    biased over 0.02 s, seed 3."""
    scenario = LoadScenario(MODELS_DIR / "scenarios" / "translational.yaml")
    return dataclasses.replace(
        scenario, seed=3, hand=dataclasses.replace(scenario.hand, grasp_time=0.05),
        preprocessing=dataclasses.replace(scenario.preprocessing, bias_time=0.02))


STATION_OUTPUTS = ("robot_state", "e_V", "v_command", "wrench", "F_H_W")


@pytest.mark.slow
def test_two_contexts_of_the_station_advanced_alternately_equal_each_alone():
    station = MakeStation(make_scenario())
    check_alternate_equals_alone(station, two_contexts(station, station.plant), TIMES[:24],
                                 STATION_OUTPUTS)


@pytest.mark.slow
def test_a_plain_simulator_of_the_station_starts_held_as_initialize_context_did():
    station = MakeStation(make_scenario())
    plain = trace(Simulator(station), TIMES[:8], STATION_OUTPUTS)
    simulator = Simulator(station)
    with pytest.warns(DeprecationWarning, match="InitializeContext"):
        station.InitializeContext(simulator.get_mutable_context())
    np.testing.assert_array_equal(plain, trace(simulator, TIMES[:8], STATION_OUTPUTS))
    q = plain[-1, :6]  # before the grasp: held at q0
    assert np.abs(q - station.q0).max() < 1e-4  # rad (with the servo's integral at 0: 2e-3)


@pytest.mark.slow
def test_monte_carlo_over_the_station_spreads_the_seed():
    station = MakeStation(make_scenario())

    def make_simulator(generator):
        return Simulator(station)

    def output(system, context):  # the seed, then the F/T chain's measured sum of volts
        seeds.append(seed_of(system.GetOutputPort("seed").Eval(context)[0]))
        return system.GetSubsystemByName("ft_sensor").GetOutputPort("ft_samples").Eval(
            system.GetSubsystemContext(system.GetSubsystemByName("ft_sensor"), context))[0]

    seeds = []
    results = MonteCarloSimulation(make_simulator=make_simulator, output=output,
                                   final_time=0.02, num_samples=3,
                                   generator=RandomGenerator(5))
    assert len(set(seeds)) == 3 and 3 not in seeds
    assert len({result.output for result in results}) == 3  # the noise differs
    # A default Context is the scenario's seed; a random one still starts held at q0.
    assert seed_of(station.GetOutputPort("seed").Eval(station.CreateDefaultContext())[0]) == 3
    context = station.CreateDefaultContext()
    station.SetRandomContext(context, RandomGenerator(6))
    q = trace(Simulator(station, context), TIMES[:8], ("robot_state",))[-1, :6]
    assert np.abs(q - station.q0).max() < 1e-4  # rad (with the servo's integral at 0: 2e-3)


@pytest.mark.slow
def test_the_station_starting_at_5_s_is_the_station_starting_at_0_shifted():
    station = MakeStation(make_scenario())
    at_zero = trace(Simulator(station), TIMES, STATION_OUTPUTS)
    context = station.CreateDefaultContext()
    context.SetTime(5.0)
    simulator = Simulator(station, context)
    simulator.Initialize()
    np.testing.assert_allclose(trace(simulator, TIMES, STATION_OUTPUTS, t0=5.0), at_zero,
                               rtol=1e-9, atol=1e-9)


def test_bad_seeds_are_one_line_errors():
    with pytest.raises(ValueError, match=r"seed: expected an integer in \[0, 2\*\*32\)"):
        MakeSeedSource(2**32)
    with pytest.raises(ValueError, match=r"SimulatedSurgeon\.seed: expected an integer"):
        SimulatedSurgeon(1, [0.0, 0.0, 0.0], VoluntaryMotion(MOTION, RigidTransform()), seed=-1)
    with pytest.raises(ValueError, match="seed: expected a finite value"):
        seed_of(float("nan"))
    assert seed_of(7.0) == 7 and seed_of(-1.0) == 2**32 - 1
