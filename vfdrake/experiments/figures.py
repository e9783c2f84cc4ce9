"""Results as figures (matplotlib, Agg backend, PNG files): the reproduction's, like the
paper's Figs. 5-8, 10 and 11, plus the section 6 offset trials (``write_reproduction_figures``),
and a sweep's metrics against each swept number (``write_sweep_figures``). Every file is
written atomically (``vfdrake.files.write_atomically``).

The reproduction's curves are the mean over the seeds at each sample, with a shaded band: the
95 % t-interval of that mean (``vfdrake.core.metrics``), the tables' interval; the 3-D tip
path (fig10) is the first seed's.
"""

import math
import pathlib

import numpy as np

from vfdrake.core.metrics import INTERVAL_LEVEL, student_t_quantile
from vfdrake.experiments.protocols import HYBRID, MANUAL_JOINT, MANUAL_SOFT, ROW_LABELS
from vfdrake.files import safe_file_name, write_atomically

COLORS = {"none": "tab:red", "manual": "tab:blue", "autonomous": "tab:green",
          MANUAL_JOINT: "tab:purple", MANUAL_SOFT: "tab:cyan", HYBRID: "tab:orange"}
DASHED = (MANUAL_JOINT, MANUAL_SOFT)
"""Rows drawn dashed: variants of manual that are not in the paper."""


def style(label):
    """Line style of a compensation's curves: the variants of manual dashed, so that they
    read as such."""
    return {"color": COLORS.get(label), "label": ROW_LABELS.get(label, label),
            "linestyle": "--" if label in DASHED else "-"}


def pyplot():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def write_reproduction_figures(out_dir: pathlib.Path, trials: dict) -> list[pathlib.Path]:
    """Writes fig5 ... fig11 and sec6_offset_error PNGs into ``out_dir``.

    Args:
        out_dir: pathlib.Path of an existing directory.
        trials: dict (group, label) -> list of vfdrake.experiments.runner.TrialResult, one
            per seed (the first seed first); group "kd_sweep" (label k_d) or a
            ``vfdrake.experiments.protocols.TABLE_GROUPS`` entry (label a ``GROUP_ROWS``
            entry). The seeds of a row share their sample times.

    Returns:
        list of the written paths.
    """
    plt = pyplot()

    def group(name):
        return {label: results for (g, label), results in trials.items() if g == name}

    seeds = max((len(results) for results in trials.values()), default=1)
    band = f"mean over {seeds} seeds, band: 95 % t-interval" if seeds > 1 else "one seed"
    figures = {
        "fig5_kd_sweep_error.png": _kd_sweep(plt, group("kd_sweep"), band),
        "fig6_translational_position.png": _pose_components(
            plt, group("translational"), "p_WC", 1e3, "TCP position (mm)", "xyz", band),
        "fig7_translational_orientation.png": _pose_components(
            plt, group("translational"), "rpy_WC", np.rad2deg(1.0),
            "TCP orientation, roll-pitch-yaw (deg)", ("roll", "pitch", "yaw"), band),
        "fig8_translational_error.png": _error_norms(
            plt, group("translational"), f"Translational VF: error norms (eq. 19)\n{band}"),
        "fig10_rotational_tip_path.png": _tip_path(plt, group("rotational")),
        "fig11_rotational_error.png": _error_norms(
            plt, group("rotational"), f"Rotational VF: error norms (eq. 19)\n{band}"),
        "sec6_offset_error.png": _error_norms(
            plt, group("offset"),
            f"Sec. 6 proposal (not in the paper), from 20 mm off the fixture\n{band}"),
    }
    paths = []
    for name, figure in figures.items():
        paths.append(save(plt, figure, pathlib.Path(out_dir) / name, dpi=110))
    return paths


def save(plt, figure, path, dpi):
    """Writes ``figure`` as a PNG to ``path`` atomically and closes it; returns ``path``."""
    try:
        return write_atomically(path, lambda file: figure.savefig(file, format="png", dpi=dpi))
    finally:
        plt.close(figure)


