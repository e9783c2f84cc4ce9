"""``vfdrake hypotheses``: which explanation of the uncompensated error fits the paper's
Tables I and II best, all rows at once, no row tuned?

Each ``Hypothesis`` is one model of why the paper's "none" trials drift (issue 15 item 4),
applied to every trial of Tables I and II (the paper's rows) alike:

- (a) ``servo_leak``: the scenarios as they are, the velocity servo's integral leaking with
  3 s (chosen on Table I none's position, docs/fidelity.md), so the arm creeps under gravity.
- (b) ``kinematic_model_error``: the controller's model differs from the plant, the servo a
  pure PI: the scenario's ``model_error`` (vfdrake.config.model_error) drawn for each seed
  from ``MODEL_ERROR_STD`` (joint zero offsets, link lengths, tool length; what a
  calibration leaves, est); the station builds the controller's and the F/T chain's model
  with it, and the metrics are those of the true TCP.
- (c) ``pure_pi``: no leak (a pure PI velocity servo, friction kept): the none trial keeps
  its initial error, the integral holding position.
- (b) again with every error's spread a third and three times ``MODEL_ERROR_STD``
  (``MODEL_ERROR_SCALES``): the magnitudes are estimates, so the report shows whether (b)'s
  verdict hangs on them.

The fit of a hypothesis is the root mean square of log10(simulated / paper) over the twelve
figures of Tables I and II (0: every figure on the paper's; 0.3: a factor 2 on average), over
the eleven but the one the leak of (a) was chosen on (``CHOSEN_ON``), and over the two "none"
rows alone (the figures the hypotheses are about).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable

import numpy as np

from vfdrake.config.model_error import KinematicModelErrorParams
from vfdrake.experiments.protocols import PAPER_TABLE_I, PAPER_TABLE_II
from vfdrake.experiments.runner import FAULT_FIELDS
from vfdrake.experiments.sensitivity import TABLE_FIGURES, run_scenarios, sensitivity_trials
from vfdrake.experiments.spread import group_rows
from vfdrake.experiments.sweep import with_overrides
from vfdrake.files import prepare_output_dir, write_atomically

PAPER = {"translational": PAPER_TABLE_I, "rotational": PAPER_TABLE_II}
HYPOTHESIS_SEEDS = 3
"""Seeds per trial by default."""


@dataclasses.dataclass(frozen=True)
class Hypothesis:
    """One explanation of the uncompensated error.

    Args:
        key: identifier.
        label: what it assumes.
        apply: Scenario -> the Scenario under the hypothesis.
    """

    key: str
    label: str
    apply: Callable


MODEL_ERROR_STD = {"joint_offsets": math.radians(0.05), "link_length_errors": 3e-4,
                   "tool_length_error": 5e-4}
"""1 sigma of hypothesis (b)'s errors (est: what a kinematic calibration of a 6-DOF arm
leaves, 0.05 deg per joint zero and 0.3 mm per link; the tool, calibrated with the
navigation system in the paper, 0.5 mm, that system's accuracy in order of magnitude)."""


def pure_pi(scenario):
    """The scenario with a pure PI velocity servo (no integral leak)."""
    return with_overrides(scenario, {"servo.integral_leak_time_constant": math.inf})


MODEL_ERROR_SCALES = (1 / 3, 3.0)
"""The factors on MODEL_ERROR_STD of (b)'s two variants (the project's x/÷ 3 for an
estimate)."""


def kinematic_model_error(scenario, scale: float = 1.0):
    """``pure_pi`` of the scenario with a model error drawn for its seed (``scale`` times
    MODEL_ERROR_STD; the same draw, scaled, for every trial of that seed)."""
    rng = np.random.default_rng([scenario.seed, 15])
    std = {name: scale * value for name, value in MODEL_ERROR_STD.items()}
    error = KinematicModelErrorParams(
        joint_offsets=rng.normal(0.0, std["joint_offsets"], 6).tolist(),
        link_length_errors=rng.normal(0.0, std["link_length_errors"], 6).tolist(),
        tool_length_error=float(rng.normal(0.0, std["tool_length_error"])))
    return dataclasses.replace(pure_pi(scenario), model_error=error)


def _scaled_model_error(scale):
    """Hypothesis (b) with its spreads times ``scale``."""
    return Hypothesis(
        f"b_model_error_x{scale:.2g}",
        f"(b) with every error's spread x {scale:.2g} (0.05 deg, 0.3 mm, 0.5 mm x {scale:.2g})",
        lambda scenario: kinematic_model_error(scenario, scale))


HYPOTHESES = (
    Hypothesis("a_servo_leak", "servo integral leak 3 s (the scenarios'): gravity creep",
               lambda scenario: scenario),
    Hypothesis("b_kinematic_model_error", "the controller's kinematic model differs from "
               "the plant (joint zero offsets, link lengths, tool length, drawn per seed), "
               "pure PI servo; the true TCP's errors", kinematic_model_error),
    Hypothesis("c_pure_pi", "pure PI servo (no leak): the none trial keeps its initial error",
               pure_pi),
    *(_scaled_model_error(scale) for scale in MODEL_ERROR_SCALES),
)


def table_trials(quick: bool = False, seeds: int | None = None):
    """The trials of Tables I and II's paper rows (the k_d sweep left out), per seed."""
    return [trial for trial in sensitivity_trials(
                quick, HYPOTHESIS_SEEDS if seeds is None else seeds)
            if trial.group != "kd_sweep"]


