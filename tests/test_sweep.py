"""Tests of vfdrake.experiments.sweep: variants, overrides, the executors (this process, local
processes and a Dask LocalCluster give equal results for equal seeds), failure reporting,
outputs and the ``vfdrake sweep`` command's exit codes.

The trial here is a small picklable stand-in (``toy_trial`` on ``ToyScenario``), so that the
sweep machinery is tested apart from the cost of a simulation.
"""

import concurrent.futures
import dataclasses
import json
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

from vfdrake.cli import main
from vfdrake.experiments import executors, protocols, report, sweep

TOY_TRIAL = f"{__name__}:toy_trial"
TOY_LOADER = f"{__name__}:load_toy"


@dataclasses.dataclass
class ToyGains:
    k_d: float = 0.5
    k_V: float = 5.0


@dataclasses.dataclass
class ToyScenario:
    seed: int = 0
    controller: ToyGains = dataclasses.field(default_factory=ToyGains)
    noise_std: float = 0.01
    steps: int = 10
    compensation: str = "manual"
    bias: list[float] = dataclasses.field(default_factory=lambda: [0.5, 2.0])

    def __post_init__(self):
        if self.noise_std < 0:
            raise ValueError("ToyScenario.noise_std: expected a non-negative float")


def load_toy(path):
    """A stand-in for vfdrake.sim.scenario.LoadScenario."""
    return yaml_load_typed(schema=ToyScenario, filename=str(path))


def toy_trial(scenario):
    """A deterministic stand-in for run_trial: error falls with k_d (not at all without
    compensation), grows with noise; k_d above 1 fails like a diverging simulation."""
    if scenario.controller.k_d > 1.0:
        raise RuntimeError(f"diverged at k_d={scenario.controller.k_d}")
    rng = np.random.default_rng(scenario.seed)
    noise = scenario.noise_std * rng.standard_normal(scenario.steps)
    k_d = scenario.controller.k_d if scenario.compensation == "manual" else 0.0
    error = (1.0 - k_d) + np.abs(noise).mean()
    return {"mean_position_error_mm": 10.0 * error, "max_noise": float(np.abs(noise).max()),
            "settling_time_s": float("inf") if k_d == 0.0 else 1.0 / k_d}


def interrupting_trial(scenario):
    """``toy_trial`` until k_d reaches 0.5, where the user presses Ctrl-C."""
    if scenario.controller.k_d >= 0.5:
        raise KeyboardInterrupt
    return toy_trial(scenario)


def exiting_trial(scenario):
    """``toy_trial``, but k_d 0.5 raises SystemExit, as pydrake does on some bad inputs."""
    if scenario.controller.k_d == 0.5:
        raise SystemExit("pydrake: start_offset is not finite")
    return toy_trial(scenario)


SATURATED = {"fault_code": 1, "fault_name": "SATURATED", "fault_time_s": 0.02}


def latching_trial(scenario):
    """``toy_trial``, and from k_d 0.9 on the controller ends with its fault latched."""
    metrics = toy_trial(scenario)
    return {**metrics, **SATURATED} if scenario.controller.k_d >= 0.9 else metrics


def write_sweep(tmp_path, grid, seeds=(0, 1), extra="", trial=TOY_TRIAL):
    (tmp_path / "base.yaml").write_text("noise_std: 0.01\ncontroller:\n  k_V: 4.0\n")
    grid_yaml = "".join(f"  {k}: {list(v)}\n" for k, v in grid.items())
    path = tmp_path / "sweep.yaml"
    path.write_text(
        f"scenario: base.yaml\nfixed: {{noise_std*: 2.0}}\nseeds: {list(seeds)}\n"
        f"trial: {trial}\n"
        f"scenario_loader: {TOY_LOADER}\ngrid:\n{grid_yaml}{extra}")
    return path


def test_with_overrides_sets_nested_fields_and_keeps_the_base():
    base = ToyScenario()
    changed = sweep.with_overrides(base, {"controller.k_d": 0.9, "seed": 3.0, "noise_std": 1})
    assert changed.controller.k_d == 0.9 and changed.controller.k_V == 5.0
    assert changed.seed == 3 and isinstance(changed.seed, int)
    assert isinstance(changed.noise_std, float)
    assert base.controller.k_d == 0.5 and base.seed == 0


def test_a_path_ending_in_star_scales_numbers_and_lists():
    changed = sweep.with_overrides(ToyScenario(), {"bias*": 3.0, "controller.k_V*": 0.5})
    assert changed.bias == [1.5, 6.0] and changed.controller.k_V == 2.5
    with pytest.raises(ValueError, match="scaling expects a float or a list of numbers"):
        sweep.with_overrides(ToyScenario(), {"compensation*": 2.0})


