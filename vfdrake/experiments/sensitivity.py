"""``vfdrake sensitivity``: does each of the paper's claims hold across the plausible range of
every estimated parameter?

Each ``Estimate`` is a parameter of the simulated set-up that no source fixes (marked (est) in
the configs and docs/fidelity.md), or one chosen to match the paper, with its plausible range:
from its source where it has one, else x/÷ 3 (``ESTIMATES`` says which, and why a range is
narrower). One at a time, each is set to the low and the high end of its range, everything else
nominal (a one-at-a-time design: it finds the estimates a claim hangs on, not their
interactions). Only the trials the estimate changes are run again (``Estimate.concerns``: a
manual-law weight does not change a trial without manual compensation); the others are the
nominal run's. The trials are the paper's own rows (``PAPER_ROWS`` of Tables I and II, the
k_d sweep), each over ``seeds`` seeds through an executor (local processes or Dask).

Every claim of ``vfdrake.experiments.claims`` that the nominal run decides is checked on every
variant: the report (sensitivity.md, sensitivity.json) says for each claim whether it holds at
both ends of every range, and one tornado figure per claim (``figures.tornado_file``) shows its
margin (below 1 it holds) at each end of each range. A third table gives the range each Table
I / II figure covers and the estimate that moves it most.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import time
from collections.abc import Callable

from vfdrake.experiments import runner
from vfdrake.experiments.claims import CLAIMS, Claim
from vfdrake.experiments.executors import (
    WorkerDeaths,
    as_finished,
    check_executor_options,
    make_executor,
)
from vfdrake.experiments.figures import write_tornado_figures
from vfdrake.experiments.protocols import PAPER_ROWS, Trial, seeded_trials
from vfdrake.experiments.reproduce import ProgressBar
from vfdrake.experiments.runner import FAULT_FIELDS
from vfdrake.experiments.spread import group_rows
from vfdrake.experiments.sweep import with_overrides
from vfdrake.files import prepare_output_dir, write_atomically

SENSITIVITY_SEEDS = 1
"""Seeds per trial by default: the budget's choice; the reproduction's seed spread
(claims.md, 'seeds holding') says which margins are within the seeds' noise."""


@dataclasses.dataclass(frozen=True)
class Estimate:
    """An estimated parameter and its plausible range.

    Args:
        key: identifier (``--only``, the report).
        label: what it is, with its nominal value and unit.
        source: where the nominal value and the range come from.
        low, high: the ends of the range, as ``apply``'s argument (a factor on the nominal
            value, or a shift in ``unit``).
        unit: "x" (a factor) or the unit of a shift.
        apply: (Scenario, low or high) -> the varied Scenario.
        concerns: Trial -> whether the estimate changes that trial.
    """

    key: str
    label: str
    source: str
    low: float
    high: float
    unit: str
    apply: Callable
    concerns: Callable

    def ends(self) -> tuple[tuple[str, float], tuple[str, float]]:
        """(("low", value), ("high", value))."""
        return ("low", self.low), ("high", self.high)

    def describe(self, end: str) -> str:
        """``x 0.333`` / ``+100 mm``: one end, as the report writes it."""
        value = self.low if end == "low" else self.high
        return f"x {value:.3g}" if self.unit == "x" else f"{value:+g} {self.unit}"


def _scale(*paths):
    """apply: every dotted field path (a float or a list of floats) times the factor."""
    return lambda scenario, factor: with_overrides(scenario, {f"{p}*": factor for p in paths})


def _trial_length(scenario, factor):
    """The trial after the grasp ``factor`` times as long (the motion unchanged)."""
    grasp = scenario.hand.grasp_time
    return dataclasses.replace(scenario, duration=grasp + factor * (scenario.duration - grasp))


def _pivot_period(scenario, factor):
    """The pivot ``factor`` times as slow, the trial still one out-and-back (after the
    grasp)."""
    return _trial_length(with_overrides(scenario, {"motion.period*": factor}), factor)


def _pivot_point(scenario, shift_mm):
    """The target (the pivot point, and the robot's start pose with it) moved along world x
    by ``shift_mm`` mm."""
    from pydrake.common.schema import Transform

    X_WT = Transform()
    X_WT.translation = scenario.X_WT.translation + [1e-3 * shift_mm, 0.0, 0.0]
    X_WT.rotation = scenario.X_WT.rotation
    return dataclasses.replace(scenario, X_WT=X_WT)


