"""Round-trip time through the project's tcpq relay between two processes (ms, p50 / p99 /
max): this process publishes PING (an 80-byte message) at 200 Hz and waits for the PONG an
echo process sends back for each, both with pydrake's DrakeLcm on tcpq://127.0.0.1:PORT.
Not a test.

    /work/venv/bin/python benchmarks/bench_tcpq_relay.py [--count 1000]
"""

import argparse
import os
import subprocess
import sys
import time

from pydrake.lcm import DrakeLcm

from vfdrake.hardware.tcpq_relay import TcpqRelay

ECHO = """
import sys, time
from pydrake.lcm import DrakeLcm
lcm = DrakeLcm(sys.argv[1])
lcm.Subscribe("PING", lambda data: lcm.Publish("PONG", data))
print("ready", flush=True)
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    lcm.HandleSubscriptions(50)
"""


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=1000)
    count = parser.parse_args().count
    with TcpqRelay(max_duration=count * 0.005 + 60) as relay:
        echo = subprocess.Popen([sys.executable, "-c", ECHO, relay.url,
                                 str(count * 0.005 + 30)], stdout=subprocess.PIPE, text=True)
        try:
            assert echo.stdout.readline().strip() == "ready"
            lcm = DrakeLcm(relay.url)
            pongs = []
            lcm.Subscribe("PONG", lambda data: pongs.append(data))
            rtts, lost, start = [], 0, time.monotonic()
            for i in range(count + 50):  # the first 50 warm up (subscriptions settling)
                time.sleep(max(0.0, start + i * 0.005 - time.monotonic()))
                pongs.clear()
                sent = time.perf_counter()
                lcm.Publish("PING", i.to_bytes(4, "big") + bytes(76))
                deadline = sent + 0.5
                while not pongs and time.perf_counter() < deadline:
                    lcm.HandleSubscriptions(1)
                if i >= 50:
                    if pongs:
                        rtts.append(1e3 * (time.perf_counter() - sent))
                    else:
                        lost += 1
        finally:
            echo.terminate()
            echo.wait(timeout=5)
    rtts.sort()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {count} pings "
          f"at 200 Hz, {lost} unanswered within 0.5 s")
    print(f"round trip through the relay (ms): p50 {rtts[len(rtts) // 2]:.2f}, "
          f"p99 {rtts[int(0.99 * (len(rtts) - 1))]:.2f}, max {rtts[-1]:.2f}")


if __name__ == "__main__":
    main()
