"""Wall and CPU time of `vfdrake reproduce`, quick and full, with and without its replays.

Each run is the CLI in a subprocess writing into a temporary directory (output discarded);
CPU time is that of all its processes (the workers included). With and without replays
(``--replay`` / ``--no-replay``) run interleaved, round by round (benchmarks/harness.py),
and the replays' share of a run is, per round, (with - without) / with, in wall and in CPU
time: its min and median are printed beside issue 12's target (replays <= 10 % of the run)
and issue 5's wall-time budgets (quick < 30 s, full < 2 min on the 2-core machine).
``--ft-rate-hz`` runs the protocols with the mini45 sampled at F Hz instead of the
scenarios' rate, on copies of models/scenarios. Prints figures; never fails on them.

    python benchmarks/bench_reproduce.py [--rounds 2] [--workers 2] [--ft-rate-hz F]
    python benchmarks/bench_reproduce.py --quick-only --rounds 1    # quick
"""

import argparse
import dataclasses
import datetime
import json
import pathlib
import re
import subprocess
import sys
import tempfile

import harness

from vfdrake.resources import MODELS_DIR

TARGET_REPLAY_SHARE = 0.10
BUDGETS = {"quick": 30.0, "full": 120.0}  # s of wall time (issue 5)

# Runs the CLI with vfdrake.experiments.protocols reading its scenarios from argv[1].
_CLI_WITH_SCENARIO_DIR = """
import pathlib, sys
from vfdrake import cli
from vfdrake.experiments import protocols
protocols.SCENARIO_DIR = pathlib.Path(sys.argv[1])
sys.exit(cli.main(sys.argv[2:]))
"""


def scenarios_at_rate(directory, rate_hz):
    """Copies models/scenarios/*.yaml into ``directory``, each with its sensor sampled at
    ``rate_hz``; returns ``directory``."""
    for source in (MODELS_DIR / "scenarios").glob("*.yaml"):
        text = re.sub(r"^sensor:.*\n", "", source.read_text(), flags=re.MULTILINE)
        text += f"sensor: {{ sample_period: {1.0 / rate_hz!r} }}\n"
        (pathlib.Path(directory) / source.name).write_text(text)
    return pathlib.Path(directory)


def reproduce(quick, replay, workers, scenario_dir=None):
    """A harness variant: one `vfdrake reproduce`; its Sample's simulated seconds are
    those of its results.json."""
    def run():
        with tempfile.TemporaryDirectory() as out:
            arguments = ["reproduce", "--out", out, "--workers", str(workers),
                         "--replay" if replay else "--no-replay"] + (["--quick"] if quick else [])
            command = ([sys.executable, "-m", "vfdrake.cli"] if scenario_dir is None else
                       [sys.executable, "-c", _CLI_WITH_SCENARIO_DIR, str(scenario_dir)])
            sample = harness.timed(lambda: subprocess.run(
                command + arguments, check=True, stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL), simulated=float("nan"))
            meta = json.loads((pathlib.Path(out) / "results.json").read_text())["meta"]
            return dataclasses.replace(sample, simulated=meta["simulated_seconds"])
    return run


def replay_share(comparison, field):
    """(min, median) over rounds of (with - without) / with, in ``field`` (cpu or wall)."""
    def share(samples):
        with_, without = (getattr(samples[name], field) for name in ("replays", "no replays"))
        return (with_ - without) / with_
    return comparison.per_round(share)


def print_runs(kind, comparison):
    """The rows of one kind (quick or full) and its replay share beside the targets."""
    for name in ("no replays", "replays"):
        wall, cpu = comparison.stat(name, "wall"), comparison.stat(name, "cpu")
        print(f"  {kind + ', ' + name:22s} {wall[0]:7.1f} {wall[1]:7.1f} {cpu[0]:7.1f} "
              f"{cpu[1]:7.1f} {comparison.samples(name)[0].simulated:9.1f}   "
              f"{'within' if wall[1] < BUDGETS[kind] else 'OVER'} the "
              f"{BUDGETS[kind]:.0f} s budget (median)")
    shares = {field: replay_share(comparison, field) for field in ("wall", "cpu")}
    met = shares["wall"][1] <= TARGET_REPLAY_SHARE
    print(f"  {kind + ', replay share':22s} " + "   ".join(
        f"{field} min {100 * low:4.1f} % median {100 * median:4.1f} %"
        for field, (low, median) in shares.items())
        + f"   target <= {100 * TARGET_REPLAY_SHARE:.0f} % (wall): {'met' if met else 'not met'}")
    print(f"  {'':22s} {harness.load_line(comparison.load_start, comparison.load_end)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="interleaved rounds per kind")
    parser.add_argument("--quick-only", action="store_true", help="skip the full run")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ft-rate-hz", type=float, default=None,
                        help="mini45 sample rate (Hz) instead of the scenarios' own")
    args = parser.parse_args()
    rate = "the scenarios' F/T rate" if args.ft_rate_hz is None else \
        f"F/T at {args.ft_rate_hz:g} Hz"
    print(f"bench_reproduce: `vfdrake reproduce`, {args.workers} workers, {rate}, "
          f"{args.rounds} interleaved rounds per kind")
    print(f"date: {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}")
    print("\n".join(harness.machine()))
    print(f"\n  {'run':22s} {'wall s':>15s} {'CPU s (all)':>15s} {'simulated':>9s}")
    print(f"  {'':22s} {'min':>7s} {'median':>7s} {'min':>7s} {'median':>7s} {'s':>9s}")
    with tempfile.TemporaryDirectory() as directory:
        scenario_dir = None if args.ft_rate_hz is None else scenarios_at_rate(
            directory, args.ft_rate_hz)
        for kind in ("quick",) if args.quick_only else ("quick", "full"):
            comparison = harness.compare(
                {name: reproduce(kind == "quick", replay, args.workers, scenario_dir)
                 for name, replay in (("no replays", False), ("replays", True))},
                args.rounds, warmup=False)
            print_runs(kind, comparison)


if __name__ == "__main__":
    main()
