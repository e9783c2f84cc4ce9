"""Parameter sweeps: many scenario variants run through a ``concurrent.futures.Executor``.

A sweep (``SweepConfig``, from YAML) is a base scenario plus overrides: ``fixed`` values set
in every variant, and every combination of the ``grid`` (numeric fields, e.g.
``controller.k_d``, or ``sensor.noise_std*`` to scale a per-axis list) and ``options``
(string fields, e.g. ``compensation``) values, each run once per seed. Each variant is one
call ``run_trial(scenario) -> dict of metrics`` on an executor of
``vfdrake.experiments.executors`` (local worker processes or a Dask cluster). A variant
that fails (any exception of its trial, SystemExit included) is reported in the table with
its error and the others are kept; one whose controller ended with its fault latched is a
real result, marked with the fault (the rows' ``fault_code``, ``fault_name`` and
``fault_time_s``). Results go to ``results.json``, ``results.md``
(``vfdrake.experiments.report``) and one plot per grid field (``vfdrake.experiments.figures``:
each metric against that field, mean over seeds, min/max as error bars), each written
atomically.

The trial and the scenario loader are named ``"module:function"`` so that workers import
them themselves; nothing but the scenario dataclass and the metrics crosses process
boundaries.
"""

import contextlib
import dataclasses
import importlib
import itertools
import json
import math
import pathlib
import time
import traceback

from vfdrake.config.checked import Checked
from vfdrake.config.checked import field_path as join_path
from vfdrake.core.checks import require
from vfdrake.experiments import figures, report
from vfdrake.experiments.executors import WorkerDeaths, as_finished
from vfdrake.experiments.runner import FAULT_FIELDS, error_line, fault_fields
from vfdrake.files import prepare_output_dir, safe_file_name, write_atomically

DEFAULT_TRIAL = "vfdrake.experiments.runner:run_trial"
DEFAULT_SCENARIO_LOADER = "vfdrake.sim.scenario:LoadScenario"
SCALE_SUFFIX = "*"
"""Ends a swept field path that scales the field (e.g. ``sensor.noise_std*``)."""


@dataclasses.dataclass
class SweepConfig(Checked):
    """A set of scenario variants and how to run them.

    Args:
        scenario: path of the base scenario YAML file; a relative path is taken relative
            to the sweep file (or to the working directory when the sweep is not a file).
        fixed: dotted path of a numeric scenario field -> value set in every variant
            (e.g. a shorter ``duration``); ``*`` scales as in ``grid``.
        seeds: each variant runs once per seed; the seed goes into ``seed_field``.
        seed_field: dotted path of the scenario's integer seed field.
        grid: dotted path of a numeric scenario field -> list of values; the variants are
            all the combinations (cartesian product) of ``grid`` and ``options``, in the
            order written. A path ending in ``*`` scales the field (a number or a list of
            numbers) by each value: ``sensor.noise_std*: [0, 1, 4]``.
        options: dotted path of a string scenario field (e.g. ``compensation``) -> list of
            choices, combined with ``grid`` as above.
        metrics: metric names shown in the Markdown table and the plots, in this order;
            empty shows every metric the trial returns. ``results.json`` has them all.
        trial: ``"module:function"``; ``function(scenario)`` returns a dict of name ->
            float metrics, and optionally the fault fields (``runner.FAULT_FIELDS``).
        scenario_loader: ``"module:function"``; ``function(path)`` returns the scenario
            dataclass of a YAML file (raising ValueError on a bad file).
    """

    scenario: str = ""
    fixed: dict[str, float] = dataclasses.field(default_factory=dict)
    seeds: list[int] = dataclasses.field(default_factory=lambda: [0])
    seed_field: str = "seed"
    grid: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    options: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    metrics: list[str] = dataclasses.field(default_factory=list)
    trial: str = DEFAULT_TRIAL
    scenario_loader: str = DEFAULT_SCENARIO_LOADER

    def check(self, path):
        require(bool(self.seeds) and all(isinstance(seed, int) for seed in self.seeds),
                join_path(path, "seeds"), "a non-empty list of integers", self.seeds)
        for name, kind in (("grid", "numbers"), ("options", "strings")):
            for swept, values in getattr(self, name).items():
                require(bool(values), f"{join_path(path, name)}[{swept!r}]",
                        f"a non-empty list of {kind}", values)
        both = sorted(set(self.grid) & set(self.options))
        require(not both, join_path(path, "options"), "fields not already in grid", both)
        for name in ("trial", "scenario_loader"):
            _split_reference(getattr(self, name), join_path(path, name))

    def swept_fields(self):
        """Dotted path -> values of every swept field: ``grid`` then ``options``."""
        return {**self.grid, **self.options}