@pytest.mark.parametrize("overrides, message", [
    ({"controller.kd": 1.0}, "'controller.kd': ToyGains has no field 'kd'"),
    ({"seed.x": 1.0}, "int has no field 'x'"),
    ({"seed": 1.5}, "'seed': expected an integer"),
    ({"controller": 1.0}, "expected a numeric field for a number"),
    ({"compensation": 1.0}, "found str for 1.0"),
    ({"noise_std": "high"}, "found float for 'high'"),
    ({"noise_std": -1.0}, "ToyScenario.noise_std"),
])
def test_with_overrides_rejects_bad_paths_and_values(overrides, message):
    with pytest.raises(ValueError, match=message.replace(".", r"\.").replace("(", r"\(")):
        sweep.with_overrides(ToyScenario(), overrides)


def test_make_variants_is_the_grid_product_times_the_seeds(tmp_path):
    config = sweep.load_sweep(write_sweep(
        tmp_path, {"controller.k_d": [0.1, 0.9], "noise_std": [0.0, 0.1, 0.2]}, seeds=(4, 5)))
    variants = sweep.make_variants(config, ToyScenario())
    assert len(variants) == 2 * 3 * 2
    assert len({v.name for v in variants}) == len(variants)
    first = variants[0]
    assert first.name == "controller.k_d=0.1 noise_std=0 seed=4"
    assert (first.scenario.controller.k_d, first.scenario.noise_std, first.scenario.seed) == (
        0.1, 0.0, 4)
    assert variants[-1].scenario.seed == 5 and variants[-1].scenario.noise_std == 0.2


def test_load_sweep_resolves_the_scenario_next_to_the_sweep_file(tmp_path):
    config = sweep.load_sweep(write_sweep(tmp_path, {"controller.k_d": [0.5]}))
    assert config.scenario == str(tmp_path / "base.yaml")
    assert config.seeds == [0, 1]


@pytest.mark.parametrize("extra, message", [
    ("typo: 1\n", r"sweep\.yaml: typo: unknown key"),
    ("metrics: []\nseeds: []\n", r"sweep\.yaml: seeds: expected a non-empty list of integers"),
])
def test_load_sweep_rejects_bad_files(tmp_path, extra, message):
    path = write_sweep(tmp_path, {"controller.k_d": [0.5]})
    path.write_text(path.read_text().replace("seeds: [0, 1]\n", "") + extra)
    with pytest.raises(ValueError, match=message):
        sweep.load_sweep(path)


def test_a_relative_scenario_path_that_leads_nowhere_says_what_it_is_relative_to(tmp_path):
    path = tmp_path / "sweep.yaml"
    path.write_text("scenario: models/scenarios/translational.yaml\n")
    with pytest.raises(ValueError, match=r"sweep\.yaml: scenario: 'models/scenarios/"
                                         r"translational\.yaml' is taken relative to the sweep "
                                         r"file's folder \(.*\), and .* is not a file"):
        sweep.load_sweep(path)


def test_every_built_in_sweep_loads_by_name_and_its_variants_are_made():
    from vfdrake.resources import SWEEP_DIR, builtin_names, resolve_builtin

    assert {"smoke", "kd_noise", "kv_noise"} <= set(builtin_names(SWEEP_DIR))
    for name in builtin_names(SWEEP_DIR):
        config = sweep.load_sweep(resolve_builtin(name, SWEEP_DIR))
        assert sweep.prepare_variants(config)


