"""The ``vfdrake`` command: ``reproduce``, ``run SCENARIO.yaml`` and ``sweep SWEEP.yaml``.

Exit codes, the same for every command:

- 0: success.
- 1: the run completed but some trial or variant failed; the others' results are written
  and a line ``vfdrake <command>: error: <message>`` names the failure.
- 2: bad input (usage, an unreadable or invalid scenario / sweep file, a bad option value);
  nothing is run, and the message is one line ``vfdrake <command>: error: <message>``
  (argparse's usage errors add the usage line before it).
- 130: interrupted (Ctrl-C); the results that finished are kept.

Only the command line lives here: the work is in ``vfdrake.experiments`` (imported when a
command runs, so that ``vfdrake --help`` does not import pydrake).
"""

import argparse
import json
import pathlib
import sys

import vfdrake

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_CODES = """exit codes (every command):
  0    success
  1    the run completed but some trial or variant failed (the others' results written)
  2    bad input: usage, an unreadable or invalid scenario / sweep file, a bad option value
  130  interrupted (Ctrl-C); the results that finished are kept"""


def _parser():
    parser = argparse.ArgumentParser(
        prog="vfdrake", epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Virtual fixtures with manual and autonomous error compensation, on Drake.",
    )
    parser.add_argument("--version", action="version", version=f"vfdrake {vfdrake.__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in (_add_reproduce, _add_run, _add_sweep):
        add(commands)
    return parser


def _add_reproduce(commands):
    parser = commands.add_parser(
        "reproduce", help="run the paper's section 5 (k_d sweep, Tables I and II, figures)")
    parser.add_argument("--out", default="vfdrake-results", help="output directory")
    parser.add_argument("--quick", action="store_true", help="short trials (< 30 s)")
    parser.add_argument("--workers", type=int, default=2,
                        help="parallel processes (1: in this process; default: %(default)s)")
    replay = parser.add_mutually_exclusive_group()
    replay.add_argument("--replay", dest="replay", action="store_true", default=None,
                        help="write a Meshcat replay HTML per trial (default unless --quick)")
    replay.add_argument("--no-replay", dest="replay", action="store_false")
    parser.set_defaults(func=_reproduce)


def _add_run(commands):
    parser = commands.add_parser("run", help="run one scenario YAML file")
    parser.add_argument("scenario", help="scenario YAML (see models/scenarios/)")
    parser.add_argument("--out", default=None, help="also write metrics.json and a replay here")
    parser.add_argument("--meshcat", action="store_true",
                        help="show the run live in Meshcat at real-time rate (prints the URL); "
                             "--out then gets metrics.json only, no replay")
    parser.set_defaults(func=_run)


def _add_sweep(commands):
    parser = commands.add_parser(
        "sweep", help="run scenario variants (seeds, gains, noise) in parallel",
        description="Runs every variant of a sweep YAML file on local processes or a Dask "
                    "cluster; writes results.json, results.md and plots.")
    parser.add_argument("sweep_file", metavar="SWEEP.yaml", help="the sweep configuration")
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="address of a dask.distributed scheduler (default: local processes)")
    parser.add_argument("--out", metavar="DIR", default="sweep_results",
                        help="output directory (default: %(default)s)")
    parser.add_argument("--workers", metavar="N", type=int, default=None,
                        help="number of local worker processes (1: in this process; "
                             "default: one per CPU)")
    parser.set_defaults(func=_sweep)


class _Exit(Exception):
    """Ends a command with ``code``, printing ``vfdrake <command>: <message>`` to stderr."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def _reproduce(args):
    from vfdrake.experiments.report import format_tables
    from vfdrake.experiments.reproduce import ReproductionFailed, reproduce

    replay = not args.quick if args.replay is None else args.replay
    try:
        results = reproduce(args.out, quick=args.quick, workers=args.workers, replay=replay)
    except ReproductionFailed as failure:
        raise _Exit(EXIT_FAILED, f"error: {failure}") from None
    except KeyboardInterrupt:
        raise _Exit(EXIT_INTERRUPTED, f"interrupted; the trials that finished are in "
                                      f"{pathlib.Path(args.out) / 'results.json'}") from None
    print(format_tables(results))
    print(f"results in {pathlib.Path(args.out).resolve()}")


def _run(args):
    from vfdrake.experiments import runner
    from vfdrake.sim.scenario import LoadScenario

    scenario = LoadScenario(args.scenario)
    out = pathlib.Path(args.out) if args.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    replay = out / f"{scenario.name}.html" if out and not args.meshcat else None
    try:
        if args.meshcat:  # drawn live: no replay (recording one would stop the live view)
            trial = runner.run_live(scenario)
        else:
            trial = runner.simulate(scenario, replay_path=replay)
    except Exception as error:  # noqa: BLE001 - the trial failed: one line, exit 1
        raise _Exit(EXIT_FAILED, f"error: trial {scenario.name} failed: "
                                 f"{type(error).__name__}: {error}") from None
    text = json.dumps({k: (v if v != float("inf") else None) for k, v in trial.metrics.items()},
                      indent=2)
    print(text)
    if out:
        (out / "metrics.json").write_text(text)


def _sweep(args):
    from vfdrake.experiments import sweep
    from vfdrake.experiments.executors import make_executor
    from vfdrake.experiments.report import sweep_table

    config = sweep.load_sweep(args.sweep_file)
    try:
        with make_executor(args.dask, args.workers) as executor:
            rows = sweep.run_sweep(config, executor,
                                   progress=lambda line: print(line, file=sys.stderr))
    except sweep.SweepInterrupted as interrupt:
        sweep.write_results(config, interrupt.rows, args.out)
        raise _Exit(EXIT_INTERRUPTED, f"interrupted; the variants that finished are in "
                                      f"{pathlib.Path(args.out) / 'results.json'}") from None
    paths = sweep.write_results(config, rows, args.out)
    print(sweep_table(rows, sweep.table_columns(config, rows)))
    print("wrote " + ", ".join(str(p) for p in paths))
    failed = [row for row in rows if row["status"] != "ok"]
    if failed:
        raise _Exit(EXIT_FAILED, f"error: {len(failed)} of {len(rows)} variants failed "
                                 f"(first: {failed[0]['variant']}: {failed[0]['error']}); "
                                 f"every row is in {paths[0]}")


def main(argv=None) -> int:
    """Entry point of the ``vfdrake`` console script; returns the exit code (see the
    module docstring)."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        args.func(args)
    except _Exit as end:
        return _report(args.command, end.code, str(end))
    except (ValueError, OSError) as error:  # a bad file or option, found before any run
        return _report(args.command, EXIT_BAD_INPUT, f"error: {error}")
    except KeyboardInterrupt:
        return _report(args.command, EXIT_INTERRUPTED, "interrupted")
    return EXIT_OK


def _report(command, code, message):
    """Prints ``vfdrake <command>: <message>`` as one line to stderr (after a line break
    when interrupted, which ends a progress bar's line); returns ``code``."""
    start = "\n" if code == EXIT_INTERRUPTED else ""
    print(f"{start}vfdrake {command}: {' '.join(message.split())}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