@dataclasses.dataclass
class Variant:
    """One scenario of a sweep: the base scenario with ``overrides`` and ``seed`` applied.

    Args:
        name: unique label, e.g. ``"controller.k_d=0.9 seed=1"``.
        seed: the seed written into the scenario.
        overrides: dotted field path -> value, from ``grid`` and ``options``.
        scenario: the scenario dataclass to run.
    """

    name: str
    seed: int
    overrides: dict
    scenario: object


def load_sweep(filename) -> SweepConfig:
    """Loads and validates a ``SweepConfig`` from a YAML file (every key checked, as a
    scenario's: ``vfdrake.config.loading``); a relative ``scenario`` path is resolved against
    the file's directory.

    Args:
        filename: the sweep's YAML file.
    """
    from vfdrake.config.loading import load_config_file  # here: `vfdrake --help` skips pydrake

    path = pathlib.Path(filename)
    config = load_config_file(SweepConfig, path)
    if not config.scenario:
        raise ValueError(f"{path}: scenario: expected the path of a scenario YAML file")
    scenario_path = pathlib.Path(config.scenario)
    if not scenario_path.is_absolute():
        scenario_path = path.parent / scenario_path
        if not scenario_path.is_file():
            raise ValueError(f"{path}: scenario: {config.scenario!r} is taken relative to the "
                             f"sweep file's folder ({path.parent}), and {scenario_path} is not "
                             "a file; expected a path from there, or an absolute path")
    return dataclasses.replace(config, scenario=str(scenario_path))


def import_reference(reference, what="reference"):
    """Returns the attribute named by ``"module:attribute"``."""
    module_name, attribute = _split_reference(reference, what)
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"{what}: cannot import {module_name!r} ({e})") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise ValueError(
            f"{what}: module {module_name!r} has no attribute {attribute!r}") from None


def _split_reference(reference, what):
    module_name, colon, attribute = reference.partition(":")
    if not (module_name and colon and attribute):
        raise ValueError(f"{what}: expected 'module:attribute', got {reference!r}")
    return module_name, attribute


def with_overrides(scenario, overrides):
    """Returns a copy of the dataclass ``scenario`` with each dotted field path set.

    A numeric field takes a number (an integer field only an integral one: a YAML grid
    holds floats), a string field a string. A path ending in ``*`` (``sensor.noise_std*``)
    scales the field, a number or a list of numbers, by the value instead of setting it:
    the way to sweep a per-component level such as sensor noise. Raises ValueError naming
    the path when a field does not exist or the value does not fit it.
    """
    for field_path, value in overrides.items():
        scale = field_path.endswith(SCALE_SUFFIX)
        names = field_path.removesuffix(SCALE_SUFFIX).split(".")
        scenario = _replace_path(scenario, names, value, field_path, scale)
    return scenario


def _replace_path(obj, names, value, field_path, scale):
    name = names[0]
    if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
        fields = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
        raise ValueError(
            f"sweep override {field_path!r}: {type(obj).__name__} has no field {name!r}; "
            f"expected one of {fields}")
    current = getattr(obj, name)
    if len(names) > 1:
        new = _replace_path(current, names[1:], value, field_path, scale)
    elif scale:
        new = _scaled(current, value, field_path)
    else:
        new = _coerce(current, value, field_path)
    return dataclasses.replace(obj, **{name: new})


def _scaled(current, factor, field_path):
    if isinstance(current, list) and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in current):
        return [float(x) * factor for x in current]
    if isinstance(current, float):
        return current * factor
    raise ValueError(f"sweep override {field_path!r}: scaling expects a float or a list of "
                     f"numbers, found {type(current).__name__}")


def _coerce(current, value, field_path):
    if isinstance(current, str) and isinstance(value, str):
        return value
    if isinstance(current, bool) or not isinstance(current, (int, float)) or isinstance(
            value, str):
        raise ValueError(  # noqa: TRY004 (a YAML value that does not fit: bad input)
            f"sweep override {field_path!r}: expected a numeric field for a number or a "
            f"string field for a string, found {type(current).__name__} for {value!r}")
    if isinstance(current, int):
        if float(value) != int(value):
            raise ValueError(f"sweep override {field_path!r}: expected an integer, got {value}")
        return int(value)
    return float(value)


