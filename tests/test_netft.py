"""The ATI Net F/T side of the hardware station: the RDT codec byte for byte, NetFTParams'
errors, RecordHealth's rules, NetFTReceiver against an RDT peer written here from the
protocol alone (struct, not the project's codec), the simulated RdtServer's fault injection,
the receiver on the server (each fault -> its status), the lcmt_force_torque receiver and
the channel order into FTPreprocessor.

Everything on 127.0.0.1; every wait is bounded (a few seconds at most); ticks are driven by
hand (``EvalUniquePeriodicDiscreteUpdate``) with an injected clock where time matters.
"""

import math
import select
import socket
import struct
import time

import numpy as np
import pytest
from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource
from test_ft_sensor import make_test_plant

from vfdrake.config import FTPreprocessorParams, NetFTParams, RdtFaultParams, ToolParams
from vfdrake.core.status import SEVERITY, WrenchStatus, worst_status
from vfdrake.hardware import rdt
from vfdrake.hardware.lcm_force_torque import LcmForceTorqueReceiver
from vfdrake.hardware.netft_receiver import START_RETRY, NetFTReceiver
from vfdrake.hardware.rdt_server import RdtServer
from vfdrake.hardware.wrench_receiver import (
    IDENTITY_CALIBRATION,
    RESYNC_AFTER,
    RecordHealth,
    WrenchRecord,
)
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessor
from vfdrake.systems.sensing.worst_status import WorstStatus

CPF, CPT = 1_000_000, 500_000  # counts per N, per N*m (a calibration unlike the default)
WAIT = 3.0  # s: the longest any test waits for a datagram


# --- An RDT peer from the protocol alone (struct), not the project's codec -----------------

class Peer:
    """A UDP endpoint on 127.0.0.1 speaking RDT by hand."""

    def __init__(self):
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(WAIT)
        self.port = self.socket.getsockname()[1]
        self.client = None

    def request(self):
        """The next request as (header, command, sample count); remembers the client."""
        data, self.client = self.socket.recvfrom(64)
        assert len(data) == 8
        return struct.unpack(">HHI", data)

    def send(self, rdt_sequence, status=0, counts=(0, 0, 0, 0, 0, 0), ft_sequence=None):
        ft = rdt_sequence if ft_sequence is None else ft_sequence
        self.socket.sendto(struct.pack(">III6i", rdt_sequence, ft, status, *counts),
                           self.client)

    def close(self):
        self.socket.close()


def counts_for(wrench):
    """Wire-order counts (Fx Fy Fz Tx Ty Tz) of [tau; f] at CPF, CPT, by hand."""
    tau, force = wrench[:3], wrench[3:]
    return tuple(int(round(f * CPF)) for f in force) + tuple(int(round(t * CPT)) for t in tau)


class Clock:
    """A monotonic clock the test moves."""

    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


class Bench:
    """A NetFTReceiver on a Peer, ticked by hand. Arrival times are the kernel's, mapped
    onto the test's clock, so a record read late on a loaded machine looks that much older:
    stale_timeout is 1 s unless a test sets it, with margins of 100 ms where it does."""

    def __init__(self, **params):
        self.peer = Peer()
        self.clock = Clock()
        params.setdefault("stale_timeout", 1.0)
        self.params = NetFTParams(address="127.0.0.1", port=self.peer.port,
                                  counts_per_force=CPF, counts_per_torque=CPT, **params)
        self.receiver = NetFTReceiver(self.params, clock=self.clock)
        self.context = self.receiver.CreateDefaultContext()

    def start(self):
        self.receiver.ExecuteInitializationEvents(self.context)
        return self.peer.request()

    def wait(self):
        assert self.receiver.wait_for_data(WAIT)

    def tick(self, dt=0.005):
        self.clock.now += dt
        self.context.SetTime(self.context.get_time() + dt)
        self.context.SetDiscreteState(
            self.receiver.EvalUniquePeriodicDiscreteUpdate(self.context))

    def out(self, name):
        return self.receiver.GetOutputPort(name).Eval(self.context).copy()

    def status(self):
        return WrenchStatus(int(self.out("status")[0]))

    def close(self):
        self.receiver.close()
        self.peer.close()


@pytest.fixture
def bench():
    made = []

    def make(**params):
        made.append(Bench(**params))
        return made[-1]
    yield make
    for b in made:
        b.close()


# --- The codec, byte for byte ---------------------------------------------------------------

