"""The ``vfdrake`` command: ``reproduce``, ``run SCENARIO.yaml`` and ``sweep SWEEP.yaml``."""

import argparse
import json
import pathlib
import sys

import vfdrake
from vfdrake.experiments.sweep import add_sweep_command


def _parser():
    parser = argparse.ArgumentParser(
        prog="vfdrake",
        description="Virtual fixtures with manual and autonomous error compensation, on Drake.",
    )
    parser.add_argument("--version", action="version", version=f"vfdrake {vfdrake.__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    reproduce = commands.add_parser(
        "reproduce", help="run the paper's section 5 (k_d sweep, Tables I and II, figures)")
    reproduce.add_argument("--out", default="vfdrake-results", help="output directory")
    reproduce.add_argument("--quick", action="store_true", help="short trials (< 30 s)")
    reproduce.add_argument("--workers", type=int, default=2, help="parallel processes")
    replay = reproduce.add_mutually_exclusive_group()
    replay.add_argument("--replay", dest="replay", action="store_true", default=None,
                        help="write a Meshcat replay HTML per trial (default unless --quick)")
    replay.add_argument("--no-replay", dest="replay", action="store_false")
    reproduce.set_defaults(func=_reproduce)
    run = commands.add_parser("run", help="run one scenario YAML file")
    run.add_argument("scenario", help="scenario YAML (see models/scenarios/)")
    run.add_argument("--out", default=None, help="also write metrics.json and a replay here")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat at real-time rate (prints the URL); "
                          "--out then gets metrics.json only, no replay")
    run.set_defaults(func=_run)
    add_sweep_command(commands)
    return parser


def _reproduce(args):
    from vfdrake.experiments import runner as experiments
    if args.workers < 1:
        raise ValueError(f"--workers: expected an integer >= 1, got {args.workers}")
    replay = not args.quick if args.replay is None else args.replay
    try:
        results = experiments.reproduce(args.out, quick=args.quick, workers=args.workers,
                                        replay=replay)
    except experiments.ReproductionFailed as failure:
        print(f"vfdrake reproduce: error: {failure}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"\nvfdrake reproduce: interrupted; the trials that finished are in "
              f"{pathlib.Path(args.out) / 'results.json'}", file=sys.stderr)
        return 130
    print(experiments.format_tables(results))
    print(f"results in {pathlib.Path(args.out).resolve()}")


def _run(args):
    from vfdrake.experiments import runner as experiments
    scenario = experiments.load_scenario(args.scenario)
    out = pathlib.Path(args.out) if args.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    if args.meshcat:  # drawn live: no replay (recording one would stop the live view)
        from vfdrake.visualization.scene import run_live
        trial = run_live(scenario)
    else:
        replay = out / f"{scenario.name}.html" if out else None
        trial = experiments.simulate(scenario, replay_path=replay)
    text = json.dumps({k: (v if v != float("inf") else None) for k, v in trial.metrics.items()},
                      indent=2)
    print(text)
    if out:
        (out / "metrics.json").write_text(text)


def main(argv=None):
    """Entry point of the ``vfdrake`` console script; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.func(args) or 0
    except (ValueError, TypeError, OSError) as error:
        print(f"vfdrake {args.command}: error: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
