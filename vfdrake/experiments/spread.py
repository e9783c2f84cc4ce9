"""The spread over seeds of a reproduction row: one results.json row from its seeds' metrics.

A row of results.json (a Table I / II row, a k_d of the sweep, an offset trial) is the
aggregate of that trial run once per seed (``aggregate``): every metric's key holds the mean
over the seeds, ``<metric>_ci95`` beside it the 95 % t-interval of that mean ``[low, high]``
(``vfdrake.core.metrics.mean_interval``; null with fewer than two finite values), and the
row carries ``n_seeds``, ``seeds`` and ``per_seed`` (metric -> the value of each seed, in
``seeds`` order; null where a trial never settles). A metric that is not finite for some
seeds (a settling time that never comes) is averaged over the others; ``per_seed`` shows
which.

The fault fields of a row are those of its first seed that ended with the controller's
fault latched (0, "OK", None when none did); ``latched_seeds`` lists them.
"""

import math

from vfdrake.core.metrics import mean_interval
from vfdrake.experiments.protocols import TABLE_GROUPS
from vfdrake.experiments.runner import FAULT_FIELDS

INTERVAL_SUFFIX = "_ci95"
"""The key beside a metric's mean that holds its 95 % t-interval ``[low, high]``."""
SPREAD_KEYS = ("n_seeds", "seeds", "per_seed", "latched_seeds")
"""The keys of a row that describe its seeds rather than a metric."""
OK_FAULT = {"fault_code": 0, "fault_name": "OK", "fault_time_s": None}


def aggregate(runs: list[tuple[int, dict]]) -> dict:
    """One results.json row from ``runs``: (seed, metrics) of each finished seed of a trial,
    metrics being a trial's ``metrics`` (eq. 19 figures in mm, deg and s, and the fault
    fields). See the module docstring for the row's keys."""
    runs = sorted(runs, key=lambda run: run[0])
    names = [name for name in runs[0][1] if name not in FAULT_FIELDS] if runs else []
    row, per_seed = {}, {}
    for name in names:
        values = [_finite_or_none(metrics.get(name)) for _, metrics in runs]
        mean, low, high = mean_interval(values)
        row[name] = _finite_or_none(mean)
        row[name + INTERVAL_SUFFIX] = None if math.isnan(low) else [low, high]
        per_seed[name] = values
    latched = [(seed, metrics) for seed, metrics in runs if metrics.get("fault_code")]
    first = latched[0][1] if latched else OK_FAULT
    row.update({field: first.get(field) for field in FAULT_FIELDS})
    row.update({"n_seeds": len(runs), "seeds": [seed for seed, _ in runs],
                "latched_seeds": [seed for seed, _ in latched], "per_seed": per_seed})
    return row


def group_rows(trials: list, runs: dict) -> dict:
    """The rows of results.json: ``kd_sweep`` (a list of rows, each with its ``k_d``) and one
    dict label -> row per ``TABLE_GROUPS`` entry, each row the ``aggregate`` of its seeds.

    Args:
        trials: the run's ``protocols.Trial``s (their order sets the rows' order).
        runs: index into ``trials`` -> the trial's metrics (the fault fields included), for
            the trials that finished; a row none of whose seeds finished is left out.
    """
    seeds = {}
    for i, metrics in runs.items():
        seeds.setdefault(tuple(trials[i][:2]), []).append((trials[i].seed, metrics))
    rows = {group: {} for group in TABLE_GROUPS}
    rows["kd_sweep"] = []
    for group, label in dict.fromkeys(tuple(trial[:2]) for trial in trials):
        if (group, label) not in seeds:
            continue
        row = aggregate(seeds[group, label])
        if group == "kd_sweep":
            rows["kd_sweep"].append({"k_d": label, **row})
        else:
            rows[group][label] = row
    return rows


def seed_view(row: dict, seed: int) -> dict | None:
    """The metrics of ``row`` (an ``aggregate`` row) for one of its seeds, as a row of a
    one-seed run (metric -> value); None when that seed did not finish."""
    if seed not in row.get("seeds", ()):
        return None
    index = row["seeds"].index(seed)
    return {name: values[index] for name, values in row["per_seed"].items()}


def half_width(row: dict, name: str) -> float | None:
    """Half the width of the 95 % t-interval of ``row``'s metric ``name`` (None if none)."""
    interval = row.get(name + INTERVAL_SUFFIX)
    return None if interval is None else 0.5 * (interval[1] - interval[0])


def _finite_or_none(value):
    """A number for JSON: a non-finite float (a never-settling time) as None."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return None
    return float(value) if isinstance(value, (int, float)) else value
