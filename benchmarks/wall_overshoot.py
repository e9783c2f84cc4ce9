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

from vfdrake.testing import Q_START, MakeTestArm, push_into_a_wall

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
            depth, _ = push_into_a_wall(*MakeTestArm(dof), q0, normal, compensation)
            rows.append((dof, label, compensation, depth))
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