def _manual(trial):
    return trial.scenario.compensation in ("manual", "hybrid")


def _every(trial):
    return True


def _groups(*groups):
    return lambda trial: trial.group in groups


ESTIMATES = (
    Estimate("manual_error_length", "manual law's error length, 10 mm",
             "est (AdmittanceParams): x/÷ 3", 1 / 3, 3.0, "x",
             _scale("controller.manual_error_length"), _manual),
    Estimate("manual_error_angle", "manual law's error angle, 0.1 rad",
             "est (AdmittanceParams): x/÷ 3", 1 / 3, 3.0, "x",
             _scale("controller.manual_error_angle"), _manual),
    Estimate("hand_springs", "hand springs, 300 N/m and 3 N*m/rad",
             "sheet 100-1000 N/m; the wrist's est: x/÷ 3 both", 1 / 3, 3.0, "x",
             _scale("hand.stiffness", "hand.rotational_stiffness"), _every),
    Estimate("hand_damping", "hand dampers, 20 N*s/m and 0.1 N*m*s/rad",
             "sheet 5-30 N*s/m: x 0.25 to x 1.5 both (the wrist's est)", 0.25, 1.5, "x",
             _scale("hand.damping", "hand.rotational_damping"), _every),
    Estimate("hand_imprecision", "hand's slow off-axis force 0.5 N and wrist torque "
             "0.05 N*m rms", "est (HandParams): x/÷ 3", 1 / 3, 3.0, "x",
             _scale("hand.off_axis_force_rms", "hand.wrist_torque_rms"), _every),
    Estimate("ft_deadband", "F/T deadband, 0.3 N and 0.02 N*m",
             "est (FTPreprocessorParams): x/÷ 3", 1 / 3, 3.0, "x",
             _scale("preprocessing.deadband_force", "preprocessing.deadband_torque"), _every),
    Estimate("servo_leak", "servo integral leak time constant, 3 s",
             "chosen on Table I none (tried 1-8 s): x/÷ 3", 1 / 3, 3.0, "x",
             _scale("servo.integral_leak_time_constant"), _every),
    Estimate("linear_period", "hand's out-and-back period along y, 10 s",
             "est (scenarios): x/÷ 3", 1 / 3, 3.0, "x", _scale("motion.period"),
             _groups("kd_sweep", "translational")),
    Estimate("linear_stroke", "hand's stroke along y, 0.15 m",
             "est (scenarios): x/÷ 2 (x 3 leaves the PA10's comfortable workspace)", 0.5, 2.0,
             "x", _scale("motion.amplitude"), _groups("kd_sweep", "translational")),
    Estimate("pivot_period", "pivot's out-and-back period (and the trial), 30 s",
             "est (scenarios): x/÷ 3", 1 / 3, 3.0, "x", _pivot_period, _groups("rotational")),
    Estimate("pivot_point", "pivot point, [621, 0, 548] mm",
             "est (the paper: 'a specific point in the space'): -100 to +50 mm along x "
             "(at +100 mm the pivot drives joint 5 within 0.044 rad of its limit, where the "
             "joint-limit guard holds it: measured, seed 0; +50 mm leaves 0.13 rad)", -100.0,
             50.0, "mm", _pivot_point, _groups("rotational")),
    Estimate("trial_length", "k_d sweep and translational trial lengths, 6 and 12 s",
             "est (chosen for the compute budget, issue 15 item 5): x/÷ 2", 0.5, 2.0, "x",
             _trial_length, _groups("kd_sweep", "translational")),
)
"""The estimates varied, each over its plausible range. Not varied: the tool's length (the
station builds the tool tip from a constant, vfdrake.robots.pa10.TOOL_TIP_X_EC; it needs a
scenario field first)."""

ESTIMATES_BY_KEY = {estimate.key: estimate for estimate in ESTIMATES}


