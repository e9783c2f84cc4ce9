"""How long the machine takes a core away from a busy loop: the floor under any real-time loop.

A pure-Python loop that only reads the clock (no system call, no allocation, the garbage
collector off), on one CPU, optionally at a SCHED_FIFO priority, for ``--duration`` s; it
counts the gaps between consecutive clock readings longer than 0.5, 1, 2, 5 and 10 ms, and
prints the longest and the CPU's steal time (/proc/stat) over the run. A gap of more than a
controller period (5 ms) here is time in which no loop on that CPU could have sent a command:
on a virtual machine, the host running other work on that core. With ``--sleep S`` the loop
sleeps S between readings instead and counts how much later than S each wake-up came (the
floor under a loop that sleeps to its ticks). Not a test.

    python benchmarks/bench_host_gaps.py [--duration 600] [--cpu 0] [--fifo 50] [--sleep S]
"""

import argparse
import gc
import os
import time

THRESHOLDS = (0.0005, 0.001, 0.002, 0.005, 0.010)  # s


def steal_ticks(cpu: int) -> int | None:
    """The CPU's steal time so far in USER_HZ ticks (1/100 s), or None where unknown."""
    try:
        with open("/proc/stat") as stat:
            for line in stat:
                fields = line.split()
                if fields[0] == f"cpu{cpu}" and len(fields) > 8:
                    return int(fields[8])
    except OSError:
        pass
    return None


def gaps(duration: float, nap: float = 0.0,
         clock=time.perf_counter) -> tuple[list[int], list[tuple]]:
    """(counts of gaps longer than each of THRESHOLDS, [(time into the run, gap)] of the gaps
    over 2 ms, both in s) while reading ``clock`` for ``duration`` s: busy (``nap`` 0), or
    sleeping ``nap`` s between readings (a gap is then the time beyond ``nap``)."""
    counts = [0] * len(THRESHOLDS)
    long_gaps = []
    start = previous = clock()
    end = start + duration
    while previous < end:
        if nap:
            time.sleep(nap)
        now = clock()
        gap = now - previous - nap
        if gap > THRESHOLDS[0]:
            for i, threshold in enumerate(THRESHOLDS):
                counts[i] += gap > threshold
            if gap > 0.002:
                long_gaps.append((now - start, gap))
        previous = now
    return counts, long_gaps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="s of busy loop")
    parser.add_argument("--cpu", type=int, default=0, help="the CPU to run on")
    parser.add_argument("--fifo", type=int, default=50,
                        help="SCHED_FIFO priority, 1-99 (as chrt -f; needs CAP_SYS_NICE; 0: "
                             "the normal scheduler)")
    parser.add_argument("--sleep", type=float, default=0.0,
                        help="s to sleep between clock readings (0: busy; a gap is then the "
                             "wake-up's lateness)")
    args = parser.parse_args()
    if not 0.0 <= args.sleep <= 1.0:
        parser.error(f"--sleep: expected seconds in [0, 1], got {args.sleep}")
    if args.cpu not in os.sched_getaffinity(0):
        parser.error(f"--cpu: expected one of {sorted(os.sched_getaffinity(0))}, got {args.cpu}")
    os.sched_setaffinity(0, {args.cpu})
    if args.fifo:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.fifo))
        except (PermissionError, OSError) as error:
            parser.error(f"--fifo {args.fifo}: {error} (run as root, or --fifo 0)")
    load = os.getloadavg()
    steal_before = steal_ticks(args.cpu)
    gc.disable()
    counts, long_gaps = gaps(args.duration, args.sleep)
    gc.enable()
    steal_after = steal_ticks(args.cpu)
    kind = f"loop sleeping {args.sleep * 1e3:g} ms a reading" if args.sleep else "busy loop"
    print(f"{kind} on CPU {args.cpu} for {args.duration:g} s"
          f"{f', SCHED_FIFO {args.fifo}' if args.fifo else ''}, load before "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    for threshold, count in zip(THRESHOLDS, counts):
        print(f"  gaps > {threshold * 1e3:4.1f} ms: {count}")
    longest = sorted(long_gaps, key=lambda entry: -entry[1])[:10]
    print("  longest (s into the run, ms):",
          ", ".join(f"{at:.1f} s {gap * 1e3:.1f}" for at, gap in longest) or "none")
    if steal_before is not None and steal_after is not None:
        print(f"  CPU {args.cpu} steal time over the run: {(steal_after - steal_before) * 10} ms")


if __name__ == "__main__":
    main()
