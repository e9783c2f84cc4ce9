"""The paper's section 5, end to end: every protocol trial (``vfdrake.experiments.protocols``)
simulated, then results.json, tables.md (``report``) and the figures (``figures``).

Every number comes from a simulation of the station (``vfdrake.experiments.runner.simulate``);
the paper's values are only printed beside them.
"""

import contextlib
import json
import math
import platform
import sys
import time

import numpy as np

import vfdrake
from vfdrake.experiments import figures, report, runner
from vfdrake.experiments.executors import as_finished, check_executor_options, make_executor
from vfdrake.experiments.protocols import protocol_scenarios
from vfdrake.files import prepare_output_dir, safe_file_name, write_atomically


class ReproductionFailed(Exception):
    """Some trials of ``reproduce`` failed; the others' results are in results.json, and in
    ``results`` (the results dict)."""

    def __init__(self, message, results):
        super().__init__(message)
        self.results = results


def reproduce(out_dir, quick: bool = False, workers: int | None = 2, replay: bool = True,
              progress=None) -> dict:
    """Runs every trial, writes results.json, tables.md and the figures to ``out_dir``.

    results.json is rewritten (atomically) as each trial finishes, so the finished trials'
    results stay on disk if a later one fails or the run is interrupted. Each row carries
    the trial's fault fields (``runner.FAULT_FIELDS``); ``meta`` says which trials
    ``failed`` (name -> error), which ended ``latched`` (name -> fault fields: their rows are
    real results of a run the controller stopped), which are ``not_finished`` (started, then
    interrupted), which are ``not_started`` (never started: interrupted before), and
    whether it is ``complete`` (every trial finished).

    Args:
        out_dir: output directory (created, and checked writable before any trial runs).
        quick: shorter trials (see protocols.QUICK_TIME_SCALE) and a 3-value k_d sweep.
        workers: parallel worker processes (1 runs in this process; None one per CPU).
        replay: write a Meshcat replay HTML per trial into ``out_dir/replays``.
        progress: callable(done, total, label) after each trial; None prints a bar to stderr.

    Returns:
        the results dict (DESIGN's results.json schema).

    Raises:
        ValueError: ``workers`` < 1, or ``out_dir`` not a writable directory (before
            anything runs).
        ReproductionFailed: one or more trials raised (SystemExit included; the others
            still ran); its message is one line naming them.
        vfdrake.files.OutputError: an output file could not be written.
        KeyboardInterrupt: passes through once results.json holds what finished (and the
            worker processes are stopped).
    """
    check_executor_options(workers=workers)
    progress = progress or _print_progress
    trials = protocol_scenarios(quick)
    out_dir = prepare_output_dir(out_dir)
    jobs = _jobs(trials, out_dir, replay)
    outcomes, failed, started = {}, {}, set()
    start = time.perf_counter()

    def write_results():
        results = _results(trials, outcomes, failed, started, quick,
                           time.perf_counter() - start)
        write_atomically(out_dir / "results.json",
                         json.dumps(results, indent=2, default=_json_default))
        return results

    with make_executor(workers=workers) as executor:
        try:
            with contextlib.closing(
                    as_finished(executor, _simulate, jobs, started)) as finished:
                for done, (i, future) in enumerate(finished, start=1):
                    error = future.exception()
                    if isinstance(error, KeyboardInterrupt):  # a worker was interrupted
                        raise error
                    if error is None:
                        outcomes[i] = future.result()
                    else:
                        failed[trials[i][2].name] = runner.error_line(error)
                    write_results()
                    progress(done, len(trials), trials[i][2].name)
        finally:  # also on KeyboardInterrupt, before the workers are stopped: keep what finished
            results = write_results()
    write_atomically(out_dir / "tables.md", report.format_tables(results))
    if failed:
        first = next(iter(failed.items()))
        raise ReproductionFailed(
            f"{len(failed)} of {len(trials)} trials failed (first: {first[0]}: {first[1]}); "
            f"the {len(outcomes)} finished and every error are in {out_dir / 'results.json'}",
            results)
    figures.write_reproduction_figures(
        out_dir, {trials[i][:2]: outcome for i, outcome in outcomes.items()})
    return results


def _jobs(trials, out_dir, replay):
    """Each trial's (scenario, replay path or None); creates ``out_dir/replays`` (checked
    writable) when ``replay``."""
    if not replay:
        return [(scenario, None) for _, _, scenario in trials]
    replay_dir = prepare_output_dir(out_dir / "replays", "--out (its replays folder)")
    return [(scenario, str(replay_dir / f"{safe_file_name(scenario.name)}.html"))
            for _, _, scenario in trials]


def _simulate(scenario, replay_path):
    """One trial (in a worker): ``runner.simulate``, looked up when called."""
    return runner.simulate(scenario, replay_path=replay_path)


def _print_progress(done, total, label):
    width = 30
    filled = round(width * done / total)
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<28}",
          end="\n" if done == total else "", file=sys.stderr, flush=True)


def _results(trials, outcomes, failed, started, quick, wall_seconds):
    """The results.json dict of the finished trials (``outcomes``: index -> TrialResult),
    the ``failed`` ones (name -> error text) and the ``started`` ones (indices)."""
    from importlib.metadata import version

    results = {"translational": {}, "rotational": {}, "kd_sweep": []}
    for i, outcome in sorted(outcomes.items()):
        group, label, _ = trials[i]
        metrics = {k: _finite_or_none(v) for k, v in outcome.metrics.items()}
        metrics.update(outcome.fault_fields())
        if group == "kd_sweep":
            results["kd_sweep"].append({"k_d": label, **metrics})
        else:
            results[group][label] = metrics
    finished = list(outcomes.values())
    unfinished = [(i, scenario.name) for i, (_, _, scenario) in enumerate(trials)
                  if i not in outcomes and scenario.name not in failed]
    results["meta"] = {
        "quick": quick,
        "complete": len(finished) == len(trials),
        "failed": dict(failed),
        "latched": {o.name: o.fault_fields() for _, o in sorted(outcomes.items()) if o.latched},
        "not_finished": [name for i, name in unfinished if i in started],
        "not_started": [name for i, name in unfinished if i not in started],
        "versions": {"vfdrake": vfdrake.__version__, "drake": version("drake"),
                     "numpy": np.__version__, "python": platform.python_version()},
        "simulated_seconds": float(sum(o.sim_seconds for o in finished)),
        "wall_seconds": float(wall_seconds),
        "trial_wall_seconds": {o.name: float(o.wall_seconds) for o in finished},
    }
    return results


def _finite_or_none(value):
    """A metric for JSON: a non-finite float (a never-settling time) as None."""
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return None
    return value


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {value!r}")
