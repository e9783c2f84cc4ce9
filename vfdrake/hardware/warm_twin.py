"""WarmTwin: a second hardware station of the same scenario, ticked while the real-time loop
spins, so that the controller's code is still in the CPU's caches when the real tick comes.

On a shared host the caches that the controller tick's code and data live in are taken by
other work within milliseconds, even while the loop busy-waits: the same tick took 0.33 ms
(p50) right after another and 0.80 ms after a 5 ms pause (docs/guides/real_robot.md, "Real
time, measured"). Ticking an identical station on the same code, fed the arm's newest status,
every ``hardware.realtime.warm_period`` s while the loop spins keeps that code warm (the
technique low-latency systems call warming the hot path). The twin is isolated: its LCM is its
own ``memq://`` (nothing it publishes leaves the process), its F/T source is an
``lcmt_force_torque`` channel on that bus fed a small alternating test wrench (never the real
sensor's socket), and its log lines are dropped (its faults are not the session's: it re-arms
itself after each, e.g. the F/T's STALE before its first record).
"""

import dataclasses
import logging

import numpy as np
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.hardware.station import TICK_SETTLED_OFFSET, MakeHardwareStation
from vfdrake.sim.scenario import Scenario

TWIN_NAME = "warm_twin"
"""The twin station's system name (the prefix of its DifferentialIK's log lines)."""


class _DropTwinRecords(logging.Filter):
    """Drops the log records of the twin's systems (their messages start with its name)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith(TWIN_NAME)


def twin_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` with its F/T source an ``lcmt_force_torque`` channel on the arm's bus (the
    twin reads no real sensor); everything else, the controller's blocks included, as it is."""
    hardware = scenario.hardware
    ft = dataclasses.replace(hardware.ft, kind="lcm", lcm_bus=hardware.arm_driver.lcm_bus)
    return dataclasses.replace(scenario, hardware=dataclasses.replace(hardware, ft=ft))


class WarmTwin:
    """A HardwareStation of ``scenario`` on a private ``memq://`` bus, armed, that
    :meth:`tick` advances by one controller tick on the given arm status.

    Attributes: ``station`` (the twin's HardwareStation, named ``TWIN_NAME``), ``context``
    (its Simulator's Context), ``ticks`` (how many :meth:`tick` ran).

    Args:
        scenario: the session's Scenario (``hardware.arm_driver`` set).
    """

    def __init__(self, scenario: Scenario):
        scenario = twin_scenario(scenario)
        self._lcm = DrakeLcm("memq://")
        buses = {name: self._lcm for name in scenario.hardware.lcm_buses}
        self.station = station = MakeHardwareStation(scenario, buses)
        station.set_name(TWIN_NAME)
        self._status_channel = station.arm.status_channel
        self._ft_channel = scenario.hardware.ft.lcm_channel
        self._wrench = lcmt_force_torque()
        self._settle = TICK_SETTLED_OFFSET
        self._simulator = Simulator(station)
        self.context = context = self._simulator.get_mutable_context()
        station.GetInputPort("hold").FixValue(context, [0.0])
        self._rearm = station.GetInputPort("rearm").FixValue(context, [0.0])
        self._rearm_level = 0.0
        self._fault = station.GetOutputPort("fault")
        self._simulator.Initialize()
        self._filter = _DropTwinRecords()
        logging.getLogger("drake").addFilter(self._filter)
        self.ticks = 0

    def tick(self, status: bytes) -> None:
        """Publishes ``status`` (the arm's newest encoded status message) and a test wrench
        (1 mN alternating, so that it is never stale) on the twin's bus, then advances the
        twin through one controller tick and its events; latched, it re-arms (a rising edge
        of its ``rearm`` at one tick, released at the next)."""
        self._set_rearm(1.0 if self._rearm_level == 0.0
                        and self._fault.Eval(self.context)[0] != 0.0 else 0.0)
        self.ticks += 1
        wrench = self._wrench
        wrench.timestamp = self.ticks
        wrench.fz = 1e-3 * (self.ticks % 2)
        self._lcm.Publish(self._status_channel, status)
        self._lcm.Publish(self._ft_channel, wrench.encode())
        self._simulator.AdvanceTo(self.ticks * CONTROLLER_PERIOD + self._settle)

    def _set_rearm(self, level: float) -> None:
        if level != self._rearm_level:
            self._rearm_level = level
            self._rearm.GetMutableData().set_value(np.array([level]))

    def close(self) -> None:
        """Stops dropping the twin's log records."""
        logging.getLogger("drake").removeFilter(self._filter)
