"""The paper's section 5, end to end: every protocol trial (``vfdrake.experiments.protocols``)
simulated once per seed, then results.json (each row the mean over the seeds with its 95 %
t-interval, ``spread``), tables.md (``report``), claims.md (``claims``) and the figures
(``figures``).

Every number comes from a simulation of the station (``vfdrake.experiments.runner.simulate``);
the paper's values are only printed beside them.
"""

import contextlib
import json
import os
import platform
import sys
import time

import numpy as np

import vfdrake
from vfdrake.experiments import claims, figures, report, runner
from vfdrake.experiments.executors import (
    WorkerDeaths,
    as_finished,
    check_executor_options,
    make_executor,
)
from vfdrake.experiments.protocols import seeded_trials
from vfdrake.experiments.spread import group_rows
from vfdrake.files import prepare_output_dir, safe_file_name, write_atomically


class ReproductionFailed(Exception):
    """Some trials of ``reproduce`` failed; the others' results are in results.json, and in
    ``results`` (the results dict).

    Args:
        message: the one-line reason.
        results: the results dict, as written to results.json.
    """

    def __init__(self, message, results):
        super().__init__(message)
        self.results = results


def reproduce(out_dir, quick: bool = False, workers: int | None = 2, replay: bool = True,
              progress=None, seeds: int | None = None,
              dask_address: str | None = None) -> dict:
    """Runs every trial once per seed, writes results.json, tables.md, claims.md and the
    figures to ``out_dir``.

    results.json is rewritten (atomically) as each trial finishes, so the finished trials'
    results stay on disk if a later one fails or the run is interrupted. Each row is the
    aggregate of its seeds (``vfdrake.experiments.spread``: the means, their 95 %
    t-intervals, ``n_seeds``, ``seeds``, ``per_seed``) and carries the fault fields
    (``runner.FAULT_FIELDS``); ``meta`` says which trials ``failed`` (name -> error), which
    ended ``latched`` (name -> fault fields: their rows are real results of a run the
    controller stopped), which are ``not_finished`` (started, then interrupted), which are
    ``not_started`` (never started: interrupted before), whether it is ``complete``
    (every trial finished), and ``worker_deaths`` (``executors.WorkerDeaths.record``: the
    trials run again because a worker process died, and those failed so, also in
    ``failed``).

    Args:
        out_dir: output directory (created, and checked writable before any trial runs).
        quick: shorter trials (see protocols.QUICK_TIME_SCALE), QUICK_KD_VALUES and
            QUICK_SEEDS seeds.
        workers: parallel worker processes (1 runs in this process; None one per CPU);
            must be None with ``dask_address``.
        replay: write a Meshcat replay HTML per trial of the first seed into
            ``out_dir/replays``.
        progress: callable(done, total, label) after each trial; None prints a bar with the
            elapsed time and an estimate of the time left to stderr.
        seeds: seeds per trial (1 to protocols.MAX_SEEDS); None: protocols.SEEDS, or
            QUICK_SEEDS when ``quick``.
        dask_address: a dask.distributed scheduler's address: run the trials there.

    Returns:
        the results dict (DESIGN's results.json schema, plus the spread keys).

    Raises:
        ValueError: ``workers`` < 1 or given with ``dask_address``, ``seeds`` not in range,
            or ``out_dir`` not a writable directory (before anything runs).
        ReproductionFailed: one or more trials raised (SystemExit included; the others
            still ran); its message is one line naming them.
        vfdrake.files.OutputError: an output file could not be written.
        KeyboardInterrupt: passes through once results.json holds what finished (and the
            worker processes are stopped).
    """
    check_executor_options(dask_address, workers)
    trials = seeded_trials(quick, seeds)
    results, outcomes = run_seeded_trials(
        trials, out_dir, _simulate,
        lambda *run: _results(trials, *run, quick),
        {"tables.md": report.format_tables, "claims.md": claims.format_claims},
        replay=replay, workers=workers, dask_address=dask_address, progress=progress)
    figures.write_reproduction_figures(out_dir, by_row(trials, outcomes))
    return results


def run_seeded_trials(trials, out_dir, simulate, results_of, reports: dict, *, replay: bool,
                      workers: int | None, dask_address: str | None, progress=None
                      ) -> tuple[dict, dict]:
    """Runs each trial's scenario (``simulate(scenario, replay_path)`` in a worker) and keeps
    ``out_dir/results.json`` up to date as each finishes: the loop of ``vfdrake reproduce``
    and ``vfdrake studies``.

    Args:
        trials: protocols.Trial-like rows (``scenario``, ``seed``), seed-major.
        out_dir: created and checked writable before anything runs.
        simulate: the worker's function (module level, so that it pickles).
        results_of: ``(outcomes, failed, started, wall_seconds) -> results dict`` (its
            ``meta`` gets ``worker_deaths``).
        reports: file name -> ``format(results) -> str``, written once every trial ended.
        replay, workers, dask_address, progress: as ``reproduce``'s.

    Returns:
        (the results dict, index -> TrialResult of the finished trials).

    Raises:
        ReproductionFailed: some trials raised (the others' results and the reports written).
        KeyboardInterrupt: passes through once results.json holds what finished.
    """
    progress = progress or ProgressBar()
    out_dir = prepare_output_dir(out_dir)
    jobs = _jobs(trials, out_dir, replay)
    outcomes, failed, started = {}, {}, set()
    deaths = WorkerDeaths([trial.scenario.name for trial in trials],
                          getattr(progress, "note", None))
    start = time.perf_counter()

    def write_results():
        results = results_of(outcomes, failed, started, time.perf_counter() - start)
        results["meta"]["worker_deaths"] = deaths.record()
        write_atomically(out_dir / "results.json",
                         json.dumps(results, indent=2, default=_json_default))
        return results

    with make_executor(dask_address, workers) as executor:
        try:
            with contextlib.closing(
                    as_finished(executor, simulate, jobs, started, deaths)) as finished:
                for done, (i, future) in enumerate(finished, start=1):
                    error = future.exception()
                    if isinstance(error, KeyboardInterrupt):  # a worker was interrupted
                        raise error
                    if error is None:
                        outcomes[i] = future.result()
                    else:
                        failed[trials[i].scenario.name] = runner.error_line(error)
                    write_results()
                    progress(done, len(trials), trials[i].scenario.name)
        finally:  # also on KeyboardInterrupt, before the workers are stopped: keep what finished
            results = write_results()
    for name, format_report in reports.items():
        write_atomically(out_dir / name, format_report(results))
    if failed:
        first = next(iter(failed.items()))
        raise ReproductionFailed(
            f"{len(failed)} of {len(trials)} trials failed (first: {first[0]}: {first[1]}); "
            f"the {len(outcomes)} finished and every error are in {out_dir / 'results.json'}",
            results)
    return results, outcomes


