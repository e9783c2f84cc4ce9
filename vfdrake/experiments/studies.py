"""Studies beyond the paper (``vfdrake studies``): a curved path, graded guidance, the hybrid
law's threshold and a region, each trial run once per seed with the reproduction's machinery
(``runner.simulate``, the executors, ``spread.aggregate``'s rows with 95 % t-intervals).

- ``path``: the path fixture along a quarter circle (models/scenarios/path_arc.yaml), none /
  manual / autonomous: mean and final deviation from the curve, progress rate along it.
- ``graded``: the translational trial (translational.yaml) with c_V in ``C_V_VALUES`` for
  manual and autonomous, testing sec. 5's sentence on soft guidance (``CLAIMS``).
- ``hybrid``: the sec. 6 offset trial (offset.yaml) with the hybrid's switch threshold
  ``hybrid_manual_above`` in ``HYBRID_THRESHOLDS`` (``hybrid_autonomous_below`` half of it),
  beside manual and autonomous: when the switch to autonomous happens and what it costs.
- ``region``: the cone region (region_cone.yaml), none / manual / autonomous: time outside
  the region and the worst excursion.

None of these is one of the paper's experiments; their tables say so. Writes results.json,
tables.md, claims.md, figures (PNG) and, for the first seed, Meshcat replays.
"""

import dataclasses
import math
import pathlib

import numpy as np

from vfdrake.experiments import figures, runner
from vfdrake.experiments.claims import Claim, Verdict
from vfdrake.experiments.executors import check_executor_options
from vfdrake.experiments.protocols import SCENARIO_DIR, Trial, check_seeds, time_scaled
from vfdrake.experiments.report import cell
from vfdrake.experiments.reproduce import by_row, reproduction_meta, run_seeded_trials
from vfdrake.experiments.spread import aggregate, seed_view

C_V_VALUES = (0.0, 0.25, 0.5, 0.75, 1.0)
"""The graded-guidance sweep's c_V (0 hard guidance, 1 none)."""
HYBRID_THRESHOLDS = (0.5, 1.0, 1.5, 2.5)
"""The hybrid sweep's ``hybrid_manual_above`` (weighted error units: x manual_error_length,
10 mm by default); ``hybrid_autonomous_below`` is half of each."""
STUDY_FILES = {"path": "path_arc.yaml", "graded": "translational.yaml",
               "hybrid": "offset.yaml", "region": "region_cone.yaml"}
"""Each study's scenario file (models/scenarios/)."""
QUICK_TIME_SCALE = {"path": 0.5, "graded": 0.2, "hybrid": 0.5, "region": 0.5}
"""Per study: the quick trial's length after the grasp, and its motion, as a fraction (the
hand's speeds kept, ``protocols.time_scaled``)."""
SEEDS, QUICK_SEEDS = 10, 2
"""Seeds per trial of ``vfdrake studies`` and of ``--quick``."""
POSITION = "mean_position_error_mm"


def _graded_label(compensation, c_V):
    return f"{compensation}_cV{c_V:g}"


def _hybrid_label(threshold):
    return f"hybrid_above{threshold:g}"


def study_scenarios(quick: bool = False) -> list[tuple[str, str, object]]:
    """Every study's trials for one seed (the files'): (study, label, Scenario)."""
    from vfdrake.sim.scenario import LoadScenario  # here: the labels need no pydrake

    def base(study):
        scenario = LoadScenario(SCENARIO_DIR / STUDY_FILES[study])
        return time_scaled(scenario, QUICK_TIME_SCALE[study]) if quick else scenario

    def variant(scenario, label, compensation, **controller):
        return dataclasses.replace(
            scenario, name=f"{scenario.name}_{label}", compensation=compensation,
            controller=dataclasses.replace(scenario.controller, **controller))

    trials = []
    for study in ("path", "region"):
        scenario = base(study)
        trials += [(study, row, variant(scenario, row, row))
                   for row in ("none", "manual", "autonomous")]
    graded = base("graded")
    trials += [("graded", _graded_label(row, c_V), variant(graded, _graded_label(row, c_V), row,
                                                           c_V=c_V))
               for row in ("manual", "autonomous") for c_V in C_V_VALUES]
    hybrid = base("hybrid")
    trials += [("hybrid", row, variant(hybrid, row, row)) for row in ("manual", "autonomous")]
    trials += [("hybrid", _hybrid_label(above), variant(
        hybrid, _hybrid_label(above), "hybrid", hybrid_manual_above=above,
        hybrid_autonomous_below=0.5 * above)) for above in HYBRID_THRESHOLDS]
    return trials


