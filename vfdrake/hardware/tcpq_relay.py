"""``TcpqRelay``: the hub LCM's ``tcpq://`` provider connects to, on 127.0.0.1, so that two
processes exchange LCM messages without multicast (the tests', the rehearsal's transport).

The wire format (LCM's lcm_tcpq.c and TCPService.java), every integer a big-endian uint32: the
client opens with ``CLIENT_MAGIC`` and its version, the server sends ``SERVER_MAGIC`` and its
version (``VERSION``); then the client sends PUBLISH (1), channel length, channel, data length,
data, or SUBSCRIBE (2) / UNSUBSCRIBE (3), channel length, channel (a regular expression,
matched against the whole channel name). The relay sends every published message once to
each client one of whose subscriptions matches, the publisher included, as PUBLISH (1),
channel length, channel, data length, data (the type code LCM's own server forwards with).

``TcpqRelay`` runs it in a child process (pydrake's LCM calls hold the GIL, so a DrakeLcm
cannot use a relay served by a thread of its own process); ``TcpqRelayServer`` is the relay
itself. From a shell: ``python -m vfdrake.hardware.tcpq_relay --port 7700 --duration 60``
(prints its URL on the first line).
"""

import argparse
import re
import select
import selectors
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

from vfdrake.core.checks import require_loopback

CLIENT_MAGIC = 0x287617FB
SERVER_MAGIC = 0x287617FA
VERSION = 0x0100
PUBLISH, SUBSCRIBE, UNSUBSCRIBE = 1, 2, 3

MAX_CHANNEL = 4096  # bytes; LCM's channels are at most 63 characters
MAX_DATA = 64 << 20  # bytes of one message
MAX_BACKLOG = 64 << 20  # bytes queued for one client before it is dropped (a stalled reader)
_QUICKACK = getattr(socket, "TCP_QUICKACK", None)
"""Acknowledge at once: LCM's tcpq client does not set TCP_NODELAY, so each of its small
writes waits for the relay's ACK, which Linux delays by up to ~40 ms unless asked not to."""
_WORD = struct.Struct(">I")
_TWO_WORDS = struct.Struct(">II")


class _Client:
    """One connection: its socket, bytes in and out, its subscriptions."""

    def __init__(self, connection: socket.socket):
        self.socket = connection
        self.inbox = bytearray()
        self.outbox = bytearray(_TWO_WORDS.pack(SERVER_MAGIC, VERSION))
        self.greeted = False
        self.subscriptions: dict[str, re.Pattern] = {}

    def wants(self, channel: str) -> bool:
        return any(pattern.fullmatch(channel) for pattern in self.subscriptions.values())


