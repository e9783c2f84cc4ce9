"""The ``vfdrake`` command: ``reproduce``, ``run SCENARIO``, ``sweep SWEEP`` (each a YAML file
or a built-in name), ``sensitivity``, ``hypotheses`` and ``studies``.

Exit codes, the same for every command:

- 0: success: every trial ran and ended with the controller armed.
- 1: an error, named in one line ``vfdrake <command>: error: <message>``: either bad input
  (an unreadable or invalid scenario / sweep file, a bad option value, an ``--out`` that is
  not a creatable, writable directory), found before anything runs, so nothing is written;
  or, after the run, some trial or variant failed (any exception inside a trial, SystemExit
  from pydrake included, or its worker process died twice: a trial whose worker dies is run
  again once, see ``vfdrake.experiments.executors``) or an output could not be written, the
  others' results written; or an internal error: one line ``vfdrake <command>: internal
  error: <error>; the traceback is in <log file>``. 1 takes precedence over 3 (the fault
  lines are still printed). A command that wrote nothing (a bad input, an unreachable
  ``--dask`` scheduler, an interrupted ``run``) leaves no ``--out`` folder it
  created.
- 2: a command-line usage error (argparse's: an unknown command or option, a missing
  argument), or no command; the usage is printed.
- 3: every trial ran, but some ended with the controller's fault latched (the robot was
  stopped, e.g. by a saturated F/T sensor); their results are written with the fault
  (``fault_code``, ``fault_name``, ``fault_time_s``), and one line per such trial
  ``vfdrake <command>: fault: trial <name> ended with the controller's fault latched:
  <NAME> (code <c>), logged from t = <t> s`` names it.
- 130: interrupted (Ctrl-C, SIGINT); the results that finished are kept (trials never
  started are listed as not started), and the worker processes are stopped.
- 143: terminated (SIGTERM): the same as Ctrl-C.
- A second Ctrl-C or SIGTERM while the command is ending kills the workers and exits at
  once, with 130 or 143 (the results already written are kept; each file is written
  atomically, so none is ever half-written).

Only the command line lives here: the work is in ``vfdrake.experiments`` (imported when a
command runs, so that ``vfdrake --help`` does not import pydrake).
"""

import argparse
import contextlib
import dataclasses
import functools
import json
import os
import pathlib
import sys

import vfdrake

EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_FAULT = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143
EXIT_CODES = """exit codes (every command):
  0    success
  1    an error, in one line: bad input (an unreadable or invalid scenario / sweep file,
       a bad option value, an --out that is not a writable directory: nothing is run),
       or some trial or variant failed (its worker process died twice: a dead worker's
       trial is run again once) / an output could not be written (the others' results
       written), or an internal error (one line naming a log of the traceback);
       takes precedence over 3
  2    usage: an unknown command or option, a missing argument, no command
  3    some trial ended with the controller's fault latched (the robot stopped); its
       results are written with the fault, and a line per such trial names it
  130  interrupted (Ctrl-C); the results that finished are kept, workers stopped
  143  terminated (SIGTERM): as Ctrl-C
  a second Ctrl-C / SIGTERM exits at once (130 / 143)"""


def _int_or_text(text):
    """argparse type of --seeds and --workers: the integer, or the text as typed when it is
    none, so that the command's own check names the option and its range in one line with
    exit 1 (a bad value, as ``--seeds 0`` is), not argparse's usage error (exit 2)."""
    try:
        return int(text)
    except ValueError:
        return text


WORKERS_HELP = "parallel local processes (1: in this process; default: 2)"


def _parser():
    parser = argparse.ArgumentParser(
        prog="vfdrake", epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Virtual fixtures with manual and autonomous error compensation, on Drake.",
    )
    parser.add_argument("--version", action="version", version=f"vfdrake {vfdrake.__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in (_add_reproduce, _add_run, _add_sweep, _add_sensitivity, _add_hypotheses,
                _add_studies):
        add(commands)
    _add_rehearse(commands)
    return parser


