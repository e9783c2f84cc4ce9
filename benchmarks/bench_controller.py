"""Cost of the whole cooperative controller per 200 Hz tick (us), for each compensation.

One tick = a new robot_state (FixValue, whose own cost is measured and subtracted) and the
controller's periodic update, which evaluates TcpPose, VFProjector, the compensator and
DifferentialIK once. CPU time (time.process_time), best of several repeats, so other
processes on the shared cores inflate it less. Also prints the cost of a 6x6
np.linalg.solve as a yardstick for this machine (DESIGN.md measured ~4 us), the load
average (other processes inflate even CPU time on 2 shared cores), and where a 6-DOF
"manual" tick goes: cumulative cost up to each stage's output (each from a fresh
robot_state); and, for the 6- and 7-DOF test arms, the cost per tick inside a Simulator
closing the loop through vfdrake.testing's ideal kinematic robot (1 kHz), less the same loop
with a constant zero command, the two interleaved round by round (benchmarks/harness.py), so
the Simulator's per-event work is counted as in the station; the tick with a plane wall
1 mm ahead of the TCP, where the final check of the sent command acts. Last, a tick of the
controller fed by a PathFixture (a curve through the TCP) or a RegionFixture (a sphere the
TCP is 10 mm outside of) beside the same tick with the fixed fixture, with the guided
fixture's own share. Not a test.

    /work/venv/bin/python benchmarks/bench_controller.py
"""

import os
import time
import timeit

import harness
import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from vfdrake.config import CONTROLLER_PERIOD, AdmittanceParams, PlaneWall
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.paths import Path
from vfdrake.core.regions import Sphere
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.controller.path_fixture import PathFixture
from vfdrake.systems.controller.region_fixture import RegionFixture
from vfdrake.testing import Q_START, ControllerLoop, IdealKinematicRobot, MakeTestArm

TICKS = 400
REPEATS = 7
FIXTURE = VirtualFixture(linear=[[0, 1, 0]], angular=[[0, 0, 1]], frame="target")


def best_us_per_call(function, calls):
    return 1e6 * min(timeit.repeat(function, number=calls, repeat=REPEATS,
                                   timer=time.process_time)) / calls


def controller_context(dof, compensation, wall=False):
    """(controller, context, robot_state port, the states to cycle through); with ``wall``,
    a plane 1 mm ahead of the TCP along the push (the final check then acts)."""
    plant, tcp = MakeTestArm(dof)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, Q_START[dof])
    X_WC = tcp.CalcPoseInWorld(plant_context)
    params = AdmittanceParams()
    if wall:
        params.safety.planes = [PlaneWall(point=(X_WC.translation() + [0, 0.001, 0]).tolist(),
                                          normal=[0, 1, 0])]
    builder = DiagramBuilder()
    controller = AddCooperativeController(builder, plant, tcp, FIXTURE, compensation, params)
    builder.Build()
    context = controller.CreateDefaultContext()
    controller.GetInputPort("status").FixValue(context, [0.0])
    controller.GetInputPort("X_WT").FixValue(context, RigidTransform(
        RollPitchYaw(0.02, 0.01, 0).ToRotationMatrix().multiply(X_WC.rotation()),
        X_WC.translation() + [0, 0, 0.003]))
    controller.GetInputPort("wrench").FixValue(context, [0.1, 0, 0.3, 0.5, 8.0, -0.4])
    robot_state = controller.GetInputPort("estimated_state")
    states = [np.concatenate((Q_START[dof] + 1e-4 * i, np.zeros(dof))) for i in range(TICKS)]
    return controller, context, robot_state, states


def us_after_new_state(dof, compensation, evaluate, wall=False):
    """us of CPU of ``evaluate(controller, context)`` after a new robot_state, less the
    FixValue's own cost."""
    controller, context, robot_state, states = controller_context(dof, compensation, wall)
    index = iter(range(10 ** 9))

    def fix_only():
        robot_state.FixValue(context, states[next(index) % TICKS])

    def fix_and_evaluate():
        fix_only()
        evaluate(controller, context)

    fix = best_us_per_call(fix_only, TICKS)
    return best_us_per_call(fix_and_evaluate, TICKS) - fix