def test_requests_are_the_eight_bytes_the_protocol_states():
    assert rdt.encode_request(rdt.START_REALTIME) == b"\x12\x34\x00\x02\x00\x00\x00\x00"
    assert rdt.encode_request(rdt.STOP) == b"\x12\x34\x00\x00\x00\x00\x00\x00"
    assert rdt.encode_request(rdt.SET_SOFTWARE_BIAS) == b"\x12\x34\x00\x42\x00\x00\x00\x00"
    assert rdt.encode_request(2, 1000) == struct.pack(">HHI", 0x1234, 2, 1000)
    assert rdt.REQUEST_SIZE == 8
    assert rdt.decode_request(b"\x12\x34\x00\x02\x00\x00\x03\xe8") == rdt.Request(2, 1000)


def test_a_record_is_the_36_bytes_the_protocol_states():
    counts = (1, -2, 3_000_000, -4, 2**31 - 1, -2**31)
    packed = struct.pack(">III6i", 7, 4_000_000_000, 0x20000, *counts)
    assert rdt.RECORD_SIZE == 36 and len(packed) == 36
    assert rdt.encode_record(7, 4_000_000_000, 0x20000, counts) == packed
    record = rdt.decode_record(packed)
    assert record == rdt.Record(7, 4_000_000_000, 0x20000, counts)
    # by hand: big-endian, Fx first
    handmade = (b"\x00\x00\x00\x07" + b"\xee\x6b\x28\x00" + b"\x00\x02\x00\x00"
                + b"\x00\x00\x00\x01" + b"\xff\xff\xff\xfe" + (3_000_000).to_bytes(4, "big")
                + b"\xff\xff\xff\xfc" + b"\x7f\xff\xff\xff" + b"\x80\x00\x00\x00")
    assert handmade == packed


def test_counts_become_tau_then_f_by_the_calibration():
    wrench = rdt.wrench_of_counts((1_000_000, -2_000_000, 500_000, 250_000, 0, -500_000),
                                  CPF, CPT)
    assert wrench == [0.5, 0.0, -1.0, 1.0, -2.0, 0.5]  # [Tx Ty Tz Fx Fy Fz]
    assert rdt.counts_of_wrench(wrench, CPF, CPT) == (1_000_000, -2_000_000, 500_000,
                                                       250_000, 0, -500_000)
    assert rdt.counts_of_wrench([0, 0, 0, 1e9, -1e9, 0], CPF, CPT)[:2] == (2**31 - 1, -2**31)


@pytest.mark.parametrize("data, message", [
    (b"\x12\x34\x00\x02\x00\x00\x00", "expected 8 bytes, got 7"),
    (b"\x43\x21\x00\x02\x00\x00\x00\x00", "expected header 0x1234, got 0x4321"),
])
def test_a_malformed_request_is_one_clear_line(data, message):
    with pytest.raises(ValueError, match=message):
        rdt.decode_request(data)
    with pytest.raises(ValueError, match="RDT command"):
        rdt.encode_request(3)
    with pytest.raises(ValueError, match="expected 36 bytes, got 35"):
        rdt.decode_record(b"\x00" * 35)


def test_sequence_gaps_wrap_at_two_to_the_32():
    assert rdt.sequence_gap(2**32 - 1, 0) == 1
    assert rdt.sequence_gap(2**32 - 2, 2) == 4
    assert rdt.sequence_gap(5, 5) == 0
    assert rdt.sequence_gap(5, 3) == -2
    assert rdt.sequence_gap(1, 2**32 - 1) == -2


# --- Config errors --------------------------------------------------------------------------

@pytest.mark.parametrize("fields, message", [
    (dict(address="192.168.1"), "NetFTParams.address: expected an IPv4 address such as "
                                "192.168.1.1, got '192.168.1'"),
    (dict(address="sensor.local"), "NetFTParams.address: expected an IPv4 address"),
    (dict(counts_per_force=0), r"NetFTParams.counts_per_force: expected a number in "
                               r"\[1, 1e\+09\] counts/N, got 0"),
    (dict(counts_per_torque=float("nan")), "NetFTParams.counts_per_torque: expected"),
    (dict(counts_per_force=-1e6), "NetFTParams.counts_per_force: expected"),
    (dict(port=0), r"NetFTParams.port: expected an integer in \[1, 65535\], got 0"),
    (dict(bind_address="localhost"), "NetFTParams.bind_address: expected an IPv4"),
    (dict(max_lost_share=1.5), "NetFTParams.max_lost_share: expected"),
    (dict(saturation_counts=2**31), "NetFTParams.saturation_counts: expected an integer"),
    (dict(stale_timeout=0.0), "NetFTParams.stale_timeout: expected"),
])
def test_bad_netft_params_name_the_field_in_one_line(fields, message):
    with pytest.raises(ValueError, match=message) as error:
        NetFTParams(**fields)
    assert "\n" not in str(error.value)