def _add_reproduce(commands):
    parser = commands.add_parser(
        "reproduce", help="run the paper's section 5 (k_d sweep, Tables I and II, figures)",
        description="Simulates the paper's section 5 on the PA10 station (the k_d sweep, "
                    "Tables I and II, the section 6 offset trials), every trial once per "
                    "seed; writes results.json, tables.md, claims.md, the figures and "
                    "(unless --quick) one Meshcat replay per trial of the first seed.")
    _add_trial_options(parser, "vfdrake-results", "short trials, 3 seeds",
                       "default: 10, --quick: 3")
    _add_replay_options(parser)
    parser.set_defaults(func=_reproduce)


def _add_replay_options(parser):
    """--replay / --no-replay of the commands whose trials write replays (reproduce,
    studies): ``args.replay`` None means "unless --quick"."""
    replay = parser.add_mutually_exclusive_group()
    replay.add_argument("--replay", dest="replay", action="store_true", default=None,
                        help="write a Meshcat replay HTML per trial (default unless --quick)")
    replay.add_argument("--no-replay", dest="replay", action="store_false",
                        help="write no replay (default with --quick)")


def _add_trial_options(parser, out, quick_help, seeds_default):
    """--out, --quick, --seeds, --workers and --dask of the commands that run the paper's
    trials over seeds (reproduce, sensitivity, hypotheses, studies)."""
    parser.add_argument("--out", metavar="DIR", default=out,
                        help="output directory (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help=quick_help)
    parser.add_argument("--seeds", type=_int_or_text, default=None, metavar="N",
                        help=f"seeds per trial ({seeds_default})")
    parser.add_argument("--workers", type=_int_or_text, default=None, metavar="N",
                        help=WORKERS_HELP)
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="address of a dask.distributed scheduler (default: local processes)")


def _trial_workers(args):
    """--workers, or 2 local processes when neither it nor --dask is given."""
    return 2 if args.workers is None and not args.dask else args.workers


def _add_run(commands):
    parser = commands.add_parser(
        "run", help="run one scenario (a YAML file or a built-in name)",
        description="Simulates one scenario on its station and prints its metrics (eq. 19); "
                    "SCENARIO is a YAML file or the name of a built-in one "
                    "(vfdrake run translational; the built-in ones are the files of "
                    "models/scenarios/, shipped with the package).")
    parser.add_argument("scenario", metavar="SCENARIO",
                        help="scenario YAML file, or a built-in name: translational, "
                             "rotational, kd_sweep, offset, test_arm7_translational, ...")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="also write metrics.json and a replay here")
    parser.add_argument("--meshcat", action="store_true",
                        help="show the run live in Meshcat at real-time rate (prints the URL), "
                             "then keep serving it until Enter or Ctrl-C (in a terminal); "
                             "--out then gets metrics.json only, no replay")
    parser.add_argument("--interactive", action="store_true",
                        help="with --meshcat: be the surgeon, moving the hand target with keys, "
                             "sliders or a gamepad and switching the compensation and its gains "
                             "live (the guide 'Be the surgeon'), until Stop (Esc); --out then "
                             "gets metrics.json and the session's replay")
    parser.add_argument("--hardware", action="store_true",
                        help="run on the real arm and sensor of the scenario's hardware: "
                             "section (the guide 'On a real robot'), in real time; held until "
                             "armed")
    parser.add_argument("--armed", action="store_true",
                        help="with --hardware: arm by itself once the sensor's bias is taken "
                             "(otherwise nothing moves until armed: with --meshcat, its Arm "
                             "button or the R key)")
    parser.add_argument("--keep-gc", action="store_true",
                        help="with --hardware: leave Python's garbage collector on in the "
                             "real-time loop")
    parser.set_defaults(func=_run)


def _add_sweep(commands):
    parser = commands.add_parser(
        "sweep", help="run scenario variants (seeds, gains, noise) in parallel",
        description="Runs every variant of a sweep YAML file on local processes or a Dask "
                    "cluster; writes results.json, results.md and plots.")
    parser.add_argument("sweep_file", metavar="SWEEP",
                        help="sweep YAML file, or a built-in name (smoke, kd_noise, kv_noise)")
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="address of a dask.distributed scheduler (default: local processes)")
    parser.add_argument("--out", metavar="DIR", default="sweep_results",
                        help="output directory (default: %(default)s)")
    parser.add_argument("--workers", metavar="N", type=_int_or_text, default=None,
                        help=WORKERS_HELP)
    parser.set_defaults(func=_sweep)


