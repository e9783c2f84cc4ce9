"""Wall time of `vfdrake reproduce --quick` and of the full `vfdrake reproduce` (prints it).

    /work/venv/bin/python benchmarks/bench_reproduce.py [--full] [--workers N] [--ft-rate-hz F]

Budgets (issue 5): quick < 30 s, full < 2 min, on the 2-core development machine; the load
average and the CPU time (all processes) are printed beside each figure, since other work
on the machine slows the runs.
``--ft-rate-hz`` runs the protocols with the mini45 sampled at F Hz instead of the
scenarios' rate (e.g. 1538, the servo's rate), on copies of models/scenarios. This is a
benchmark, not a test: it prints figures and never fails on time.
"""

import argparse
import os
import pathlib
import re
import resource
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parent.parent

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
    for source in (REPO / "models" / "scenarios").glob("*.yaml"):
        text = re.sub(r"^sensor:.*\n", "", source.read_text(), flags=re.MULTILINE)
        text += f"sensor: {{ sample_period: {1.0 / rate_hz!r} }}\n"
        (pathlib.Path(directory) / source.name).write_text(text)
    return pathlib.Path(directory)


def measure(quick, workers, scenario_dir=None):
    """Returns (wall seconds, CPU seconds of the run and its worker processes)."""
    with tempfile.TemporaryDirectory() as out:
        arguments = ["reproduce", "--out", out, "--workers", str(workers)] + (
            ["--quick"] if quick else [])
        command = ([sys.executable, "-m", "vfdrake.cli"] if scenario_dir is None else
                   [sys.executable, "-c", _CLI_WITH_SCENARIO_DIR, str(scenario_dir)]) + arguments
        cpu_start, start = _children_cpu_seconds(), time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - start, _children_cpu_seconds() - cpu_start


def _children_cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also time the full reproduction")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--ft-rate-hz", type=float, default=None,
                        help="mini45 sample rate (Hz) instead of the scenarios' own")
    args = parser.parse_args()
    runs = [("reproduce --quick", True, 30.0)]
    if args.full:
        runs.append(("reproduce", False, 120.0))
    rate = "scenarios' F/T rate" if args.ft_rate_hz is None else f"F/T at {args.ft_rate_hz:g} Hz"
    with tempfile.TemporaryDirectory() as directory:
        scenario_dir = None if args.ft_rate_hz is None else scenarios_at_rate(
            directory, args.ft_rate_hz)
        for label, quick, budget in runs:
            load_before = os.getloadavg()[0]
            seconds, cpu_seconds = measure(quick, args.workers, scenario_dir)
            print(f"vfdrake {label:<18} {seconds:6.1f} s wall, {cpu_seconds:6.1f} s CPU "
                  f"(budget {budget:.0f} s wall, "
                  f"{args.workers} workers, {rate}, load average {load_before:.2f} before / "
                  f"{os.getloadavg()[0]:.2f} after): "
                  f"{'OK' if seconds < budget else 'OVER BUDGET'}")


if __name__ == "__main__":
    main()