def sensitivity_trials(quick: bool = False, seeds: int | None = None) -> list[Trial]:
    """The nominal trials: the paper's rows of Tables I and II and the k_d sweep, per seed."""
    seeds = SENSITIVITY_SEEDS if seeds is None else seeds
    return [trial for trial in seeded_trials(quick, seeds)
            if trial.group == "kd_sweep" or (trial.group in ("translational", "rotational")
                                             and trial.label in PAPER_ROWS)]


def select_estimates(keys: list[str] | None) -> tuple[Estimate, ...]:
    """``ESTIMATES``, or those named by ``keys``; ValueError naming ``--only`` otherwise."""
    if not keys:
        return ESTIMATES
    unknown = [key for key in keys if key not in ESTIMATES_BY_KEY]
    if unknown:
        raise ValueError(f"--only: expected names among {list(ESTIMATES_BY_KEY)}, "
                         f"got {unknown}")
    return tuple(ESTIMATES_BY_KEY[key] for key in keys)


def variant_jobs(trials: list[Trial], estimates) -> list[tuple[str, str | None, int, Trial]]:
    """Every trial to run: (estimate key or "nominal", end or None, index of the nominal
    trial it replaces, varied Trial); the nominal ones first."""
    jobs = [("nominal", None, i, trial) for i, trial in enumerate(trials)]
    for estimate in estimates:
        for end, value in estimate.ends():
            for i, trial in enumerate(trials):
                if estimate.concerns(trial):
                    scenario = estimate.apply(trial.scenario, value)
                    scenario = dataclasses.replace(
                        scenario, name=f"{trial.scenario.name}_{estimate.key}_{end}")
                    jobs.append((estimate.key, end, i, trial._replace(scenario=scenario)))
    return jobs


class SensitivityFailed(Exception):
    """Some trials of the sensitivity run failed; ``report`` holds what finished."""

    def __init__(self, message, report):
        super().__init__(message)
        self.report = report


def sensitivity(out_dir, quick: bool = False, seeds: int | None = None,
                workers: int | None = 2, dask_address: str | None = None,
                only: list[str] | None = None, progress=None) -> dict:
    """Runs the nominal trials and every estimate's ends, writes sensitivity.json,
    sensitivity.md and the tornado figures to ``out_dir``; returns the report dict.

    Args:
        out_dir: output directory (created, checked writable before any trial runs).
        quick: the quick protocols' trials (the claims that need full-length trials then
            fail at the nominal values too; they are reported as such).
        seeds: seeds per trial, 1 to protocols.MAX_SEEDS (None: SENSITIVITY_SEEDS).
        workers: local worker processes (1: this process; None with ``dask_address``).
        dask_address: a dask.distributed scheduler's address.
        only: estimate keys to vary (None: every one of ``ESTIMATES``).
        progress: callable(done, total, name) after each trial; None prints to stderr.

    Raises:
        ValueError: a bad option (before anything runs).
        SensitivityFailed: some trials failed (the report of the others is written).
    """
    check_executor_options(dask_address, workers)
    estimates = select_estimates(only)
    trials = sensitivity_trials(quick, seeds)
    jobs = variant_jobs(trials, estimates)
    out_dir = prepare_output_dir(out_dir)
    start = time.perf_counter()
    deaths = WorkerDeaths()
    metrics, failed = run_scenarios([job[3].scenario for job in jobs], workers, dask_address,
                                    progress, deaths)
    report = build_report(trials, estimates, jobs, metrics, failed, quick,
                          time.perf_counter() - start)
    report["meta"]["worker_deaths"] = deaths.record()
    write_report(out_dir, report)
    if failed:
        raise SensitivityFailed(f"{len(failed)} of {len(jobs)} trials failed (first: "
                                f"{next(iter(failed.items()))}); the report of the others is "
                                f"in {out_dir / 'sensitivity.md'}", report)
    return report