def _jobs(trials, out_dir, replay):
    """Each trial's (scenario, replay path or None): a replay for the first seed's trials
    only, when ``replay``; creates ``out_dir/replays`` (checked writable) then."""
    if not replay:
        return [(trial.scenario, None) for trial in trials]
    replay_dir = prepare_output_dir(out_dir / "replays", "--out (its replays folder)")
    first = trials[0].seed
    return [(trial.scenario, str(replay_dir / f"{safe_file_name(trial.scenario.name)}.html")
             if trial.seed == first else None) for trial in trials]


def _simulate(scenario, replay_path):
    """One trial (in a worker): ``runner.simulate``, looked up when called."""
    return runner.simulate(scenario, replay_path=replay_path)


class ProgressBar:
    """A progress callable(done, total, label): a bar on stderr with the trials done, the
    last one's name, the elapsed wall time and the time left estimated from the mean so far
    (reproduce's and sensitivity's default)."""

    width = 30

    def __init__(self):
        self._start = time.perf_counter()
        self._open = False  # the bar's line is not ended yet

    def note(self, line: str):
        """Prints ``line`` to stderr on a line of its own (below the bar)."""
        print(("\n" if self._open else "") + line, file=sys.stderr, flush=True)
        self._open = False

    def __call__(self, done, total, label):
        elapsed = time.perf_counter() - self._start
        left = elapsed * (total - done) / done
        filled = round(self.width * done / total)
        print(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {done}/{total} {label:<34} "
              f"{elapsed:4.0f} s, ~{left:4.0f} s left", end="\n" if done == total else "",
              file=sys.stderr, flush=True)
        self._open = done != total


def by_row(trials, outcomes) -> dict:
    """(group, label) -> the finished TrialResults of that row, in seed order."""
    rows = {}
    for i in sorted(outcomes, key=lambda i: trials[i].seed):
        rows.setdefault(trials[i][:2], []).append(outcomes[i])
    return rows


def _results(trials, outcomes, failed, started, wall_seconds, quick):
    """The results.json dict of the finished trials (``outcomes``: index -> TrialResult),
    the ``failed`` ones (name -> error text) and the ``started`` ones (indices)."""
    results = group_rows(trials, {i: {**outcome.metrics, **outcome.fault_fields()}
                                  for i, outcome in outcomes.items()})
    results["meta"] = reproduction_meta(trials, outcomes, failed, started, quick, wall_seconds)
    return results


def reproduction_meta(trials, outcomes, failed, started, quick, wall_seconds) -> dict:
    """results.json's ``meta`` of a run of ``trials`` (protocols.Trial-like, with
    ``scenario`` and ``seed``): ``outcomes`` index -> TrialResult of the finished ones,
    ``failed`` name -> error, ``started`` the indices started, the wall time in s (also
    ``vfdrake studies``')."""
    from importlib.metadata import version

    finished = list(outcomes.values())
    unfinished = [(i, trial.scenario.name) for i, trial in enumerate(trials)
                  if i not in outcomes and trial.scenario.name not in failed]
    return {
        "quick": quick,
        "seeds": sorted({trial.seed for trial in trials}),
        "interval": "95 % t-interval of the mean over the seeds (Student t, n - 1 degrees "
                    "of freedom); each metric's mean under its own key, [low, high] under "
                    "<key>_ci95",
        "complete": len(finished) == len(trials),
        "failed": dict(failed),
        "latched": {o.name: o.fault_fields() for _, o in sorted(outcomes.items()) if o.latched},
        "not_finished": [name for i, name in unfinished if i in started],
        "not_started": [name for i, name in unfinished if i not in started],
        "versions": {"vfdrake": vfdrake.__version__, "drake": version("drake"),
                     "numpy": np.__version__, "python": platform.python_version()},
        "simulated_seconds": float(sum(o.sim_seconds for o in finished)),
        "wall_seconds": float(wall_seconds),
        "load_average": _load_average(),
        "trial_wall_seconds": {o.name: float(o.wall_seconds) for o in finished},
    }


def _load_average():
    """The 1, 5 and 15 minute load averages (the wall time follows the machine's load);
    None where the platform has none."""
    try:
        return [round(load, 2) for load in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {value!r}")