def make_variants(config, base_scenario):
    """Returns the list of ``Variant``s of ``config`` applied to ``base_scenario``: the
    cartesian product of the swept fields (in order), each with every seed."""
    swept = config.swept_fields()
    variants = []
    for values in itertools.product(*swept.values()):
        overrides = dict(zip(swept, values))
        for seed in config.seeds:
            scenario = with_overrides(base_scenario, {**overrides, config.seed_field: seed})
            label = " ".join([f"{p}={v if isinstance(v, str) else format(v, 'g')}"
                              for p, v in overrides.items()] + [f"seed={seed}"])
            variants.append(Variant(label, seed, overrides, scenario))
    return variants


def run_variant(trial, scenario):
    """Runs ``trial`` (``"module:function"``) on ``scenario`` in the current process.

    Returns a dict with ``status`` (``"ok"`` or ``"failed"``), ``metrics`` (name -> float),
    ``fault`` (the fault fields: 0, "OK", None for a trial that reports none; all None when
    it failed), ``error`` (the exception's last traceback line, empty when ok), ``wall_s``
    and ``cpu_s`` (the worker's CPU time: when it is well below ``wall_s`` the workers
    lacked CPUs). Any exception of the trial, SystemExit included, fails the variant; a
    KeyboardInterrupt passes through.
    """
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        metrics = dict(import_reference(trial, "SweepConfig.trial")(scenario))
        fault = fault_fields(metrics)
        metrics = {str(k): float(v) for k, v in metrics.items() if k not in FAULT_FIELDS}
        status, error = "ok", ""
    except KeyboardInterrupt:
        raise
    except BaseException:  # noqa: BLE001 (a failed variant is reported, the sweep goes on)
        metrics, fault = {}, _no_fault()
        status, error = "failed", traceback.format_exc(limit=-1).strip().splitlines()[-1]
    return {"status": status, "metrics": metrics, "fault": fault, "error": error,
            "wall_s": time.perf_counter() - start, "cpu_s": time.process_time() - cpu_start}


def _no_fault():
    """The fault fields of a variant without a result: unknown."""
    return dict.fromkeys(FAULT_FIELDS)



class SweepInterrupted(KeyboardInterrupt):
    """``run_sweep`` was interrupted; ``rows`` holds every variant's row, those that did not
    finish with status ``"not_finished"`` (started, then interrupted) or ``"not_started"``."""

    def __init__(self, rows):
        super().__init__("sweep interrupted")
        self.rows = rows


def prepare_variants(config: SweepConfig) -> list[Variant]:
    """Loads the base scenario, applies ``config.fixed`` and returns the variants
    (``make_variants``); raises ValueError on an invalid scenario or override."""
    base = with_overrides(import_reference(
        config.scenario_loader, "SweepConfig.scenario_loader")(config.scenario), config.fixed)
    return make_variants(config, base)


def run_sweep(config: SweepConfig, executor, progress=None,
              variants: list[Variant] | None = None,
              deaths: WorkerDeaths | None = None) -> list[dict]:
    """Runs every variant of ``config`` on ``executor`` and returns the table rows.

    Args:
        config: the ``SweepConfig``.
        executor: a ``concurrent.futures.Executor`` (``vfdrake.experiments.executors.
            make_executor``: this process, local processes, Dask; or threads).
        progress: optional callable taking one line of text per finished variant.
        variants: ``prepare_variants(config)`` if already made; None makes them.
        deaths: records the variants run again, or failed, because a worker process died
            (its ``names`` set to the variants').

    Returns:
        A list of dicts in variant order, each with ``variant``, ``seed``, the swept
        fields, ``status`` (``"ok"`` or ``"failed"``), ``error``, the fault fields
        (``fault_code``, ``fault_name``, ``fault_time_s``: 0, "OK", None when the
        controller ended armed or the trial reports no fault; None when failed),
        ``wall_s``, ``cpu_s`` (s) and the metrics. A variant whose worker process died is
        run again; if its worker dies again, it is reported failed (``WorkerDied: worker
        process died: signal 9``) like one whose trial raised.

    Raises:
        ValueError: the base scenario or an override is invalid (before any variant runs).
        SweepInterrupted: on an interrupt, with the rows of the variants finished so far
            (the others ``"not_finished"`` or ``"not_started"``).
    """
    variants = prepare_variants(config) if variants is None else variants
    outcomes = [_unfinished() for _ in variants]
    arguments = [(config.trial, variant.scenario) for variant in variants]
    started = set()
    deaths = WorkerDeaths() if deaths is None else deaths
    deaths.names = [variant.name for variant in variants]
    try:
        with contextlib.closing(
                as_finished(executor, run_variant, arguments, started, deaths)) as finished:
            for done, (index, future) in enumerate(finished, start=1):
                outcomes[index] = _outcome(future)
                if progress is not None:
                    outcome = outcomes[index]
                    progress(f"[{done}/{len(variants)}] {variants[index].name}: "
                             f"{outcome['status']}"
                             f"{' ' + outcome['error'] if outcome['error'] else ''}")
    except KeyboardInterrupt:
        for index, outcome in enumerate(outcomes):
            if outcome["status"] == "not_finished" and index not in started:
                outcomes[index] = _unfinished("not_started")
        raise SweepInterrupted([_row(v, o) for v, o in zip(variants, outcomes)]) from None
    return [_row(v, o) for v, o in zip(variants, outcomes)]


