"""Cost of the safety rules per 200 Hz controller tick (prints figures; not a test).

1. The SafetyGovernor's healthy tick (detect, the twist limits, the joint stage, the final
   check), no walls and with 2 planes and 2 boxes.
2. The final check of the sent command (SentCommandCheck, issue 25) against the one-QP
   alternative, interleaved round by round on the same inputs: a 6-DOF Jacobian with its
   smallest singular value at 0.01, the TCP 0.1 mm from a plane, the damped least-squares
   solution moving the TCP into the wall faster than the wall allows (so the check must act),
   and the same when the command already passes (the common case). The QP: least squares
   to the candidate in joint space with the wall rule, the joint bounds and the speed caps
   as linear constraints (caps per axis, an outer box: a QP needs linear caps), solved
   with OSQP (quiet, without its polish step) and with Clp through pydrake.solvers, the
   program built once and its coefficients updated each tick (the cheapest way through
   MathematicalProgram), and rebuilt every tick.

CPU time (time.process_time) per call, min and median of interleaved rounds, with the load
average (other processes inflate even CPU time on shared cores).

Usage: PYTHONPATH=$PWD python benchmarks/bench_safety.py
"""

import os
import statistics
import time
import timeit

import numpy as np
from pydrake.solvers import ClpSolver, MathematicalProgram, OsqpSolver, SolverOptions

from vfdrake.config import BoxWall, DifferentialIKParams, PlaneWall, SafetyParams
from vfdrake.core.safety import SafetyGovernor
from vfdrake.core.velocity_solver import JointVelocitySolver

PERIOD = 0.005
ROUNDS, CALLS = 7, 300

ZERO6, STATE = np.zeros(6), np.zeros(12)
P_WC = np.array([0.3, 0.0, 0.4])
GUIDANCE = [0.0, 0.0, 0.1, 0.04, 0.0, 0.0]
CORRECTION = [0.0, 0.0, 0.0, 0.0, 0.01, 0.0]
Q = [0.0] * 6
LIMITS = (-np.full(6, 3.0), np.full(6, 3.0), np.full(6, 2.0))
QUIET = SolverOptions()
QUIET.SetOption(OsqpSolver.id(), "verbose", 0)
QUIET.SetOption(OsqpSolver.id(), "polishing", 0)  # (its polish step prints; without it, faster)


def with_final_check(governor, memory, J, solver):
    """One healthy tick as DifferentialIK runs it: detect, the twist limits, the solve, the
    joint stage and the final check (governor.command_floats)."""
    governor.detect(memory, 0.0, ZERO6, ZERO6, STATE)
    governor.command_floats(memory, P_WC.tolist(), GUIDANCE, CORRECTION, Q, J,
                            lambda V: solver.solve_floats(J, np.array(V), Q))


def without_final_check(governor, memory, J, solver):
    """The same tick with the stages alone (the tick before issue 25)."""
    governor.detect(memory, 0.0, ZERO6, ZERO6, STATE)
    V = governor.limit_twist_floats(memory, P_WC.tolist(), GUIDANCE, CORRECTION)
    governor.limit_joint_velocity_floats(memory, solver.solve_floats(J, np.array(V), Q), Q, J)


def governor_figures():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 6)) + 3 * np.eye(6)
    solver = JointVelocitySolver(*LIMITS, DifferentialIKParams(), PERIOD)
    print(f"SafetyGovernor tick with the IK solve, CPU us, min / median of {ROUNDS} "
          f"interleaved rounds of {CALLS} ticks (the TCP moving freely: the check passes):")
    for label, params in [
            ("no walls", SafetyParams()),
            ("2 planes + 1 box inside + 1 box outside", SafetyParams(
                planes=[PlaneWall(point=[0, 0, 0.1], normal=[0, 0, -1]),
                        PlaneWall(point=[0.6, 0, 0], normal=[1, 0, 0])],
                boxes=[BoxWall(lower=[-1, -1, 0], upper=[1, 1, 1.5]),
                       BoxWall(lower=[0.4, 0.2, 0.2], upper=[0.5, 0.3, 0.3], keep="outside")]))]:
        governor = SafetyGovernor(params, PERIOD, *LIMITS)
        variants = {"with the final check": with_final_check,
                    "stages alone": without_final_check}
        memories = {name: governor.initial_memory().tolist() for name in variants}
        samples = {name: [] for name in variants}
        for _ in range(ROUNDS):
            for name, tick in variants.items():
                memory = memories[name]
                samples[name].append(1e6 * timeit.timeit(
                    lambda tick=tick, memory=memory: tick(governor, memory, J, solver),
                    number=CALLS, timer=time.process_time) / CALLS)
        figures = ", ".join(f"{name} {min(samples[name]):.1f} / "
                            f"{statistics.median(samples[name]):.1f}" for name in variants)
        print(f"  {label}: {figures}")


