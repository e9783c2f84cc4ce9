"""The project's LCM tcpq relay: the wire format checked with clients written here from the
protocol (struct only), then pydrake's own DrakeLcm through it (tcpq://127.0.0.1:PORT, two
instances), memq:// for the in-process case, the command line, and an lcmt_force_torque
bridge in another process into LcmForceTorqueReceiver. All on 127.0.0.1, every
wait bounded."""

import socket
import struct
import subprocess
import sys
import time

import pytest
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm

from vfdrake.config import NetFTParams
from vfdrake.core.status import WrenchStatus
from vfdrake.hardware.lcm_force_torque import LcmForceTorqueReceiver
from vfdrake.hardware.tcpq_relay import TcpqRelay, TcpqRelayServer

WAIT = 5.0  # s: the longest any step waits


class RawClient:
    """A tcpq client by hand: uint32 big-endian words."""

    def __init__(self, port, magic=0x287617FB):
        self.socket = socket.create_connection(("127.0.0.1", port), timeout=WAIT)
        self.socket.sendall(struct.pack(">II", magic, 0x0100))

    def greeting(self):
        return struct.unpack(">II", self.read(8))

    def read(self, size):
        data = b""
        while len(data) < size:
            chunk = self.socket.recv(size - len(data))
            if not chunk:
                raise ConnectionError("closed")
            data += chunk
        return data

    def subscribe(self, channel, kind=2):
        self.socket.sendall(struct.pack(">II", kind, len(channel)) + channel.encode())

    def publish(self, channel, data):
        self.socket.sendall(struct.pack(">II", 1, len(channel)) + channel.encode()
                            + struct.pack(">I", len(data)) + data)

    def message(self):
        kind, length = struct.unpack(">II", self.read(8))
        channel = self.read(length).decode()
        (size,) = struct.unpack(">I", self.read(4))
        return kind, channel, self.read(size)

    def nothing_within(self, seconds):
        self.socket.settimeout(seconds)
        try:
            return self.socket.recv(1) == b""  # closed counts as nothing
        except TimeoutError:
            return True
        finally:
            self.socket.settimeout(WAIT)

    def close(self):
        self.socket.close()


@pytest.fixture
def relay():
    server = TcpqRelayServer(max_duration=60)
    yield server
    server.close()


def settle(relay, clients):
    """Waits until the relay has greeted and read every client's subscriptions (TCP order
    holds within a connection only): a round trip on a private channel per client."""
    for client in clients:
        channel = f"settle_{id(client)}"  # nobody else's: no stray copy reaches another
        client.subscribe(channel)
        client.publish(channel, b"")
        assert client.message()[1] == channel
        client.subscribe(channel, kind=3)


def test_the_handshake_is_the_magic_words_and_the_version(relay):
    client = RawClient(relay.port)
    assert client.greeting() == (0x287617FA, 0x0100)
    assert relay.url == f"tcpq://127.0.0.1:{relay.port}"
    client.close()


def test_published_messages_reach_every_matching_subscriber_the_publisher_too(relay):
    publisher, exact, pattern, partial = (RawClient(relay.port) for _ in range(4))
    for client in (publisher, exact, pattern, partial):
        client.greeting()
    publisher.subscribe("IIWA_STATUS")
    exact.subscribe("IIWA_STATUS")
    pattern.subscribe("IIWA_.*")
    pattern.subscribe("IIWA_STAT.S")  # two matches: still one copy
    partial.subscribe("IIWA")  # a regex matched whole: "IIWA" is not "IIWA_STATUS"
    settle(relay, [publisher, exact, pattern, partial])
    publisher.publish("IIWA_STATUS", b"\x01\x02\x03")
    expected = (1, "IIWA_STATUS", b"\x01\x02\x03")
    assert publisher.message() == expected
    assert exact.message() == expected
    assert pattern.message() == expected
    assert pattern.nothing_within(0.1) and partial.nothing_within(0.1)
    # unsubscribe: the next one no longer reaches it
    exact.subscribe("IIWA_STATUS", kind=3)
    settle(relay, [exact])
    publisher.publish("IIWA_STATUS", b"")
    assert publisher.message() == (1, "IIWA_STATUS", b"")
    assert exact.nothing_within(0.1)
    assert relay.relayed >= 2
    for client in (publisher, exact, pattern, partial):
        client.close()


def test_requests_split_across_segments_are_reassembled(relay):
    publisher, subscriber = RawClient(relay.port), RawClient(relay.port)
    publisher.greeting()
    subscriber.greeting()
    subscriber.subscribe("FT")
    settle(relay, [subscriber])
    frame = (struct.pack(">II", 1, 2) + b"FT" + struct.pack(">I", 5000) + bytes(range(250)) * 20)
    for start in range(0, len(frame), 7):
        publisher.socket.sendall(frame[start:start + 7])
    assert subscriber.message() == (1, "FT", bytes(range(250)) * 20)
    publisher.close()
    subscriber.close()


