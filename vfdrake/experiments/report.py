"""Results as Markdown: the reproduction's Tables I and II and k_d sweep (``format_tables``,
tables.md) and a sweep's table of variants (``sweep_table``, results.md)."""

from vfdrake.experiments.protocols import (
    PAPER_TABLE_I,
    PAPER_TABLE_II,
    ROW_LABELS,
    TABLE_ROWS,
)

NOT_FINISHED = "(not finished)"
"""A table cell of a trial that did not finish."""
LATCHED_MARK = " (latched: {fault_name})"
"""Appended to the cells of a trial that ended with the controller's fault latched."""


def format_tables(results: dict) -> str:
    """Tables I and II (simulated beside the paper) and the k_d sweep, as Markdown.

    Args:
        results: the results.json dict of ``vfdrake.experiments.reproduce.reproduce``
            (errors in mm and deg, settling times in s, None where a trial never settles).
    """
    lines = []
    for title, group, paper in (("Table I: translational VF", "translational", PAPER_TABLE_I),
                                ("Table II: rotational VF", "rotational", PAPER_TABLE_II)):
        lines += _paper_table(title, results[group], paper)
    lines += _kd_sweep_table(results["kd_sweep"])
    meta = results["meta"]
    quick = " (quick)" if meta["quick"] else ""
    lines += ["", f"{meta['simulated_seconds']:.1f} s simulated in "
                  f"{meta['wall_seconds']:.1f} s of wall time{quick}."]
    lines += [f"Trial {name} failed: {error}" for name, error in meta.get("failed", {}).items()]
    lines += [f"Trial {name} ended with the controller's fault latched: {_fault(fault)}; "
              "its figures are those of a stopped robot."
              for name, fault in meta.get("latched", {}).items()]
    lines += [f"Trial {name} was interrupted (started, not finished)."
              for name in meta.get("not_finished", [])]
    lines += [f"Trial {name} was not started." for name in meta.get("not_started", [])]
    return "\n".join(lines + [""])


def _fault(fields):
    """``NAME (code c), logged from t = T s`` of a row's fault fields."""
    time_s = fields.get("fault_time_s")
    when = "" if time_s is None else f", logged from t = {time_s:g} s"
    return f"{fields.get('fault_name')} (code {fields.get('fault_code')}){when}"


def _latched(row):
    """The mark of a row whose trial ended latched ("" otherwise)."""
    return LATCHED_MARK.format(**row) if row.get("fault_code") else ""


def _paper_table(title, rows, paper):
    """Markdown lines of one of Tables I / II: simulated mean errors beside ``paper``'s."""
    lines = [f"### {title} (mean errors over the trial, eq. 19)", "",
             ("| control | position (mm), sim | position (mm), paper "
              "| orientation (deg), sim | orientation (deg), paper |"),
             "|---|---|---|---|---|"]
    for label in TABLE_ROWS:
        row = rows.get(label)  # None: the trial did not finish
        simulated = [NOT_FINISHED if row is None else f"{row[key]:.4f}{_latched(row)}"
                     for key in ("mean_position_error_mm", "mean_orientation_error_deg")]
        published = ([f"{value:.4f}" for value in paper[label]] if label in paper
                     else ["— (not in the paper)"] * 2)
        lines.append(f"| {ROW_LABELS[label]} | {simulated[0]} | {published[0]} "
                     f"| {simulated[1]} | {published[1]} |")
    return lines + [""]


def _kd_sweep_table(rows):
    """Markdown lines of the section 5.1 k_d sweep."""
    lines = ["### Section 5.1: k_d sweep (manual compensation from 6 mm along z)", "",
             ("| k_d | mean position (mm) | final position (mm) | settles to 10 % at (s) "
              "| mean orientation (deg) |"), "|---|---|---|---|---|"]
    for row in rows:
        settle = row["position_settling_time_s"]
        lines.append(f"| {row['k_d']:g}{_latched(row)} | {row['mean_position_error_mm']:.4f} "
                     f"| {row['final_position_error_mm']:.4f} "
                     f"| {'never' if settle is None else f'{settle:.2f}'} "
                     f"| {row['mean_orientation_error_deg']:.4f} |")
    return lines


def sweep_table(rows: list[dict], columns: list[str]) -> str:
    """A sweep's rows (``vfdrake.experiments.sweep.run_sweep``) as a Markdown table of
    ``columns`` (floats to 4 significant digits, a missing value empty; the status of a
    variant that ended with the controller's fault latched reads ``ok (latched: NAME)``),
    followed by the lists of the variants that failed (with their errors), that ended
    latched (fault and time), and that were interrupted or not started."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        cells = [_cell(row.get(c, "")) + (_latched(row) if c == "status" else "")
                 for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [row for row in rows if row["status"] == "failed"]
    if failed:
        lines += ["", f"{len(failed)} of {len(rows)} variants failed:"]
        lines += [f"- {row['variant']}: {row['error']}" for row in failed]
    latched = [row for row in rows if row.get("fault_code")]
    if latched:
        lines += ["", f"{len(latched)} of {len(rows)} variants ended with the controller's "
                      "fault latched (their metrics are those of a stopped robot):"]
        lines += [f"- {row['variant']}: {_fault(row)}" for row in latched]
    for status, what in (("not_finished", "were interrupted (started, not finished)"),
                         ("not_started", "were not started")):
        names = [row["variant"] for row in rows if row["status"] == status]
        if names:
            lines += ["", f"{len(names)} of {len(rows)} variants {what}:"]
            lines += [f"- {name}" for name in names]
    return "\n".join(lines) + "\n"


def _cell(value):
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