def tick(controller, context):
    controller.EvalUniquePeriodicDiscreteUpdate(context)


def stage_output(system_name, port_name):
    """An ``evaluate`` for us_after_new_state: one inner system's output port."""
    def evaluate(controller, context):
        system = controller.GetSubsystemByName(system_name)
        system.GetOutputPort(port_name).Eval(controller.GetSubsystemContext(system, context))
    return evaluate


def ideal_robot_loop(dof):
    """make() of the ideal kinematic robot (1 kHz) held by a zero command: the floor under
    the controller's loop."""
    def make():
        builder = DiagramBuilder()
        robot = builder.AddSystem(IdealKinematicRobot(Q_START[dof]))
        command = builder.AddSystem(ConstantVectorSource(np.zeros(dof)))
        builder.Connect(command.get_output_port(), robot.GetInputPort("v_command"))
        return builder.Build(), None
    return make


def controller_loop(dof, compensation, seconds):
    """A harness variant: ``seconds`` of the ideal robot driven by the controller
    (vfdrake.testing.ControllerLoop), target 3 mm off, the hand's wrench fixed."""
    def run():
        loop = ControllerLoop(dof, FIXTURE, compensation,
                              target_offset=RigidTransform([0.0, 0.0, 0.003]))
        loop.push([0.1, 0, 0.3, 0.5, 8.0, -0.4])
        loop.simulator.Initialize()
        return harness.timed(lambda: loop.run_for(seconds), seconds)
    return run


def controller_tick_us(dof, compensation, seconds=2.0, rounds=7):
    """(min, median) over interleaved rounds of the controller's CPU us per tick inside a
    Simulator: the loop with the controller less the loop with a zero command."""
    comparison = harness.compare({
        "zero command": harness.simulation(ideal_robot_loop(dof), seconds),
        "controller": controller_loop(dof, compensation, seconds)}, rounds)
    ticks = seconds / CONTROLLER_PERIOD
    return comparison.per_round(
        lambda samples: 1e6 * (samples["controller"].cpu - samples["zero command"].cpu) / ticks)


def guided_fixture(kind, X_WC):
    """A PathFixture (a curve through the TCP, 100 mm each way) or RegionFixture (a
    sphere 10 mm from the TCP, the TCP outside), rotations about the tool axis free."""
    rotations = VirtualFixture(angular=[[0, 0, 1]], frame="tcp")
    p = X_WC.translation()
    if kind == "path":
        path = Path([RigidTransform(X_WC.rotation(), p + offset) for offset in
                     ([0, -0.1, 0], [0.01, 0, 0], [0, 0.1, 0.02])])
        return PathFixture(path, rotations, initial_s=path.closest_global(p).s)
    return RegionFixture(Sphere(p + [0.06, 0, 0], 0.05), rotations, X_WC.rotation())


