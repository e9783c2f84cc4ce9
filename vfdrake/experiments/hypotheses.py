"""``vfdrake hypotheses``: which explanation of the uncompensated error fits the paper's
Tables I and II best, all rows at once, no row tuned?

Each ``Hypothesis`` is one model of why the paper's "none" trials drift (issue 15 item 4),
applied to every trial of Tables I and II (the paper's rows) alike:

- (a) ``servo_leak``: the scenarios as they are, the velocity servo's integral leaking with
  3 s (chosen on Table I none's position, docs/fidelity.md), so the arm creeps under gravity.
- (b) ``kinematic_model_error``: the controller's model differs from the plant (link lengths,
  joint offsets, tool length within what a PA10 calibration leaves), the servo a pure PI.
  Not runnable yet: the station builds the controller's model from the plant it simulates.
  What it needs: a scenario field (say ``robot.controller_model_errors``: per-link length and
  per-joint offset errors, m and rad, and a tool-length error) from which MakePA10Station
  builds a second MultibodyPlant for AddCooperativeController (which already takes its model
  as an argument), the simulated plant unchanged.
- (c) ``pure_pi``: no leak (a pure PI velocity servo, friction kept): the none trial keeps
  its initial error, the integral holding position.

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
        apply: Scenario -> the Scenario under the hypothesis; None when the station cannot
            run it yet (``needs`` says what it must offer).
        needs: what a hypothesis that cannot run needs.
    """

    key: str
    label: str
    apply: Callable | None
    needs: str = ""


HYPOTHESES = (
    Hypothesis("a_servo_leak", "servo integral leak 3 s (the scenarios'): gravity creep",
               lambda scenario: scenario),
    Hypothesis("b_kinematic_model_error", "the controller's kinematic model differs from "
               "the plant (link lengths, joint offsets, tool length), pure PI servo", None,
               "a scenario field giving the controller's model errors, from which the station "
               "builds the controller's own MultibodyPlant (vfdrake.experiments.hypotheses)"),
    Hypothesis("c_pure_pi", "pure PI servo (no leak): the none trial keeps its initial error",
               lambda scenario: with_overrides(
                   scenario, {"servo.integral_leak_time_constant": math.inf})),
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
        RuntimeError: some trials failed (named; nothing is written).
    """
    from vfdrake.experiments.executors import check_executor_options

    check_executor_options(dask_address, workers)
    trials = table_trials(quick, seeds)
    runnable = [h for h in HYPOTHESES if h.apply is not None]
    scenarios = [dataclasses.replace(h.apply(t.scenario), name=f"{t.scenario.name}_{h.key}")
                 for h in runnable for t in trials]
    out_dir = prepare_output_dir(out_dir)
    start = time.perf_counter()
    metrics, failed = run_scenarios(scenarios, workers, dask_address, progress)
    if failed:
        raise RuntimeError(f"{len(failed)} of {len(scenarios)} trials failed (first: "
                           f"{next(iter(failed.items()))})")
    report = build_report(trials, runnable, metrics, quick, time.perf_counter() - start)
    report["meta"]["latched"] = {scenarios[k].name: {f: m.get(f) for f in FAULT_FIELDS}
                                 for k, m in sorted(metrics.items()) if m.get("fault_code")}
    write_atomically(out_dir / "hypotheses.json", json.dumps(report, indent=2))
    write_atomically(out_dir / "hypotheses.md", format_report(report))
    return report


def build_report(trials, runnable, metrics, quick, wall_seconds) -> dict:
    """Each hypothesis's Table I / II figures (means over the seeds; None when it cannot
    run) and its fit; meta."""
    figures = {}
    for k, hypothesis in enumerate(runnable):
        runs = {i: metrics[k * len(trials) + i] for i in range(len(trials))}
        results = group_rows(trials, runs)
        figures[hypothesis.key] = {f"{g} {label} {m}": results[g][label][m]
                                   for g, label, m in TABLE_FIGURES}
    return {
        "hypotheses": [{"key": h.key, "label": h.label, "needs": h.needs,
                        "figures": figures.get(h.key),
                        "fit": fit(figures[h.key]) if h.key in figures else None}
                       for h in HYPOTHESES],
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
        cells = ["not run" if h["figures"] is None else f"{h['figures'][name]:.4g}"
                 for h in hypotheses_]
        lines.append(f"| {name} | {paper:.4g} | " + " | ".join(cells) + " |")
    for part, what in FITS.items():
        cells = ["—" if h["fit"] is None else f"{h['fit'][part]:.3f}" for h in hypotheses_]
        lines.append(f"| RMS log10(sim / paper), {what} | 0 | " + " | ".join(cells) + " |")
    lines += [""] + [f"- {h['key']}: {h['label']}" + (f". Not run: needs {h['needs']}."
                                                       if h["figures"] is None else "")
                     for h in hypotheses_]
    return "\n".join(lines + [""])
