"""Wall time of `vfdrake reproduce --quick` and of the full `vfdrake reproduce` (prints it).

    /work/venv/bin/python benchmarks/bench_reproduce.py [--full] [--workers N]

Budgets (issue 5): quick < 30 s, full < 2 min, on the 2-core development machine. This is a
benchmark, not a test: it prints figures and never fails on time.
"""

import argparse
import subprocess
import sys
import tempfile
import time


def measure(quick, workers):
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "vfdrake.cli", "reproduce", "--out", out,
                   "--workers", str(workers)] + (["--quick"] if quick else [])
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also time the full reproduction")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    runs = [("reproduce --quick", True, 30.0)] + ([("reproduce", False, 120.0)] if args.full else [])
    for label, quick, budget in runs:
        seconds = measure(quick, args.workers)
        print(f"vfdrake {label:<18} {seconds:6.1f} s wall (budget {budget:.0f} s, "
              f"{args.workers} workers): {'OK' if seconds < budget else 'OVER BUDGET'}")


if __name__ == "__main__":
    main()
