"""The hardware station's real-time loop, measured: one controller tick per 5 ms of wall time.

``RealtimeLoop`` paces a Simulator of the hardware station by the wall clock (its own loop, not
the Simulator's realtime rate: each tick is due at ``t0 + k h``; the loop sleeps to it, pumping
LCM, busy-waiting its last ``RealtimeParams.spin`` s and, with a warm twin
(vfdrake.hardware.warm_twin, ``RealtimeParams.warm_period``), ticking that copy of the station
as it spins so that the tick's code is still cached, then, with ``RealtimeParams.prime_lead``,
computing the tick once ahead of time on the session's own Context (HardwareStation.Prime) so
that its data are cached too; then it advances the diagram through the tick and its command's
publication, which is then on the wire, and then through the tick's events after the command,
such as the F/T chain's, ``settle_lag``). Per tick it records the due,
start and end (the command sent) times; ``TickTimes.summary`` gives the session's
tick-to-command latency (end minus due), the period jitter (start minus the previous start,
minus h), and the deadline misses (ticks that end later than ``deadline`` after their due
time). Several consecutive misses, or robot status older than ``status_timeout``, latch a
SessionFault; the caller then holds the arm.

The loop freezes the objects that exist at its start (``gc.freeze``) and disables automatic
collection while it runs, so that no collection pause lands in a tick (``disable_gc=False``,
``vfdrake run --hardware --keep-gc``, leaves it on). benchmarks/bench_hardware.py measures
both: the README's "Real time, measured" has the figures (no consistent difference on this
machine, where waiting for a core decides the latency).
"""

import enum
import gc
import math
import struct
import time
from collections.abc import Callable

import numpy as np

from vfdrake.config.hardware import RealtimeParams
from vfdrake.config.timing import CONTROLLER_PERIOD


class SessionFault(enum.IntEnum):
    """Faults of a hardware session that the controller cannot see (codes apart from
    ControllerFault's)."""

    MISSED_DEADLINES = 20  # max_consecutive_misses ticks in a row ended past the deadline
    STALE_ROBOT_STATUS = 21  # no robot status for longer than arm_driver.status_timeout


SESSION_FAULT_REASONS = {
    SessionFault.MISSED_DEADLINES: "consecutive controller ticks sent their command later "
                                   "than the deadline",
    SessionFault.STALE_ROBOT_STATUS: "the robot's status stopped arriving (older than "
                                     "arm_driver.status_timeout)",
}

_UTIME = struct.Struct(">q")  # every lcmt_*_status: 8-byte fingerprint, then int64 utime


class StatusWatch:
    """Watches the arm's status channel: arrival times, count, lost messages, the newest.

    A second subscriber on the channel (the station's LcmSubscriberSystem is the first) that
    reads only each message's ``utime`` (after the 8-byte LCM fingerprint): a forward jump
    of more than 1.5 status periods counts the missing ones lost; a step back (a restarted
    sender) is not counted.
    """

    def __init__(self, lcm, channel: str, period: float = CONTROLLER_PERIOD,
                 clock: Callable[[], float] = time.perf_counter):
        self.channel = channel
        self._period_us = period * 1e6
        self._clock = clock
        self.count = self.lost = 0
        self.last_arrival = -math.inf
        self.last_data: bytes | None = None
        self._last_utime = None
        lcm.Subscribe(channel, self._handle)

    def _handle(self, data: bytes) -> None:
        self.last_arrival = self._clock()
        self.count += 1
        self.last_data = data
        if len(data) < 16:
            return
        utime = _UTIME.unpack_from(data, 8)[0]
        if self._last_utime is not None and utime > self._last_utime:
            self.lost += max(0, round((utime - self._last_utime) / self._period_us) - 1)
        self._last_utime = utime

    def age(self, now: float) -> float:
        """Seconds since the newest status arrived (inf before the first)."""
        return now - self.last_arrival


