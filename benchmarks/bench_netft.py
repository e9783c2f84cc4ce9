"""Cost of one NetFTReceiver tick (us) with k RDT records waiting in its socket, and of one
LcmForceTorqueReceiver tick with k messages over memq://. The records come from a UDP peer on
127.0.0.1 before each tick (its sending is not timed); the tick (drain, health, outputs) is
timed with time.perf_counter, median and best of the ticks. At 200 Hz a Net F/T streaming at
1 kHz leaves 5 records per tick, at 7 kHz 35. Then the age of the newest record at each tick
(p50, p99, max, ms) with the simulated RdtServer streaming at 1 kHz on a thread of this
process, ticks every 5 ms of wall time for 3 s. Not a test.

    /work/venv/bin/python benchmarks/bench_netft.py
"""

import os
import socket
import statistics
import struct
import time

from drake import lcmt_force_torque
from pydrake.lcm import DrakeLcm

from vfdrake.config import NetFTParams
from vfdrake.hardware.lcm_force_torque import LcmForceTorqueReceiver
from vfdrake.hardware.netft_receiver import NetFTReceiver
from vfdrake.hardware.rdt_server import RdtServer

TICKS = 300
BACKLOGS = (0, 1, 5, 35, 200)


def time_ticks(receiver, feed):
    """Median and best us of TICKS ticks of ``receiver``, ``feed(tick)`` before each."""
    context = receiver.CreateDefaultContext()
    receiver.ExecuteInitializationEvents(context)
    times = []
    for tick in range(TICKS):
        feed(tick)
        context.SetTime((tick + 1) * 0.005)
        start = time.perf_counter()
        context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times), 1e6 * min(times)


def netft_tick(backlog):
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    receiver = NetFTReceiver(NetFTParams(address="127.0.0.1", port=peer.getsockname()[1]))
    sequence = [0]
    client = receiver.local_address

    def feed(tick):
        for _ in range(backlog):
            sequence[0] += 1
            peer.sendto(struct.pack(">III6i", sequence[0], sequence[0], 0, 1, 2, 3, 4, 5, 6),
                        client)
        if backlog:
            receiver.wait_for_data(1.0)
    try:
        return time_ticks(receiver, feed)
    finally:
        receiver.close()
        peer.close()


def lcm_tick(backlog):
    lcm = DrakeLcm("memq://")
    receiver = LcmForceTorqueReceiver(lcm, channel="FT")
    message = lcmt_force_torque()
    stamp = [0]

    def feed(tick):
        for _ in range(backlog):
            stamp[0] += 1
            message.timestamp = stamp[0]
            lcm.Publish("FT", message.encode())
    return time_ticks(receiver, feed)


def record_ages(seconds=3.0, rate=1000.0):
    """Ages (ms) of the newest record at each tick, ticking on a 5 ms wall-clock grid."""
    with RdtServer(rate=rate, max_duration=seconds + 10) as server:
        receiver = NetFTReceiver(NetFTParams(address="127.0.0.1", port=server.port))
        context = receiver.CreateDefaultContext()
        receiver.ExecuteInitializationEvents(context)
        ages, start = [], time.monotonic()
        try:
            for tick in range(1, int(seconds / 0.005) + 1):
                time.sleep(max(0.0, start + tick * 0.005 - time.monotonic()))
                context.SetTime(tick * 0.005)
                context.SetDiscreteState(receiver.EvalUniquePeriodicDiscreteUpdate(context))
                ages.append(1e3 * receiver.GetOutputPort("records").Eval(context)[4])
        finally:
            receiver.close()
    ages = sorted(age for age in ages[20:] if age >= 0)  # past start-up
    return ages[len(ages) // 2], ages[int(0.99 * (len(ages) - 1))], ages[-1]


def main():
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {TICKS} ticks")
    print(f"{'records waiting':>16} {'NetFT median':>13} {'best':>7} {'LCM median':>11} "
          f"{'best':>7}  (us per tick)")
    for backlog in BACKLOGS:
        netft, lcm = netft_tick(backlog), lcm_tick(backlog)
        print(f"{backlog:>16} {netft[0]:>13.1f} {netft[1]:>7.1f} {lcm[0]:>11.1f} "
              f"{lcm[1]:>7.1f}")
    p50, p99, worst = record_ages()
    print(f"age of the newest record at a tick, RdtServer at 1 kHz in this process: "
          f"p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {worst:.2f} ms")


if __name__ == "__main__":
    main()
