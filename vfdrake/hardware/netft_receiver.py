"""``NetFTReceiver``: an ATI Net F/T over UDP (RDT), as a LeafSystem that never blocks."""

import errno
import math
import select
import socket
import struct
import time
from collections.abc import Callable

from vfdrake.config.checked import validated
from vfdrake.config.netft import NetFTParams
from vfdrake.hardware import rdt
from vfdrake.hardware.wrench_receiver import RecordHealth, WrenchRecord, WrenchRecordReceiver

START_RETRY = 0.5
"""s between start requests while no record has come (NetFTReceiver.poll_start)."""
_RECEIVE_BUFFER = 1 << 20  # bytes: ~29000 records, seconds of the fastest stream
_TIMESPEC = struct.Struct("@qq")  # SO_TIMESTAMPNS's struct timespec (seconds, ns)
_ANCILLARY_SIZE = socket.CMSG_SPACE(_TIMESPEC.size)


class NetFTReceiver(WrenchRecordReceiver):
    """Reads an ATI Net F/T's RDT stream: the measured wrench at the sensor frame S.

    At construction a UDP socket is bound (``params.local_bind_address()``, non-blocking);
    at the context's initialization it sends the start request (real-time streaming,
    endless) unless :meth:`start` already did. Each tick it reads every record that has
    arrived (at most ``params.max_records_per_tick``), keeps the newest with its arrival
    time (the kernel's receive time where the platform gives it, else the read time) and
    counts lost and out-of-order records by ``rdt_sequence``; see WrenchRecordReceiver for
    the outputs and RecordHealth for the statuses. A record counts as saturated when any of
    its counts reaches ``params.saturation_counts``. Datagrams from another address or of
    another size than 36 bytes are counted invalid and dropped.

    Only the records' Fx..Tz are used; the wire order is force first, the outputs are
    ``[tau; f]`` (Drake's order). Call :meth:`close` when done (sends the stop request).

    .. pydrake_system::

        name: NetFTReceiver
        output_ports:
        - ft_samples
        - wrench_S
        - status
        - records
    """

    def __init__(self, params: NetFTParams,
                 clock: Callable[[], float] = time.monotonic, offset: float = 0.0):
        """
        Args:
            params: NetFTParams (the sensor's address, calibration and health rules).
            clock: monotonic seconds, for arrival times and STALE (tests inject one).
            offset: s, the ticks' phase in [0, params.period).

        Raises:
            OSError: the local address cannot be bound (one line naming it).
        """
        self._params = params = validated(params, NetFTParams, "NetFTReceiver.params")
        super().__init__(params.period, RecordHealth(
            params.period, params.stale_timeout, params.lost_window, params.max_lost_share),
            clock, offset)
        self._sensor = (params.address, params.port)
        self._per_count = (1.0 / params.counts_per_force, 1.0 / params.counts_per_torque)
        self._socket = _bind_udp(params.local_bind_address(), params.local_port)
        self._started = False
        self._start_sent = -math.inf
        self._kernel_times = hasattr(socket, "SO_TIMESTAMPNS")
        if self._kernel_times:
            self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_TIMESTAMPNS, 1)
        self.set_name("netft_receiver")

    @property
    def local_address(self) -> tuple[str, int]:
        """The (host, port) the socket is bound to."""
        return self._socket.getsockname()

    def send(self, command: int) -> None:
        """Sends one RDT request (``rdt.START_REALTIME``, ``rdt.STOP``,
        ``rdt.SET_SOFTWARE_BIAS``); RuntimeError (one line) if the sensor is unreachable."""
        try:
            self._socket.sendto(rdt.encode_request(command, 0), self._sensor)
        except OSError as error:
            raise RuntimeError(f"Net F/T at {self._sensor[0]}:{self._sensor[1]}: cannot send "
                               f"the RDT request ({error.strerror or error})") from None

    def bias(self) -> None:
        """Asks the sensor to take its current reading as zero (its software bias)."""
        self.send(rdt.SET_SOFTWARE_BIAS)

    def wait_for_data(self, timeout: float) -> bool:
        """Whether a datagram is waiting within ``timeout`` s (nothing is read; for a
        start-up check after :meth:`start`)."""
        readable, _, _ = select.select([self._socket], [], [], max(0.0, timeout))
        return bool(readable)

    def start(self) -> None:
        """Sends the start request, once: the context's initialization sends it unless this
        was called first (a start-up wait before the Simulator's Initialize). A second
        request would restart the sensor's rdt_sequence mid-stream."""
        if not self._started:
            self.send(rdt.START_REALTIME)
            self._started = True
            self._start_sent = self._clock()

    def poll_start(self) -> bool:
        """For a start-up wait: :meth:`start`, then whether a datagram is waiting (nothing
        is read); while none is, the start request again every START_RETRY s (a sensor
        still booting, or an RDT server not yet bound, drops the first one; before any
        record, restarting the stream loses nothing)."""
        self.start()
        if self.wait_for_data(0.0):
            return True
        if self._clock() - self._start_sent >= START_RETRY:
            self.send(rdt.START_REALTIME)
            self._start_sent = self._clock()
        return False

    def close(self) -> None:
        """Sends the stop request (best effort) and closes the socket; idempotent."""
        if self._socket.fileno() < 0:
            return
        try:
            self._socket.sendto(rdt.encode_request(rdt.STOP), self._sensor)
        except OSError:
            pass
        self._socket.close()
        self._started = False

    def _start(self) -> None:
        self.start()

    def _read_records(self):
        records, invalid = [], 0
        sensor_host, receive, clock = self._sensor[0], self._socket.recvmsg, self._clock
        offset = clock() - time.time()  # kernel times are wall-clock seconds
        for _ in range(self._params.max_records_per_tick):
            try:
                data, ancillary, _, sender = receive(rdt.RECORD_SIZE + 1, _ANCILLARY_SIZE)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # an ICMP error from an earlier send
                continue
            if sender[0] != sensor_host or len(data) != rdt.RECORD_SIZE:
                invalid += 1
                continue
            records.append(self._record(rdt.unpack_record(data),
                                        _arrival(ancillary, offset, clock)))
        return records, invalid

    def _record(self, fields: tuple[int, ...], arrival: float) -> WrenchRecord:
        """A WrenchRecord from ``rdt.unpack_record``'s fields (the hot loop: inline)."""
        sequence, _, status, fx, fy, fz, tx, ty, tz = fields
        per_newton, per_newton_metre = self._per_count
        limit = self._params.saturation_counts
        return WrenchRecord(
            arrival, sequence, status,
            [tx * per_newton_metre, ty * per_newton_metre, tz * per_newton_metre,
             fx * per_newton, fy * per_newton, fz * per_newton],
            max(fields[3:]) >= limit or min(fields[3:]) <= -limit)


def _arrival(ancillary, offset: float, clock: Callable[[], float]) -> float:
    """The kernel's receive time on ``clock`` (``offset`` = clock - wall), else now."""
    for level, kind, data in ancillary:
        if (level == socket.SOL_SOCKET and kind == getattr(socket, "SO_TIMESTAMPNS", None)
                and len(data) >= _TIMESPEC.size):
            seconds, nanoseconds = _TIMESPEC.unpack_from(data)
            arrival = seconds + nanoseconds * 1e-9 + offset
            if math.isfinite(arrival):
                return arrival
    return clock()


def _bind_udp(host: str, port: int) -> socket.socket:
    """A non-blocking UDP socket bound to (host, port), with a large receive buffer."""
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        udp.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RECEIVE_BUFFER)
        udp.bind((host, port))
    except OSError as error:
        udp.close()
        reason = errno.errorcode.get(error.errno, "") if error.errno else ""
        raise OSError(error.errno, f"Net F/T receiver: cannot bind UDP {host}:{port} "
                                   f"({error.strerror or reason or error})") from None
    udp.setblocking(False)
    return udp