def seed_band(series: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mean, low, high) at each sample of ``series`` (one array (N,) per seed, the same
    samples): the mean over the seeds and its 95 % t-interval (low = high = mean with one
    seed)."""
    values = np.asarray(series, dtype=float)
    mean = values.mean(axis=0)
    if len(values) < 2:
        return mean, mean, mean
    t = student_t_quantile(0.5 * (1.0 + INTERVAL_LEVEL), len(values) - 1)
    half = t * values.std(axis=0, ddof=1) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def plot_band(axis, times, series, **line):
    """Plots on ``axis`` the mean of ``series`` (one array per seed) at ``times`` with the
    ``line`` keywords, and its 95 % t-interval as a band (with two seeds or more)."""
    mean, low, high = seed_band(series)
    axis.plot(times, mean, **line)
    if len(series) > 1:
        axis.fill_between(times, low, high, color=line.get("color"), alpha=0.25, linewidth=0)


def _norms(trial):
    return 1e3 * np.linalg.norm(trial.e_V[3:], axis=0), np.rad2deg(
        np.linalg.norm(trial.e_V[:3], axis=0))


def _kd_sweep(plt, trials, band):
    figure, axis = plt.subplots(figsize=(7, 4))
    for k_d, results in sorted(trials.items()):
        plot_band(axis, results[0].times, [_norms(trial)[0] for trial in results],
                   label=f"k_d = {k_d:g}", color=f"C{len(axis.lines)}")
    axis.set(xlabel="time (s)", ylabel="|e_Vp| (mm)",
             title=f"Manual compensation from a 6 mm offset: influence of k_d (cf. Fig. 5)\n"
                   f"{band}")
    axis.legend(fontsize="small")
    axis.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _pose_components(plt, trials, field, scale, ylabel, names, band):
    figure, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for label, results in trials.items():
        values = [scale * (np.unwrap(getattr(trial, field), axis=1) if field == "rpy_WC"
                           else getattr(trial, field)) for trial in results]
        for index, (axis, name) in enumerate(zip(axes, names)):
            plot_band(axis, results[0].times, [v[index] for v in values], **style(label))
            axis.set_ylabel(name)
    axes[0].set_title(f"Translational VF: {ylabel} (cf. Figs. 6-7)\n{band}")
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _error_norms(plt, trials, title):
    figure, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, results in trials.items():
        norms = [_norms(trial) for trial in results]
        plot_band(axes[0], results[0].times, [n[0] for n in norms], **style(label))
        plot_band(axes[1], results[0].times, [n[1] for n in norms], **style(label))
    axes[0].set(ylabel="|e_Vp| (mm)", title=title)
    axes[1].set(ylabel="|e_Vr| (deg)", xlabel="time (s)")
    axes[0].legend(fontsize="small")
    for axis in axes:
        axis.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _tip_path(plt, trials):
    figure = plt.figure(figsize=(7, 6))
    axis = figure.add_subplot(projection="3d")
    for label, results in trials.items():
        p = 1e3 * results[0].p_WC
        axis.plot(p[0], p[1], p[2], **style(label))
    axis.set(xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)",
             title="Rotational VF: tool tip position during the pivot (cf. Fig. 10), "
                   "first seed")
    axis.legend(fontsize="small")
    figure.tight_layout()
    return figure


def write_tornado_figures(out_dir: pathlib.Path, report: dict) -> list[pathlib.Path]:
    """One tornado figure per claim of a sensitivity report
    (``vfdrake.experiments.sensitivity``): for each estimate, a bar from the claim's nominal
    margin to its margin at the low end and one to the high end of the estimate's range
    (log scale; the claim holds left of 1), the estimates sorted by how far they move it.

    Returns:
        the written paths (``tornado_file`` names).
    """
    plt = pyplot()
    paths = []
    for claim in report["claims"]:
        figure = _tornado(plt, report, claim)
        paths.append(save(plt, figure, pathlib.Path(out_dir) / tornado_file(claim["key"]),
                           dpi=100))
    return paths


def tornado_file(claim_key: str) -> str:
    """The file name of a claim's tornado figure."""
    return safe_file_name(f"tornado_{claim_key}") + ".png"