class TickTimes:
    """The wall times of up to ``capacity`` ticks (preallocated: nothing allocated per tick)."""

    def __init__(self, capacity: int, period: float = CONTROLLER_PERIOD):
        self.period = period
        self.times = np.zeros((3, capacity))  # due, start, end (s)
        self.count = 0

    def record(self, due: float, start: float, end: float) -> None:
        if self.count < self.times.shape[1]:
            self.times[:, self.count] = due, start, end
            self.count += 1

    def summary(self, deadline: float) -> dict:
        """The session's figures (ms): ``latency_ms`` (tick-to-command: end - due), its two
        parts ``wake_ms`` (the loop's wake-up: start - due) and ``advance_ms`` (the tick's
        work and the command's publication: end - start), and ``jitter_ms`` (|start -
        previous start - h|), each {p50, p99, max}; ``ticks``; ``deadline_misses`` (end -
        due > ``deadline``)."""
        due, start, end = self.times[:, :self.count]
        latency = (end - due) * 1e3
        jitter = np.abs(np.diff(start) - self.period) * 1e3
        return {"ticks": int(self.count), "latency_ms": _percentiles(latency),
                "wake_ms": _percentiles((start - due) * 1e3),
                "advance_ms": _percentiles((end - start) * 1e3),
                "jitter_ms": _percentiles(jitter),
                "deadline_misses": int(np.count_nonzero(end - due > deadline))}


def _percentiles(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"p50": None, "p99": None, "max": None}
    p50, p99 = np.percentile(values, [50, 99])
    return {"p50": float(p50), "p99": float(p99), "max": float(values.max())}