class Case:
    """The inputs of one final check: J (s_min 0.01), the TCP 0.1 mm from a plane, the
    candidate v (the solver's answer to a twist into and along the wall) and the history."""

    def __init__(self, into_wall):
        rng = np.random.default_rng(3)
        U, _, Vt = np.linalg.svd(rng.normal(size=(6, 6)))
        self.J = (U * np.array([1.4, 1.1, 0.8, 0.6, 0.3, 0.01])) @ Vt
        self.n = np.array([0.0, 0.0, -1.0])
        self.params = SafetyParams(planes=[PlaneWall(point=[0, 0, -1e-4],
                                                     normal=self.n.tolist())])
        self.governor = SafetyGovernor(self.params, PERIOD, *LIMITS)
        solver = JointVelocitySolver(*LIMITS, DifferentialIKParams(), PERIOD)
        V = np.r_[0, 0, 0.05, 0.08, 0.0, -0.02 if into_wall else 0.004]
        self.previous = solver.solve(self.J, 0.95 * V, np.zeros(6)).tolist()
        self.v = solver.solve(self.J, V, np.zeros(6)).tolist()
        self.V_previous = (self.J @ self.previous).tolist()
        self.guidance, self.q, self.p = V.tolist(), [0.0] * 6, [0.0, 0.0, 0.0]

    def final_check(self):
        return self.governor.final_check.admissible(
            self.v, self.previous, self.V_previous, self.guidance, self.q, self.J, self.p)

    def linear_constraints(self):
        """(A, lower, upper) on v: the wall rule, the caps per axis on J v, the joint bounds."""
        check = self.governor.final_check
        rules = check.wall_rules(self.p)
        speeds = check.speed_bounds(self.V_previous, self.guidance)
        A = np.vstack([np.array([n for n, _ in rules]) @ self.J[3:], self.J])
        caps = np.repeat(speeds, 3)
        upper = np.r_[[rule for _, rule in rules], caps]
        lower = np.r_[np.full(len(rules), -np.inf), -caps]
        joints = np.array(check.joint_bounds(self.q))
        return A, lower, upper, -joints[:, 1], joints[:, 0]


class BuiltOnceQP:
    """The QP built once; each tick updates its coefficients and solves."""

    def __init__(self, case, solver):
        self.case, self.solver = case, solver
        self.prog = MathematicalProgram()
        self.x = self.prog.NewContinuousVariables(6, "v")
        A, lower, upper, v_lower, v_upper = case.linear_constraints()
        self.cost = self.prog.AddQuadraticErrorCost(np.eye(6), np.array(case.v), self.x)
        self.rows = self.prog.AddLinearConstraint(A, lower, upper, self.x)
        self.box = self.prog.AddBoundingBoxConstraint(v_lower, v_upper, self.x)

    def solve(self):
        case = self.case
        A, lower, upper, v_lower, v_upper = case.linear_constraints()
        v = np.array(case.v)
        self.cost.evaluator().UpdateCoefficients(2 * np.eye(6), -2 * v, v @ v)
        self.rows.evaluator().UpdateCoefficients(A, lower, upper)
        self.box.evaluator().UpdateLowerBound(v_lower)
        self.box.evaluator().UpdateUpperBound(v_upper)
        result = self.solver.Solve(self.prog, None, QUIET)
        return result.GetSolution(self.x)


def rebuilt_qp(case, solver):
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(6, "v")
    A, lower, upper, v_lower, v_upper = case.linear_constraints()
    prog.AddQuadraticErrorCost(np.eye(6), np.array(case.v), x)
    prog.AddLinearConstraint(A, lower, upper, x)
    prog.AddBoundingBoxConstraint(v_lower, v_upper, x)
    return solver.Solve(prog, None, QUIET).GetSolution(x)


def approach(case, v):
    return 1e3 * case.n @ (case.J @ np.asarray(v))[3:]


def final_check_vs_qp():
    print("final check of the sent command vs one QP, CPU us per call, min / median of "
          f"{ROUNDS} interleaved rounds of {CALLS} calls:")
    for into_wall in (True, False):
        case = Case(into_wall)
        osqp, clp = OsqpSolver(), ClpSolver()
        variants = {
            "final check (SentCommandCheck)": case.final_check,
            "QP, OSQP, built once": BuiltOnceQP(case, osqp).solve,
            "QP, Clp, built once": BuiltOnceQP(case, clp).solve,
            "QP, OSQP, rebuilt each tick": lambda case=case: rebuilt_qp(case, osqp),
        }
        samples = {name: [] for name in variants}
        for _ in range(ROUNDS):
            for name, function in variants.items():
                samples[name].append(1e6 * timeit.timeit(function, number=CALLS,
                                                         timer=time.process_time) / CALLS)
        allowed = 1e3 * case.governor.walls._limit(1e-4)
        print(f"  candidate {'into the wall' if into_wall else 'already passing'}: "
              f"n.J v = {approach(case, case.v):+.2f} mm/s, the wall allows {allowed:.2f}")
        for name, function in variants.items():
            print(f"    {name:32s} {min(samples[name]):7.1f} / "
                  f"{statistics.median(samples[name]):7.1f} us  -> n.J v = "
                  f"{approach(case, function()):+.3f} mm/s")


def main():
    print(f"load average (1, 5, 15 min) at start: {os.getloadavg()}")
    governor_figures()
    final_check_vs_qp()
    print(f"load average (1, 5, 15 min) at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
