"""Results as figures (matplotlib, Agg backend, PNG files): the reproduction's, like the
paper's Figs. 5-8, 10 and 11 (``write_reproduction_figures``), and a sweep's metrics against
each swept number (``write_sweep_figures``). Every file is written atomically
(``vfdrake.files.write_atomically``)."""

import math
import pathlib

import numpy as np

from vfdrake.experiments.protocols import MANUAL_JOINT, ROW_LABELS
from vfdrake.files import write_atomically

COLORS = {"none": "tab:red", "manual": "tab:blue", "autonomous": "tab:green",
          MANUAL_JOINT: "tab:purple"}


def _style(label):
    """Line style of a compensation's curves: the extra row (eq. 15 as one 6-D direction)
    dashed, so that it reads as a variant of manual."""
    return {"color": COLORS.get(label), "label": ROW_LABELS.get(label, label),
            "linestyle": "--" if label == MANUAL_JOINT else "-"}


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def write_reproduction_figures(out_dir: pathlib.Path, trials: dict) -> list[pathlib.Path]:
    """Writes fig5 ... fig11 PNGs into ``out_dir``.

    Args:
        out_dir: pathlib.Path of an existing directory.
        trials: dict (group, label) -> vfdrake.experiments.runner.TrialResult; group
            "kd_sweep" (label k_d), "translational" or "rotational" (label a
            ``vfdrake.experiments.protocols.TABLE_ROWS`` entry).

    Returns:
        list of the written paths.
    """
    plt = _pyplot()

    def group(name):
        return {label: result for (g, label), result in trials.items() if g == name}

    figures = {
        "fig5_kd_sweep_error.png": _kd_sweep(plt, group("kd_sweep")),
        "fig6_translational_position.png": _pose_components(
            plt, group("translational"), "p_WC", 1e3, "TCP position (mm)", "xyz"),
        "fig7_translational_orientation.png": _pose_components(
            plt, group("translational"), "rpy_WC", np.rad2deg(1.0),
            "TCP orientation, roll-pitch-yaw (deg)", ("roll", "pitch", "yaw")),
        "fig8_translational_error.png": _error_norms(plt, group("translational"),
                                                     "Translational VF: error norms (eq. 19)"),
        "fig10_rotational_tip_path.png": _tip_path(plt, group("rotational")),
        "fig11_rotational_error.png": _error_norms(plt, group("rotational"),
                                                   "Rotational VF: error norms (eq. 19)"),
    }
    paths = []
    for name, figure in figures.items():
        paths.append(_save(plt, figure, pathlib.Path(out_dir) / name, dpi=110))
    return paths


def _save(plt, figure, path, dpi):
    """Writes ``figure`` as a PNG to ``path`` atomically and closes it; returns ``path``."""
    try:
        return write_atomically(path, lambda file: figure.savefig(file, format="png", dpi=dpi))
    finally:
        plt.close(figure)


def _norms(trial):
    return 1e3 * np.linalg.norm(trial.e_V[3:], axis=0), np.rad2deg(
        np.linalg.norm(trial.e_V[:3], axis=0))


def _kd_sweep(plt, trials):
    figure, axis = plt.subplots(figsize=(7, 4))
    for k_d, trial in sorted(trials.items()):
        axis.plot(trial.times, _norms(trial)[0], label=f"k_d = {k_d:g}")
    axis.set(xlabel="time (s)", ylabel="|e_Vp| (mm)",
             title="Manual compensation from a 6 mm offset: influence of k_d (cf. Fig. 5)")
    axis.legend(fontsize="small")
    axis.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _pose_components(plt, trials, field, scale, ylabel, names):
    figure, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for label, trial in trials.items():
        values = scale * np.unwrap(getattr(trial, field), axis=1) if field == "rpy_WC" \
            else scale * getattr(trial, field)
        for axis, row, name in zip(axes, values, names):
            axis.plot(trial.times, row, **_style(label))
            axis.set_ylabel(name)
    axes[0].set_title(f"Translational VF: {ylabel} (cf. Figs. 6-7)")
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
    figure.tight_layout()
    return figure


def _error_norms(plt, trials, title):
    figure, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, trial in trials.items():
        position, orientation = _norms(trial)
        axes[0].plot(trial.times, position, **_style(label))
        axes[1].plot(trial.times, orientation, **_style(label))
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
    for label, trial in trials.items():
        p = 1e3 * trial.p_WC
        axis.plot(p[0], p[1], p[2], **_style(label))
    axis.set(xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)",
             title="Rotational VF: tool tip position during the pivot (cf. Fig. 10)")
    axis.legend(fontsize="small")
    figure.tight_layout()
    return figure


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
    plt = _pyplot()
    ok_rows = [row for row in rows if row["status"] == "ok"]
    paths = []
    for field_path, (xlabel, name) in axes.items():
        others = [p for p in swept_fields if p != field_path]
        figure = _sweep_figure(plt, ok_rows, field_path, others, metrics, xlabel)
        paths.append(_save(plt, figure, pathlib.Path(out_dir) / name, dpi=100))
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