class RealtimeLoop:
    """Runs a hardware station's Simulator one tick per period of wall time.

    Args:
        simulator: a pydrake Simulator of a diagram containing the station, initialized,
            not paced (realtime rate 0).
        lcm: the DrakeLcm buses to pump while waiting for a tick (their subscribers'
            messages reach the diagram at its next step).
        watch: the arm's StatusWatch.
        params: RealtimeParams (deadline, consecutive misses).
        status_timeout: s, robot status older than this latches STALE_ROBOT_STATUS.
        publish_lag: s after a tick's time by which its command is published (the
            ArmInterface's publish offset): each tick advances to k h + publish_lag.
        disable_gc: freeze and disable the garbage collector while the loop runs.
        settle_lag: s after a tick's time by which all of its events have run (the
            hardware station's TICK_SETTLED_OFFSET): once the command is sent, the loop
            advances on to k h + settle_lag (the events after the command, such as the F/T
            chain's, outside the measured latency); at most publish_lag: none.
        warm: a WarmTwin (``tick(status)``) that the loop ticks on the arm's newest status
            every ``params.warm_period`` s while it spins (the last ``params.spin`` s before a
            tick), until ``params.warm_guard`` s before the tick; None, or a warm_period of
            0: none.
        prime: called once before each tick, once fewer than ``params.prime_lead`` s
            remain (and after the warm twin's last tick): the station's Prime on the
            session's Context, computing the tick ahead of time; None, or a prime_lead of
            0: never.
    """

    def __init__(self, simulator, lcm: list, watch: StatusWatch, params: RealtimeParams,
                 status_timeout: float, publish_lag: float, disable_gc: bool = True,
                 clock: Callable[[], float] = time.perf_counter, settle_lag: float = 0.0,
                 warm=None, prime: Callable[[], None] | None = None):
        self._simulator = simulator
        self._lcm = lcm
        self._watch = watch
        self._params = params
        self._status_timeout = status_timeout
        self._lag = publish_lag
        self._settle = max(settle_lag, publish_lag)
        self._disable_gc = disable_gc
        self._clock = clock
        self._warm = warm if params.warm_period > 0.0 else None
        self._next_warm = -math.inf
        self.warm_ticks = 0
        self._prime = prime if params.prime_lead > 0.0 else None
        self.primes = 0
        self.fault: SessionFault | None = None
        self.times: TickTimes | None = None

    def summary(self, deadline: float) -> dict | None:
        """The session's TickTimes.summary, ``warm_ticks`` (the warm twin's ticks) and
        ``primes`` (the ticks computed ahead of time); None before :meth:`run`."""
        if self.times is None:
            return None
        return {**self.times.summary(deadline), "warm_ticks": self.warm_ticks,
                "primes": self.primes}

    def run(self, duration: float, stop: Callable[[float], bool] | None = None,
            on_tick: Callable[[float], None] | None = None,
            armed: Callable[[], bool] = lambda: True) -> SessionFault | None:
        """Runs ticks until ``duration`` s of session time, ``stop(t)`` is true (checked
        each tick) or a SessionFault latches (returned; None otherwise). ``on_tick(t)``
        runs before each tick's advance (e.g. to arm or hold the station). A tick that
        starts more than a period late is timed from its own due time (its lateness is in
        the latency and the misses) and moves the clock's anchor to its start (the ticks
        after it are due a period apart again, not run back to back to catch up). Deadline
        misses latch only after ``armed()`` is true (while the arm is held a late tick sends a
        late hold); they are counted from the start."""
        period = CONTROLLER_PERIOD
        ticks = int(math.floor(duration / period + 1e-9))
        self.times = times = TickTimes(ticks + 1, period)
        params, clock, simulator = self._params, self._clock, self._simulator
        misses = 0
        was_enabled = gc.isenabled()
        if self._disable_gc:
            gc.collect()
            gc.freeze()
            gc.disable()
        try:
            t0 = clock() - simulator.get_context().get_time()
            start_tick = int(round(simulator.get_context().get_time() / period)) + 1
            for k in range(start_tick, start_tick + ticks):
                t = k * period
                due = t0 + t
                self._wait_until(due)
                start = clock()
                if start - due > period:  # overrun: the ticks after it are due from here
                    t0 += start - due
                if on_tick is not None:
                    on_tick(t)
                simulator.AdvanceTo(t + self._lag)  # handles the LCM messages that came
                end = clock()
                times.record(due, start, end)
                simulator.AdvanceTo(t + self._settle)
                if self._watch.age(end) > self._status_timeout:
                    self.fault = SessionFault.STALE_ROBOT_STATUS
                    return self.fault
                misses = misses + 1 if end - due > params.deadline else 0
                if misses >= params.max_consecutive_misses and armed():
                    self.fault = SessionFault.MISSED_DEADLINES
                    return self.fault
                if stop is not None and stop(t):
                    return None
            return None
        finally:
            if self._disable_gc:
                gc.unfreeze()
                if was_enabled:
                    gc.enable()

    def _wait_until(self, due: float) -> None:
        """Pumps LCM until ``due`` (s, on the clock): sleeping in steps of at most 1 ms
        until ``params.spin`` s before it, then busy-waiting (or sleeping the rest, without
        spin); with a warm twin, the busy wait ticks it every ``params.warm_period`` s while
        more than ``params.warm_guard`` s remain; with a prime, it primes once when fewer
        than ``params.prime_lead`` s remain."""
        spin, guard, lead = self._params.spin, self._params.warm_guard, self._params.prime_lead
        primed = self._prime is None
        while True:
            now = self._clock()
            remaining = due - now
            if remaining <= 0.0:
                return
            if remaining <= spin:
                if self._warm is not None and remaining > guard and now >= self._next_warm:
                    self._warm_tick(now)
                elif not primed and remaining <= lead:
                    primed = True
                    self._prime()
                    self.primes += 1
                for lcm in self._lcm:
                    lcm.HandleSubscriptions(0)
            elif remaining > spin + 0.002:
                for lcm in self._lcm:
                    lcm.HandleSubscriptions(0)
                time.sleep(min(remaining - spin - 0.001, 0.001))
            else:
                time.sleep(remaining - spin)

    def _warm_tick(self, now: float) -> None:
        """One tick of the warm twin on the arm's newest status (none before the first)."""
        self._next_warm = now + self._params.warm_period
        status = self._watch.last_data
        if status is not None:
            self._warm.tick(status)
            self.warm_ticks += 1