def _tornado(plt, report, claim):
    variants, key = report["variants"], claim["key"]
    nominal = variants["nominal"]["verdicts"][key]["margin"]
    ends = {e["key"]: [variants[f"{e['key']} {end}"]["verdicts"][key]["margin"]
                       for end in ("low", "high")] for e in report["estimates"]}

    def spread(item):
        if not (nominal is not None and math.isfinite(nominal) and nominal > 0):
            return 0.0
        finite = [m for m in item[1] if m is not None and math.isfinite(m) and m > 0]
        return max((abs(math.log(m / nominal)) for m in finite), default=0.0)

    ordered = sorted(ends.items(), key=spread)
    figure, axis = plt.subplots(figsize=(7.5, 0.45 * len(ordered) + 1.8))
    for row, (name, margins) in enumerate(ordered):
        for margin, color, end, offset in zip(margins, ("tab:blue", "tab:red"),
                                              ("low", "high"), (0.2, -0.2)):
            if margin is not None and math.isfinite(margin) and margin > 0:
                axis.barh(row + offset, margin - nominal, left=nominal, height=0.4,
                          color=color, alpha=0.8,
                          label=f"{end} end of the range" if row == len(ordered) - 1 else None)
    axis.axvline(nominal, color="black", linewidth=1, label=f"nominal ({nominal:.2f})")
    axis.axvline(1.0, color="tab:gray", linestyle="--", label="1: the claim holds to the left")
    axis.set_xscale("log")
    axis.xaxis.set_major_formatter("{x:g}")
    axis.xaxis.set_minor_formatter("{x:g}")
    axis.tick_params(axis="x", which="minor", labelsize="x-small")
    axis.set_yticks(range(len(ordered)), [name + _undecided(margins)
                                          for name, margins in ordered], fontsize="small")
    axis.set_xlabel("margin: largest ratio of a figure to its bound")
    axis.set_title(f"{key} (sec. {claim['section']})", fontsize="medium")
    axis.legend(fontsize="x-small", loc="lower right")
    axis.grid(alpha=0.3, axis="x")
    figure.tight_layout()
    return figure


def _undecided(margins):
    """`` (? low)``, `` (? high)``, `` (? both)`` for the ends where a claim is not decided."""
    ends = [end for end, m in zip(("low", "high"), margins) if m is None or not math.isfinite(m)]
    return "" if not ends else f" (? {ends[0] if len(ends) == 1 else 'both'})"


def write_sweep_figures(out_dir: pathlib.Path, rows: list[dict], metrics: list[str],
                        swept_fields: list[str], axes: dict) -> list[pathlib.Path]:
    """Writes one PNG per numeric swept field: each metric against that field, one line per
    combination of the other swept fields, mean over seeds, min/max bars (failed variants
    and non-finite values left out).

    Args:
        out_dir: an existing directory.
        rows: the sweep's rows (``vfdrake.experiments.sweep.run_sweep``).
        metrics: the metric names to plot, one panel each.
        swept_fields: every swept field path (the rows' keys of the swept values).
        axes: field path -> (x-axis label, file name) of each figure to write.

    Returns:
        list of the written paths.
    """
    plt = pyplot()
    ok_rows = [row for row in rows if row["status"] == "ok"]
    paths = []
    for field_path, (xlabel, name) in axes.items():
        others = [p for p in swept_fields if p != field_path]
        figure = _sweep_figure(plt, ok_rows, field_path, others, metrics, xlabel)
        paths.append(save(plt, figure, pathlib.Path(out_dir) / name, dpi=100))
    return paths


def _sweep_figure(plt, rows, field_path, others, metrics, xlabel):
    panels = max(len(metrics), 1)
    figure, axes = plt.subplots(1, panels, squeeze=False, figsize=(4.5 * panels, 3.5))
    for axis, metric in zip(axes[0], metrics):
        for key in sorted({tuple(row[p] for p in others) for row in rows}):
            group = [row for row in rows if tuple(row[p] for p in others) == key]
            xs, means, lows, highs = _seed_statistics(group, field_path, metric)
            label = ", ".join(f"{p}={v}" for p, v in zip(others, key)) or None
            axis.errorbar(xs, means, yerr=[lows, highs], marker="o", capsize=3, label=label)
        axis.set_xlabel(xlabel)
        axis.set_ylabel(metric)
        axis.grid(True, alpha=0.3)
        if others:
            axis.legend(fontsize="small")
    figure.tight_layout()
    return figure


def _seed_statistics(rows, field_path, metric):
    """Per value of ``field_path``: (values, means, mean - min, max - mean) of ``metric``
    over the rows (the seeds), non-finite values left out."""
    finite = [row for row in rows if math.isfinite(row.get(metric, math.nan))]
    xs = sorted({row[field_path] for row in finite})
    means, lows, highs = [], [], []
    for x in xs:
        values = [row[metric] for row in finite if row[field_path] == x]
        mean = sum(values) / len(values)
        means.append(mean)
        lows.append(mean - min(values))
        highs.append(max(values) - mean)
    return xs, means, lows, highs
