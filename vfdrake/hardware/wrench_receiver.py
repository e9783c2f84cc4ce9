"""What every receiver of a real F/T sensor's records shares: the health rules (lost and
out-of-order records, STALE, the sensor's fault word, saturation) and the LeafSystem that turns
the records drained each tick into FTPreprocessor's cumulative counters and a WrenchStatus.

``NetFTReceiver`` (RDT over UDP) and ``LcmForceTorqueReceiver`` (``lcmt_force_torque``) differ
only in how they read records (:meth:`WrenchRecordReceiver._read_records`).
"""

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from vfdrake.core.checks import require_number
from vfdrake.core.status import WrenchStatus
from vfdrake.hardware.rdt import sequence_gap

RESYNC_AFTER = 8
"""Consecutive records behind the last one after which the receiver takes the sequence as
restarted (a sensor rebooted or restreaming from 1) rather than out of order."""

IDENTITY_CALIBRATION = np.eye(6)
"""The ``calibration`` to give ``FTPreprocessor`` fed by a receiver's ``ft_samples``: the
receiver sums wrenches already calibrated, in FTPreprocessor's ``[tau; f]`` order (N*m, N)."""

_OK, _STALE = float(WrenchStatus.OK), float(WrenchStatus.STALE)


@dataclasses.dataclass(slots=True)
class WrenchRecord:
    """One record as read: ``arrival`` (s, on the receiver's clock), ``sequence`` (the
    sender's record counter, uint32, or None when the transport has none), the sensor's
    ``status_word`` (0: healthy), ``wrench`` [tau; f] in S (N*m, N) and ``saturated``."""

    arrival: float
    sequence: int | None
    status_word: int
    wrench: list[float]
    saturated: bool


class RecordHealth:
    """The health of a stream of WrenchRecords, updated once a tick (pure Python, no Drake).

    Per tick (:meth:`update`): records whose sequence is not past the last one's are counted
    out of order and otherwise ignored (a repeated sequence too: a frozen sender goes STALE);
    a jump forward by n counts n - 1 lost (with ``count_lost``); ``RESYNC_AFTER`` consecutive
    records behind the last restart the count. The newest in-order record is kept with its
    arrival time.

    The status, the first that holds: STALE when the newest record is older than
    ``stale_timeout`` (or none came yet: nothing else is known then); SENSOR_FAULT when its
    status word is non-zero; NON_FINITE when its wrench is not finite; SATURATED when it or
    any record this tick was saturated; RECORDS_LOST when more than ``max_lost_share`` of
    the records the last ``lost_window`` seconds should have brought were lost.
    """

    def __init__(self, period: float, stale_timeout: float, lost_window: float,
                 max_lost_share: float, count_lost: bool = True):
        """
        Args:
            period: s between updates (ticks).
            stale_timeout: s without an in-order record before STALE.
            lost_window: s over which the lost share is taken.
            max_lost_share: the largest lost share that is still healthy, in [0, 1].
            count_lost: True: sequences are uint32 counters of every record sent (RDT), a
                jump counts the records between as lost; False: they only order records
                (timestamps), nothing counts lost.
        """
        self._count_lost = count_lost
        self._stale_timeout = stale_timeout
        self._max_lost_share = max_lost_share
        self._window_ticks = max(1, math.ceil(lost_window / period - 1e-9))
        self.reset()

    def reset(self) -> None:
        """Forgets every record (as at start-up)."""
        self.received = self.lost = self.out_of_order = self.invalid = 0
        self.newest: WrenchRecord | None = None
        self._last_sequence = None
        self._behind = 0
        self._saturated_this_tick = False
        self._window = [(0, 0)] * self._window_ticks  # per tick: (lost, in order)
        self._window_index = 0
        self._window_lost = self._window_in_order = 0

    def update(self, records: list[WrenchRecord], invalid: int = 0) -> None:
        """Takes the records read this tick, oldest first, and ``invalid`` unreadable ones."""
        lost = in_order = 0
        self._saturated_this_tick = False
        self.invalid += invalid
        for record in records:
            self.received += 1
            gap = self._gap(record.sequence)
            if gap <= 0:
                self.out_of_order += 1
                continue
            lost += gap - 1
            in_order += 1
            self.newest = record
            self._saturated_this_tick |= record.saturated
        self.lost += lost
        self._slide_window(lost, in_order)

    def _gap(self, sequence: int | None) -> int:
        """1 for the next record, n > 1 after n - 1 lost, <= 0 behind (counted, ignored)."""
        if sequence is None:
            return 1
        last = self._last_sequence
        if last is None:
            gap = 1
        elif self._count_lost:
            gap = sequence_gap(last, sequence)
        else:
            gap = (sequence > last) - (sequence < last)
        if gap < 0:
            self._behind += 1
            if self._behind < RESYNC_AFTER:
                return gap
            gap = 1  # the sender restarted its sequence
        self._behind = 0
        if gap > 0:
            self._last_sequence = sequence
        return gap

    def _slide_window(self, lost: int, in_order: int) -> None:
        old_lost, old_in_order = self._window[self._window_index]
        self._window[self._window_index] = (lost, in_order)
        self._window_index = (self._window_index + 1) % self._window_ticks
        self._window_lost += lost - old_lost
        self._window_in_order += in_order - old_in_order

    def lost_share(self) -> float:
        """Lost records over the records due in the window (0 when none were due)."""
        due = self._window_lost + self._window_in_order
        return self._window_lost / due if due else 0.0

    def age(self, now: float) -> float:
        """Seconds since the newest record arrived (inf before the first)."""
        return math.inf if self.newest is None else now - self.newest.arrival

    def status(self, now: float) -> WrenchStatus:
        """The stream's WrenchStatus at ``now`` (s, the records' clock), as documented."""
        newest = self.newest
        if self.age(now) > self._stale_timeout:
            return WrenchStatus.STALE
        if newest.status_word != 0:
            return WrenchStatus.SENSOR_FAULT
        if not all(map(math.isfinite, newest.wrench)):
            return WrenchStatus.NON_FINITE
        if newest.saturated or self._saturated_this_tick:
            return WrenchStatus.SATURATED
        if self.lost_share() > self._max_lost_share:
            return WrenchStatus.RECORDS_LOST
        return WrenchStatus.OK