def _add_sensitivity(commands):
    parser = commands.add_parser(
        "sensitivity", help="the paper's claims across the estimated parameters' ranges",
        description="Runs the paper's trials with each estimated parameter at the low and "
                    "high end of its plausible range; writes sensitivity.md, sensitivity.json "
                    "and one tornado figure per claim.")
    _add_trial_options(parser, "vfdrake-sensitivity", "the quick protocols' trials",
                       "default: 1")
    parser.add_argument("--only", metavar="KEY,...", default=None,
                        help="vary only these estimates (default: every one)")
    parser.format_help = functools.partial(_help_with_estimates, parser, parser.format_help)
    parser.set_defaults(func=_sensitivity)


def _help_with_estimates(parser, format_help):
    """``sensitivity --help`` with --only's keys (imported only then: they need pydrake)."""
    from vfdrake.experiments.sensitivity import ESTIMATES_BY_KEY

    only = next(action for action in parser._actions if action.dest == "only")
    only.help = ("vary only these estimates (default: every one); the keys: "
                 + ", ".join(ESTIMATES_BY_KEY))
    return format_help()


def _sensitivity(args):
    from vfdrake.experiments.sensitivity import SensitivityFailed, format_report, sensitivity

    workers = _trial_workers(args)
    only = args.only.split(",") if args.only else None
    try:
        report = sensitivity(args.out, quick=args.quick, seeds=args.seeds, workers=workers,
                             dask_address=args.dask, only=only)
    except SensitivityFailed as failure:
        _fault_lines("sensitivity", failure.report["meta"]["latched"])
        raise _Exit(EXIT_ERROR, f"error: {failure}") from None
    print(format_report(report))
    print(f"results in {pathlib.Path(args.out).resolve()}")
    return _fault_lines("sensitivity", report["meta"]["latched"])


def _add_hypotheses(commands):
    parser = commands.add_parser(
        "hypotheses", help="explanations of the uncompensated error against Tables I and II",
        description="Runs Tables I and II's paper rows under each hypothesis for the "
                    "uncompensated error (servo leak, kinematic model error, pure PI); writes "
                    "hypotheses.md and hypotheses.json.")
    _add_trial_options(parser, "vfdrake-hypotheses", "the quick protocols' trials",
                       "default: 3")
    parser.set_defaults(func=_hypotheses)


def _hypotheses(args):
    from vfdrake.experiments.hypotheses import format_report, hypotheses

    workers = _trial_workers(args)
    try:
        report = hypotheses(args.out, quick=args.quick, seeds=args.seeds, workers=workers,
                            dask_address=args.dask)
    except RuntimeError as failure:  # some trials failed
        raise _Exit(EXIT_ERROR, f"error: {failure}") from None
    print(format_report(report))
    print(f"results in {pathlib.Path(args.out).resolve()}")
    return _fault_lines("hypotheses", report["meta"]["latched"])


def _add_studies(commands):
    parser = commands.add_parser(
        "studies", help="beyond the paper: curved path, graded guidance, hybrid threshold, region",
        description="Runs the studies beyond the paper (a curved-path fixture, the c_V sweep, "
                    "the hybrid threshold sweep, a cone region) over seeds; writes "
                    "results.json, tables.md, claims.md, figures and replays.")
    _add_trial_options(parser, "vfdrake-studies", "short trials, 2 seeds",
                       "default: 10, --quick: 2")
    _add_replay_options(parser)
    parser.set_defaults(func=_studies)


def _studies(args):
    from vfdrake.experiments.studies import format_tables, studies

    return _trial_command("studies", studies, format_tables, args)


class _Exit(Exception):
    """Ends a command with ``code``, printing ``vfdrake <command>: <message>`` to stderr
    (a command that ends otherwise returns its code: 0, or 3 when a trial ended latched)."""

    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


class _Interrupted(_Exit):
    """Ends an interrupted command: ``vfdrake <command>: interrupted<detail>`` ("terminated
    (SIGTERM)" after SIGTERM), exit code 130 or 143."""

    def __init__(self, detail=""):
        super().__init__(EXIT_INTERRUPTED, detail)


def _fault_lines(command, latched):
    """Prints one line per latched trial (``latched``: name -> fault fields); returns
    EXIT_FAULT if there was any, else EXIT_OK."""
    from vfdrake.experiments.runner import describe_fault

    for name, fields in latched.items():
        _report(command, EXIT_FAULT, f"fault: {describe_fault(name, fields)}")
    return EXIT_FAULT if latched else EXIT_OK