def run_scenarios(scenarios: list, workers: int | None = 2, dask_address: str | None = None,
                  progress=None, deaths: WorkerDeaths | None = None) -> tuple[dict, dict]:
    """Runs every scenario on an executor (``executors.make_executor``); returns (index ->
    the trial's metrics and fault fields, name -> the one-line error of each failed trial).
    ``progress``: callable(done, total, name) after each trial (None: a ProgressBar);
    ``deaths``: records the trials run again or failed because a worker process died (its
    ``names`` set to the scenarios', its ``say`` to the bar's note if unset)."""
    progress = progress or ProgressBar()
    deaths = WorkerDeaths() if deaths is None else deaths
    deaths.names = [scenario.name for scenario in scenarios]
    deaths.say = deaths.say or getattr(progress, "note", None)
    metrics, failed = {}, {}
    with make_executor(dask_address, workers) as executor, contextlib.closing(as_finished(
            executor, _run, [(scenario,) for scenario in scenarios], deaths=deaths)) as finished:
        for done, (index, future) in enumerate(finished, start=1):
            error = future.exception()
            if isinstance(error, KeyboardInterrupt):
                raise error
            if error is None:
                metrics[index] = future.result()
            else:
                failed[scenarios[index].name] = runner.error_line(error)
            progress(done, len(scenarios), scenarios[index].name)
    return metrics, failed


def _run(scenario):
    """One trial's metrics and fault fields (in a worker)."""
    trial = runner.simulate(scenario)
    return {**trial.metrics, **trial.fault_fields()}


def build_report(trials, estimates, jobs, metrics, failed, quick, wall_seconds) -> dict:
    """The report dict: per variant ("nominal", "<key> low", "<key> high") its results
    (``group_rows``: the nominal trials with the varied ones in their place) and every
    claim's verdict; the estimates with their ranges; meta (seeds, simulated and wall
    seconds, failed trials)."""
    nominal = {job[2]: metrics[k] for k, job in enumerate(jobs)
               if job[0] == "nominal" and k in metrics}
    claims = [claim for claim in CLAIMS
              if claim.evaluate(group_rows(trials, nominal)).holds is not None]
    variants = {"nominal": _variant(trials, nominal, claims)}
    for estimate in estimates:
        for end, _ in estimate.ends():
            runs = _variant_runs(nominal, jobs, metrics, estimate.key, end)
            variants[f"{estimate.key} {end}"] = _variant(trials, runs, claims)
    return {
        "estimates": [{"key": e.key, "label": e.label, "source": e.source,
                       "low": e.describe("low"), "high": e.describe("high"),
                       "trials": sum(e.concerns(t) for t in trials)} for e in estimates],
        "claims": [{"key": c.key, "section": c.section, "quote": c.quote,
                    "check": c.check_text} for c in claims],
        "variants": variants,
        "meta": {"quick": quick, "seeds": sorted({t.seed for t in trials}),
                 "trials": len(jobs), "failed": failed,
                 "latched": {jobs[k][3].scenario.name: {f: m.get(f) for f in FAULT_FIELDS}
                             for k, m in sorted(metrics.items()) if m.get("fault_code")},
                 "simulated_seconds": float(sum(jobs[k][3].scenario.duration for k in metrics)),
                 "wall_seconds": float(wall_seconds)},
    }


def _variant_runs(nominal, jobs, metrics, key, end):
    """The runs of one variant: the nominal ones, each trial the estimate changes replaced
    by its varied run (left out when that run failed, so that no nominal figure stands in
    for it)."""
    runs = dict(nominal)
    for k, (job_key, job_end, index, _) in enumerate(jobs):
        if (job_key, job_end) != (key, end):
            continue
        if k in metrics:
            runs[index] = metrics[k]
        else:
            runs.pop(index, None)
    return runs


def _variant(trials, runs, claims: list[Claim]):
    results = group_rows(trials, runs)
    verdicts = {claim.key: claim.evaluate(results) for claim in claims}
    return {"verdicts": {key: {"holds": v.holds, "margin": v.margin, "figures": v.figures}
                         for key, v in verdicts.items()},
            "tables": _table_figures(results)}


TABLE_FIGURES = tuple((group, label, metric) for group in ("translational", "rotational")
                      for label in PAPER_ROWS
                      for metric in ("mean_position_error_mm", "mean_orientation_error_deg"))
"""The figures of Tables I and II: (group, row, metric)."""


def _table_figures(results):
    """'<group> <row> <metric>' -> the figure (None when its trial did not finish or ended
    with the controller's fault latched: a stopped robot's figure)."""
    def figure(group, label, metric):
        row = results[group].get(label, {})
        return None if row.get("fault_code") else row.get(metric)
    return {f"{group} {label} {metric}": figure(group, label, metric)
            for group, label, metric in TABLE_FIGURES}