def test_a_client_with_the_wrong_magic_or_an_unknown_request_is_dropped(relay):
    stranger = RawClient(relay.port, magic=0x12345678)
    stranger.greeting()
    assert stranger.nothing_within(1.0)  # closed, not served
    rude = RawClient(relay.port)
    rude.greeting()
    rude.socket.sendall(struct.pack(">II", 9, 0))
    assert rude.nothing_within(1.0)
    stranger.close()
    rude.close()


def test_only_loopback_addresses_are_served():
    with pytest.raises(ValueError, match="TcpqRelay.host: expected a loopback IPv4 address"):
        TcpqRelayServer(host="0.0.0.0")
    with pytest.raises(ValueError, match="TcpqRelay.host"):
        TcpqRelay(host="192.168.1.1")
    with pytest.raises(ValueError, match="TcpqRelay.max_duration"):
        TcpqRelayServer(max_duration=0)


def test_the_relay_stops_by_itself_after_its_duration():
    server = TcpqRelayServer(max_duration=0.3)
    deadline = time.monotonic() + WAIT
    while server.running and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not server.running
    with pytest.raises(OSError):
        RawClient(server.port)


def exchange(sender, receivers, channel="FT_SENSOR"):
    """Publishes an lcmt_force_torque from ``sender`` until every receiver has one
    (subscriptions reach the relay on their own connections: the first may be early)."""
    got = {id(lcm): [] for lcm in receivers}
    for lcm in receivers:
        lcm.Subscribe(channel, lambda data, box=got[id(lcm)]: box.append(
            lcmt_force_torque.decode(data)))
    message = lcmt_force_torque()
    message.timestamp, message.fz, message.tx = 123, -4.5, 0.25
    deadline = time.monotonic() + WAIT
    while not all(got.values()) and time.monotonic() < deadline:
        sender.Publish(channel, message.encode())
        for lcm in {id(x): x for x in [sender, *receivers]}.values():
            lcm.HandleSubscriptions(10)
    return [got[id(lcm)] for lcm in receivers]


def test_two_drake_lcms_exchange_a_message_through_the_relay():
    with TcpqRelay(max_duration=60) as relay:
        assert relay.url == f"tcpq://127.0.0.1:{relay.port}"
        robot, controller = DrakeLcm(relay.url), DrakeLcm(relay.url)
        to_controller, to_robot = exchange(robot, [controller, robot])
        assert to_controller and to_robot  # the publisher hears itself, as on multicast
        first = to_controller[0]
        assert (first.timestamp, first.fz, first.tx) == (123, -4.5, 0.25)
        assert relay.running
    assert not relay.running


def test_memq_carries_it_within_one_process():
    lcm = DrakeLcm("memq://")
    (got,) = exchange(lcm, [lcm])
    assert got[0].fz == -4.5


def test_the_command_line_prints_its_url_and_stops_after_its_duration():
    start = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "vfdrake.hardware.tcpq_relay", "--port", "0",
         "--duration", "0.5"], capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("tcpq://127.0.0.1:")
    assert time.monotonic() - start < 25
    bad = subprocess.run([sys.executable, "-m", "vfdrake.hardware.tcpq_relay", "--host",
                          "10.0.0.1"], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "tcpq_relay: TcpqRelay.host: expected a loopback IPv4 address such as 127.0.0.1, "
        "got '10.0.0.1'"]


PUBLISHER = """
import sys, time
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm
lcm = DrakeLcm(sys.argv[1])
message = lcmt_force_torque()
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    message.timestamp = int(time.time() * 1e6)
    message.fx, message.tz = 1.5, -0.25
    lcm.Publish("FT_SENSOR", message.encode())
    time.sleep(0.002)
"""


def test_an_ft_bridge_in_another_process_reaches_the_lcm_receiver():
    """A lab's bridge publishing lcmt_force_torque from its own process, through the relay,
    into LcmForceTorqueReceiver: OK and the wrench, then STALE once the bridge stops."""
    with TcpqRelay(max_duration=60) as relay:
        lcm = DrakeLcm(relay.url)
        receiver = LcmForceTorqueReceiver(lcm, NetFTParams(stale_timeout=0.2))
        context = receiver.CreateDefaultContext()
        receiver.ExecuteInitializationEvents(context)
        bridge = subprocess.Popen([sys.executable, "-c", PUBLISHER, relay.url, "1.5"])
        statuses = []
        try:
            deadline = time.monotonic() + 20.0
            while time.monotonic() < deadline and bridge.poll() is None:
                context.SetTime(context.get_time() + 0.005)
                context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
                statuses.append(int(receiver.GetOutputPort("status").Eval(context)[0]))
                time.sleep(0.005)
            assert bridge.wait(timeout=10) == 0
        finally:
            bridge.kill()
            bridge.wait()
        assert WrenchStatus.OK in statuses
        assert receiver.GetOutputPort("wrench_S").Eval(context)[[2, 3]].tolist() == [-0.25, 1.5]
        time.sleep(0.3)
        context.SetTime(context.get_time() + 0.3)
        context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
        assert receiver.GetOutputPort("status").Eval(context)[0] == WrenchStatus.STALE
