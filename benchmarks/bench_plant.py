"""Cost of the PA10 plant + JointVelocityServo at 1538 Hz, per simulated second.

Prints CPU and wall ms per simulated second (min and median of interleaved rounds,
benchmarks/harness.py) and the real-time factor (simulated / median wall) for two commands:
holding zero velocity under gravity, and a 0.5 Hz sine on every joint, with the sine's
per-round ratio to holding. No loggers, no visualiser: the loop alone.

    python benchmarks/bench_plant.py [--seconds 5] [--rounds 5] [--dead-time 1]
"""

import argparse

import harness
import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Sine

from vfdrake.robots.pa10 import PA10_NOMINAL_Q, MakePA10Plant
from vfdrake.systems.drivers.joint_velocity_servo import (
    JointVelocityServo,
    JointVelocityServoParams,
)

SINE_AMPLITUDE = np.array([0.2, 0.2, 0.3, 0.5, 0.5, 0.5])  # rad/s, inside the velocity limits
SINE_FREQUENCY_HZ = 0.5


def _commands(n):
    return {
        "hold zero velocity": lambda: ConstantVectorSource(np.zeros(n)),
        f"sine {SINE_FREQUENCY_HZ} Hz": lambda: Sine(
            SINE_AMPLITUDE, np.full(n, 2 * np.pi * SINE_FREQUENCY_HZ), np.zeros(n)),
    }


def make_loop(make_source, params):
    """make() of plant + servo driven by make_source(), at PA10_NOMINAL_Q."""
    def make():
        builder = DiagramBuilder()
        plant = builder.AddSystem(MakePA10Plant()[0])
        servo = builder.AddSystem(JointVelocityServo(plant, params))
        source = builder.AddSystem(make_source())
        builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
        builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
        builder.Connect(source.get_output_port(0), servo.GetInputPort("v_command"))

        def initialize(context):
            plant_context = plant.GetMyMutableContextFromRoot(context)
            plant.SetPositions(plant_context, PA10_NOMINAL_Q)
            servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))

        return builder.Build(), initialize
    return make


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--dead-time", type=int, default=1, help="servo dead time, cycles")
    args = parser.parse_args()
    params = JointVelocityServoParams(dead_time_cycles=args.dead_time)
    comparison = harness.compare(
        {name: harness.simulation(make_loop(make_source, params), args.seconds)
         for name, make_source in _commands(6).items()}, args.rounds)
    print(f"PA10 plant (SAP, 1/1538 s) + JointVelocityServo (dead time {args.dead_time}), "
          f"{args.seconds:g} s simulated, {args.rounds} interleaved rounds")
    print("\n".join(harness.machine()))
    print(harness.load_line(comparison.load_start, comparison.load_end))
    print(f"  {'command':20s} CPU ms/sim-s min  median   wall median   real-time factor   "
          "ratio min  median")
    for name in _commands(6):
        cpu, wall = comparison.stat(name, "cpu_ms_per_sim_s"), comparison.stat(
            name, "wall_ms_per_sim_s")
        ratio = comparison.ratio(name)
        print(f"  {name:20s} {cpu[0]:16.1f} {cpu[1]:7.1f} {wall[1]:13.1f} "
              f"{1e3 / wall[1]:18.1f} {ratio[0]:11.2f} {ratio[1]:7.2f}")


if __name__ == "__main__":
    main()
