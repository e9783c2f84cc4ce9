"""Wall time of the PA10 plant + JointVelocityServo at 1538 Hz, per simulated second.

Prints ms of wall time per simulated second and the real-time factor (simulated / wall) for
two commands: holding zero velocity under gravity, and a 0.5 Hz sine on every joint. No
loggers, no visualiser: the loop alone.

    python benchmarks/bench_plant.py [--seconds 10] [--dead-time 1]
"""

import argparse
import time

import numpy as np
from pydrake.systems.analysis import Simulator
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


def wall_seconds(make_source, simulated_seconds, params):
    """Wall time of simulated_seconds of plant + servo driven by make_source()."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(MakePA10Plant()[0])
    servo = builder.AddSystem(JointVelocityServo(plant, params))
    source = builder.AddSystem(make_source())
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("robot_state"))
    builder.Connect(servo.GetOutputPort("torque"), plant.get_actuation_input_port())
    builder.Connect(source.get_output_port(0), servo.GetInputPort("v_command"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, PA10_NOMINAL_Q)
    servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(simulated_seconds)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    parser.add_argument("--dead-time", type=int, default=1, help="servo dead time, cycles")
    args = parser.parse_args()
    params = JointVelocityServoParams(dead_time_cycles=args.dead_time)
    print(f"PA10 plant (SAP, 1/1538 s) + JointVelocityServo (dead time {args.dead_time}), "
          f"{args.seconds:g} s simulated")
    for name, make_source in _commands(6).items():
        wall = wall_seconds(make_source, args.seconds, params)
        print(f"  {name:20s} {1000 * wall / args.seconds:7.1f} ms / sim-s   "
              f"real-time factor {args.seconds / wall:6.1f}")


if __name__ == "__main__":
    main()
