"""The ``vfdrake`` command (vfdrake.cli) and its exit codes: 0 success, 1 some trial or
variant failed (the others' results written), 2 bad input, 3 some trial ended with the
controller's fault latched, 130 interrupted (143 after SIGTERM: tests/test_interrupts.py);
and its outputs: the --out folder checked first, names made safe, every file atomic."""

import io
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from vfdrake.cli import main
from vfdrake.experiments import protocols, runner
from vfdrake.testing import ALONG_Y_SCENARIO

TINY = ALONG_Y_SCENARIO + """
name: tiny
duration: 0.8
compensation: autonomous
motion: {kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.02, period: 1.0}
hand: {grasp_time: 0.3}
"""


def test_run_prints_and_writes_the_trial_metrics(tmp_path, capsys):
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    written = json.loads((out / "metrics.json").read_text())
    assert printed == written
    assert 0.0 <= written["mean_position_error_mm"] < 1.0


def test_run_meshcat_prints_the_url_then_the_metrics(tmp_path, capsys):
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY.replace("duration: 0.8", "duration: 0.4"))  # real time: 0.4 s
    assert main(["run", str(scenario), "--meshcat", "--out", str(tmp_path)]) == 0
    url, metrics = capsys.readouterr().out.split("\n", 1)
    assert url.startswith("Meshcat: http")
    assert json.loads(metrics) == json.loads((tmp_path / "metrics.json").read_text())
    assert not (tmp_path / "tiny.html").exists()


