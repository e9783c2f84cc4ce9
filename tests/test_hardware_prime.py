"""HardwareStation.Prime (DifferentialIK.Prime): the controller's next tick computed ahead of
time on the session's own Context changes nothing: not the state, not the commands, not the
log."""

import logging
import math
import pathlib

import numpy as np
import pytest
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.hardware.station import TICK_SETTLED_OFFSET, MakeHardwareStation
from vfdrake.sim.scenario import ParseScenario
from vfdrake.testing import iiwa_status_message

ROOT = pathlib.Path(__file__).resolve().parents[1]
ARM7 = (ROOT / "models/scenarios/test_arm7_translational.yaml").read_text()
Q0 = [0.0, 0.8, 0.0, 1.5, 0.0, 0.84, 0.0]
PUSH_FROM = 40  # ticks: after the F/T chain's start-up bias (0.1 s)


class Bench:
    """A hardware station over memq://, armed, advanced tick by tick on a status and a
    wrench published before each tick (``force`` N along each sensor axis, ramped in over 5
    ticks from tick PUSH_FROM on; NaN at ``nan_at``);
    ``prime`` primes it before each tick."""

    def __init__(self, prime: bool, force: float = 3.0, nan_at: int | None = None):
        self.lcm = DrakeLcm("memq://")
        self.station = MakeHardwareStation(ParseScenario(ARM7 + """
hardware:
  arm_driver: {kind: iiwa}
  ft: {kind: lcm, netft: {stale_timeout: 10.0}}
"""), {"default": self.lcm})
        self.simulator = Simulator(self.station)
        self.context = self.simulator.get_mutable_context()
        self.station.GetInputPort("hold").FixValue(self.context, [0.0])
        self.prime, self.force, self.nan_at = prime, force, nan_at
        self.status, self.wrench = iiwa_status_message(Q0), lcmt_force_torque()

    def _discrete_state(self) -> np.ndarray:
        discrete = self.context.get_discrete_state()
        return np.concatenate([discrete.get_vector(group).CopyToVector()
                               for group in range(discrete.num_groups())])

    def tick(self, k: int) -> np.ndarray:
        """Tick k's v_command (rad/s)."""
        self.status.utime = self.wrench.timestamp = 5000 * k
        push = (math.nan if k == self.nan_at
                else min(0.2 * (k - PUSH_FROM), 1.0) * self.force if k >= PUSH_FROM else 0.0)
        self.wrench.fx = self.wrench.fy = self.wrench.fz = push
        self.lcm.Publish("IIWA_STATUS", self.status.encode())
        self.lcm.Publish("FT_SENSOR", self.wrench.encode())
        if self.prime:
            before = self._discrete_state()
            self.station.Prime(self.context)
            np.testing.assert_array_equal(self._discrete_state(), before)
        self.simulator.AdvanceTo(k * CONTROLLER_PERIOD + TICK_SETTLED_OFFSET)
        return self.station.GetOutputPort("v_command").Eval(self.context).copy()


def test_a_primed_station_commands_exactly_what_an_unprimed_one_does():
    plain, primed = Bench(prime=False), Bench(prime=True)
    commands = [(plain.tick(k), primed.tick(k)) for k in range(1, 80)]
    for v_plain, v_primed in commands:
        np.testing.assert_array_equal(v_primed, v_plain)
    assert np.abs(commands[-1][0]).max() > 1e-3  # the push moved the arm


@pytest.mark.parametrize("prime", [False, True])
def test_priming_a_tick_that_latches_logs_nothing_and_the_tick_logs_once(prime, caplog):
    bench = Bench(prime=prime, nan_at=PUSH_FROM + 5)
    with caplog.at_level(logging.WARNING, logger="drake"):
        for k in range(1, PUSH_FROM + 15):
            bench.tick(k)
    latches = [record for record in caplog.records if "diff_ik" in record.getMessage()]
    assert len(latches) == 1, [record.getMessage() for record in latches]
    assert bench.station.GetOutputPort("fault").Eval(bench.context)[0] != 0.0