def _reproduce(args):
    from vfdrake.experiments.report import format_tables
    from vfdrake.experiments.reproduce import reproduce

    return _trial_command("reproduce", reproduce, format_tables, args)


def _trial_command(command, run, format_tables, args):
    """Runs ``run(out, quick=, replay=, seeds=, workers=, dask_address=)`` (reproduce,
    studies) with the shared trial options, prints its tables, and returns the exit code."""
    from vfdrake.experiments.reproduce import ReproductionFailed

    replay = not args.quick if args.replay is None else args.replay
    try:
        results = run(args.out, quick=args.quick, replay=replay, seeds=args.seeds,
                      workers=_trial_workers(args), dask_address=args.dask)
    except ReproductionFailed as failure:
        _fault_lines(command, failure.results["meta"]["latched"])
        raise _Exit(EXIT_ERROR, f"error: {failure}") from None
    except KeyboardInterrupt:
        raise _Interrupted(f"; the trials that finished are in "
                           f"{pathlib.Path(args.out) / 'results.json'}") from None
    print(format_tables(results))
    print(f"results in {pathlib.Path(args.out).resolve()}")
    return _fault_lines(command, results["meta"]["latched"])


def _run(args):
    from vfdrake.experiments import interactive, runner
    from vfdrake.files import prepare_output_dir, safe_file_name, write_atomically
    from vfdrake.sim.scenario import LoadScenario

    if args.interactive and not args.meshcat:
        raise _Exit(EXIT_USAGE, "error: --interactive needs --meshcat (the session is shown "
                                "and driven in Meshcat)")
    from vfdrake.resources import SCENARIO_DIR, resolve_builtin

    scenario = LoadScenario(resolve_builtin(args.scenario, SCENARIO_DIR))
    if args.hardware:
        return _run_hardware(args, scenario)
    if args.interactive:
        interactive.check_scenario(scenario)
    out = prepare_output_dir(args.out) if args.out else None
    recorded = args.interactive or not args.meshcat
    replay = out / f"{safe_file_name(scenario.name)}.html" if out and recorded else None
    try:
        if args.interactive:  # drawn live and recorded
            trial = interactive.run_interactive(scenario, replay_path=replay)
        elif args.meshcat:  # drawn live: no replay (recording one would stop the live view)
            from pydrake.geometry import Meshcat

            meshcat = Meshcat()
            trial = runner.run_live(scenario, meshcat)
        else:
            trial = runner.simulate(scenario, replay_path=replay)
    except KeyboardInterrupt:
        raise
    except BaseException as error:  # noqa: BLE001 - the trial failed (SystemExit too): exit 1
        raise _Exit(EXIT_ERROR, f"error: trial {scenario.name} failed: "
                                 f"{runner.error_line(error)}") from None
    text = json.dumps({k: (v if v != float("inf") else None) for k, v in trial.metrics.items()},
                      indent=2)
    print(text)
    if out:
        write_atomically(out / "metrics.json", text)
    code = _fault_lines("run", {trial.name: trial.fault_fields()} if trial.latched else {})
    if args.meshcat and not args.interactive:
        _keep_serving(meshcat)
    return code


def _keep_serving(meshcat, stdin=None):
    """After a live run, keeps Meshcat serving its final scene until Enter or Ctrl-C, saying
    so on stderr; returns at once when stdin is not a terminal (a script, a test)."""
    stdin = sys.stdin if stdin is None else stdin
    if not stdin.isatty():
        return
    print(f"Meshcat still shows the run at {meshcat.web_url()}; press Enter or Ctrl-C to quit",
          file=sys.stderr, flush=True)
    try:
        stdin.readline()
    except KeyboardInterrupt:
        pass