def test_the_bind_address_follows_the_sensor_unless_given():
    assert NetFTParams(address="127.0.0.1").local_bind_address() == "127.0.0.1"
    assert NetFTParams(address="192.168.1.1").local_bind_address() == "0.0.0.0"
    assert NetFTParams(address="192.168.1.1",
                       bind_address="192.168.1.100").local_bind_address() == "192.168.1.100"


@pytest.mark.parametrize("fields, message", [
    (dict(kind="jam"), "RdtFaultParams.kind: expected one of"),
    (dict(kind="drop", value=0.0), "RdtFaultParams.value: expected a number in"),
    (dict(kind="delay", value=11.0), "RdtFaultParams.value: expected a number in"),
    (dict(kind="status", value=0.5), "RdtFaultParams.value: expected a status word"),
    (dict(duration=0.0), "RdtFaultParams.duration: expected"),
])
def test_bad_rdt_faults_name_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        RdtFaultParams(**fields)


# --- RecordHealth (pure) --------------------------------------------------------------------

def health(**kwargs):
    rules = dict(period=0.005, stale_timeout=0.05, lost_window=0.5, max_lost_share=0.1)
    rules.update(kwargs)
    return RecordHealth(**rules)


def record(sequence, arrival=0.0, status=0, wrench=(0.0,) * 6, saturated=False):
    return WrenchRecord(arrival, sequence, status, list(wrench), saturated)


def test_lost_and_out_of_order_records_are_counted_by_sequence():
    h = health()
    h.update([record(s) for s in (10, 11, 14, 13, 15, 15, 2**32 - 1)])
    assert (h.received, h.lost, h.out_of_order) == (7, 2, 3)
    assert h.newest.sequence == 15
    h.update([record(16), record(18)])
    assert (h.lost, h.newest.sequence) == (3, 18)


def test_a_restarted_sequence_is_taken_after_several_records_behind():
    h = health()
    h.update([record(1000)])
    h.update([record(s) for s in range(1, RESYNC_AFTER)])
    assert h.newest.sequence == 1000 and h.out_of_order == RESYNC_AFTER - 1
    h.update([record(RESYNC_AFTER), record(RESYNC_AFTER + 1)])
    assert h.newest.sequence == RESYNC_AFTER + 1 and h.lost == 0


def test_the_lost_share_of_the_window_sets_records_lost_then_clears():
    h = health(period=0.005, lost_window=0.5, max_lost_share=0.1)
    sequence = 0
    for tick in range(100):  # 0.5 s at 5 records a tick, none lost
        h.update([record(sequence := sequence + 1, arrival=tick * 0.005) for _ in range(5)])
    assert h.status(0.5) == WrenchStatus.OK and h.lost_share() == 0.0
    for tick in range(10):  # 2 lost of every 5 for 50 ms: 20 lost of 500 due
        sequence += 3
        h.update([record(sequence, 0.5 + tick * 0.005), record(sequence + 1, 0.5 + tick * 0.005),
                  record(sequence + 2, 0.5 + tick * 0.005)])
        sequence += 2
    assert h.lost == 20 and 0.03 < h.lost_share() < 0.05
    assert h.status(0.55) == WrenchStatus.OK
    for tick in range(20):  # now 3 of 5 lost: the share passes 10 %
        sequence += 4
        h.update([record(sequence, 0.55 + tick * 0.005), record(sequence + 1, 0.65)])
        sequence += 1
    assert h.lost_share() > 0.1
    assert h.status(0.65) == WrenchStatus.RECORDS_LOST
    for tick in range(100):  # another clean 0.5 s: the window forgets
        h.update([record(sequence := sequence + 1, arrival=0.65 + tick * 0.005)])
    assert h.lost_share() == 0.0 and h.status(1.15) == WrenchStatus.OK


def test_stale_before_any_record_and_after_the_timeout():
    h = health(stale_timeout=0.05)
    h.update([])
    assert h.status(0.0) == WrenchStatus.STALE and math.isinf(h.age(0.0))
    h.update([record(1, arrival=1.0)])
    assert h.status(1.049) == WrenchStatus.OK
    assert h.status(1.051) == WrenchStatus.STALE


def test_a_frozen_sequence_goes_stale():
    h = health(stale_timeout=0.05)
    h.update([record(7, arrival=0.0)])
    for tick in range(1, 20):  # the same sequence again and again: nothing new
        h.update([record(7, arrival=tick * 0.005)])
    assert h.newest.arrival == 0.0
    assert h.status(0.095) == WrenchStatus.STALE