class TcpqRelayServer:
    """The relay itself, serving on a thread of this process from construction; stops at
    :meth:`close` or after ``max_duration`` s, whichever comes first.

    A DrakeLcm must not use it from the same process: pydrake's LCM calls hold Python's
    GIL while they wait on the socket (DrakeLcm's constructor waits for the server's
    greeting), so this thread could never answer. Use :class:`TcpqRelay` (a child process).

    Args:
        host: a loopback IPv4 address (ValueError for any other).
        port: TCP port, 0 for any free one (see ``port``).
        max_duration: s after which the relay stops by itself, in (0, 86400].
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, max_duration: float = 3600.0):
        require_loopback("TcpqRelay.host", host)
        _check_duration(max_duration)
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind((host, port))
        except OSError as error:
            self._listener.close()
            raise OSError(error.errno, f"TcpqRelay: cannot listen on {host}:{port} "
                                       f"({error.strerror})") from None
        self._listener.listen(16)
        self._listener.setblocking(False)
        self._selector = selectors.DefaultSelector()
        self._selector.register(self._listener, selectors.EVENT_READ, None)
        self._clients: list[_Client] = []
        self._deadline = time.monotonic() + max_duration
        self._stop = threading.Event()
        self.relayed = 0
        """Messages published through the relay (each counted once)."""
        self._thread = threading.Thread(target=self._serve, name="tcpq-relay", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        """The TCP port the relay listens on."""
        return self._listener.getsockname()[1]

    @property
    def url(self) -> str:
        """The LCM URL of the relay: ``tcpq://HOST:PORT``."""
        host, port = self._listener.getsockname()
        return f"tcpq://{host}:{port}"

    @property
    def running(self) -> bool:
        """Whether the relay's thread still serves."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stops serving, closes every connection; idempotent."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)

    def wait(self) -> None:
        """Blocks until the relay stops (``max_duration`` or :meth:`close`)."""
        while self._thread.is_alive():
            self._thread.join(timeout=0.2)

    def __enter__(self) -> "TcpqRelayServer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _serve(self) -> None:
        try:
            while not self._stop.is_set() and time.monotonic() < self._deadline:
                for key, events in self._selector.select(timeout=0.1):
                    if key.data is None:
                        self._accept()
                    else:
                        self._service(key.data, events)
        finally:
            for client in list(self._clients):
                self._drop(client)
            self._selector.close()
            self._listener.close()

    def _accept(self) -> None:
        try:
            connection, _ = self._listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        connection.setblocking(False)
        connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        client = _Client(connection)
        self._clients.append(client)
        self._selector.register(connection, selectors.EVENT_READ, client)
        self._flush(client)

    def _service(self, client: _Client, events: int) -> None:
        if events & selectors.EVENT_READ:
            try:
                data = client.socket.recv(1 << 16)
                if _QUICKACK is not None:  # re-armed after each read (Linux)
                    client.socket.setsockopt(socket.IPPROTO_TCP, _QUICKACK, 1)
            except (BlockingIOError, InterruptedError):
                data = None
            except OSError:
                data = b""
            if data == b"":
                self._drop(client)
                return
            if data:
                client.inbox += data
                if not self._parse(client):
                    self._drop(client)
                    return
        if events & selectors.EVENT_WRITE:
            self._flush(client)

    def _parse(self, client: _Client) -> bool:
        """Handles every complete request in the client's inbox; False: close it."""
        inbox = client.inbox
        offset = 0
        while True:
            if not client.greeted:
                if len(inbox) - offset < 8:
                    break
                magic, _ = _TWO_WORDS.unpack_from(inbox, offset)
                if magic != CLIENT_MAGIC:
                    return False
                client.greeted, offset = True, offset + 8
                continue
            message = _read_message(inbox, offset)
            if message is None:
                break
            if message is False:
                return False
            kind, channel, data, offset = message
            if kind == PUBLISH:
                self._publish(channel, data)
            elif kind == SUBSCRIBE:
                try:
                    client.subscriptions[channel] = re.compile(channel)
                except re.error:
                    pass  # LCM would refuse it too; nothing can match
            else:
                client.subscriptions.pop(channel, None)
        del inbox[:offset]
        return True

    def _publish(self, channel: str, data: bytes) -> None:
        self.relayed += 1
        encoded = channel.encode()
        frame = (_TWO_WORDS.pack(PUBLISH, len(encoded)) + encoded + _WORD.pack(len(data))
                 + data)
        for client in list(self._clients):
            if client.greeted and client.wants(channel):
                client.outbox += frame
                if len(client.outbox) > MAX_BACKLOG:
                    self._drop(client)
                else:
                    self._flush(client)

    def _flush(self, client: _Client) -> None:
        """Sends what the socket takes now; waits for writability only while bytes remain."""
        sent = 0
        if client.outbox:
            try:
                sent = client.socket.send(client.outbox)
            except (BlockingIOError, InterruptedError):
                pass
            except OSError:
                self._drop(client)
                return
        del client.outbox[:sent]
        events = selectors.EVENT_READ | (selectors.EVENT_WRITE if client.outbox else 0)
        if self._selector.get_key(client.socket).events != events:
            self._selector.modify(client.socket, events, client)

    def _drop(self, client: _Client) -> None:
        if client in self._clients:
            self._clients.remove(client)
            try:
                self._selector.unregister(client.socket)
            except (KeyError, ValueError):
                pass
            client.socket.close()


