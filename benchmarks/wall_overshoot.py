"""How far beyond a plane wall the TCP gets, end to end (prints figures; not a test).

As a user would try it (issue 25): AddCooperativeController on the 6- and 7-DOF test arms
(models/test_arms, not the PA10), vfdrake.testing's ideal robot integrating v_command
(1 kHz), one plane wall 1 mm ahead of the TCP, the hand pushing 10 N into the wall and
30 N along it for 1.5 s, a fixture free in translation. 3 start configurations per arm
(well-conditioned, elbow and wrist near-singular: s_min 0.15-0.18, ~3e-3, ~1e-3 or 6e-3),
9 wall normals, compensation none and autonomous: 108 runs. The penetration is measured on
the kinematics at every robot step (1 ms). Runs on any vfdrake tree (the status input is
connected, OK), so that a tree before the final check can be compared:

    PYTHONPATH=$PWD python benchmarks/wall_overshoot.py [--quick]
"""

import argparse
import itertools

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from vfdrake.config import AdmittanceParams, PlaneWall, SafetyParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.testing import Q_START, IdealKinematicRobot, MakeTestArm

FREE_TRANSLATION = VirtualFixture(linear=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
NORMALS = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1],
           [1, 1, 0], [0, -1, 1], [-1, 1, 1]]
# (elbow joint, wrist joint) set near zero for the near-singular starts
SINGULAR_JOINTS = {6: (2, 4), 7: (3, 3)}
SINGULAR_VALUES = {6: (0.02, 0.02), 7: (0.02, 0.005)}


def starts(dof):
    """The three start configurations of an arm: regular, elbow, wrist near-singular."""
    configurations = [Q_START[dof]]
    for joint, value in zip(SINGULAR_JOINTS[dof], SINGULAR_VALUES[dof]):
        q = Q_START[dof].copy()
        q[joint] = value
        configurations.append(q)
    return configurations


def penetration(dof, q0, normal, compensation, seconds=1.5, force=10.0):
    """The largest distance (m) of the TCP beyond the wall over the run (<= 0: never)."""
    plant, tcp = MakeTestArm(dof)
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q0)
    X_WC0 = tcp.CalcPoseInWorld(plant_context)
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    along = np.cross(n, [0.3, 0.5, 0.8])
    along /= np.linalg.norm(along)
    wall = X_WC0.translation() + 0.001 * n
    params = AdmittanceParams(safety=SafetyParams(planes=[
        PlaneWall(point=wall.tolist(), normal=n.tolist())]))
    builder = DiagramBuilder()
    robot = builder.AddSystem(IdealKinematicRobot(q0))
    controller = AddCooperativeController(builder, plant, tcp, FREE_TRANSLATION, compensation,
                                          params)
    builder.Connect(robot.get_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("v_command"), robot.get_input_port())
    log = LogVectorOutput(robot.get_output_port(), builder, 0.001)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = controller.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    controller.GetInputPort("X_WT").FixValue(context, RigidTransform(X_WC0))
    controller.GetInputPort("status").FixValue(context, [0.0])
    controller.GetInputPort("rearm").FixValue(context, [0.0])
    controller.GetInputPort("wrench").FixValue(context, np.r_[0, 0, 0, force * (n + 3 * along)])
    simulator.AdvanceTo(seconds)
    deepest = -np.inf
    for x in log.FindLog(simulator.get_context()).data().T:
        plant.SetPositions(plant_context, x[:dof])
        deepest = max(deepest, n @ (tcp.CalcPoseInWorld(plant_context).translation() - wall))
    return deepest


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="the 7-DOF arm, 3 normals only")
    args = parser.parse_args()
    dofs, normals = ((7,), NORMALS[:3]) if args.quick else ((6, 7), NORMALS)
    rows = []
    for dof in dofs:
        for (label, q0), normal, compensation in itertools.product(
                zip(("regular", "elbow", "wrist"), starts(dof)), normals,
                ("none", "autonomous")):
            rows.append((dof, label, compensation, penetration(dof, q0, normal, compensation)))
    depths = np.array([row[3] for row in rows])
    for tolerance in (1e-4, 1e-5, 1e-6):
        print(f"runs beyond the wall by more than {1e3 * tolerance:g} mm: "
              f"{int(np.sum(depths > tolerance))} of {len(rows)}")
    for label in ("regular", "elbow", "wrist"):
        subset = [row[3] for row in rows if row[1] == label]
        print(f"  {label:8s} start: deepest {1e3 * max(subset):+.4f} mm")
    worst = rows[int(np.argmax(depths))]
    print(f"worst: {1e3 * worst[3]:+.4f} mm beyond the wall ({worst[0]}-DOF, {worst[1]} start, "
          f"{worst[2]}); negative: never reached it")


if __name__ == "__main__":
    main()