def _run_hardware(args, scenario):
    """``run --hardware``: one session on the scenario's real arm and sensor (held on every
    exit path; metrics.json and the replay written as for a simulated run)."""
    from vfdrake.experiments.hardware_session import (
        HardwareStartupError,
        run_session,
        write_session,
    )
    from vfdrake.experiments.runner import error_line
    from vfdrake.files import prepare_output_dir

    if args.interactive:
        raise _Exit(EXIT_USAGE, "error: --hardware runs without --interactive (your hand is "
                                "the surgeon's)")
    scenario.hardware.require_arm_driver()
    out = prepare_output_dir(args.out) if args.out else None
    arm_request = _meshcat_arm_button() if args.meshcat else None
    try:
        result = run_session(scenario, armed=args.armed, arm_request=arm_request,
                             disable_gc=not args.keep_gc)
    except HardwareStartupError as error:
        raise _Exit(EXIT_ERROR, f"error: {error}") from None
    except KeyboardInterrupt:
        raise
    except BaseException as error:  # noqa: BLE001 - the session failed: held, exit 1
        raise _Exit(EXIT_ERROR, f"error: session {scenario.name} failed: "
                                 f"{error_line(error)}") from None
    text = write_session(result, out)
    print(text)
    if isinstance(result.interrupted, KeyboardInterrupt):
        raise result.interrupted
    if result.interrupted is not None:
        raise _Exit(EXIT_ERROR, f"error: session {scenario.name} failed (the arm held, "
                                 f"metrics written): {error_line(result.interrupted)}")
    return _fault_lines("run", {result.name: result.fault_fields()} if result.latched else {})


def _meshcat_arm_button():
    """``run --hardware --meshcat``: a Meshcat (its URL printed) with an "Arm" button (or
    the R key); returns the session's arm request (true once clicked)."""
    from pydrake.geometry import Meshcat

    meshcat = Meshcat()
    meshcat.AddButton("Arm (R)", "KeyR")
    print(f"Meshcat: {meshcat.web_url()} (held until you press Arm or R)", flush=True)
    return lambda: meshcat.GetButtonClicks("Arm (R)") > 0


def _add_rehearse(commands):
    parser = commands.add_parser(
        "rehearse", help="play a scenario's robot side (arm, Net F/T, surgeon) on 127.0.0.1",
        description="Simulates the scenario's arm behind its LCM driver, the mini45 as a Net "
                    "F/T and the surgeon, on the scenario's hardware: bus and sensor address "
                    "(loopback), for `vfdrake run SCENARIO --hardware` in another process.")
    parser.add_argument("scenario", help="scenario YAML (or a built-in name) with a hardware: "
                                         "section")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="seconds after the controller connects (default: the "
                             "scenario's duration + 1)")
    parser.add_argument("--fault", action="append", default=[], metavar="KIND:START[:DUR[:V]]",
                        help="inject a fault (repeatable): robot status late (V s) or "
                             "missing; F/T records drop (share V), delay (V s), freeze, "
                             "status (word V), saturate")
    parser.set_defaults(func=_rehearse)


def _rehearse(args):
    from vfdrake.hardware.rehearsal import StatusFault, parse_fault, rehearse
    from vfdrake.resources import SCENARIO_DIR, resolve_builtin
    from vfdrake.sim.scenario import LoadScenario

    scenario = LoadScenario(resolve_builtin(args.scenario, SCENARIO_DIR))
    scenario.hardware.require_arm_driver()
    faults = [parse_fault(text) for text in args.fault]
    status_faults = [fault for fault in faults if isinstance(fault, StatusFault)]
    ft_faults = [fault for fault in faults if not isinstance(fault, StatusFault)]
    try:
        result = rehearse(scenario, args.duration, status_faults, ft_faults)
    except RuntimeError as error:
        raise _Exit(EXIT_ERROR, f"error: {error}") from None
    print(json.dumps(dataclasses.asdict(result)))
    return EXIT_OK


