"""The ``vfdrake`` command (vfdrake.cli) and its exit codes: 0 success, 1 some trial or
variant failed (the others' results written), 2 bad input, 130 interrupted."""

import json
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
def test_run_input_errors_are_one_line_and_exit_2(tmp_path, capsys, text, message):
    scenario = tmp_path / "bad.yaml"
    if text is not None:
        scenario.write_text(text)
    assert main(["run", str(scenario)]) == 2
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
    (["sweep", "no/such/sweep.yaml"], "does not exist"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"vfdrake {argv[0]}: error: ") and message in err
    assert err.count("\n") == 1 and not out.exists()


@pytest.mark.parametrize("argv", [["reproduce", "--workers", "two"], ["run"], ["nope"]])
def test_usage_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_help_states_the_exit_codes_and_imports_no_pydrake():
    code = ("import sys\nfrom vfdrake.cli import main\ntry:\n    main(['--help'])\n"
            "except SystemExit:\n    print('pydrake' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert out.endswith("False\n")
    for line in ("0    success", "1    the run completed but some trial or variant failed",
                 "2    bad input", "130  interrupted (Ctrl-C)"):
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
    monkeypatch.setattr(reproduce, "reproduce", lambda out, **kwargs: calls.append(kwargs))
    monkeypatch.setattr(report, "format_tables", lambda results: "")
    assert main(argv + ["--out", str(tmp_path)]) == 0
    assert calls[0]["replay"] is replay and calls[0]["quick"] == ("--quick" in argv)


FAILING_TRIAL = "translational_manual"
DIVERGED = RuntimeError("solver diverged\nat t = 3 s")


def _fake_simulate(scenario, replay_path=None):
    """A stand-in for runner.simulate (module level: worker processes unpickle it): a
    constant 1 mm deviation per trial; FAILING_TRIAL raises DIVERGED."""
    from vfdrake.core.metrics import trial_metrics

    if scenario.name == FAILING_TRIAL:
        raise DIVERGED
    times = np.linspace(0.0, 1.0, 11)
    e_V = np.zeros((6, 11))
    e_V[5] = 0.001
    zeros = np.zeros((6, 11))
    return runner.TrialResult(scenario.name, times, np.zeros((12, 11)), zeros, e_V, zeros[:3],
                       zeros[:3], zeros, zeros, trial_metrics(times, e_V), 1.0, 0.01)


def _quick_trial_names():
    return [scenario.name for _, _, scenario in protocols.protocol_scenarios(quick=True)]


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
    assert err.startswith(f"vfdrake reproduce: error: 1 of {len(_quick_trial_names())} trials "
                          "failed (first: translational_manual: RuntimeError: solver diverged "
                          "at t = 3 s)")
    results = _finished_before_the_failing_trial(tmp_path)
    assert set(results["rotational"]) == {  # the rest still ran
        "none", "manual", "autonomous", protocols.MANUAL_JOINT}
    assert results["meta"]["failed"] == {
        "translational_manual": "RuntimeError: solver diverged at t = 3 s"}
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
    names = _quick_trial_names()  # the interrupted trial and every one after it
    assert len(results["meta"]["not_finished"]) == len(names) - names.index("translational_manual")
