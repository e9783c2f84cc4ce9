"""``LcmForceTorqueReceiver``: an F/T sensor bridged onto LCM as Drake's ``lcmt_force_torque``."""

import collections
import time
from collections.abc import Callable

from drake import lcmt_force_torque

from vfdrake.config.checked import validated
from vfdrake.config.netft import NetFTParams
from vfdrake.hardware.wrench_receiver import RecordHealth, WrenchRecord, WrenchRecordReceiver

DEFAULT_CHANNEL = "FT_SENSOR"


class LcmForceTorqueReceiver(WrenchRecordReceiver):
    """Reads ``drake.lcmt_force_torque`` messages (``timestamp``, int64, us; ``fx fy fz``, N;
    ``tx ty tz``, N*m; at the sensor frame S, in S) from one LCM channel.

    The same outputs and statuses as NetFTReceiver (see WrenchRecordReceiver, RecordHealth):
    each tick it handles the LCM's pending messages itself (``HandleSubscriptions(0)``, never
    blocking; an LcmInterfaceSystem on the same LCM may handle them too) and takes every
    message that arrived. The message has no sequence number: one whose ``timestamp`` is not
    after the last one's counts out of order, and none counts lost. A message is saturated
    when a force component reaches ``params.saturation_counts / params.counts_per_force``
    (N) or a torque ``saturation_counts / counts_per_torque`` (N*m): the bridged sensor's
    calibration and range. ``params.address`` and ``port`` are unused; an undecodable
    message counts invalid; beyond ``params.max_records_per_tick`` messages in one tick the
    oldest are forgotten (only the newest matters).

    .. pydrake_system::

        name: LcmForceTorqueReceiver
        output_ports:
        - ft_samples
        - wrench_S
        - status
        - records
    """

    def __init__(self, lcm, params: NetFTParams | None = None,
                 channel: str = DEFAULT_CHANNEL,
                 clock: Callable[[], float] = time.monotonic, offset: float = 0.0):
        """
        Args:
            lcm: a pydrake DrakeLcmInterface (e.g. ``DrakeLcm("tcpq://127.0.0.1:PORT")``).
            params: NetFTParams (period, stale_timeout, saturation; default NetFTParams()).
            channel: the LCM channel, a non-empty string.
            clock: monotonic seconds, for arrival times and STALE.
            offset: s, the ticks' phase in [0, params.period).
        """
        params = validated(NetFTParams() if params is None else params, NetFTParams,
                           "LcmForceTorqueReceiver.params")
        if not (isinstance(channel, str) and channel):
            raise ValueError(f"LcmForceTorqueReceiver.channel: expected a non-empty string, "
                             f"got {channel!r}")
        super().__init__(params.period, RecordHealth(
            params.period, params.stale_timeout, params.lost_window, params.max_lost_share,
            count_lost=False), clock, offset)
        self._lcm = lcm
        self._limits = (params.saturation_counts / params.counts_per_torque,
                        params.saturation_counts / params.counts_per_force)
        self._pending: collections.deque = collections.deque(
            maxlen=params.max_records_per_tick)
        self._invalid = 0
        lcm.Subscribe(channel, self._on_message)
        self.set_name("lcm_force_torque_receiver")

    def _on_message(self, data: bytes) -> None:
        """LCM handler (never raises): decodes and queues the message with its arrival."""
        try:
            message = lcmt_force_torque.decode(data)
        except Exception:  # noqa: BLE001 -- an LCM handler must not throw
            self._invalid += 1
            return
        self._pending.append((self._clock(), message))

    def _read_records(self):
        self._lcm.HandleSubscriptions(0)
        records = [self._record(arrival, message) for arrival, message in self._pending]
        self._pending.clear()
        invalid, self._invalid = self._invalid, 0
        return records, invalid

    def _record(self, arrival: float, message) -> WrenchRecord:
        wrench = [message.tx, message.ty, message.tz, message.fx, message.fy, message.fz]
        torque_limit, force_limit = self._limits
        saturated = (any(abs(t) >= torque_limit for t in wrench[:3])
                     or any(abs(f) >= force_limit for f in wrench[3:]))
        return WrenchRecord(arrival, message.timestamp, 0, wrench, saturated)
