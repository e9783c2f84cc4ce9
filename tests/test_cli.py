"""The ``vfdrake`` command (vfdrake.cli)."""

import json

import pytest

from vfdrake.cli import main

TINY = """
name: tiny
duration: 0.8
X_WT: {translation: [0.621, 0.0, 0.548], rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }}
compensation: autonomous
fixture: {linear: [[0.0, 1.0, 0.0]]}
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


@pytest.mark.parametrize("text, message", [
    (None, "does not exist"),
    ("hand: {stifness: 3}\n", "hand.stifness: unknown key"),
    ("duration: -1\n", "duration"),
    ("", "bad.yaml: expected a mapping of scenario fields"),
    ("# only a comment\n", "bad.yaml: expected a mapping of scenario fields"),
    ("- 1\n- 2\n", "expected a mapping of scenario fields (name: ..., duration: ..., X_WT: ..."),
    ("name: [1\n", "not valid YAML"),
])
def test_run_errors_are_one_line_and_exit_non_zero(tmp_path, capsys, text, message):
    scenario = tmp_path / "bad.yaml"
    if text is not None:
        scenario.write_text(text)
    assert main(["run", str(scenario)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("vfdrake run: error:") and message in err and "\n" not in err


def test_reproduce_rejects_bad_workers(capsys):
    assert main(["reproduce", "--workers", "0", "--out", "unused"]) == 1
    assert "--workers" in capsys.readouterr().err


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
    from vfdrake import experiments
    calls = []
    monkeypatch.setattr(experiments, "reproduce", lambda out, **kwargs: calls.append(kwargs))
    monkeypatch.setattr(experiments, "format_tables", lambda results: "")
    assert main(argv + ["--out", str(tmp_path)]) == 0
    assert calls[0]["replay"] is replay and calls[0]["quick"] == ("--quick" in argv)


def test_sweep_is_a_vfdrake_command_with_one_line_errors(capsys):
    assert main(["sweep", "no/such/sweep.yaml"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vfdrake sweep:") and "\n" not in err