def seeded_study_trials(quick: bool = False, seeds: int | None = None) -> list[Trial]:
    """``study_scenarios`` once per seed, seed-major, named ``<name>_seed<seed>``; ``seeds``
    None: SEEDS (QUICK_SEEDS when quick); ValueError naming ``--seeds`` out of range."""
    count = check_seeds(QUICK_SEEDS if quick and seeds is None else
                        SEEDS if seeds is None else seeds)
    return [Trial(study, label, scenario.seed + i, dataclasses.replace(
                scenario, seed=scenario.seed + i, name=f"{scenario.name}_seed{scenario.seed + i}"))
            for i in range(count) for study, label, scenario in study_scenarios(quick)]


def switch_time(result, scenario) -> float | None:
    """s: when the hybrid law's switch (replayed on the logged e_V, at the log period's
    resolution) first goes from manual to autonomous after the grasp; None if it never does."""
    from vfdrake.core.admittance import MANUAL, AdmittanceLaw

    law, mode = AdmittanceLaw(scenario.controller), MANUAL
    for t, e_V in zip(result.times, result.e_V.T):
        if t < scenario.hand.grasp_time - 1e-9:
            continue
        mode = law.next_mode(mode, e_V)
        if mode != MANUAL:
            return float(t)
    return None


def studies(out_dir, quick: bool = False, workers: int | None = 2, replay: bool = True,
            progress=None, seeds: int | None = None, dask_address: str | None = None) -> dict:
    """Runs every study's trials once per seed; writes results.json (rewritten as each
    trial finishes), tables.md, claims.md and the figures to ``out_dir`` (and replays of the
    first seed into ``out_dir/replays`` when ``replay``). Arguments as
    ``vfdrake.experiments.reproduce.reproduce``'s; returns the results dict: per study,
    label -> row (``spread.aggregate``), and ``meta``.

    Raises:
        ValueError: bad ``workers`` / ``dask_address`` / ``seeds`` / ``out_dir``, before
            anything runs.
        ReproductionFailed: some trials raised (the others' results written).
    """
    check_executor_options(dask_address, workers)
    trials = seeded_study_trials(quick, seeds)
    results, outcomes = run_seeded_trials(
        trials, out_dir, _simulate, lambda *run: _results(trials, *run, quick),
        {"tables.md": format_tables, "claims.md": format_claims},
        replay=replay, workers=workers, dask_address=dask_address, progress=progress)
    write_figures(out_dir, by_row(trials, outcomes))
    return results


def _simulate(scenario, replay_path):
    """One trial (in a worker): ``runner.simulate`` with the hybrid's switch time added."""
    result = runner.simulate(scenario, replay_path=replay_path)
    if scenario.compensation == "hybrid":
        result.metrics["switch_time_s"] = switch_time(result, scenario)
    return result


def _results(trials, outcomes, failed, started, wall_seconds, quick):
    runs = {}
    for i, outcome in outcomes.items():
        runs.setdefault(trials[i][:2], []).append(
            (trials[i].seed, {**outcome.metrics, **outcome.fault_fields()}))
    results = {study: {} for study in STUDY_FILES}
    for study, label in dict.fromkeys(tuple(trial[:2]) for trial in trials):
        if (study, label) in runs:
            results[study][label] = aggregate(runs[study, label])
    results["meta"] = reproduction_meta(trials, outcomes, failed, started, quick, wall_seconds)
    return results