class WrenchRecordReceiver(LeafSystem):
    """Base of the real sensors' receivers: each tick drains the records that arrived
    (never blocking), updates the RecordHealth and feeds FTPreprocessor.

    ``ft_samples`` carries the layout of FTSensor's cumulative counters so FTPreprocessor
    (with ``calibration=IDENTITY_CALIBRATION``) applies bias, tool gravity and the shift to
    the TCP unchanged: each tick whose status is OK, SATURATED or NON_FINITE adds the newest
    record once (a new one, or the last one held while younger than ``stale_timeout``): its
    wrench to the sum (unless not finite), 1 to the samples, 1 to the saturated or
    non-finite counter as it is. While STALE, SENSOR_FAULT or RECORDS_LOST nothing is added,
    so a preprocessor wired without the receiver's ``status`` still fails closed (STALE after
    its ``stale_cycles``). Combine the two statuses with ``WorstStatus``.

    Outputs are discrete state, changed at ticks. Times are the receiver's ``clock`` (default
    ``time.monotonic``), not the context's: the socket lives in the process, so a receiver
    serves one running context.

    Ports:
        ft_samples (9): cumulative [wrench sum [tau; f] in S (6, N*m, N), samples,
            saturated, non-finite].
        wrench_S (6): the newest record's [tau; f] at S in S, N*m, N (zeros before the
            first).
        status (1): the receiver's WrenchStatus code as a float.
        records (5): [received, lost, out of order, invalid, age of the newest record (s;
            -1 before the first)], counted since start.
    """

    def __init__(self, period: float, health: RecordHealth,
                 clock: Callable[[], float] = time.monotonic, offset: float = 0.0):
        """``offset``: s, the ticks' phase in [0, period) (the hardware station ticks the
        F/T chain after the command is sent)."""
        super().__init__()
        require_number(f"{type(self).__name__}.offset", offset, 0.0, period, "s",
                       open_high=True)
        self._health = health
        self._clock = clock
        self._ft_samples = self.DeclareDiscreteState(9)
        self._wrench_S = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(np.array([_STALE]))
        self._records = self.DeclareDiscreteState(np.array([0.0, 0.0, 0.0, 0.0, -1.0]))
        self.DeclareStateOutputPort("ft_samples", self._ft_samples)
        self.DeclareStateOutputPort("wrench_S", self._wrench_S)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclareStateOutputPort("records", self._records)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._tick)

    @property
    def health(self) -> RecordHealth:
        """The stream's counters and newest record (for a session's metrics)."""
        return self._health

    def _start(self) -> None:
        """Starts the stream (at the context's initialization); default: nothing."""

    def _read_records(self) -> tuple[list[WrenchRecord], int]:
        """The records that arrived since the last call, oldest first, and how many
        unreadable ones; must never block."""
        raise NotImplementedError

    def _initialize(self, context, discrete_state):
        self._health.reset()
        self._start()
        self._tick(context, discrete_state)

    def _tick(self, context, discrete_state):
        health = self._health
        records, invalid = self._read_records()
        health.update(records, invalid)
        now = self._clock()
        status = health.status(now)
        newest = health.newest
        if status in (WrenchStatus.OK, WrenchStatus.SATURATED, WrenchStatus.NON_FINITE):
            samples = discrete_state.get_mutable_value(self._ft_samples)
            if status == WrenchStatus.NON_FINITE:
                samples[8] += 1.0
            else:
                samples[:6] += newest.wrench
            samples[6] += 1.0
            samples[7] += 1.0 if status == WrenchStatus.SATURATED else 0.0
        if records and newest is not None:
            discrete_state.get_mutable_value(self._wrench_S)[:] = newest.wrench
        discrete_state.get_mutable_value(self._status)[0] = float(status)
        age = health.age(now)
        discrete_state.get_mutable_value(self._records)[:] = [
            health.received, health.lost, health.out_of_order, health.invalid,
            -1.0 if math.isinf(age) else age]
