"""How long the machine takes a core away from a busy loop, and who took it: the floor under
any real-time loop.

A pure-Python loop that only reads the clock (no system call, no allocation, the garbage
collector off), on one CPU, optionally at a SCHED_FIFO priority, for ``--duration`` s; it
counts the gaps between consecutive clock readings longer than 0.5, 1, 2, 5 and 10 ms, and
prints the longest and the CPU's steal time (/proc/stat) over the run. A gap of more than a
controller period (5 ms) here is time in which no loop on that CPU could have sent a command.
With ``--sleep S`` the loop sleeps S between readings instead and counts how much later than
S each wake-up came (the floor under a loop that sleeps to its ticks).

Each gap over 2 ms is attributed (``--no-who``: not; the loop then makes no system call at
all): every 0.5 s, and after each such gap, the loop reads its own scheduler statistics and
every other thread's run time (/proc/thread-self/schedstat, /proc/*/task/*/schedstat; the
reading's own time is not counted as a gap). If the loop waited on the run queue through the
gap, a thread of this machine took the core: the one that ran longest since the last reading
is named (a kernel worker such as ``kworker/0:1`` runs work items that /sys/kernel/tracing's
workqueue events name). If it did not wait, the kernel counted the loop as running: the
hypervisor took the virtual CPU. Not a test.

    python benchmarks/bench_host_gaps.py [--duration 600] [--cpu 0] [--fifo 50] [--sleep S]
        [--no-who]
"""

import argparse
import collections
import gc
import glob
import os
import time

import scheduling

THRESHOLDS = (0.0005, 0.001, 0.002, 0.005, 0.010)  # s
ATTRIBUTED = 0.002  # s: gaps longer than this are attributed
SNAPSHOT_PERIOD = 0.5  # s between the attribution's readings
HOST = "the hypervisor (the loop counted as running)"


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


def _schedstat(path: str) -> tuple[int, int] | None:
    """(ns on a CPU, ns waiting on a run queue) of the thread at ``path``; None if gone."""
    try:
        with open(f"{path}/schedstat") as stat:
            run, wait = stat.read().split()[:2]
        return int(run), int(wait)
    except (OSError, ValueError):
        return None


def thread_run_times(exclude_pid: int) -> dict[str, int]:
    """ns on a CPU so far of every thread on the machine but ``exclude_pid``'s, by its
    /proc/PID/task/TID path."""
    times = {}
    for path in glob.glob("/proc/[0-9]*/task/[0-9]*"):
        if path.split("/")[2] != str(exclude_pid):
            stat = _schedstat(path)
            if stat is not None:
                times[path] = stat[0]
    return times


def thread_name(path: str) -> str:
    """The thread's name (comm) at a /proc/PID/task/TID path ("?" if gone)."""
    try:
        with open(f"{path}/comm") as comm:
            return comm.read().strip()
    except OSError:
        return "?"


class GapAttribution:
    """Who ran while the loop did not: readings of the loop's own wait and the machine's
    threads' run times, taken every SNAPSHOT_PERIOD s and after each attributed gap."""

    def __init__(self, clock=time.perf_counter):
        self._clock = clock
        self._pid = os.getpid()
        self.refresh()

    def refresh(self) -> None:
        """Takes a new reading."""
        self._wait = _schedstat("/proc/thread-self")[1]
        self._runs = thread_run_times(self._pid)
        self.taken = self._clock()

    def due(self, now: float) -> bool:
        """Whether the last reading is older than SNAPSHOT_PERIOD."""
        return now - self.taken > SNAPSHOT_PERIOD

    def attribute(self, gap: float) -> tuple[float, str, float]:
        """(s the loop waited on the run queue, the cause, s it ran) for a gap of ``gap`` s
        that just ended; takes a new reading."""
        wait, runs = self._wait, self._runs
        self.refresh()
        waited = (self._wait - wait) * 1e-9
        if waited < gap / 2:
            return waited, HOST, 0.0
        ran, path = max(((self._runs[path] - runs.get(path, 0), path) for path in self._runs),
                        default=(0, ""))
        return waited, thread_name(path), ran * 1e-9