def hypotheses(out_dir, quick: bool = False, seeds: int | None = None,
               workers: int | None = 2, dask_address: str | None = None,
               progress=None) -> dict:
    """Runs Tables I and II's paper rows under every runnable hypothesis; writes
    hypotheses.json and hypotheses.md to ``out_dir``; returns the report dict.

    Args as ``vfdrake.experiments.sensitivity.sensitivity`` (``seeds`` None:
    HYPOTHESIS_SEEDS).

    Raises:
        ValueError: a bad option (before anything runs).
        RuntimeError: some trials failed (named): hypotheses.json then holds the finished
            trials' metrics by name and ``meta`` (``failed``, ``worker_deaths``), no fits.
    """
    from vfdrake.experiments.executors import WorkerDeaths, check_executor_options

    check_executor_options(dask_address, workers)
    trials = table_trials(quick, seeds)
    scenarios = [dataclasses.replace(h.apply(t.scenario), name=f"{t.scenario.name}_{h.key}")
                 for h in HYPOTHESES for t in trials]
    out_dir = prepare_output_dir(out_dir)
    start = time.perf_counter()
    deaths = WorkerDeaths()
    metrics, failed = run_scenarios(scenarios, workers, dask_address, progress, deaths)
    if failed:  # no fit without every trial: keep the finished ones' metrics, then say so
        partial = {"trials": {scenarios[k].name: m for k, m in sorted(metrics.items())},
                   "meta": {"quick": quick, "complete": False, "failed": failed,
                            "worker_deaths": deaths.record(),
                            "wall_seconds": time.perf_counter() - start}}
        write_atomically(out_dir / "hypotheses.json", json.dumps(partial, indent=2))
        raise RuntimeError(f"{len(failed)} of {len(scenarios)} trials failed (first: "
                           f"{next(iter(failed.items()))}); the {len(metrics)} finished are "
                           f"in {out_dir / 'hypotheses.json'}")
    report = build_report(trials, metrics, quick, time.perf_counter() - start)
    report["meta"]["latched"] = {scenarios[k].name: {f: m.get(f) for f in FAULT_FIELDS}
                                 for k, m in sorted(metrics.items()) if m.get("fault_code")}
    report["meta"]["worker_deaths"] = deaths.record()
    write_atomically(out_dir / "hypotheses.json", json.dumps(report, indent=2))
    write_atomically(out_dir / "hypotheses.md", format_report(report))
    return report


def build_report(trials, metrics, quick, wall_seconds) -> dict:
    """Each hypothesis's Table I / II figures (means over the seeds) and its fit; meta."""
    figures = {}
    for k, hypothesis in enumerate(HYPOTHESES):
        runs = {i: metrics[k * len(trials) + i] for i in range(len(trials))}
        results = group_rows(trials, runs)
        figures[hypothesis.key] = {f"{g} {label} {m}": results[g][label][m]
                                   for g, label, m in TABLE_FIGURES}
    return {
        "hypotheses": [{"key": h.key, "label": h.label, "figures": figures[h.key],
                        "fit": fit(figures[h.key])} for h in HYPOTHESES],
        "paper": {f"{g} {label} {m}": paper_figure(g, label, m) for g, label, m in TABLE_FIGURES},
        "meta": {"quick": quick, "seeds": sorted({t.seed for t in trials}),
                 "wall_seconds": wall_seconds},
    }


def paper_figure(group: str, label: str, metric: str) -> float:
    """The paper's value of a Table I / II figure."""
    return PAPER[group][label][0 if metric.startswith("mean_position") else 1]


CHOSEN_ON = "translational none mean_position_error_mm"
"""The figure the scenarios' servo leak was chosen on (hypothesis a), left out of the
``unfitted`` fit."""
FITS = {"all": "all figures", "unfitted": "all but Table I none's position",
        "none": "the none rows"}
"""The fits a report gives: key -> the figures it is over."""


def fit(figures: dict) -> dict:
    """``FITS`` -> the RMS of log10(simulated / paper) over those figures."""
    def rms(names):
        logs = [math.log10(figures[n] / paper_figure(*n.split(" "))) for n in names]
        return math.sqrt(sum(x * x for x in logs) / len(logs))
    return {"all": rms(list(figures)), "unfitted": rms([n for n in figures if n != CHOSEN_ON]),
            "none": rms([n for n in figures if " none " in n])}


def format_report(report: dict) -> str:
    """hypotheses.md: every figure of Tables I and II under each hypothesis, beside the
    paper's, and each hypothesis's fit."""
    hypotheses_ = report["hypotheses"]
    lines = ["### The uncompensated error: hypotheses against Tables I and II "
             f"({'quick' if report['meta']['quick'] else 'full-length'} trials, means over "
             f"seeds {report['meta']['seeds']})", "",
             "| figure | paper | " + " | ".join(h["key"] for h in hypotheses_) + " |",
             "|---|---|" + "---|" * len(hypotheses_)]
    for name, paper in report["paper"].items():
        cells = [f"{h['figures'][name]:.4g}" for h in hypotheses_]
        lines.append(f"| {name} | {paper:.4g} | " + " | ".join(cells) + " |")
    for part, what in FITS.items():
        cells = [f"{h['fit'][part]:.3f}" for h in hypotheses_]
        lines.append(f"| RMS log10(sim / paper), {what} | 0 | " + " | ".join(cells) + " |")
    lines += [""] + [f"- {h['key']}: {h['label']}" for h in hypotheses_]
    return "\n".join(lines + [""])