@pytest.mark.parametrize("kind, expected", [
    (dict(status=0x10000), WrenchStatus.SENSOR_FAULT),
    (dict(saturated=True), WrenchStatus.SATURATED),
    (dict(wrench=(0.0, 0.0, math.nan, 0.0, 0.0, 0.0)), WrenchStatus.NON_FINITE),
    (dict(), WrenchStatus.OK),
])
def test_each_record_fault_sets_its_status(kind, expected):
    h = health()
    h.update([record(1, arrival=0.0, **kind)])
    assert h.status(0.001) == expected


def test_worst_status_follows_the_severity_order():
    assert SEVERITY[0] == WrenchStatus.SENSOR_FAULT and SEVERITY[-1] == WrenchStatus.OK
    assert set(SEVERITY) == set(WrenchStatus)
    assert worst_status([0.0, 3.0]) == 3.0
    assert worst_status([3.0, 1.0, 0.0]) == 1.0
    assert worst_status([1.0, 5.0]) == 5.0
    assert worst_status([1.0, 99.0]) == 99.0  # an unknown code passes through
    assert worst_status([]) == 0.0


def test_the_worst_status_block_combines_its_inputs():
    block = WorstStatus(3)
    context = block.CreateDefaultContext()
    for i, code in enumerate((0.0, 3.0, 6.0)):
        block.GetInputPort(f"status_{i}").FixValue(context, [code])
    assert block.GetOutputPort("status").Eval(context)[0] == 6.0
    with pytest.raises(ValueError, match="WorstStatus.num_inputs: expected an integer >= 1"):
        WorstStatus(0)


# --- NetFTReceiver against the hand-written peer -------------------------------------------

def test_start_up_sends_the_start_request_and_is_stale_until_a_record(bench):
    b = bench()
    assert b.receiver.local_address[0] == "127.0.0.1"
    assert b.status() == WrenchStatus.STALE  # before initialization
    assert b.start() == (0x1234, 0x0002, 0)
    assert b.status() == WrenchStatus.STALE
    assert list(b.out("records")) == [0, 0, 0, 0, -1]
    b.tick()
    assert b.status() == WrenchStatus.STALE and list(b.out("ft_samples")) == [0.0] * 9
    assert not b.receiver.wait_for_data(0.05)  # a start-up check: nothing came
    b.peer.send(1, counts=counts_for([0.1, 0.2, 0.3, 1.0, 2.0, 3.0]))
    b.wait()
    b.tick()
    assert b.status() == WrenchStatus.OK
    np.testing.assert_allclose(b.out("wrench_S"), [0.1, 0.2, 0.3, 1.0, 2.0, 3.0])
    b.receiver.bias()
    assert b.peer.request() == (0x1234, 0x0042, 0)
    b.receiver.close()
    assert b.peer.request() == (0x1234, 0x0000, 0)


def test_the_start_up_poll_asks_again_until_a_record_comes_then_never(bench):
    """A sensor still booting (or an RDT server not yet bound) drops the first request:
    poll_start sends it again every START_RETRY s of the receiver's clock while nothing
    came, and not once a record is waiting."""
    b = bench()
    assert not b.receiver.poll_start()
    assert b.peer.request() == (0x1234, 0x0002, 0)
    b.clock.now += START_RETRY / 2
    assert not b.receiver.poll_start()  # too soon to ask again
    b.clock.now += START_RETRY / 2
    assert not b.receiver.poll_start()
    assert b.peer.request() == (0x1234, 0x0002, 0)
    b.peer.send(1)
    b.wait()
    b.clock.now += 2 * START_RETRY
    assert b.receiver.poll_start()
    b.receiver.ExecuteInitializationEvents(b.context)  # started already: no request
    b.peer.socket.settimeout(0.1)
    with pytest.raises(TimeoutError):
        b.peer.request()


def test_start_is_sent_once_when_called_before_initialization(bench):
    """A start-up wait calls start() before the Simulator initializes: one request only
    (a second would restart the sensor's rdt_sequence mid-stream)."""
    b = bench()
    b.receiver.start()
    b.receiver.ExecuteInitializationEvents(b.context)
    assert b.peer.request() == (0x1234, 0x0002, 0)
    b.peer.socket.settimeout(0.1)
    with pytest.raises(TimeoutError):
        b.peer.request()


