"""Real time, measured: a rehearsal of the hardware station (``vfdrake rehearse`` as the robot
side, ``vfdrake run --hardware --armed`` as the controller, LCM over tcpq://127.0.0.1 through
the project's relay, the Net F/T over UDP on 127.0.0.1), the controller's figures per session:
tick-to-command latency (the command on the wire minus the tick's due time) and period jitter
(p50, p99, max, ms), ticks past the 5 ms period, lost robot status and F/T records.

Each session is printed once with the garbage collector frozen and disabled in the loop (the
default) and once with it left on (``--keep-gc``), so the two can be compared. Three processes
on the machine's cores (the relay, the robot side, the controller) beside whatever else runs:
the load average is printed before each session. Not a test.

    /work/venv/bin/python benchmarks/bench_hardware.py [--duration 60] [--gc both|off|on]
        [--held] [--arm iiwa|panda] [--pin] [--spin S] [--warm S] [--warm-guard S] [--prime S]
        [--fifo PRIORITY]
"""

import argparse
import json
import os
import pathlib
import socket
import subprocess
import sys
import tempfile

import scheduling

from vfdrake.hardware.tcpq_relay import TcpqRelay

ROOT = pathlib.Path(__file__).resolve().parents[1]
ARM7 = (ROOT / "models/scenarios/test_arm7_translational.yaml").read_text()


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _child_setup(cpus, fifo: int = 0):
    """A Popen preexec_fn running the child on ``cpus`` only (None: wherever) and, with
    ``fifo`` > 0, at that SCHED_FIFO priority (as ``chrt -f FIFO`` would; None: neither)."""
    if cpus is None and not fifo:
        return None
    return lambda: scheduling.place(cpus, fifo)


def session(duration: float, keep_gc: bool, kind: str, held: bool = False,
            pin: bool = False, fifo: int = 0, realtime: dict | None = None) -> dict:
    """One rehearsed session's metrics.json (the controller's). ``pin``: the controller on
    CPU 0, the relay and the robot side on CPU 1 (the issue's "robot side on the other
    core"); else the scheduler places all three. ``realtime``: hardware.realtime's fields
    (spin, warm_period, warm_guard, prime_lead; s) beside the benchmark's own.
    ``fifo``: the controller's SCHED_FIFO priority (0: the normal scheduler)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    controller_cpus, robot_cpus = ({0}, {1}) if pin else (None, None)
    if pin:  # this process, and so the relay it starts, on the robot side's core
        os.sched_setaffinity(0, robot_cpus)
    mode = "velocity" if kind == "panda" else "position"
    with TcpqRelay(max_duration=duration + 120.0) as relay, \
            tempfile.TemporaryDirectory() as folder:
        path = pathlib.Path(folder) / "scenario.yaml"
        # Many misses tolerated: the benchmark measures them instead of stopping at them.
        path.write_text(ARM7.replace("duration: 12.0", f"duration: {duration}") + f"""
hardware:
  lcm_buses: {{default: {{lcm_url: "{relay.url}"}}}}
  arm_driver: {{kind: {kind}, control_mode: {mode}, status_timeout: 1.0}}
  ft: {{netft: {{address: 127.0.0.1, port: {_free_udp_port()}, stale_timeout: 0.5}}}}
  realtime: {json.dumps(dict(max_consecutive_misses=1000, startup_timeout=30.0,
                             **(realtime or {})))}
""")
        # The robot side runs 30 s longer: the controller's session time falls behind the
        # wall clock by each overrun it re-anchors on, the rehearsal's does not.
        robot = subprocess.Popen([sys.executable, "-m", "vfdrake.cli", "rehearse", str(path),
                                  "--duration", str(duration + 30.0)],
                                 env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 preexec_fn=_child_setup(robot_cpus))
        try:
            command = ([sys.executable, "-m", "vfdrake.cli", "run", str(path), "--hardware",
                        "--out", folder] + ([] if held else ["--armed"])
                       + (["--keep-gc"] if keep_gc else []))
            run = subprocess.run(command, env=env, capture_output=True, text=True,
                                 timeout=duration + 180.0,
                                 preexec_fn=_child_setup(controller_cpus, fifo))
            if run.returncode not in (0, 3):
                raise RuntimeError(run.stderr.strip().splitlines()[-1])
            return json.loads((pathlib.Path(folder) / "metrics.json").read_text())
        finally:
            robot.terminate()
            robot.wait(timeout=30)


def tick_costs(ticks: int, keep_gc: bool) -> dict:
    """The controller's tick alone, in this process over memq:// (no pacing, no other
    process): a status and an F/T message published, then the station advanced through the
    tick and its command's publication; wall ms per tick, p50 / p99 / max."""
    import gc
    import time

    import numpy as np
    from drake import lcmt_force_torque
    from pydrake.lcm import DrakeLcm
    from pydrake.systems.analysis import Simulator

    from vfdrake.hardware.station import MakeHardwareStation
    from vfdrake.sim.scenario import ParseScenario
    from vfdrake.testing import iiwa_status_message

    scenario = ParseScenario(ARM7 + """
hardware:
  arm_driver: {kind: iiwa}
  ft: {kind: lcm, netft: {stale_timeout: 10.0}}
""")
    lcm = DrakeLcm("memq://")
    station = MakeHardwareStation(scenario, {"default": lcm})
    status = iiwa_status_message([0.0, 0.8, 0.0, 1.5, 0.0, 0.84, 0.0])
    wrench = lcmt_force_torque()
    simulator = Simulator(station)
    station.GetInputPort("hold").FixValue(simulator.get_mutable_context(), [1.0])
    costs = np.zeros(ticks)
    gc.collect()
    if not keep_gc:
        gc.freeze()
        gc.disable()
    try:
        for k in range(ticks):
            start = time.perf_counter()
            status.utime = wrench.timestamp = 5000 * k
            lcm.Publish("IIWA_STATUS", status.encode())
            lcm.Publish("FT_SENSOR", wrench.encode())
            simulator.AdvanceTo(k * 0.005 + 2e-4)
            costs[k] = time.perf_counter() - start
    finally:
        gc.unfreeze()
        gc.enable()
    costs = costs[20:] * 1e3  # after the first ticks' warm-up
    p50, p99 = np.percentile(costs, [50, 99])
    return {"p50": p50, "p99": p99, "max": costs.max()}