def write_report(out_dir, report: dict) -> list:
    """Writes sensitivity.json, sensitivity.md and one tornado_<claim>.png per claim."""
    json_path = out_dir / "sensitivity.json"
    write_atomically(json_path, json.dumps(report, indent=2, default=_json_number))
    write_atomically(out_dir / "sensitivity.md", format_report(report))
    return [json_path, *write_tornado_figures(out_dir, report)]


def _json_number(value):
    return None if isinstance(value, float) and not math.isfinite(value) else float(value)


def _mark(verdict):
    return {True: "✓", False: "✗", None: "?"}[verdict["holds"]]


def robust(report: dict, claim_key: str) -> bool:
    """Whether ``claim_key`` holds at the nominal values and fails at no end of any range
    (an end where it is not decided, a trial having ended latched, does not count)."""
    verdicts = [variant["verdicts"][claim_key]["holds"] for variant in report["variants"].values()]
    return verdicts[0] is True and False not in verdicts


def format_report(report: dict) -> str:
    """sensitivity.md: the estimates and their ranges, the claims' verdicts at each end
    (a table: claims by estimates), and how far each Table I / II figure moves."""
    meta, variants = report["meta"], report["variants"]
    keys = [estimate["key"] for estimate in report["estimates"]]
    lines = [f"### Sensitivity of the paper's claims to the estimated parameters "
             f"({'quick' if meta['quick'] else 'full-length'} trials, seeds {meta['seeds']})",
             "", "One estimate at a time at the low and the high end of its range, every other "
             "parameter nominal.", "",
             "| estimate | range (low, high) | source | trials run again |", "|---|---|---|---|"]
    lines += [f"| {e['key']}: {e['label']} | {e['low']}, {e['high']} | {e['source']} "
              f"| {e['trials']} |" for e in report["estimates"]]
    lines += ["", "Each cell: the claim's verdict at the low / high end (✓ holds, ✗ fails, ? not "
              "decided: a trial it needs ended with the controller's fault latched, the robot "
              "stopped); robust: holds at the nominal values and fails at no end.", "",
              "| claim | nominal (margin) | " + " | ".join(keys) + " | robust |",
              "|---|---|" + "---|" * (len(keys) + 1)]
    for claim in report["claims"]:
        nominal = variants["nominal"]["verdicts"][claim["key"]]
        cells = [_mark(variants[f"{key} low"]["verdicts"][claim["key"]]) + " / "
                 + _mark(variants[f"{key} high"]["verdicts"][claim["key"]]) for key in keys]
        lines.append(f"| {claim['key']} (sec. {claim['section']}) | {_mark(nominal)} "
                     f"({nominal['margin']:.2f}) | " + " | ".join(cells)
                     + f" | {'yes' if robust(report, claim['key']) else '**no**'} |")
    lines += ["", "How far each Table I / II figure moves over the ranges (min and max over "
              "every end whose trial did not latch; the estimate that gives the extreme):", "",
              "| figure | nominal | min | max |", "|---|---|---|---|"]
    for name in variants["nominal"]["tables"]:
        lines.append(_figure_range(name, variants))
    lines += ["", f"{meta['trials']} trials, {meta['simulated_seconds']:.0f} s simulated in "
                  f"{meta['wall_seconds']:.0f} s of wall time."]
    lines += [f"Trial {name} failed: {error}" for name, error in meta["failed"].items()]
    lines += [f"Trial {name} ended with the controller's fault latched: {fault['fault_name']} "
              f"(code {fault['fault_code']}), logged from t = {fault['fault_time_s']:g} s; the "
              "claims it enters are not decided there." for name, fault in meta["latched"].items()]
    return "\n".join(lines + [""])


def _figure_range(name, variants):
    values = {variant: data["tables"][name] for variant, data in variants.items()
              if data["tables"][name] is not None}
    if not values:
        return f"| {name} | (not finished) | | |"
    low = min(values, key=values.get)
    high = max(values, key=values.get)
    nominal = values.get("nominal")
    nominal_text = "(not finished)" if nominal is None else f"{nominal:.4g}"
    return (f"| {name} | {nominal_text} | {values[low]:.4g} ({low}) "
            f"| {values[high]:.4g} ({high}) |")