def test_each_tick_drains_every_record_and_keeps_the_newest(bench):
    """A reader taking one record per tick lags by the backlog; this one does not."""
    lagging, draining = bench(max_records_per_tick=1), bench()
    for b in (lagging, draining):
        b.start()
        for sequence in range(1, 51):
            b.peer.send(sequence, counts=counts_for([0, 0, 0, sequence, 0, 0]))
        b.wait()
        time.sleep(0.01)  # loopback delivers at once; margin for a loaded machine
        b.tick()
    assert draining.out("wrench_S")[3] == 50.0 and draining.out("records")[0] == 50
    assert lagging.out("wrench_S")[3] == 1.0  # 49 records behind
    for _ in range(10):
        lagging.tick()
    assert lagging.out("wrench_S")[3] == 11.0  # still 39 behind, 10 ticks later
    # ft_samples: one sample a tick, the newest wrench, in [tau; f]
    np.testing.assert_allclose(draining.out("ft_samples"), [0, 0, 0, 50, 0, 0, 1, 0, 0])


def test_lost_out_of_order_and_invalid_datagrams_are_counted(bench):
    b = bench()
    b.start()
    for sequence in (1, 2, 6, 5, 7, 7):
        b.peer.send(sequence)
    b.peer.socket.sendto(b"\x00" * 20, b.peer.client)  # not a record
    b.wait()
    time.sleep(0.01)
    b.tick()
    received, lost, out_of_order, invalid, age = b.out("records")
    assert (received, lost, out_of_order, invalid) == (6, 3, 2, 1)
    assert 0.0 <= age < 1.0


@pytest.mark.parametrize("send, expected", [
    (dict(status=0x80000000), WrenchStatus.SENSOR_FAULT),
    (dict(counts=(0, 0, 2**31 - 1, 0, 0, 0)), WrenchStatus.SATURATED),
    (dict(counts=(0, 0, 0, -150_000_000, 0, 0)), WrenchStatus.SATURATED),  # at the limit
])
def test_a_fault_in_the_record_sets_the_status(bench, send, expected):
    b = bench(saturation_counts=75_000_000)  # 75 N, 150 N*m at CPF, CPT
    b.start()
    b.peer.send(1, **send)
    b.wait()
    b.tick()
    assert b.status() == expected
    samples = b.out("ft_samples")
    if expected == WrenchStatus.SATURATED:
        assert list(samples[6:]) == [1, 1, 0]  # FTPreprocessor reports SATURATED too
    else:
        assert list(samples) == [0.0] * 9  # nothing fed: fails closed without the status


def test_no_record_for_the_stale_timeout_is_stale_and_the_last_one_is_held_until(bench):
    b = bench(stale_timeout=1.0)
    b.start()
    b.peer.send(1, counts=counts_for([0, 0, 0, 2.0, 0, 0]))
    b.wait()
    b.tick(dt=0.0)
    for _ in range(9):  # 0.9 s: the held record is fed each tick
        b.tick(dt=0.1)
        assert b.status() == WrenchStatus.OK
    assert b.out("ft_samples")[6] == 10 and b.out("ft_samples")[3] == 20.0
    b.tick(dt=0.2)
    assert b.status() == WrenchStatus.STALE
    assert b.out("ft_samples")[6] == 10  # nothing more fed
    b.peer.send(2)
    b.wait()
    b.tick()
    assert b.status() == WrenchStatus.OK


def test_the_socket_never_blocks_and_a_failed_send_is_one_clear_error(bench):
    b = bench()
    assert b.receiver._socket.getblocking() is False
    b.tick()  # nothing waiting: returns at once
    b.receiver._socket.close()
    with pytest.raises(RuntimeError, match=r"^Net F/T at 127.0.0.1:\d+: cannot send the RDT "
                                           r"request \(.*\)$"):
        b.receiver.start()


def test_an_unbindable_address_is_one_clear_error():
    peer = Peer()
    try:
        with pytest.raises(OSError, match="Net F/T receiver: cannot bind UDP 127.0.0.1:"):
            NetFTReceiver(NetFTParams(address="127.0.0.1", local_port=peer.port))
    finally:
        peer.close()


# --- The channel order into FTPreprocessor ---------------------------------------------------

