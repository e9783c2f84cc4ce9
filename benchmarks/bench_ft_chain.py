"""Wall time of the F/T chain (FTSensor at 1538 Hz + FTPreprocessor at 200 Hz) per simulated s.

Runs the PA10 plant + JointVelocityServo holding zero velocity: alone, with a no-op Python
event at 1538 Hz (the framework's floor), with FTSensor, and with FTSensor + FTPreprocessor,
interleaved round by round (benchmarks/harness.py). Prints CPU ms per simulated second (min
and median), each stage's per-round ratio to the plant alone, the chain's share and the load
average, plus the cost per event of each block ticked by hand.

    python benchmarks/bench_ft_chain.py [--seconds 3] [--rounds 5]
"""

import argparse
import time

import harness
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource

from vfdrake.robots.pa10 import (
    PA10_NOMINAL_Q,
    PA10_SERVO_PERIOD,
    TOOL_TIP_X_EC,
    MakePA10Plant,
)
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessor
from vfdrake.systems.sensing.ft_sensor import FTSensor

STAGES = ("plant + servo", "+ no-op Python event, 1538 Hz", "+ FTSensor",
          "+ FTSensor + FTPreprocessor")


class _NoOpEvent(LeafSystem):
    """The cheapest Python periodic event: the floor under FTSensor's cost."""

    def __init__(self):
        super().__init__()
        self.DeclarePeriodicDiscreteUpdateEvent(PA10_SERVO_PERIOD, 0.0, lambda *_: None)


def make_stage(stage):
    """make() of the loop up to ``stage`` (an index into STAGES)."""
    def make():
        plant, model = MakePA10Plant(X_EC=TOOL_TIP_X_EC)
        builder = DiagramBuilder()
        builder.AddSystem(plant)
        servo = builder.AddSystem(JointVelocityServo(plant))
        command = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
        builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
        builder.Connect(command.get_output_port(), servo.GetInputPort("v_command"))
        builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
        if stage == 1:
            builder.AddSystem(_NoOpEvent())
        if stage >= 2:
            sensor = builder.AddSystem(FTSensor(model.sensor_weld))
            builder.Connect(plant.get_reaction_forces_output_port(),
                            sensor.GetInputPort("reaction_forces"))
        if stage >= 3:
            block = builder.AddSystem(FTPreprocessor(plant, model.S, model.C))
            builder.Connect(sensor.GetOutputPort("ft_samples"),
                            block.GetInputPort("ft_samples"))
            builder.Connect(plant.get_state_output_port(), block.GetInputPort("robot_state"))

        def initialize(context):
            plant.SetPositions(plant.GetMyMutableContextFromRoot(context), PA10_NOMINAL_Q)

        return builder.Build(), initialize
    return make


def us_per_event(system, context, count=3000):
    """Cost of one EvalUniquePeriodicDiscreteUpdate + state write, ticked by hand."""
    start = time.perf_counter()
    for _ in range(count):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return 1e6 * (time.perf_counter() - start) / count


def per_event_figures():
    plant, model = MakePA10Plant(X_EC=TOOL_TIP_X_EC)
    sensor = FTSensor(model.sensor_weld)
    sensor_context = sensor.CreateDefaultContext()
    forces = [SpatialForce(np.array([0, 0.3, 0, 0, 0, 4.4]))] * plant.num_joints()
    sensor.GetInputPort("reaction_forces").FixValue(sensor_context, AbstractValue.Make(forces))
    block = FTPreprocessor(plant, model.S, model.C)
    block_context = block.CreateDefaultContext()
    block.GetInputPort("robot_state").FixValue(
        block_context, np.concatenate([PA10_NOMINAL_Q, np.zeros(6)]))
    block.GetInputPort("ft_samples").FixValue(block_context, np.zeros(9))
    # The preprocessor's usual path needs new samples each tick: feed growing counters.
    samples = np.zeros(9)
    start, count = time.perf_counter(), 2000
    port = block.GetInputPort("ft_samples")
    for _ in range(count):
        samples[:6] += 0.01
        samples[6] += 8
        port.FixValue(block_context, samples)
        block_context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(block_context))
    preprocessor_us = 1e6 * (time.perf_counter() - start) / count
    return us_per_event(sensor, sensor_context), preprocessor_us


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    comparison = harness.compare(
        {name: harness.simulation(make_stage(stage), args.seconds)
         for stage, name in enumerate(STAGES)}, args.rounds)
    print(harness.load_line(comparison.load_start, comparison.load_end))
    print(f"{'':32s} CPU ms/sim-s min  median   ratio to {STAGES[0]!r} min  median")
    for name in STAGES:
        cpu, ratio = comparison.stat(name, "cpu_ms_per_sim_s"), comparison.ratio(name)
        print(f"{name:32s} {cpu[0]:16.1f} {cpu[1]:7.1f} {ratio[0]:29.2f} {ratio[1]:7.2f}")
    chain = comparison.per_round(
        lambda samples: samples[STAGES[3]].cpu_ms_per_sim_s - samples[STAGES[0]].cpu_ms_per_sim_s)
    print(f"{'F/T chain share (per round)':32s} {chain[0]:16.1f} {chain[1]:7.1f} ms CPU / sim-s")
    sensor_us, preprocessor_us = per_event_figures()
    print(f"FTSensor event (by hand, incl. framework)       {sensor_us:6.1f} us "
          f"x 1538/s = {sensor_us * 1.538:5.1f} ms/s")
    print(f"FTPreprocessor event (by hand, incl. FixValue)  {preprocessor_us:6.1f} us "
          f"x 200/s  = {preprocessor_us * 0.2:5.1f} ms/s")


if __name__ == "__main__":
    main()