def _sweep(args):
    from vfdrake.experiments import sweep
    from vfdrake.experiments.executors import WorkerDeaths, check_executor_options, make_executor
    from vfdrake.experiments.report import sweep_table
    from vfdrake.files import prepare_output_dir
    from vfdrake.resources import SWEEP_DIR, resolve_builtin

    sweep_path = resolve_builtin(args.sweep_file, SWEEP_DIR)
    config = sweep.load_sweep(sweep_path)
    try:
        variants = sweep.prepare_variants(config)
    except ValueError as error:  # a grid, options or fixed key the scenario lacks
        raise ValueError(f"{sweep_path}: {error}") from None
    workers = _trial_workers(args)
    check_executor_options(args.dask, workers)
    out = prepare_output_dir(args.out)  # before any variant runs
    rows, deaths = None, WorkerDeaths()
    try:
        with make_executor(args.dask, workers) as executor:
            try:
                rows = sweep.run_sweep(config, executor, variants=variants, deaths=deaths,
                                       progress=lambda line: print(line, file=sys.stderr))
            except sweep.SweepInterrupted as interrupt:  # saved before the workers stop
                rows = interrupt.rows
                sweep.write_results(config, rows, out, plots=False,
                                    worker_deaths=deaths.record())
                raise
    except KeyboardInterrupt:  # in the sweep, or while its workers were stopping
        if rows is None:
            raise
        sweep.write_results(config, rows, out, worker_deaths=deaths.record())
        raise _Interrupted(f"; the variants that finished are in "
                           f"{out / 'results.json'}") from None
    paths = sweep.write_results(config, rows, out, worker_deaths=deaths.record())
    print(sweep_table(rows, sweep.table_columns(config, rows)))
    print("wrote " + ", ".join(str(p) for p in paths))
    latched = {row["variant"]: row for row in rows if row.get("fault_code")}
    failed = [row for row in rows if row["status"] != "ok"]
    code = _fault_lines("sweep", latched)
    if failed:
        raise _Exit(EXIT_ERROR, f"error: {len(failed)} of {len(rows)} variants failed "
                                 f"(first: {failed[0]['variant']}: {failed[0]['error']}); "
                                 f"every row is in {paths[0]}")
    return code


def main(argv=None) -> int:
    """Entry point of the ``vfdrake`` console script; returns the exit code (see the
    module docstring)."""
    parser = _parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # an option the command does not have: its own usage, not the top-level one
        commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        (commands.choices.get(args.command) or parser).error(
            f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    from vfdrake.experiments.executors import handle_interrupts
    from vfdrake.files import OutputError

    new_out = _new_out_folder(args)
    with handle_interrupts() as interrupts:
        try:
            return args.func(args) or EXIT_OK
        except _Interrupted as end:
            return _report(args.command, interrupts.exit_code,
                           _interrupted(interrupts) + str(end))
        except _Exit as end:
            return _report(args.command, end.code, str(end))
        except OutputError as error:  # an output that could not be written, after the run
            return _report(args.command, EXIT_ERROR, f"error: {error}")
        except (ValueError, OSError) as error:  # a bad file or option, found before any run
            return _report(args.command, EXIT_ERROR, f"error: {error}")
        except KeyboardInterrupt:
            return _report(args.command, interrupts.exit_code, _interrupted(interrupts))
        except Exception as error:  # noqa: BLE001 - a bug: one line, the traceback in a log
            return _report(args.command, EXIT_ERROR, _internal_error(args.command, error))
        finally:
            _remove_empty_folders(new_out)


def _new_out_folder(args):
    """The command's ``--out`` folder if it does not exist yet (else None)."""
    out = getattr(args, "out", None)
    return None if out is None or os.path.lexists(out) else pathlib.Path(out)


def _remove_empty_folders(folder):
    """Removes ``folder`` (made by this run) if the run wrote nothing into it, and its empty
    subfolders (e.g. an unused ``replays``)."""
    if folder is None or not folder.is_dir():
        return
    for path, _, _ in os.walk(folder, topdown=False):
        with contextlib.suppress(OSError):  # not empty
            os.rmdir(path)


def _internal_error(command, error):
    """The line of an unexpected exception; its traceback goes to a log file, named."""
    import tempfile
    import traceback

    line = " ".join(f"internal error: {type(error).__name__}: {error}".split())
    try:
        with tempfile.NamedTemporaryFile("w", prefix=f"vfdrake-{command}-", suffix=".log",
                                         delete=False) as log:
            log.write(traceback.format_exc())
    except OSError as log_error:
        return f"{line} (no traceback log: {log_error})"
    return f"{line}; the traceback is in {log.name}"


def _interrupted(interrupts):
    return "terminated (SIGTERM)" if interrupts.exit_code == EXIT_TERMINATED else "interrupted"


def _report(command, code, message):
    """Prints ``vfdrake <command>: <message>`` as one line to stderr (after a line break
    when interrupted, which ends a progress bar's line); returns ``code``."""
    start = "\n" if code in (EXIT_INTERRUPTED, EXIT_TERMINATED) else ""
    print(f"{start}vfdrake {command}: {' '.join(message.split())}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