def test_the_receivers_samples_give_the_preprocessor_the_wrench_at_s():
    """[tau; f] at S from the RDT counts, through FTPreprocessor with the identity
    calibration: the shift to C and the rotation into W as for any wrench at S."""
    plant, _, S, C, _ = make_test_plant()
    pre = FTPreprocessor(plant, S, C, FTPreprocessorParams(
        bias_time=0.0, filter_cutoff=1e4, deadband_force=0.0, deadband_torque=0.0,
        drift_time_constant=0.0), ToolParams(mass=0.0), calibration=IDENTITY_CALIBRATION)
    context = pre.CreateDefaultContext()
    q = np.array([0.4, -0.7])
    pre.GetInputPort("robot_state").FixValue(context, np.concatenate([q, [0.0, 0.0]]))
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q)
    wrench_S = np.array([0.3, -0.2, 0.1, 4.0, -6.0, 9.0])
    counts = counts_for(wrench_S)
    samples = np.zeros(9)
    for tick, reading in enumerate((np.zeros(6), rdt.wrench_of_counts(counts, CPF, CPT))):
        samples[:6] += reading
        samples[6] += 1
        pre.GetInputPort("ft_samples").FixValue(context, samples)
        context.SetTime(tick * 0.005)
        context.SetDiscreteState(pre.EvalUniquePeriodicDiscreteUpdate(context))
    R_WS = S.CalcPoseInWorld(plant_context).rotation().matrix()
    p_SC = C.CalcPose(plant_context, S).translation()
    expected = np.concatenate([R_WS @ (wrench_S[:3] - np.cross(p_SC, wrench_S[3:])),
                               R_WS @ wrench_S[3:]])
    np.testing.assert_allclose(pre.GetOutputPort("wrench").Eval(context), expected,
                               atol=2e-6)
    assert pre.GetOutputPort("status").Eval(context)[0] == WrenchStatus.OK


def test_the_chain_in_a_simulator_reports_the_hand_at_c_and_the_sensors_fault():
    """RdtServer -> NetFTReceiver -> FTPreprocessor, statuses through WorstStatus, in a
    Simulator at real time: the wrench at C in W from the records, then the status word
    fault (which the preprocessor alone cannot see) on the combined status."""
    plant, _, S, C, _ = make_test_plant()
    wrench_S = [0.05, 0.0, -0.1, 2.0, -3.0, 4.0]
    fault = RdtFaultParams(kind="status", start=0.35, duration=5.0, value=0x1)
    with RdtServer(lambda t: wrench_S if t >= 0.1 else [0.0] * 6, rate=1000,
                   counts_per_force=CPF, counts_per_torque=CPT, faults=[fault],
                   max_duration=10) as server:
        builder = DiagramBuilder()
        receiver = builder.AddNamedSystem("netft", NetFTReceiver(NetFTParams(
            address="127.0.0.1", port=server.port, counts_per_force=CPF,
            counts_per_torque=CPT, stale_timeout=0.3)))
        pre = builder.AddNamedSystem("pre", FTPreprocessor(plant, S, C, FTPreprocessorParams(
            bias_time=0.05, filter_cutoff=1e4, deadband_force=0.0, deadband_torque=0.0,
            drift_time_constant=0.0, stale_cycles=60), ToolParams(mass=0.0),
            calibration=IDENTITY_CALIBRATION))
        worst = builder.AddNamedSystem("worst", WorstStatus(2))
        state = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
        builder.Connect(receiver.GetOutputPort("ft_samples"), pre.GetInputPort("ft_samples"))
        builder.Connect(state.get_output_port(), pre.GetInputPort("robot_state"))
        builder.Connect(receiver.GetOutputPort("status"), worst.GetInputPort("status_0"))
        builder.Connect(pre.GetOutputPort("status"), worst.GetInputPort("status_1"))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.set_target_realtime_rate(1.0)
        context = simulator.get_mutable_context()
        try:
            simulator.Initialize()
            simulator.AdvanceTo(0.3)
            pre_context = pre.GetMyContextFromRoot(context)
            worst_context = worst.GetMyContextFromRoot(context)
            got = pre.GetOutputPort("wrench").Eval(pre_context).copy()
            ok = worst.GetOutputPort("status").Eval(worst_context)[0]
            simulator.AdvanceTo(0.6)
            faulted = worst.GetOutputPort("status").Eval(worst_context)[0]
            alone = pre.GetOutputPort("status").Eval(pre_context)[0]
        finally:
            receiver.close()
    plant_context = plant.CreateDefaultContext()
    R_WS = S.CalcPoseInWorld(plant_context).rotation().matrix()
    p_SC = C.CalcPose(plant_context, S).translation()
    w = np.array(wrench_S)
    expected = np.concatenate([R_WS @ (w[:3] - np.cross(p_SC, w[3:])), R_WS @ w[3:]])
    np.testing.assert_allclose(got, expected, atol=2e-6)
    assert ok == WrenchStatus.OK
    assert faulted == WrenchStatus.SENSOR_FAULT
    assert alone != WrenchStatus.SENSOR_FAULT  # seen only through the receiver's status


