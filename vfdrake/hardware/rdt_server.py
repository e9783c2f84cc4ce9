"""``RdtServer``: a simulated ATI Net F/T on 127.0.0.1, for the rehearsal and the tests.

It answers the RDT requests as the sensor does (start real-time streaming, stop, set software
bias), streams records at a fixed rate from a wrench callback, and injects the faults its
``RdtFaultParams`` schedule. It runs on a thread that stops by itself (``max_duration``).
"""

import heapq
import random
import select
import socket
import threading
import time
from collections.abc import Callable, Sequence

from vfdrake.config.checked import validated
from vfdrake.config.netft import RdtFaultParams
from vfdrake.core.checks import require_loopback
from vfdrake.hardware import rdt

_INT32_MIN, _INT32_MAX = -rdt.INT32_MAX - 1, rdt.INT32_MAX


class RdtServer:
    """A simulated Net F/T: ``with RdtServer(source) as server: ... server.port``.

    Records: ``rdt_sequence`` counts records from 1 at each start request, ``ft_sequence``
    counts samples since the server started; the counts are ``source(t)`` ([tau; f] at S in
    S, N*m and N, ``t`` s since streaming started) minus the software bias, through the
    calibration, in wire order. A start request from another client moves the stream to it.

    Args:
        source: ``t -> [tau; f]``, called once per record on the server's thread; None
            (default): the last wrench given to :meth:`set_wrench` (zeros at first).
        rate: records per second, in (0, 10000] (the Net F/T streams at up to 7000).
        host: a loopback IPv4 address (ValueError for any other).
        port: UDP port, 0 for any free one (see ``port``).
        counts_per_force, counts_per_torque: the calibration, counts per N and per N*m.
        faults: RdtFaultParams, times since streaming started.
        max_duration: s after which the thread stops by itself, in (0, 3600].
        seed: seed of the "drop" faults' random choice.
    """

    def __init__(self, source: Callable[[float], Sequence[float]] | None = None,
                 rate: float = 1000.0, host: str = "127.0.0.1", port: int = 0,
                 counts_per_force: float = 1e6, counts_per_torque: float = 1e6,
                 faults: Sequence[RdtFaultParams] = (), max_duration: float = 600.0,
                 seed: int = 0):
        require_loopback("RdtServer.host", host)
        if not 0 < rate <= 10000:
            raise ValueError(f"RdtServer.rate: expected a number in (0, 10000] Hz, got {rate!r}")
        if not 0 < max_duration <= 3600:
            raise ValueError(f"RdtServer.max_duration: expected a number in (0, 3600] s, "
                             f"got {max_duration!r}")
        self._faults = [validated(fault, RdtFaultParams, f"RdtServer.faults[{i}]")
                        for i, fault in enumerate(faults)]
        self._wrench = [0.0] * 6
        self._source = self._held_wrench if source is None else source
        self._period = 1.0 / rate
        self._calibration = (counts_per_force, counts_per_torque)
        self._max_duration = max_duration
        self._random = random.Random(seed)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind((host, port))
        self._socket.setblocking(False)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rdt-server", daemon=True)
        self._client = None
        self._stream_start = self._next_send = 0.0
        self._rdt_sequence = self._ft_sequence = 0
        self._bias = [0.0] * 6
        self._delayed: list[tuple[float, int, bytes]] = []  # (due, ft_sequence, record)
        self._last_due = 0.0
        self.requests: list[int] = []
        """Every request's command as received, in order (invalid ones as -1)."""
        self.sent = self.dropped = 0
        self.error: Exception | None = None
        """What stopped the thread early (e.g. ``source`` raised), else None."""

    @property
    def port(self) -> int:
        """The UDP port the server listens on."""
        return self._socket.getsockname()[1]

    def set_wrench(self, wrench: Sequence[float]) -> None:
        """The wrench [tau; f] (N*m, N) the next records carry when no ``source`` was given
        (thread-safe: one list assignment); ValueError unless 6 numbers."""
        values = [float(w) for w in wrench]
        if len(values) != 6:
            raise ValueError(f"RdtServer.set_wrench: expected 6 numbers [tau; f], "
                             f"got {len(values)}")
        self._wrench = values

    def _held_wrench(self, t: float) -> list[float]:
        return self._wrench

    @property
    def streaming(self) -> bool:
        """Whether a client asked for the stream and did not stop it."""
        return self._client is not None

    def start(self) -> "RdtServer":
        """Starts the server's thread; returns the server."""
        self._thread.start()
        return self

    def close(self) -> None:
        """Stops the thread (within one select timeout) and closes the socket."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._socket.close()

    def __enter__(self) -> "RdtServer":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _run(self) -> None:
        try:
            self._serve()
        except Exception as error:  # noqa: BLE001 -- reported, the stream stops (STALE)
            self.error = error
        finally:
            self._client = None

    def _serve(self) -> None:
        deadline = time.monotonic() + self._max_duration
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= deadline:
                break
            wake = min(deadline, self._next_send if self.streaming else now + 0.05,
                       self._delayed[0][0] if self._delayed else deadline)
            readable, _, _ = select.select([self._socket], [], [], max(0.0, wake - now))
            if readable:
                self._answer()
            now = time.monotonic()
            if self.streaming and now >= self._next_send:
                self._stream(now)
            self._send_delayed(now)

    def _answer(self) -> None:
        """Handles the waiting requests (bounded: what the socket holds now)."""
        for _ in range(64):
            try:
                data, sender = self._socket.recvfrom(64)
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                return
            try:
                command = rdt.decode_request(data).command
            except ValueError:
                self.requests.append(-1)
                continue
            self.requests.append(command)
            if command == rdt.START_REALTIME:
                self._client, self._rdt_sequence = sender, 0
                self._stream_start = self._next_send = time.monotonic()
                self._delayed.clear()
            elif command == rdt.STOP and sender == self._client:
                self._client = None
                self._delayed.clear()
            elif command == rdt.SET_SOFTWARE_BIAS:
                self._bias = list(self._source(time.monotonic() - self._stream_start))

    def _stream(self, now: float) -> None:
        """Sends the records due by ``now`` (several if the thread was late, at most 100)."""
        for _ in range(100):
            if now < self._next_send:
                return
            self._send_record(self._next_send - self._stream_start)
            self._next_send += self._period
        self._next_send = now + self._period  # far behind: skip ahead, do not burst

    def _send_record(self, t: float) -> None:
        active = {fault.kind: fault for fault in self._faults if fault.active(t)}
        self._ft_sequence += 1
        if "freeze" not in active or self._rdt_sequence == 0:
            self._rdt_sequence += 1
        wrench = [w - b for w, b in zip(self._source(t), self._bias)]
        counts = rdt.counts_of_wrench(wrench, *self._calibration)
        if "saturate" in active:
            counts = tuple(_INT32_MIN if c < 0 else _INT32_MAX for c in counts)
        status = int(active["status"].value) if "status" in active else 0
        record = rdt.encode_record(self._rdt_sequence, self._ft_sequence, status, counts)
        drop = active.get("drop")
        if drop is not None and (drop.value >= 1.0 or self._random.random() < drop.value):
            self.dropped += 1
            return
        delay = active["delay"].value if "delay" in active else 0.0
        self._last_due = max(self._last_due, time.monotonic() + delay)  # in order
        heapq.heappush(self._delayed, (self._last_due, self._ft_sequence, record))

    def _send_delayed(self, now: float) -> None:
        while self._delayed and self._delayed[0][0] <= now and self._client is not None:
            _, _, record = heapq.heappop(self._delayed)
            try:
                self._socket.sendto(record, self._client)
                self.sent += 1
            except OSError:  # the client went away; the stream stops with it
                self._client = None