@pytest.mark.parametrize("text, message", [
    (None, "does not exist"),
    ("hand: {stifness: 3}\n", "hand.stifness: unknown key"),
    ("duration: -1\n", "duration"),
    ("", "bad.yaml: expected a mapping of scenario fields"),
    ("# only a comment\n", "bad.yaml: expected a mapping of scenario fields"),
    ("- 1\n- 2\n", "expected a mapping of scenario fields (name"),
    ("name: [1\n", "not valid YAML"),
])
def test_run_input_errors_are_one_line_and_exit_1(tmp_path, capsys, text, message):
    scenario = tmp_path / "bad.yaml"
    if text is not None:
        scenario.write_text(text)
    assert main(["run", str(scenario)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("vfdrake run: error:") and "\n" not in err
    assert message.lower() in err.lower()


def test_run_a_failing_trial_exits_1_and_an_interrupt_130(monkeypatch, tmp_path, capsys):
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    monkeypatch.setattr(sys.modules[__name__], "FAILING_TRIAL", "tiny")
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == ("vfdrake run: error: trial tiny failed: RuntimeError: "
                                       "solver diverged at t = 3 s\n")
    assert not (tmp_path / "out" / "metrics.json").exists()
    monkeypatch.setattr(sys.modules[__name__], "DIVERGED", KeyboardInterrupt())
    assert main(["run", str(scenario)]) == 130
    assert capsys.readouterr().err.strip() == "vfdrake run: interrupted"


@pytest.mark.parametrize("argv, message", [
    (["reproduce", "--workers", "0"], "--workers: expected an integer >= 1, got 0"),
    (["reproduce", "--seeds", "0"], "--seeds: expected an integer in [1, 1000], got 0"),
    (["sensitivity", "--seeds", "0"], "--seeds: expected an integer in [1, 1000], got 0"),
    (["reproduce", "--seeds", "abc"], "--seeds: expected an integer in [1, 1000], got 'abc'"),
    (["reproduce", "--workers", "two"], "--workers: expected an integer >= 1, got two"),
    (["sweep", "smoke", "--workers", "0"], "--workers: expected an integer >= 1, got 0"),
    (["reproduce", "--dask", "tcp://nowhere:1", "--workers", "2"], "--workers: applies to"),
    (["sweep", "no/such/sweep.yaml"], "does not exist"),
])
def test_bad_input_exits_1_with_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"vfdrake {argv[0]}: error: ") and message in err
    assert err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("argv", [["run"], ["nope"], ["run", "x.yaml", "--quick"]])
def test_usage_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err
    if len(argv) > 1:  # an option the command lacks: that command's usage, not the top level
        assert err.startswith(f"usage: vfdrake {argv[0]} ") and "unrecognized arguments" in err


def test_help_states_the_exit_codes_and_imports_no_pydrake():
    code = ("import sys\nfrom vfdrake.cli import main\ntry:\n    main(['--help'])\n"
            "except SystemExit:\n    print('pydrake' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert out.endswith("False\n")
    for line in ("0    success", "1    an error, in one line: bad input",
                 "2    usage: an unknown command",
                 "3    some trial ended with the controller's fault latched",
                 "130  interrupted (Ctrl-C)", "143  terminated (SIGTERM)",
                 "a second Ctrl-C / SIGTERM exits at once"):
        assert line in out


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "reproduce" in capsys.readouterr().out


@pytest.mark.parametrize("argv, replay", [
    (["reproduce", "--quick"], False),
    (["reproduce"], True),
    (["reproduce", "--quick", "--replay"], True),
    (["reproduce", "--no-replay"], False),
])
def test_reproduce_writes_replays_unless_quick(monkeypatch, tmp_path, argv, replay):
    from vfdrake.experiments import report, reproduce
    calls = []
    monkeypatch.setattr(reproduce, "reproduce", lambda out, **kwargs: calls.append(kwargs) or {
        "meta": {"latched": {}}})
    monkeypatch.setattr(report, "format_tables", lambda results: "")
    assert main(argv + ["--out", str(tmp_path)]) == 0
    assert calls[0]["replay"] is replay and calls[0]["quick"] == ("--quick" in argv)


FAILING_TRIAL = "translational_manual"
"""The trial (every seed of it: names without their ``_seed<n>``) that raises DIVERGED."""
DIVERGED = RuntimeError("solver diverged\nat t = 3 s")
LATCHED_TRIAL = None
SATURATED = {"fault_code": 1, "fault_name": "SATURATED", "fault_time_s": 0.02}


def _fake_simulate(scenario, replay_path=None):
    """A stand-in for runner.simulate (module level: worker processes unpickle it): a
    constant 1 mm deviation per trial; FAILING_TRIAL raises DIVERGED; LATCHED_TRIAL ends
    with the controller's fault latched (SATURATED); both match every seed of a trial."""
    from vfdrake.core.metrics import trial_metrics

    name = re.sub(r"_seed\d+$", "", scenario.name)
    if name == FAILING_TRIAL:
        raise DIVERGED
    times = np.linspace(0.0, 1.0, 11)
    e_V = np.zeros((6, 11))
    e_V[5] = 0.001
    zeros = np.zeros((6, 11))
    fault = SATURATED if name == LATCHED_TRIAL else {}
    return runner.TrialResult(scenario.name, times, np.zeros((12, 11)), zeros, e_V, zeros[:3],
                              zeros[:3], zeros, zeros, {**trial_metrics(times, e_V), **fault},
                              1.0, 0.01, **fault)


def _quick_trial_names():
    return [trial.scenario.name for trial in protocols.seeded_trials(quick=True)]


def _seeds_of(name):
    """The quick run's trial names of every seed of ``name``."""
    return [f"{name}_seed{seed}" for seed in range(protocols.QUICK_SEEDS)]


def _reproduce_quick(out, workers=1):
    return main(["reproduce", "--quick", "--workers", str(workers), "--out", str(out)])


def _finished_before_the_failing_trial(out):
    results = json.loads((out / "results.json").read_text())
    assert [row["k_d"] for row in results["kd_sweep"]] == list(protocols.QUICK_KD_VALUES)
    assert results["translational"]["none"]["mean_position_error_mm"] == pytest.approx(1.0)
    assert "manual" not in results["translational"]
    assert results["meta"]["complete"] is False
    return results


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_trial_leaves_the_others_results_on_disk(monkeypatch, tmp_path, capsys,
                                                          workers):
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    assert _reproduce_quick(tmp_path, workers) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"vfdrake reproduce: error: {protocols.QUICK_SEEDS} of "
                          f"{len(_quick_trial_names())} trials failed (first: "
                          "translational_manual_seed0: RuntimeError: solver diverged at t = 3 s)")
    results = _finished_before_the_failing_trial(tmp_path)
    assert set(results["rotational"]) == set(protocols.GROUP_ROWS["rotational"])  # still ran
    assert results["meta"]["failed"] == dict.fromkeys(
        _seeds_of("translational_manual"), "RuntimeError: solver diverged at t = 3 s")
    assert "| manual | (not finished) | 0.1006 |" in (tmp_path / "tables.md").read_text()


def test_an_interrupt_keeps_the_finished_trials_on_disk(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(sys.modules[__name__], "DIVERGED", KeyboardInterrupt())
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    assert _reproduce_quick(tmp_path) == 130
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == ("vfdrake reproduce: interrupted; the trials that finished are in "
                   f"{tmp_path / 'results.json'}")
    results = _finished_before_the_failing_trial(tmp_path)
    assert results["rotational"] == {}  # nothing started after the interrupt
    names = _quick_trial_names()  # the interrupted trial, then every one never started
    assert results["meta"]["not_finished"] == ["translational_manual_seed0"]
    assert results["meta"]["not_started"] == names[
        names.index("translational_manual_seed0") + 1:]


@pytest.mark.parametrize("error", [SystemExit("pydrake: bad start offset"), SystemExit(1)])
def test_a_trial_raising_system_exit_is_a_failed_trial(monkeypatch, tmp_path, capsys, error):
    """pydrake may raise SystemExit inside a trial: the trial fails (exit 1, one line), the
    others' results are kept; it does not end the command."""
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    monkeypatch.setattr(sys.modules[__name__], "DIVERGED", error)
    monkeypatch.setattr(sys.modules[__name__], "FAILING_TRIAL", "tiny")
    assert main(["run", str(scenario)]) == 1
    assert capsys.readouterr().err == (
        f"vfdrake run: error: trial tiny failed: SystemExit: {error}\n")
    monkeypatch.setattr(sys.modules[__name__], "FAILING_TRIAL", "translational_manual")
    assert _reproduce_quick(tmp_path / "out") == 1
    results = _finished_before_the_failing_trial(tmp_path / "out")
    assert results["meta"]["failed"] == dict.fromkeys(
        _seeds_of("translational_manual"), f"SystemExit: {error}")
    assert len(results["rotational"]) == 4  # the others still ran


NOISY = TINY.replace("name: tiny", "name: noisy") + (
    "sensor: {noise_std: [10.0, 10.0, 10.0, 100.0, 100.0, 100.0]}\n")
"""Sensor noise far beyond the mini45's calibration range: the F/T chain reports it
saturated at once, and the controller latches SATURATED within 0.02 s."""


@pytest.mark.slow
def test_run_of_a_trial_that_latched_a_fault_exits_3_with_the_fault_written(tmp_path, capsys):
    scenario = tmp_path / "noisy.yaml"
    scenario.write_text(NOISY)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 3
    captured = capsys.readouterr()
    written = json.loads((out / "metrics.json").read_text())
    assert json.loads(captured.out) == written
    assert (written["fault_code"], written["fault_name"]) == (1, "SATURATED")
    assert 0.0 < written["fault_time_s"] <= 0.05
    assert np.isfinite(written["mean_position_error_mm"])  # real (stopped-robot) metrics
    assert captured.err.strip().splitlines()[-1] == (
        "vfdrake run: fault: trial noisy ended with the controller's fault latched: "
        f"SATURATED (code 1), logged from t = {written['fault_time_s']:g} s")
    assert (out / "noisy.html").is_file()


@pytest.mark.slow
def test_a_trial_without_a_fault_reports_none(tmp_path):
    from vfdrake.sim.scenario import ParseScenario

    trial = runner.simulate(ParseScenario(TINY))
    assert {k: trial.metrics[k] for k in runner.FAULT_FIELDS} == {
        "fault_code": 0, "fault_name": "OK", "fault_time_s": None}
    assert not trial.latched and trial.fault.shape == trial.times.shape and not trial.fault.any()


def test_fault_summary_names_the_final_latch_and_its_first_sample():
    times = np.array([0.0, 0.01, 0.02, 0.03])
    assert runner.fault_summary(times, [0, 0, 1, 1]) == SATURATED
    assert runner.fault_summary(times, [0, 0, 0, 0]) == {
        "fault_code": 0, "fault_name": "OK", "fault_time_s": None}
    assert runner.fault_summary(times, [0, 3, 0, 6]) == {
        "fault_code": 6, "fault_name": "NON_FINITE_STATE", "fault_time_s": 0.03}
    assert runner.fault_summary(times, [42] * 4)["fault_name"] == "UNKNOWN_FAULT_42"


@pytest.mark.parametrize("workers", [1, 2])
def test_reproduce_with_a_latched_trial_exits_3_and_marks_it(monkeypatch, tmp_path, capsys,
                                                             workers):
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    monkeypatch.setattr(sys.modules[__name__], "FAILING_TRIAL", None)
    monkeypatch.setattr(sys.modules[__name__], "LATCHED_TRIAL", "rotational_manual")
    monkeypatch.setattr("vfdrake.experiments.figures.write_reproduction_figures",
                        lambda out_dir, trials: [])
    assert _reproduce_quick(tmp_path, workers) == 3
    latched = _seeds_of("rotational_manual")
    assert capsys.readouterr().err.strip().splitlines()[-len(latched):] == [
        f"vfdrake reproduce: fault: trial {name} ended with the controller's fault "
        "latched: SATURATED (code 1), logged from t = 0.02 s" for name in latched]
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["meta"]["complete"] is True and results["meta"]["failed"] == {}
    assert results["meta"]["latched"] == dict.fromkeys(latched, SATURATED)
    row = results["rotational"]["manual"]
    assert {k: row[k] for k in SATURATED} == SATURATED
    assert row["latched_seeds"] == list(range(protocols.QUICK_SEEDS))
    assert row["mean_position_error_mm"] == pytest.approx(1.0)  # its results are written
    assert results["rotational"]["none"]["fault_code"] == 0
    assert results["kd_sweep"][0]["fault_name"] == "OK"
    tables = (tmp_path / "tables.md").read_text()
    assert "| manual | 1.0000 ± 0.0000 (latched: SATURATED) |" in tables
    assert (f"Trial {latched[0]} ended with the controller's fault latched: SATURATED "
            "(code 1), logged from t = 0.02 s") in tables


def test_a_failed_trial_takes_precedence_over_a_latched_one(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    monkeypatch.setattr(sys.modules[__name__], "LATCHED_TRIAL", "rotational_manual")
    assert _reproduce_quick(tmp_path) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-2].startswith("vfdrake reproduce: fault: trial rotational_manual_seed2 ended")
    assert err[-1].startswith(f"vfdrake reproduce: error: {protocols.QUICK_SEEDS} of "
                              f"{len(_quick_trial_names())} trials failed")
    meta = json.loads((tmp_path / "results.json").read_text())["meta"]
    assert list(meta["latched"]) == _seeds_of("rotational_manual")
    assert list(meta["failed"]) == _seeds_of("translational_manual")


def _never_simulate(scenario, replay_path=None):
    raise AssertionError(f"trial {scenario.name} ran")


@pytest.mark.parametrize("command", ["run", "reproduce", "sweep"])
def test_an_out_that_is_a_file_exits_1_before_any_trial_runs(monkeypatch, tmp_path, capsys,
                                                              command):
    monkeypatch.setattr(runner, "simulate", _never_simulate)
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    sweep_file = tmp_path / "sweep.yaml"
    sweep_file.write_text(f"scenario: tiny.yaml\ntrial: {__name__}:_never_run_trial\n"
                          "fixed: {duration: 0.5}\n")
    out = tmp_path / "taken"
    out.write_text("not a directory")
    argv = {"run": ["run", str(scenario)], "reproduce": ["reproduce", "--quick"],
            "sweep": ["sweep", str(sweep_file), "--workers", "1"]}[command]
    assert main(argv + ["--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err == f"vfdrake {command}: error: --out: {out} exists and is not a directory\n"
    assert out.read_text() == "not a directory"
    assert main(argv + ["--out", str(out / "sub")]) == 1  # its parent is a file
    assert "--out: cannot create the directory" in capsys.readouterr().err


def _never_run_trial(scenario):
    raise AssertionError("a variant ran")


def test_an_out_that_is_not_writable_exits_1(monkeypatch, tmp_path, capsys):
    import tempfile

    def refused(*args, **kwargs):  # a read-only directory (root would write anyway)
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(runner, "simulate", _never_simulate)
    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    monkeypatch.setattr(tempfile, "TemporaryFile", refused)
    assert main(["run", str(scenario), "--out", str(tmp_path / "locked")]) == 1
    assert capsys.readouterr().err == (f"vfdrake run: error: --out: cannot write into the "
                                       f"directory {tmp_path / 'locked'}: Permission denied\n")


@pytest.mark.slow
def test_a_scenario_name_cannot_write_outside_out(tmp_path, capsys):
    scenario = tmp_path / "escape.yaml"
    scenario.write_text(TINY.replace("name: tiny", 'name: "../x"'))
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["_._x.html", "metrics.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["escape.yaml", "out"]


def test_safe_file_name_keeps_names_inside_one_folder():
    from vfdrake.files import safe_file_name

    assert safe_file_name("../x") == "_._x"
    assert safe_file_name("kd_sweep_kd0.5") == "kd_sweep_kd0.5"
    assert safe_file_name("a/b\\c d:e") == "a_b_c_d_e"
    assert safe_file_name("..") == "_."
    assert safe_file_name("") == "trial" and len(safe_file_name("x" * 500)) == 120


def _half_then_disk_full(file):
    import errno

    file.write(b'{"rows": [1, 2')
    raise OSError(errno.ENOSPC, "No space left on device")


def _half_then_interrupted(file):
    file.write(b'{"rows": [1, 2')
    raise KeyboardInterrupt


def test_a_write_that_fails_half_way_leaves_the_previous_file_or_none(tmp_path):
    from vfdrake.files import OutputError, write_atomically

    path = tmp_path / "results.json"
    with pytest.raises(OutputError, match="cannot write .*results.json: No space left"):
        write_atomically(path, _half_then_disk_full)
    assert list(tmp_path.iterdir()) == []  # none, and no partial file
    write_atomically(path, '{"rows": [1, 2, 3]}')
    with pytest.raises(OutputError):
        write_atomically(path, _half_then_disk_full)
    assert path.read_text() == '{"rows": [1, 2, 3]}' and list(tmp_path.iterdir()) == [path]
    with pytest.raises(KeyboardInterrupt):  # an interrupt while writing: the same
        write_atomically(path, _half_then_interrupted)
    assert path.read_text() == '{"rows": [1, 2, 3]}' and list(tmp_path.iterdir()) == [path]
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    current = os.umask(0o022)
    os.umask(current)
    return current


def test_run_exits_1_when_metrics_json_cannot_be_written(monkeypatch, tmp_path, capsys):
    import errno

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY)
    out = tmp_path / "out"
    monkeypatch.setattr(runner, "simulate", _fake_simulate)
    assert main(["run", str(scenario), "--out", str(out)]) == 0
    before = (out / "metrics.json").read_text()

    def disk_full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    assert main(["run", str(scenario), "--out", str(out)]) == 1
    assert capsys.readouterr().err == (f"vfdrake run: error: cannot write {out / 'metrics.json'}"
                                       ": No space left on device\n")
    assert (out / "metrics.json").read_text() == before
    assert [p.name for p in out.iterdir()] == ["metrics.json"]


class _FakeMeshcat:
    """What export_replay asks of a Meshcat: a recording and its HTML."""

    def __init__(self, html):
        self.html = html

    def StopRecording(self):  # noqa: N802 - Meshcat's names
        pass

    def PublishRecording(self):  # noqa: N802
        pass

    def StaticHtml(self):  # noqa: N802
        return self.html


def test_a_replay_that_cannot_be_written_leaves_the_previous_complete_file(monkeypatch,
                                                                           tmp_path):
    import errno

    from vfdrake.files import OutputError
    from vfdrake.visualization.replay import export_replay

    path = tmp_path / "replays" / "trial.html"
    export_replay(_FakeMeshcat("<html>first</html>"), path)
    assert path.read_text() == "<html>first</html>"

    def disk_full(fd):  # the data is in the partial file; flushing it to disk fails
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(OutputError, match="No space left"):
        export_replay(_FakeMeshcat("<html>" + "x" * 1_000_000 + "</html>"), path)
    assert path.read_text() == "<html>first</html>"
    assert list(path.parent.iterdir()) == [path]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


class _UrlOnlyMeshcat:
    def web_url(self):
        return "http://localhost:7000"


def test_meshcat_keeps_serving_until_enter_in_a_terminal_only(capsys):
    from vfdrake.cli import _keep_serving

    _keep_serving(_UrlOnlyMeshcat(), io.StringIO("\n"))  # not a terminal: returns at once
    assert capsys.readouterr().err == ""
    terminal = _Terminal("\n")
    _keep_serving(_UrlOnlyMeshcat(), terminal)
    assert "press Enter or Ctrl-C to quit" in capsys.readouterr().err
    assert terminal.tell() == 1  # it waited for (read) the Enter