# --- The simulated Net F/T (RdtServer), checked with the hand-written client ---------------

class Client:
    """An RDT client by hand: sends requests, reads records with struct."""

    def __init__(self, port):
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(WAIT)
        self.server = ("127.0.0.1", port)

    def request(self, command):
        self.socket.sendto(struct.pack(">HHI", 0x1234, command, 0), self.server)

    def records(self, count):
        out = []
        for _ in range(count):
            data = self.socket.recv(64)
            assert len(data) == 36
            out.append(struct.unpack(">III6i", data))
        return out

    def drain(self, seconds):
        """Every record arriving within ``seconds``, with its arrival time."""
        out, end = [], time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            if select.select([self.socket], [], [], left)[0]:
                out.append((time.monotonic(), struct.unpack(">III6i", self.socket.recv(64))))
        return out

    def close(self):
        self.socket.close()


@pytest.fixture
def client():
    made = []

    def make(port):
        made.append(Client(port))
        return made[-1]
    yield make
    for c in made:
        c.close()


def test_the_server_streams_on_start_and_stops_on_stop(client):
    wrench = [0.1, -0.2, 0.3, 1.0, -2.0, 3.0]
    with RdtServer(lambda t: wrench, rate=1000, counts_per_force=CPF,
                   counts_per_torque=CPT, max_duration=10) as server:
        c = client(server.port)
        assert not server.streaming
        c.request(2)
        records = c.records(20)
        assert [r[0] for r in records] == list(range(1, 21))
        assert all(r[2] == 0 and r[3:] == counts_for(wrench) for r in records)
        c.request(0x42)  # software bias: the current reading becomes zero
        time.sleep(0.05)
        assert c.drain(0.05)[-1][1][3:] == (0,) * 6
        c.request(0)
        time.sleep(0.05)
        c.drain(0.05)
        assert c.drain(0.1) == [] and not server.streaming
        assert server.requests == [2, 0x42, 0]


def test_the_server_only_binds_loopback_and_stops_by_itself():
    with pytest.raises(ValueError, match="RdtServer.host: expected a loopback IPv4 address"):
        RdtServer(host="0.0.0.0")
    with pytest.raises(ValueError, match="RdtServer.host: expected a loopback IPv4 address"):
        RdtServer(host="localhost")
    server = RdtServer(max_duration=0.2).start()
    server._thread.join(timeout=2.0)
    assert not server._thread.is_alive() and server.error is None
    server.close()


def test_a_failing_source_stops_the_stream_and_is_kept(client):
    def source(t):
        raise RuntimeError("the simulated surgeon broke")
    with RdtServer(source, max_duration=10) as server:
        client(server.port).request(2)
        server._thread.join(timeout=WAIT)
        assert not server.streaming
        assert str(server.error) == "the simulated surgeon broke"


@pytest.mark.parametrize("kind, value", [("drop", 1.0), ("freeze", 1.0), ("status", 0x4000),
                                         ("saturate", 1.0), ("delay", 0.15)])
def test_the_servers_faults_act_in_their_window_only(client, kind, value):
    fault = RdtFaultParams(kind=kind, start=0.1, duration=0.1, value=value)
    with RdtServer(lambda t: [0, 0, 0, 1.0, 0, 0], rate=500, faults=[fault],
                   max_duration=10) as server:
        c = client(server.port)
        sent = time.monotonic()
        c.request(2)
        got = c.drain(0.45)
    records = [r for _, r in got]
    sequences = [r[0] for r in records]
    ft = [r[1] for r in records]
    inside = [r for r in records if 53 <= r[1] <= 98]  # record k is due at (k - 1) / 500 s
    outside = [r for r in records if r[1] < 40 or r[1] > 110]
    assert outside and all(r[2] == 0 and r[3] == 1_000_000 for r in outside)
    if kind == "drop":
        assert server.dropped >= 40 and not inside
        assert max(b - a for a, b in zip(sequences, sequences[1:])) > 40
    elif kind == "freeze":
        assert len({r[0] for r in inside}) == 1 and len(inside) >= 40
    elif kind == "status":
        assert inside and all(r[2] == 0x4000 for r in inside)
    elif kind == "saturate":
        assert inside and all(r[3:] == (2**31 - 1,) + (2**31 - 1,) * 5 for r in inside)
    else:  # delay: in order, and a record of the window arrives >= 0.15 s after it was due
        assert ft == sorted(ft)
        late = [t - sent - r[1] / 500 for t, r in got if 55 <= r[1] <= 95]
        assert late and min(late) > 0.1