def gaps(duration: float, nap: float = 0.0, clock=time.perf_counter,
         who: bool = True) -> tuple[list[int], list[tuple]]:
    """(counts of gaps longer than each of THRESHOLDS, [(time into the run, gap, waited,
    cause, cause's run time)] of the gaps over ATTRIBUTED, all in s) while reading ``clock``
    for ``duration`` s: busy (``nap`` 0), or sleeping ``nap`` s between readings (a gap is
    then the time beyond ``nap``). Without ``who`` the cause is None."""
    counts = [0] * len(THRESHOLDS)
    long_gaps = []
    attribution = GapAttribution(clock) if who else None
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
            if gap > ATTRIBUTED:
                cause = attribution.attribute(gap) if who else (0.0, None, 0.0)
                long_gaps.append((now - start, gap, *cause))
                now = clock()
        elif who and attribution.due(now):
            attribution.refresh()
            now = clock()
        previous = now
    return counts, long_gaps


def _thread_kind(name: str) -> str:
    """A kernel worker's name without the workqueue it last served ("kworker/0:1-events" ->
    "kworker/0:1"); any other name as it is."""
    return name.split("-")[0] if name.startswith("kworker/") else name


def _describe(entry) -> str:
    at, gap, waited, cause, ran = entry
    text = f"{at:.1f} s {gap * 1e3:.1f} ms"
    if cause is None:
        return text
    if cause == HOST:
        return f"{text} ({cause})"
    return f"{text} (waited {waited * 1e3:.1f} ms; {cause} ran {ran * 1e3:.1f} ms)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="s of busy loop")
    parser.add_argument("--cpu", type=int, default=0, help="the CPU to run on")
    scheduling.add_fifo_option(parser, 50, "the loop")
    parser.add_argument("--sleep", type=float, default=0.0,
                        help="s to sleep between clock readings (0: busy; a gap is then the "
                             "wake-up's lateness)")
    parser.add_argument("--no-who", dest="who", action="store_false",
                        help="do not attribute the gaps (no reading of /proc during the run)")
    args = parser.parse_args()
    if not 0.0 <= args.sleep <= 1.0:
        parser.error(f"--sleep: expected seconds in [0, 1], got {args.sleep}")
    if args.cpu not in os.sched_getaffinity(0):
        parser.error(f"--cpu: expected one of {sorted(os.sched_getaffinity(0))}, got {args.cpu}")
    if args.who and _schedstat("/proc/thread-self") is None:
        parser.error("--no-who is needed here: /proc/thread-self/schedstat is not readable "
                     "(a kernel without CONFIG_SCHED_INFO)")
    try:
        scheduling.place({args.cpu}, args.fifo)
    except OSError as error:
        parser.error(f"--fifo {args.fifo}: {error} (run as root, or --fifo 0)")
    load = os.getloadavg()
    steal_before = steal_ticks(args.cpu)
    gc.disable()
    counts, long_gaps = gaps(args.duration, args.sleep, who=args.who)
    gc.enable()
    steal_after = steal_ticks(args.cpu)
    kind = f"loop sleeping {args.sleep * 1e3:g} ms a reading" if args.sleep else "busy loop"
    print(f"{kind} on CPU {args.cpu} for {args.duration:g} s"
          f"{f', SCHED_FIFO {args.fifo}' if args.fifo else ''}, load before "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    for threshold, count in zip(THRESHOLDS, counts):
        print(f"  gaps > {threshold * 1e3:4.1f} ms: {count}")
    longest = sorted(long_gaps, key=lambda entry: -entry[1])[:10]
    print("  longest (s into the run, ms):", ", ".join(map(_describe, longest)) or "none")
    if args.who:
        causes = collections.Counter(_thread_kind(entry[3]) for entry in long_gaps
                                     if entry[1] > 0.005)
        print("  gaps > 5 ms by cause:",
              ", ".join(f"{cause} {count}" for cause, count in causes.most_common()) or "none")
    if steal_before is not None and steal_after is not None:
        print(f"  CPU {args.cpu} steal time over the run: {(steal_after - steal_before) * 10} ms")


if __name__ == "__main__":
    main()