def _read_message(buffer: bytearray, offset: int):
    """(type, channel, data, next offset) of the request at ``offset``; None if incomplete;
    False if malformed (an unknown type, an oversized length, a channel not UTF-8)."""
    available = len(buffer) - offset
    if available < 8:
        return None
    kind, channel_length = _TWO_WORDS.unpack_from(buffer, offset)
    if kind not in (PUBLISH, SUBSCRIBE, UNSUBSCRIBE) or channel_length > MAX_CHANNEL:
        return False
    end = offset + 8 + channel_length
    if len(buffer) < end:
        return None
    try:
        channel = bytes(buffer[offset + 8:end]).decode()
    except UnicodeDecodeError:
        return False
    if kind != PUBLISH:
        return kind, channel, b"", end
    if len(buffer) < end + 4:
        return None
    (data_length,) = _WORD.unpack_from(buffer, end)
    if data_length > MAX_DATA:
        return False
    if len(buffer) < end + 4 + data_length:
        return None
    return kind, channel, bytes(buffer[end + 4:end + 4 + data_length]), end + 4 + data_length


class TcpqRelay:
    """An LCM tcpq relay in a child process (``python -m vfdrake.hardware.tcpq_relay``), so
    that DrakeLcm clients in this process and others can all use it.

    ``with TcpqRelay() as relay: DrakeLcm(relay.url)``. The child stops at :meth:`close`
    (SIGTERM, then SIGKILL after 2 s), after ``max_duration`` s, or when this process ends
    (its stdin closes).

    Args:
        host: a loopback IPv4 address (ValueError for any other).
        port: TCP port, 0 for any free one.
        max_duration: s after which the relay stops by itself, in (0, 86400].
        start_timeout: s to wait for the child to listen (RuntimeError past it).
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0, max_duration: float = 3600.0,
                 start_timeout: float = 20.0):
        require_loopback("TcpqRelay.host", host)
        _check_duration(max_duration)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "vfdrake.hardware.tcpq_relay", "--host", host,
             "--port", str(port), "--duration", repr(float(max_duration)), "--watch-stdin"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        readable, _, _ = select.select([self._process.stdout], [], [], start_timeout)
        line = self._process.stdout.readline().strip() if readable else ""
        if not line.startswith("tcpq://"):
            self.close()
            error = self._process.stderr.read().strip().splitlines()
            raise RuntimeError(f"TcpqRelay: the relay did not start on {host}:{port} within "
                               f"{start_timeout:g} s" + (f" ({error[-1]})" if error else ""))
        self.url = line
        """The LCM URL of the relay: ``tcpq://HOST:PORT``."""
        self.port = int(line.rsplit(":", 1)[1])
        """The TCP port the relay listens on."""

    @property
    def running(self) -> bool:
        """Whether the child still serves."""
        return self._process.poll() is None

    def close(self) -> None:
        """Stops the child and waits for it; idempotent."""
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        for stream in (self._process.stdin, self._process.stdout, self._process.stderr):
            stream.close()

    def __enter__(self) -> "TcpqRelay":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _check_duration(max_duration: float) -> None:
    if not (isinstance(max_duration, (int, float)) and 0 < max_duration <= 86400):
        raise ValueError(f"TcpqRelay.max_duration: expected a number in (0, 86400] s, "
                         f"got {max_duration!r}")


def _close_when_stdin_closes(relay: TcpqRelayServer) -> None:
    """Stops ``relay`` when stdin reaches its end (the parent process went away)."""
    def watch():
        sys.stdin.read()
        relay.close()
    threading.Thread(target=watch, name="tcpq-relay-stdin", daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    """``python -m vfdrake.hardware.tcpq_relay [--host H] [--port N] [--duration S]``."""
    parser = argparse.ArgumentParser(
        prog="python -m vfdrake.hardware.tcpq_relay",
        description="An LCM tcpq relay on a loopback address (prints its URL first).")
    parser.add_argument("--host", default="127.0.0.1", help="loopback address (127.0.0.1)")
    parser.add_argument("--port", type=int, default=7700, help="TCP port, 0: any (7700)")
    parser.add_argument("--duration", type=float, default=3600.0,
                        help="seconds to serve before stopping, in (0, 86400] (3600)")
    parser.add_argument("--watch-stdin", action="store_true",
                        help="also stop when stdin closes (TcpqRelay's child)")
    args = parser.parse_args(argv)
    try:
        relay = TcpqRelayServer(args.host, args.port, args.duration)
    except (ValueError, OSError) as error:
        print(f"tcpq_relay: {error}", file=sys.stderr)
        return 2
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: relay.close())
    if args.watch_stdin:
        _close_when_stdin_closes(relay)
    print(relay.url, flush=True)
    relay.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