# --- The receiver on the simulated server: each fault -> its status -------------------------

def run_receiver_on(server, seconds, **params):
    """Ticks a NetFTReceiver on ``server`` every 5 ms of wall time for ``seconds``;
    returns the statuses seen, in order, and the receiver's final records counters."""
    receiver = NetFTReceiver(NetFTParams(address="127.0.0.1", port=server.port, **params))
    context = receiver.CreateDefaultContext()
    statuses = []
    try:
        receiver.ExecuteInitializationEvents(context)
        start = time.monotonic()
        for tick in range(1, int(seconds / 0.005) + 1):
            time.sleep(max(0.0, start + tick * 0.005 - time.monotonic()))
            context.SetTime(tick * 0.005)
            context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
            statuses.append(WrenchStatus(int(receiver.GetOutputPort("status").Eval(context)[0])))
        return statuses, receiver.GetOutputPort("records").Eval(context).copy()
    finally:
        receiver.close()


@pytest.mark.parametrize("fault, expected", [
    (RdtFaultParams(kind="status", start=0.15, duration=0.1, value=0x20000),
     WrenchStatus.SENSOR_FAULT),
    (RdtFaultParams(kind="saturate", start=0.15, duration=0.1), WrenchStatus.SATURATED),
    (RdtFaultParams(kind="freeze", start=0.15, duration=0.25), WrenchStatus.STALE),
    (RdtFaultParams(kind="delay", start=0.15, duration=0.1, value=0.3), WrenchStatus.STALE),
    (RdtFaultParams(kind="drop", start=0.15, duration=0.4, value=0.5),
     WrenchStatus.RECORDS_LOST),
])
def test_each_injected_fault_reaches_the_receivers_status(fault, expected):
    """STALE after 0.15 s without a record: far beyond the usual scheduling stalls of the
    test's threads on a loaded machine, so no other status than the fault's shows."""
    with RdtServer(lambda t: [0, 0, 0, 0, 0, 5.0], rate=1000, faults=[fault],
                   max_duration=10, seed=3) as server:
        statuses, records = run_receiver_on(server, 0.6, stale_timeout=0.15)
    assert WrenchStatus.OK in statuses[:25]  # healthy before the fault
    assert expected in statuses
    assert set(statuses[5:]) <= {WrenchStatus.OK, expected}
    if fault.kind == "freeze":
        assert records[2] > 50  # the repeats counted out of order
    if fault.kind == "drop":
        assert records[1] > 50


# --- lcmt_force_torque over LCM (memq: both sides in this process) --------------------------

def test_the_lcm_receiver_has_the_same_outputs_and_statuses():
    lcm = DrakeLcm("memq://")
    clock = Clock()
    receiver = LcmForceTorqueReceiver(lcm, NetFTParams(counts_per_force=CPF,
                                                       saturation_counts=100_000_000),
                                      channel="FT", clock=clock)
    context = receiver.CreateDefaultContext()
    assert {receiver.get_output_port(i).get_name()
            for i in range(receiver.num_output_ports())} == {
        "ft_samples", "wrench_S", "status", "records"}

    def publish(timestamp, fz=1.0):
        message = lcmt_force_torque()
        message.timestamp, message.fx, message.tz, message.fz = timestamp, 0.5, 0.25, fz
        lcm.Publish("FT", message.encode())

    def tick(dt=0.005):
        clock.now += dt
        context.SetTime(context.get_time() + dt)
        context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
        return WrenchStatus(int(receiver.GetOutputPort("status").Eval(context)[0]))

    receiver.ExecuteInitializationEvents(context)
    assert tick() == WrenchStatus.STALE
    for timestamp in (100, 200, 150, 300):
        publish(timestamp)
    lcm.Publish("FT", b"not a message")
    assert tick() == WrenchStatus.OK
    np.testing.assert_allclose(receiver.GetOutputPort("wrench_S").Eval(context),
                               [0, 0, 0.25, 0.5, 0, 1.0])
    assert list(receiver.GetOutputPort("records").Eval(context)[:4]) == [4, 0, 1, 1]
    publish(400, fz=100.0)  # saturation_counts / counts_per_force = 100 N
    assert tick() == WrenchStatus.SATURATED
    clock.now += 1.0
    assert tick() == WrenchStatus.STALE
    with pytest.raises(ValueError, match="LcmForceTorqueReceiver.channel: expected a "
                                         "non-empty string"):
        LcmForceTorqueReceiver(lcm, channel="")
