"""Results as Markdown: the reproduction's Tables I and II, their readings of eqs. 12-14, the
section 6 offset trials and the k_d sweep (``format_tables``, tables.md) and a sweep's table of
variants (``sweep_table``, results.md)."""

from vfdrake.core.metrics import READINGS
from vfdrake.experiments.protocols import (
    GROUP_ROWS,
    PAPER_TABLE_I,
    PAPER_TABLE_II,
    ROW_LABELS,
)
from vfdrake.experiments.spread import half_width

NOT_FINISHED = "(not finished)"
"""A table cell of a trial that did not finish."""
LATCHED_MARK = " (latched: {fault_name})"
"""Appended to the cells of a trial that ended with the controller's fault latched."""
NOT_IN_PAPER = "— (not in the paper)"
"""The paper's cell of a row the paper does not have."""


def format_tables(results: dict) -> str:
    """Tables I and II (simulated beside the paper), the readings of eqs. 12-14, the section
    6 offset trials and the k_d sweep, as Markdown. Each simulated figure is the mean over
    the seeds ``± `` half the width of its 95 % t-interval (none with one seed).

    Args:
        results: the results.json dict of ``vfdrake.experiments.reproduce.reproduce``
            (errors in mm and deg, settling times in s, None where a trial never settles).
    """
    meta = results["meta"]
    seeds = meta.get("seeds", [])
    lines = [f"Each figure: the mean over {len(seeds)} seed(s) ({_seed_range(seeds)}) ± half "
             "the width of its 95 % t-interval of the mean (Student t, n - 1 degrees of "
             "freedom); eq. 19's norms of e_V, averaged over each trial from the grasp on.", ""]
    for title, group, paper in (("Table I: translational VF", "translational", PAPER_TABLE_I),
                                ("Table II: rotational VF", "rotational", PAPER_TABLE_II)):
        lines += _paper_table(title, group, results[group], paper)
        lines += _readings_table(group, results[group], paper)
    lines += _offset_table(results.get("offset", {}))
    lines += _kd_sweep_table(results["kd_sweep"])
    quick = " (quick)" if meta["quick"] else ""
    lines += ["", f"{meta['simulated_seconds']:.1f} s simulated in "
                  f"{meta['wall_seconds']:.1f} s of wall time{quick}"
                  f"{_load(meta.get('load_average'))}."]
    lines += [f"Trial {name} failed: {error}" for name, error in meta.get("failed", {}).items()]
    lines += [f"Trial {name} ended with the controller's fault latched: {_fault(fault)}; "
              "its figures are those of a stopped robot."
              for name, fault in meta.get("latched", {}).items()]
    lines += [f"Trial {name} was interrupted (started, not finished)."
              for name in meta.get("not_finished", [])]
    lines += [f"Trial {name} was not started." for name in meta.get("not_started", [])]
    return "\n".join(lines + [""])


def _seed_range(seeds):
    """``seeds 0-9`` (a run of integers) or the list."""
    if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"seeds {seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else f"seed {seeds[0]}"
    return "seeds " + ", ".join(map(str, seeds))


def _load(load_average):
    return "" if not load_average else f", load average {load_average[0]:.2f}"


def _fault(fields):
    """``NAME (code c), logged from t = T s`` of a row's fault fields."""
    time_s = fields.get("fault_time_s")
    when = "" if time_s is None else f", logged from t = {time_s:g} s"
    return f"{fields.get('fault_name')} (code {fields.get('fault_code')}){when}"


def _latched(row):
    """The mark of a row whose trial ended latched ("" otherwise)."""
    return LATCHED_MARK.format(**row) if row.get("fault_code") else ""


def cell(row: dict | None, name: str, digits: int = 4) -> str:
    """A table cell: ``row``'s metric ``name`` as ``mean ± half-width`` (``mean`` alone with
    one seed), ``never`` for a settling time no seed reached (with ``(k of n seeds)`` when
    only some did), the latched mark, or ``(not finished)`` when ``row`` is None."""
    if row is None:
        return NOT_FINISHED
    mean, half = row.get(name), half_width(row, name)
    if mean is None:
        return "never" + _latched(row) if name in row else "—"
    text = f"{mean:.{digits}f}" + ("" if half is None else f" ± {half:.{digits}f}")
    values = row.get("per_seed", {}).get(name, [])
    missing = sum(value is None for value in values)
    if missing:
        text += f" ({len(values) - missing} of {len(values)} seeds)"
    return text + _latched(row)


def _paper_table(title, group, rows, paper):
    """Markdown lines of one of Tables I / II: simulated mean errors beside ``paper``'s."""
    lines = [f"### {title} (mean errors over the trial, eq. 19)", "",
             ("| control | position (mm), sim | position (mm), paper "
              "| orientation (deg), sim | orientation (deg), paper |"),
             "|---|---|---|---|---|"]
    for label in GROUP_ROWS[group]:
        row = rows.get(label)  # None: the trial did not finish
        published = ([f"{value:.4f}" for value in paper[label]] if label in paper
                     else [NOT_IN_PAPER] * 2)
        lines.append(f"| {ROW_LABELS[label]} | {cell(row, 'mean_position_error_mm')} "
                     f"| {published[0]} | {cell(row, 'mean_orientation_error_deg')} "
                     f"| {published[1]} |")
    return lines + [""]


def _readings_table(group, rows, paper):
    """Markdown lines: the mean orientation error of each row under each reading of eqs.
    12-14 (``vfdrake.core.metrics.READINGS``), beside the paper's."""
    names = list(READINGS)
    lines = ["Orientation (deg) of the table above under each reading of eqs. 12-14 (the "
             "position column is the same in every reading), and the largest ratio of the "
             "two eq. 14 readings at one sample:", "",
             "| control | " + " | ".join(READINGS[name] for name in names)
             + " | largest ratio, P_V e_r / swing-twist | paper |",
             "|---|" + "---|" * (len(names) + 2)]
    for label in GROUP_ROWS[group]:
        row = rows.get(label)
        published = f"{paper[label][1]:.4f}" if label in paper else NOT_IN_PAPER
        lines.append(f"| {ROW_LABELS[label]} | "
                     + " | ".join(cell(row, name) for name in names)
                     + f" | {cell(row, 'max_orientation_reading_ratio', 2)} | {published} |")
    return lines + [""]


def _offset_table(rows):
    """Markdown lines of the section 6 offset trials (not in the paper)."""
    lines = ["### Section 6 proposal, not in the paper: from 20 mm off the fixture along z "
             "(translational VF)", "",
             "| control | mean position (mm) | final position (mm) | mean orientation (deg) |",
             "|---|---|---|---|"]
    for label in GROUP_ROWS["offset"]:
        row = rows.get(label)
        lines.append(f"| {ROW_LABELS[label]} | {cell(row, 'mean_position_error_mm')} "
                     f"| {cell(row, 'final_position_error_mm')} "
                     f"| {cell(row, 'mean_orientation_error_deg')} |")
    return lines + [""]


def _kd_sweep_table(rows):
    """Markdown lines of the section 5.1 k_d sweep."""
    lines = ["### Section 5.1: k_d sweep (manual compensation from 6 mm along z)", "",
             ("| k_d | mean position (mm) | final position (mm) | settles to 10 % at (s) "
              "| mean orientation (deg) |"), "|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['k_d']:g}{_latched(row)} | {cell(row, 'mean_position_error_mm')} "
                     f"| {cell(row, 'final_position_error_mm')} "
                     f"| {cell(row, 'position_settling_time_s', 2)} "
                     f"| {cell(row, 'mean_orientation_error_deg')} |")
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