def _outcome(future):
    """``run_variant``'s dict from its finished future; a failed one if the worker was lost
    (or its call raised anything but KeyboardInterrupt, which interrupts the sweep)."""
    try:
        return future.result()
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # noqa: BLE001 (worker lost: report, keep the others)
        return {"status": "failed", "metrics": {}, "fault": _no_fault(),
                "error": error_line(e),
                "wall_s": math.nan, "cpu_s": math.nan}


def _unfinished(status="not_finished"):
    return {"status": status, "metrics": {}, "fault": _no_fault(),
            "error": "interrupted" if status == "not_finished" else "not started",
            "wall_s": math.nan, "cpu_s": math.nan}


def _row(variant, outcome):
    return {"variant": variant.name, "seed": variant.seed, **variant.overrides,
            "status": outcome["status"], "error": outcome["error"], **outcome["fault"],
            "wall_s": outcome["wall_s"], "cpu_s": outcome["cpu_s"], **outcome["metrics"]}


def metric_names(config: SweepConfig, rows: list[dict]) -> list[str]:
    """The metrics to show: ``config.metrics``, or every metric found in ``rows``."""
    if config.metrics:
        return list(config.metrics)
    fixed = {"variant", "seed", "status", "error", "wall_s", "cpu_s", *FAULT_FIELDS,
             *config.swept_fields()}
    names = []
    for row in rows:
        names += [k for k in row if k not in fixed and k not in names]
    return names


def table_columns(config: SweepConfig, rows: list[dict]) -> list[str]:
    """The columns of the sweep's Markdown table: swept fields, seed, metrics, status."""
    return [*config.swept_fields(), "seed", *metric_names(config, rows), "status"]


def figure_axes(config: SweepConfig) -> dict[str, tuple[str, str]]:
    """Grid field path -> (x-axis label, PNG file name) of the sweep's figures; a scaled
    field (``sensor.noise_std*``) is labelled a scale factor."""
    axes = {}
    for field_path in config.grid:
        name = field_path.removesuffix(SCALE_SUFFIX)
        scale = field_path.endswith(SCALE_SUFFIX)
        stem = safe_file_name(f"sweep_{name.replace('.', '_')}{'_scale' if scale else ''}")
        axes[field_path] = (name + (" (scale factor)" if scale else ""), f"{stem}.png")
    return axes


def write_results(config: SweepConfig, rows: list[dict], out_dir,
                  plots: bool = True, worker_deaths: dict | None = None) -> list[pathlib.Path]:
    """Writes ``results.json`` (the config and every row; non-finite numbers as null, so
    that it is strict JSON; ``failed``: the variants not ok; ``latched``: those that ended
    with the controller's fault latched; ``worker_deaths``: ``WorkerDeaths.record()``, the
    variants run again or failed because a worker process died, if given), ``results.md``
    and (if ``plots``) the plots into ``out_dir`` (created), each atomically; returns the
    paths written."""
    out = prepare_output_dir(out_dir)
    json_path, md_path = out / "results.json", out / "results.md"
    failed = [row["variant"] for row in rows if row["status"] != "ok"]
    latched = [row["variant"] for row in rows if row.get("fault_code")]
    strict_rows = [{k: _finite_or_none(v) for k, v in row.items()} for row in rows]
    saved = {"config": dataclasses.asdict(config), "rows": strict_rows, "failed": failed,
             "latched": latched}
    if worker_deaths is not None:
        saved["worker_deaths"] = worker_deaths
    write_atomically(json_path, json.dumps(saved, indent=2, allow_nan=False))
    write_atomically(md_path, report.sweep_table(rows, table_columns(config, rows)))
    if not plots:
        return [json_path, md_path]
    paths = figures.write_sweep_figures(out, rows, metric_names(config, rows),
                                        list(config.swept_fields()), figure_axes(config))
    return [json_path, md_path, *paths]


def _finite_or_none(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value