def test_load_sweep_rejects_a_missing_file_and_bad_references(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        sweep.load_sweep(tmp_path / "nope.yaml")
    with pytest.raises(ValueError, match="SweepConfig.trial: expected 'module:attribute'"):
        sweep.SweepConfig(scenario="x.yaml", trial="no_colon")
    with pytest.raises(ValueError, match=r"SweepConfig.grid\['k'\]"):
        sweep.SweepConfig(scenario="x.yaml", grid={"k": []})


def run_toy_sweep(tmp_path, executor):
    config = sweep.load_sweep(write_sweep(
        tmp_path, {"controller.k_d": [0.0, 0.9, 1.5], "noise_std": [0.0, 0.05]}, seeds=(0, 1)))
    lines = []
    return config, sweep.run_sweep(config, executor, progress=lines.append), lines


def metrics_of(rows):
    return [{k: v for k, v in row.items() if k not in ("wall_s", "cpu_s")} for row in rows]


def test_failed_variants_are_reported_and_the_others_kept(tmp_path):
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as executor:
        config, rows, lines = run_toy_sweep(tmp_path, executor)
    assert len(rows) == 3 * 2 * 2 == len(lines)
    failed = [row for row in rows if row["status"] == "failed"]
    assert {row["controller.k_d"] for row in failed} == {1.5} and len(failed) == 4
    assert all("RuntimeError: diverged at k_d=1.5" == row["error"] for row in failed)
    ok = [row for row in rows if row["status"] == "ok"]
    expected = toy_trial(sweep.with_overrides(
        ToyScenario(), {"controller.k_d": 0.9, "noise_std": 0.05, "seed": 1}))
    match = [row for row in ok if row["variant"] == "controller.k_d=0.9 noise_std=0.05 seed=1"]
    assert match[0]["mean_position_error_mm"] == expected["mean_position_error_mm"]
    assert [row["variant"] for row in rows] == [
        v.name for v in sweep.make_variants(config, ToyScenario(noise_std=0.02))]


class LosingExecutor(concurrent.futures.ThreadPoolExecutor):
    """Runs variants in threads, but loses the worker of every other one."""

    def submit(self, fn, *args):
        self.count = getattr(self, "count", 0) + 1
        if self.count % 2:
            return super().submit(fn, *args)
        lost = concurrent.futures.Future()
        lost.set_exception(concurrent.futures.process.BrokenProcessPool("worker died"))
        return lost


def test_a_lost_worker_fails_its_variant_only(tmp_path):
    config = sweep.load_sweep(write_sweep(tmp_path, {"controller.k_d": [0.1, 0.2, 0.3]},
                                          seeds=(0,)))
    with LosingExecutor(max_workers=1) as executor:
        rows = sweep.run_sweep(config, executor)
    assert [row["status"] for row in rows] == ["ok", "failed", "ok"]
    assert rows[1]["error"] == "BrokenProcessPool: worker died"
    assert math.isnan(rows[1]["wall_s"]) and "mean_position_error_mm" in rows[2]


@pytest.mark.slow
def test_dask_local_cluster_gives_the_local_executors_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as executor:
        _, local_rows, _ = run_toy_sweep(tmp_path, executor)
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None) as cluster,
          executors.make_executor(dask_address=cluster.scheduler_address) as executor):
        _, dask_rows, _ = run_toy_sweep(tmp_path, executor)
    assert metrics_of(dask_rows) == metrics_of(local_rows)
    assert sum(row["status"] == "ok" for row in dask_rows) == 8


def test_write_results_writes_table_json_and_one_plot_per_grid_field(tmp_path):
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as executor:
        config, rows, _ = run_toy_sweep(tmp_path, executor)
    paths = sweep.write_results(config, rows, tmp_path / "out")
    names = sorted(p.name for p in paths)
    assert names == ["results.json", "results.md", "sweep_controller_k_d.png",
                     "sweep_noise_std.png"]
    assert all(p.stat().st_size > 0 for p in paths)
    saved = json.loads((tmp_path / "out" / "results.json").read_text())
    assert len(saved["rows"]) == 12 and len(saved["failed"]) == 4
    assert saved["rows"][0]["controller.k_d"] == 0.0
    assert saved["rows"][0]["settling_time_s"] is None
    table = (tmp_path / "out" / "results.md").read_text()
    assert table.splitlines()[0] == (
        "| controller.k_d | noise_std | seed | mean_position_error_mm | max_noise "
        "| settling_time_s | status |")
    assert "4 of 12 variants failed:" in table


def test_options_sweep_string_fields_alongside_the_grid(tmp_path):
    config = sweep.load_sweep(write_sweep(
        tmp_path, {"controller.k_d": [0.5, 0.9]}, seeds=(0,),
        extra="options:\n  compensation: [none, manual]\n"))
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as executor:
        rows = sweep.run_sweep(config, executor)
    assert [row["variant"] for row in rows] == [
        "controller.k_d=0.5 compensation=none seed=0",
        "controller.k_d=0.5 compensation=manual seed=0",
        "controller.k_d=0.9 compensation=none seed=0",
        "controller.k_d=0.9 compensation=manual seed=0"]
    errors = [row["mean_position_error_mm"] for row in rows]
    assert errors[0] == errors[2] > errors[1] > errors[3]
    fixed_noise = toy_trial(sweep.with_overrides(ToyScenario(), {"noise_std": 0.02}))
    assert rows[0]["max_noise"] == fixed_noise["max_noise"]  # base 0.01 scaled by `fixed`
    assert sweep.figure_axes(config) == {  # the numeric fields only
        "controller.k_d": ("controller.k_d", "sweep_controller_k_d.png")}
    assert sweep.figure_axes(sweep.SweepConfig(scenario="x.yaml", grid={"bias*": [1.0]})) == {
        "bias*": ("bias (scale factor)", "sweep_bias_scale.png")}
    with pytest.raises(ValueError, match="expected fields not already in grid"):
        sweep.SweepConfig(scenario="x.yaml", grid={"k": [1.0]}, options={"k": ["a"]})