def guided_us_per_tick(dof, compensation, kind):
    """(us per tick of the controller with the ``kind`` fixture in front, us of that
    fixture's outputs alone), CPU, after a new robot_state (its FixValue subtracted)."""
    plant, tcp = MakeTestArm(dof)
    builder = DiagramBuilder()
    controller = AddCooperativeController(builder, plant, tcp, VirtualFixture(), compensation)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, Q_START[dof])
    fixture = builder.AddSystem(guided_fixture(kind, tcp.CalcPoseInWorld(plant_context)))
    builder.Connect(controller.GetOutputPort("X_WC"), fixture.GetInputPort("X_WC"))
    for port in ("X_WT", "fixture_in_world"):
        builder.Connect(fixture.GetOutputPort(port), controller.GetInputPort(port))
    builder.ExportInput(controller.GetInputPort("estimated_state"), "robot_state")
    builder.ExportInput(controller.GetInputPort("wrench"), "wrench")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("wrench").FixValue(context, [0.1, 0, 0.3, 0.5, 8.0, -0.4])
    robot_state = diagram.GetInputPort("robot_state")
    states = [np.concatenate((Q_START[dof] + 1e-4 * i, np.zeros(dof))) for i in range(TICKS)]
    index = iter(range(10 ** 9))
    fixture_context = fixture.GetMyContextFromRoot(context)

    def fix_only():
        robot_state.FixValue(context, states[next(index) % TICKS])

    def fix_and_tick():
        fix_only()
        diagram.EvalUniquePeriodicDiscreteUpdate(context)

    def fix_and_fixture():
        fix_only()
        fixture.GetOutputPort("fixture_in_world").Eval(fixture_context)

    fix = best_us_per_call(fix_only, TICKS)
    return (best_us_per_call(fix_and_tick, TICKS) - fix,
            best_us_per_call(fix_and_fixture, TICKS) - fix)


STAGES = (("tcp_pose", "J_WC"), ("vf_projector", "e_V"),
          ("manual_compensator", "V_WC_command"))


def main():
    print("\n".join(harness.machine()))
    print(f"load average (1, 5, 15 min) at start: {harness.format_load(os.getloadavg())}")
    A, b = np.eye(6) * 6 + np.full((6, 6), 0.1), np.ones(6)
    solve = best_us_per_call(lambda: np.linalg.solve(A, b), 2000)
    print(f"yardstick: np.linalg.solve 6x6 = {solve:.1f} us CPU on this machine "
          "(DESIGN.md: ~4 us)")
    print("controller CPU per tick (us), fixture = 1 linear + 1 angular unit, frame 'target'")
    for dof in (6, 7):
        for compensation in ("none", "manual", "autonomous", "hybrid"):
            us = us_after_new_state(dof, compensation, tick)
            print(f"  {dof}-DOF {compensation:>10}: {us:6.1f} us  ({us / solve:4.1f} solves, "
                  f"{100 * us / 5000:.1f} % of the 5 ms budget)")
    print("6-DOF manual, cumulative us up to each stage (the lookups add ~2 us):")
    for system_name, port_name in STAGES:
        us = us_after_new_state(6, "manual", stage_output(system_name, port_name))
        print(f"  {system_name}.{port_name}: {us:6.1f} us")
    print(f"  diff_ik (whole tick): {us_after_new_state(6, 'manual', tick):6.1f} us")
    print("with a plane wall 1 mm ahead of the TCP along the push (the twist clipped, the "
          "final check of the sent command acting):")
    for dof in (6, 7):
        print(f"  {dof}-DOF manual: {us_after_new_state(dof, 'manual', tick, wall=True):6.1f} us")
    print("inside a Simulator (loop through the ideal kinematic robot, less the same loop "
          "with a zero command), CPU us per tick, min / median of 7 interleaved rounds:")
    for dof in (6, 7):
        for compensation in ("none", "manual", "autonomous", "hybrid"):
            low, median = controller_tick_us(dof, compensation)
            print(f"  {dof}-DOF {compensation:>10}: {low:6.1f} / {median:6.1f} us")
    print("guided fixtures: CPU us per tick (controller + fixture; the fixture's outputs "
          "alone), beside the fixed fixture's tick:")
    for dof in (6, 7):
        for compensation in ("manual", "autonomous"):
            fixed = us_after_new_state(dof, compensation, tick)
            cells = [f"fixed {fixed:6.1f}"]
            for kind in ("path", "region"):
                whole, alone = guided_us_per_tick(dof, compensation, kind)
                cells.append(f"{kind} {whole:6.1f} ({alone:5.1f} the fixture)")
            print(f"  {dof}-DOF {compensation:>10}: " + ", ".join(cells))
    print(f"load average (1, 5, 15 min) at end: {harness.format_load(os.getloadavg())}")


if __name__ == "__main__":
    main()