def _row(label, metrics):
    realtime = metrics["realtime"]
    latency, jitter = realtime["latency_ms"], realtime["jitter_ms"]
    wake, advance = realtime["wake_ms"], realtime["advance_ms"]
    records = metrics["ft_records"]
    return (f"| {label} | {realtime['ticks']} | {latency['p50']:.2f} | {latency['p99']:.2f} | "
            f"{latency['max']:.1f} | {jitter['p50']:.2f} | {jitter['p99']:.2f} | "
            f"{jitter['max']:.1f} | {realtime['deadline_misses']} | {metrics['lost_status']} | "
            f"{records['lost']} | {metrics['fault_name']} | {wake['p50']:.2f} / {wake['p99']:.2f} "
            f"| {advance['p50']:.2f} / {advance['p99']:.2f} | {realtime['warm_ticks']} "
            f"| {realtime['primes']} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="s per session")
    parser.add_argument("--gc", choices=("both", "off", "on"), default="both",
                        help="the garbage collector in the loop: off (frozen, disabled), on")
    parser.add_argument("--arm", choices=("iiwa", "panda"), default="iiwa")
    parser.add_argument("--ticks", type=int, default=4000,
                        help="ticks of the in-process tick-cost measurement (0: skip)")
    parser.add_argument("--held", action="store_true",
                        help="never arm: the controller ticks and the arm is held (the loop's "
                             "figures without the hand's physics, which a late loop can make "
                             "latch a wrench fault)")
    parser.add_argument("--pin", action="store_true",
                        help="the controller on CPU 0, the relay and the robot side on CPU 1")
    scheduling.add_fifo_option(parser, 0, "the controller")
    parser.add_argument("--spin", type=float, default=0.0,
                        help="s the controller busy-waits before each tick "
                             "(hardware.realtime.spin; 0.005: always)")
    parser.add_argument("--warm", type=float, default=0.0,
                        help="s between the warm twin's ticks while the controller spins "
                             "(hardware.realtime.warm_period, with --spin; 0: no twin)")
    parser.add_argument("--warm-guard", type=float, default=0.001,
                        help="s before a tick after which no twin tick starts "
                             "(hardware.realtime.warm_guard)")
    parser.add_argument("--prime", type=float, default=0.0,
                        help="s before a tick at which the controller computes it once ahead "
                             "of time (hardware.realtime.prime_lead, with --spin; 0: never)")
    args = parser.parse_args()
    if args.pin and len(os.sched_getaffinity(0)) < 2:
        parser.error("--pin needs two CPUs")
    if args.ticks:
        print(f"the controller's tick in this process over memq:// ({args.ticks} ticks, "
              f"load {os.getloadavg()[0]:.1f}), wall ms per tick:")
        for keep_gc in (False, True):
            cost = tick_costs(args.ticks, keep_gc)
            print(f"  gc {'on ' if keep_gc else 'off'}: p50 {cost['p50']:.3f}, "
                  f"p99 {cost['p99']:.3f}, max {cost['max']:.2f}", flush=True)
    print(f"rehearsal of {args.duration:g} s, {args.arm} (the 7-DOF test arm), "
          f"{'held' if args.held else 'armed'}, {os.cpu_count()} CPUs"
          f"{', pinned: controller CPU 0, robot side and relay CPU 1' if args.pin else ''}"
          f", spin {args.spin * 1e3:g} ms, warm twin every {args.warm * 1e3:g} ms"
          f" (guard {args.warm_guard * 1e3:g} ms), prime {args.prime * 1e3:g} ms before"
          f"{f', controller SCHED_FIFO {args.fifo}' if args.fifo else ''}")
    print("| gc in loop | ticks | latency p50 | p99 | max (ms) | jitter p50 | p99 | max (ms) "
          "| ticks past 5 ms | lost status | lost F/T | fault | wake p50 / p99 "
          "| advance p50 / p99 (ms) | warm twin ticks | primes |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for keep_gc in {"both": (False, True), "off": (False,), "on": (True,)}[args.gc]:
        load = os.getloadavg()[0]
        metrics = session(args.duration, keep_gc, args.arm, args.held, args.pin, args.fifo,
                          {"spin": args.spin, "warm_period": args.warm,
                           "warm_guard": args.warm_guard, "prime_lead": args.prime})
        label = f"{'on' if keep_gc else 'off'} (load {load:.1f})"
        print(_row(label, metrics), flush=True)


if __name__ == "__main__":
    main()
