"""Cost of the safety rules per 200 Hz controller tick (prints figures; not a test).

Usage: /work/venv/bin/python benchmarks/bench_safety.py
"""

import timeit

import numpy as np

from vfdrake.config import BoxWall, PlaneWall, SafetyParams
from vfdrake.core.safety import SafetyGovernor

PERIOD = 0.005


ZERO6, STATE = np.zeros(6), np.zeros(12)
P_WC = np.array([0.3, 0.0, 0.4])
V_GUIDANCE = np.array([0, 0, 0.1, 0.05, 0, 0.0])
V_CORRECTION = np.array([0, 0, 0, 0, 0.01, 0.0])


def governor_tick(governor, memory, J, v):
    """One healthy tick (the IK solve, about 4 us, is replaced by a fixed v)."""
    governor.detect(memory, 0.0, ZERO6, ZERO6, STATE)
    governor.limit_twist(memory, P_WC, V_GUIDANCE, V_CORRECTION)
    governor.limit_joint_velocity(memory, v, ZERO6, J)


def main():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 6)) + 3 * np.eye(6)
    for label, params in [
            ("no walls", SafetyParams()),
            ("2 planes + 1 box inside + 1 box outside", SafetyParams(
                planes=[PlaneWall(point=[0, 0, 0.1], normal=[0, 0, -1]),
                        PlaneWall(point=[0.6, 0, 0], normal=[1, 0, 0])],
                boxes=[BoxWall(lower=[-1, -1, 0], upper=[1, 1, 1.5]),
                       BoxWall(lower=[0.4, 0.2, 0.2], upper=[0.5, 0.3, 0.3], keep="outside")]))]:
        governor = SafetyGovernor(params, PERIOD, -np.full(6, 3.0), np.full(6, 3.0),
                                  np.full(6, 2.0))
        memory = governor.initial_memory()
        n = 5000
        v = np.linalg.solve(J, V_GUIDANCE)
        seconds = timeit.timeit(lambda: governor_tick(governor, memory, J, v), number=n)
        print(f"SafetyGovernor tick ({label}): {1e6 * seconds / n:.1f} us "
              f"(= {1e3 * seconds / n * 200:.2f} ms per simulated s at 200 Hz)")


if __name__ == "__main__":
    main()