def _table(title, rows, columns):
    """A Markdown table of ``rows`` (label -> row): one line per label, ``columns`` a list
    of (header, metric, digits)."""
    lines = ["", f"### {title}", "", "| trial | " + " | ".join(c[0] for c in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for label, row in rows.items():
        lines.append(f"| {label} | " + " | ".join(cell(row, metric, digits)
                                                   for _, metric, digits in columns) + " |")
    return lines


def format_tables(results: dict) -> str:
    """tables.md: one table per study, each figure the mean over the seeds ± half its 95 %
    t-interval."""
    meta = results["meta"]
    deviation = [("mean deviation (mm)", POSITION, 4),
                 ("final deviation (mm)", "final_position_error_mm", 4)]
    lines = [f"Studies beyond the paper (none of these is one of its experiments). Each figure: "
             f"the mean over {len(meta['seeds'])} seed(s) ± half the width of its 95 % "
             "t-interval of the mean; from the grasp on."]
    lines += _table("Curved path (quarter circle, 100 mm radius; path_arc.yaml)",
                    results["path"], deviation + [
                        ("progress rate (mm/s)", "path_progress_rate_mm_s", 2),
                        ("farthest point (fraction)", "path_max_fraction", 3),
                        ("mean orientation error (deg)", "mean_orientation_error_deg", 4)])
    lines += _table("Graded guidance, c_V (translational.yaml)", results["graded"], deviation
                    + [("max deviation (mm)", "max_position_error_mm", 4)])
    lines += _table("Hybrid threshold (offset.yaml, 20 mm off the fixture; hybrid_aboveX: "
                    "manual above X, autonomous below X/2, x 10 mm)", results["hybrid"],
                    deviation + [("settling time (s)", "position_settling_time_s", 2),
                                 ("switch to autonomous (s)", "switch_time_s", 2)])
    lines += _table("Region (cone, 15 deg about the vertical; region_cone.yaml)",
                    results["region"], [
                        ("time outside (s)", "region_time_outside_s", 2),
                        ("fraction outside", "region_fraction_outside", 3),
                        ("worst excursion (mm)", "region_worst_excursion_mm", 4)])
    lines += ["", f"{meta['simulated_seconds']:.1f} s simulated in {meta['wall_seconds']:.1f} s "
                  f"of wall time{' (quick)' if meta['quick'] else ''}."]
    lines += [f"Trial {name} failed: {error}" for name, error in meta["failed"].items()]
    lines += [f"Trial {name} ended with the controller's fault latched." for name in
              meta["latched"]]
    return "\n".join(lines + [""])


class _Missing(LookupError):
    """A row a check needs did not finish."""


def _value(results, study, label, metric=POSITION):
    value = results.get(study, {}).get(label, {}).get(metric)
    if value is None:
        raise _Missing(f"{study} {label} {metric}")
    return value


def _path_tenth(results):
    none, autonomous = (_value(results, "path", row) for row in ("none", "autonomous"))
    ratio = autonomous / none if none else math.inf
    return Verdict(ratio <= 0.1, ratio / 0.1, f"path mean deviation: none {none:.3f} mm, "
                   f"autonomous {autonomous:.3f} mm ({ratio:.3f}x)")


def _soft_guidance(results):
    ratios, texts = [], []
    for row in ("manual", "autonomous"):
        hard = _value(results, "graded", _graded_label(row, 0.0))
        soft = [_value(results, "graded", _graded_label(row, c)) for c in C_V_VALUES[1:-1]]
        ratios += [1.5 * hard / value if value else math.inf for value in soft]
        texts.append(f"{row}: c_V 0 {hard:.3f} mm, " + ", ".join(
            f"{c:g} {value:.3f} mm" for c, value in zip(C_V_VALUES[1:-1], soft)))
    margin = max(ratios)
    return Verdict(margin < 1.0, margin, "; ".join(texts))


def _hybrid_holds(results):
    autonomous = _value(results, "hybrid", "autonomous", "final_position_error_mm")
    ratios, texts = [], []
    for above in HYBRID_THRESHOLDS:
        label = _hybrid_label(above)
        start = _value(results, "hybrid", label, "initial_position_error_mm")
        final = _value(results, "hybrid", label, "final_position_error_mm")
        ratios += [final / (0.1 * start), final / (2.0 * autonomous) if autonomous else math.inf]
        texts.append(f"{label} final {final:.3f} mm")
    margin = max(ratios)
    return Verdict(margin < 1.0, margin, f"autonomous final {autonomous:.3f} mm; "
                   + ", ".join(texts))


CLAIMS = (
    Claim("path_autonomous_tenth", "issue (not the paper)",
          "On the curve, autonomous compensation's mean deviation is at most a tenth of no "
          "compensation's.", "path: autonomous mean deviation <= 0.1x none's", _path_tenth),
    Claim("soft_guidance_allows_deviation", "5.2 (not measured in the paper)",
          "Any soft guidance level, 0 < c_V < 1, would allow deviations along the "
          "non-preferred subspace.",
          "graded: for manual and for autonomous, the mean deviation at each c_V in "
          "{0.25, 0.5, 0.75} above 1.5x that at c_V = 0", _soft_guidance),
    Claim("hybrid_gets_there_at_every_threshold", "6 (a proposal, not measured in the paper)",
          "Once the preferred subspace is reached [...] autonomous compensation becomes "
          "active.", "hybrid: at every threshold the final deviation below 0.1x the start "
          "and below 2x autonomous's", _hybrid_holds),
)
"""The studies' checks: stated once, never tuned to a result."""


def _evaluate(claim, results):
    try:
        return claim.check(results)
    except _Missing as missing:
        return Verdict(None, math.nan, f"not decided: {missing} did not finish")


def format_claims(results: dict) -> str:
    """claims.md: each check's verdict on the means and on each seed alone."""
    seeds = results["meta"]["seeds"]
    lines = ["### Checks of the studies (beyond the paper)", "",
             f"On the means over {len(seeds)} seed(s) and on each seed alone; margin: the "
             "largest ratio of a figure to its bound (below 1 it holds).", "",
             "| source | statement | check | holds (means) | seeds holding | margin | figures |",
             "|---|---|---|---|---|---|---|"]
    for claim in CLAIMS:
        verdict = _evaluate(claim, results)
        per_seed = [_evaluate(claim, _seed_results(results, seed)) for seed in seeds]
        holds = {True: "yes", False: "**no**", None: "not decided"}[verdict.holds]
        lines.append(f"| {claim.section} | {claim.quote} | {claim.check_text} | {holds} "
                     f"| {sum(v.holds is True for v in per_seed)} of {len(per_seed)} "
                     f"| {verdict.margin:.2f} | {verdict.figures} |")
    return "\n".join(lines + [""])


def _seed_results(results, seed):
    return {study: {label: view for label, row in results.get(study, {}).items()
                    if (view := seed_view(row, seed)) is not None} for study in STUDY_FILES}


def write_figures(out_dir: pathlib.Path, trials: dict) -> list[pathlib.Path]:
    """studies_path_deviation.png, studies_region_distance.png (curves: mean over the
    seeds, band its 95 % t-interval), studies_graded_cV.png and studies_hybrid.png (each
    row's mean over the seeds); ``trials``: (study, label) -> TrialResults, one per seed."""
    plt = figures.pyplot()
    paths = []
    for study, name, ylabel, series in (
            ("path", "studies_path_deviation.png", "deviation from the curve |e_Vp| (mm)",
             lambda r: 1e3 * np.linalg.norm(r.e_V[3:], axis=0)),
            ("region", "studies_region_distance.png", "signed distance to the cone (mm, > 0 "
             "outside)", lambda r: 1e3 * r.guidance[0])):
        figure, axis = plt.subplots(figsize=(7, 4))
        for (group, label), results in trials.items():
            if group == study:
                figures.plot_band(axis, results[0].times, [series(r) for r in results],
                                  **figures.style(label))
        axis.set(xlabel="time (s)", ylabel=ylabel, title=f"{study} study (not in the paper)")
        axis.legend()
        paths.append(figures.save(plt, figure, pathlib.Path(out_dir) / name, dpi=110))
    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for row in ("manual", "autonomous"):
        means = [_mean(trials, "graded", _graded_label(row, c), POSITION) for c in C_V_VALUES]
        axes[0].plot(C_V_VALUES, means, marker="o", **figures.style(row))
    axes[0].set(xlabel="c_V", ylabel="mean deviation (mm)", title="graded guidance")
    axes[0].legend()
    for metric, label in (("final_position_error_mm", "final deviation (mm)"),
                          ("switch_time_s", "switch to autonomous (s)")):
        values = [_mean(trials, "hybrid", _hybrid_label(above), metric)
                  for above in HYBRID_THRESHOLDS]
        axes[1].plot([10 * above for above in HYBRID_THRESHOLDS], values, marker="o",
                     label=label)
    axes[1].set(xlabel="hybrid switch to manual above (mm)", title="hybrid threshold")
    axes[1].legend()
    paths.append(figures.save(plt, figure, pathlib.Path(out_dir) / "studies_sweeps.png",
                              dpi=110))
    return paths


def _mean(trials, study, label, metric):
    values = [r.metrics.get(metric) for r in trials.get((study, label), [])]
    values = [v for v in values if v is not None and math.isfinite(v)]
    return float(np.mean(values)) if values else math.nan