def test_metrics_field_selects_and_orders_the_table_columns(tmp_path):
    config = sweep.load_sweep(write_sweep(
        tmp_path, {"controller.k_d": [0.5]}, extra="metrics: [max_noise]\n"))
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as executor:
        rows = sweep.run_sweep(config, executor)
    assert report.sweep_table(rows, sweep.table_columns(config, rows)).splitlines()[0] == (
        "| controller.k_d | seed | max_noise | status |")


def test_in_process_executor_gives_the_process_pools_results(tmp_path):
    with executors.make_executor(workers=2) as executor:
        _, pool_rows, _ = run_toy_sweep(tmp_path, executor)
    with executors.make_executor(workers=1) as executor:
        assert isinstance(executor, executors.InProcessExecutor)
        _, rows, lines = run_toy_sweep(tmp_path, executor)
    assert metrics_of(rows) == metrics_of(pool_rows) and len(lines) == len(rows)


def test_sweep_command_exits_0_when_all_succeed_and_1_when_some_fail(tmp_path, capsys):
    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 0.8]}, seeds=(0,))
    assert main(["sweep", str(path), "--out", str(tmp_path / "ok"), "--workers", "2"]) == 0
    assert (tmp_path / "ok" / "results.md").is_file()
    assert "| 0.8 | 0 |" in capsys.readouterr().out

    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 1.2]}, seeds=(0,))
    assert main(["sweep", str(path), "--out", str(tmp_path / "some_failed")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    # (progress lines come in the order the workers finish)
    assert any("diverged at k_d=1.2" in line for line in err[:-1])
    assert err[-1].startswith("vfdrake sweep: error: 1 of 2 variants failed (first: "
                              "controller.k_d=1.2 seed=0: RuntimeError: diverged at k_d=1.2)")
    saved = json.loads((tmp_path / "some_failed" / "results.json").read_text())
    assert [row["status"] for row in saved["rows"]] == ["ok", "failed"]


@pytest.mark.parametrize("sweep_file, field, options, message", [
    ("sweep.yaml", "controller.k_d", ["--dask", "tcp://127.0.0.1:1", "--workers", "2"],
     "--workers: applies to local processes only"),
    ("sweep.yaml", "controller.k_d", ["--workers", "0"],
     "--workers: expected an integer >= 1, got 0"),
    ("sweep.yaml", "controller.kd", [], "sweep.yaml: sweep override 'controller.kd': ToyGains "
                                        "has no field 'kd'"),
    ("missing.yaml", "controller.k_d", [], "does not exist"),
])
def test_sweep_command_exits_1_on_bad_input_with_one_line(tmp_path, capsys, sweep_file, field,
                                                          options, message):
    write_sweep(tmp_path, {field: [0.5]})
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / sweep_file), "--out", str(out), *options]) == 1
    err = capsys.readouterr().err
    assert err.startswith("vfdrake sweep: error: ") and message in err and err.count("\n") == 1
    assert not out.exists()


def test_an_interrupted_sweep_exits_130_and_keeps_the_finished_variants(tmp_path, capsys):
    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 0.8, 0.9]}, seeds=(0,),
                       trial=f"{__name__}:interrupting_trial")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"vfdrake sweep: interrupted; the variants that finished are in {out / 'results.json'}")
    saved = json.loads((out / "results.json").read_text())
    assert [row["status"] for row in saved["rows"]] == ["ok", "not_finished", "not_started"]
    assert saved["rows"][0]["mean_position_error_mm"] > 0


