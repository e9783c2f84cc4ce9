"""The paper's section 5, end to end: every protocol trial (``vfdrake.experiments.protocols``)
simulated, then results.json, tables.md (``report``) and the figures (``figures``).

Every number comes from a simulation of the station (``vfdrake.experiments.runner.simulate``);
the paper's values are only printed beside them.
"""

import contextlib
import json
import pathlib
import platform
import sys
import time

import numpy as np

import vfdrake
from vfdrake.experiments import figures, report, runner
from vfdrake.experiments.executors import as_finished, make_executor
from vfdrake.experiments.protocols import protocol_scenarios


class ReproductionFailed(Exception):
    """Some trials of ``reproduce`` failed; the others' results are in results.json."""


def reproduce(out_dir, quick: bool = False, workers: int | None = 2, replay: bool = True,
              progress=None) -> dict:
    """Runs every trial, writes results.json, tables.md and the figures to ``out_dir``.

    results.json is rewritten as each trial finishes, so the finished trials' results stay
    on disk if a later one fails or the run is interrupted; its ``meta`` says which trials
    ``failed`` (with the error), which are ``not_finished`` (interrupted or never started),
    and whether it is ``complete``.

    Args:
        out_dir: output directory (created).
        quick: shorter trials (see protocols.QUICK_TIME_SCALE) and a 3-value k_d sweep.
        workers: parallel worker processes (1 runs in this process; None one per CPU).
        replay: write a Meshcat replay HTML per trial into ``out_dir/replays``.
        progress: callable(done, total, label) after each trial; None prints a bar to stderr.

    Returns:
        the results dict (DESIGN's results.json schema).

    Raises:
        ValueError: ``workers`` < 1 (before anything runs or is written).
        ReproductionFailed: one or more trials raised (the others still ran); its message
            is one line naming them. KeyboardInterrupt passes through once results.json
            holds what finished.
    """
    out_dir = pathlib.Path(out_dir)
    progress = progress or _print_progress
    trials = protocol_scenarios(quick)
    outcomes, failed = {}, {}
    start = time.perf_counter()

    def write_results():
        results = _results(trials, outcomes, failed, quick, time.perf_counter() - start)
        _write_atomically(out_dir / "results.json",
                          json.dumps(results, indent=2, default=_json_default))
        return results

    with make_executor(workers=workers) as executor:
        jobs = _jobs(trials, out_dir, replay)
        try:
            with contextlib.closing(as_finished(executor, _simulate, jobs)) as finished:
                for done, (i, future) in enumerate(finished, start=1):
                    error = future.exception()
                    if error is None:
                        outcomes[i] = future.result()
                    else:
                        failed[trials[i][2].name] = _one_line(error)
                    write_results()
                    progress(done, len(trials), trials[i][2].name)
        finally:  # also on KeyboardInterrupt: keep what finished
            results = write_results()
    (out_dir / "tables.md").write_text(report.format_tables(results))
    if failed:
        first = next(iter(failed.items()))
        raise ReproductionFailed(
            f"{len(failed)} of {len(trials)} trials failed (first: {first[0]}: {first[1]}); "
            f"the {len(outcomes)} finished and every error are in {out_dir / 'results.json'}")
    figures.write_reproduction_figures(
        out_dir, {trials[i][:2]: outcome for i, outcome in outcomes.items()})
    return results


def _jobs(trials, out_dir, replay):
    """Creates ``out_dir`` (and its ``replays``); returns each trial's (scenario, replay
    path or None)."""
    replay_dir = out_dir / "replays"
    (replay_dir if replay else out_dir).mkdir(parents=True, exist_ok=True)
    return [(scenario, str(replay_dir / f"{scenario.name}.html") if replay else None)
            for _, _, scenario in trials]


def _simulate(scenario, replay_path):
    """One trial (in a worker): ``runner.simulate``, looked up when called."""
    return runner.simulate(scenario, replay_path=replay_path)


def _one_line(error):
    return " ".join(f"{type(error).__name__}: {error}".split())


def _write_atomically(path, text):
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def _print_progress(done, total, label):
    width = 30
    filled = round(width * done / total)
    print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<28}",
          end="\n" if done == total else "", file=sys.stderr, flush=True)


def _results(trials, outcomes, failed, quick, wall_seconds):
    """The results.json dict of the finished trials (``outcomes``: index -> TrialResult)
    and of the ``failed`` ones (name -> error text)."""
    from importlib.metadata import version

    results = {"translational": {}, "rotational": {}, "kd_sweep": []}
    for i, outcome in sorted(outcomes.items()):
        group, label, _ = trials[i]
        metrics = {k: (v if np.isfinite(v) else None) for k, v in outcome.metrics.items()}
        if group == "kd_sweep":
            results["kd_sweep"].append({"k_d": label, **metrics})
        else:
            results[group][label] = metrics
    finished = list(outcomes.values())
    results["meta"] = {
        "quick": quick,
        "complete": len(finished) == len(trials),
        "failed": dict(failed),
        "not_finished": [scenario.name for i, (_, _, scenario) in enumerate(trials)
                         if i not in outcomes and scenario.name not in failed],
        "versions": {"vfdrake": vfdrake.__version__, "drake": version("drake"),
                     "numpy": np.__version__, "python": platform.python_version()},
        "simulated_seconds": float(sum(o.sim_seconds for o in finished)),
        "wall_seconds": float(wall_seconds),
        "trial_wall_seconds": {o.name: float(o.wall_seconds) for o in finished},
    }
    return results


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {value!r}")