@pytest.mark.slow
def test_the_real_trial_runs_through_the_sweep_in_worker_processes(tmp_path):
    """vfdrake.experiments.runner.run_trial on the translational scenario, cut to 1 s (the hand
    grasps at 0.5 s): the default trial and loader plug in, and a worker's metrics equal
    an in-process run's."""
    from vfdrake.experiments.runner import run_trial

    scenario_file = protocols.SCENARIO_DIR / "translational.yaml"
    path = tmp_path / "real.yaml"
    path.write_text(f"scenario: {scenario_file}\nfixed: {{duration: 1.0}}\nseeds: [3]\n"
                    "options: {compensation: [none, autonomous]}\n"
                    "metrics: [mean_position_error_mm]\n")
    config = sweep.load_sweep(path)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as executor:
        rows = sweep.run_sweep(config, executor)
    assert [row["status"] for row in rows] == ["ok", "ok"], [row["error"] for row in rows]
    scenario = sweep.with_overrides(sweep.import_reference(config.scenario_loader)(
        scenario_file), {"duration": 1.0, "seed": 3, "compensation": "autonomous"})
    expected = run_trial(scenario)
    assert {k: rows[1][k] for k in expected} == expected
    assert rows[1]["mean_position_error_mm"] != rows[0]["mean_position_error_mm"]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_trial_raising_system_exit_fails_its_variant_only(tmp_path, capsys, workers):
    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 0.5, 0.8]}, seeds=(0,),
                       trial=f"{__name__}:exiting_trial")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", str(workers)]) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith(
        "vfdrake sweep: error: 1 of 3 variants failed (first: controller.k_d=0.5 seed=0: "
        "SystemExit: pydrake: start_offset is not finite)")
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert [row["status"] for row in rows] == ["ok", "failed", "ok"]
    assert rows[2]["mean_position_error_mm"] > 0 and rows[1]["fault_code"] is None


def test_an_interrupt_in_a_worker_interrupts_the_sweep_and_stops_the_workers(tmp_path):
    import multiprocessing

    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 0.8, 0.9]}, seeds=(0,),
                       trial=f"{__name__}:interrupting_trial")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2"]) == 130
    statuses = [row["status"] for row in json.loads((out / "results.json").read_text())["rows"]]
    assert statuses[1] == "not_finished" and "failed" not in statuses
    assert multiprocessing.active_children() == []


def test_latched_variants_are_results_marked_with_their_fault_and_exit_3(tmp_path, capsys):
    path = write_sweep(tmp_path, {"controller.k_d": [0.2, 0.9]}, seeds=(0, 1),
                       trial=f"{__name__}:latching_trial")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-2:] == [
        f"vfdrake sweep: fault: trial controller.k_d=0.9 seed={seed} ended with the "
        "controller's fault latched: SATURATED (code 1), logged from t = 0.02 s"
        for seed in (0, 1)]
    saved = json.loads((out / "results.json").read_text())
    assert saved["latched"] == ["controller.k_d=0.9 seed=0", "controller.k_d=0.9 seed=1"]
    assert saved["failed"] == []
    rows = saved["rows"]
    assert [row["status"] for row in rows] == ["ok"] * 4
    assert {k: rows[2][k] for k in SATURATED} == SATURATED
    assert {k: rows[0][k] for k in SATURATED} == {
        "fault_code": 0, "fault_name": "OK", "fault_time_s": None}
    assert rows[2]["mean_position_error_mm"] > 0  # its metrics are kept
    table = (out / "results.md").read_text()
    assert table.splitlines()[0] == (  # the fault fields are not metric columns
        "| controller.k_d | seed | mean_position_error_mm | max_noise | settling_time_s "
        "| status |")
    assert table.count("| ok (latched: SATURATED) |") == 2
    assert "2 of 4 variants ended with the controller's fault latched" in table
    assert ("- controller.k_d=0.9 seed=1: SATURATED (code 1), logged from t = 0.02 s"
            in table)

    path = write_sweep(tmp_path, {"controller.k_d": [0.9, 1.5]}, seeds=(0,),
                       trial=f"{__name__}:latching_trial")
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 1  # 1 first
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-2].startswith("vfdrake sweep: fault: trial controller.k_d=0.9 seed=0 ended")
    assert err[-1].startswith("vfdrake sweep: error: 1 of 2 variants failed")


def test_a_plot_that_fails_half_way_leaves_the_previous_complete_file(monkeypatch, tmp_path):
    import errno

    from matplotlib.figure import Figure

    from vfdrake.files import OutputError

    config, rows, _ = run_toy_sweep(tmp_path, executors.InProcessExecutor())
    out = tmp_path / "out"
    sweep.write_results(config, rows, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real_savefig = Figure.savefig

    def disk_full(self, file, **kwargs):  # writes half the PNG, then the disk is full
        real_savefig(self, file, **kwargs)
        file.truncate(file.tell() // 2)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", disk_full)
    with pytest.raises(OutputError, match="cannot write .*sweep_controller_k_d.png: No space"):
        sweep.write_results(config, rows[:-1], out)
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert sorted(after) == sorted(before)  # no partial file left
    assert after["sweep_controller_k_d.png"] == before["sweep_controller_k_d.png"]
    assert len(json.loads(after["results.json"])["rows"]) == len(rows) - 1  # written first
