"""vfdrake sensitivity (vfdrake.experiments.sensitivity) on a tiny grid: one estimate, the
quick protocols, one seed, a stand-in trial whose figures are the paper's Tables I and II
(the k_d sweep made to decay with k_d), the manual rows' position error growing with the
square of the manual law's error length."""

import dataclasses
import json
import pickle

import pytest

from vfdrake.cli import main
from vfdrake.experiments import sensitivity
from vfdrake.experiments.figures import tornado_file
from vfdrake.experiments.protocols import PAPER_ROWS, PAPER_TABLE_I, PAPER_TABLE_II

TABLES = {"translational": PAPER_TABLE_I, "rotational": PAPER_TABLE_II}


def _paper_like(scenario):
    """Metrics of a trial of the sensitivity's protocols, from its name and scenario."""
    weight = (scenario.controller.manual_error_length / 0.01) ** 2
    group = scenario.name.split("_")[0]
    if group in TABLES:
        label = next(row for row in reversed(PAPER_ROWS) if f"_{row}_" in scenario.name)
        position, orientation = TABLES[group][label]
        position *= weight if label == "manual" else 1.0
    else:  # the k_d sweep: from 6 mm, lower with larger k_d up to 0.9
        k_d = scenario.controller.k_d
        position, orientation = 6.0 * (1.05 - min(k_d, 0.9)) * weight, 0.6
    return {"mean_position_error_mm": position, "mean_orientation_error_deg": orientation,
            "initial_position_error_mm": 6.0, "final_position_error_mm": 0.5 * position,
            "final_orientation_error_deg": 2.5 * orientation, "fault_code": 0}


@pytest.fixture()
def tiny(monkeypatch, tmp_path):
    monkeypatch.setattr(sensitivity, "_run", _paper_like)
    out = tmp_path / "out"
    code = main(["sensitivity", "--quick", "--workers", "1", "--only", "manual_error_length",
                 "--out", str(out)])
    return code, out


def test_a_claim_that_fails_at_one_end_is_not_robust_and_its_tornado_is_drawn(tiny):
    code, out = tiny
    assert code == 0
    report = json.loads((out / "sensitivity.json").read_text())
    assert list(report["variants"]) == ["nominal", "manual_error_length low",
                                        "manual_error_length high"]
    verdicts = {name: v["verdicts"]["t_position_cut_tenfold"]
                for name, v in report["variants"].items()}
    assert [v["holds"] for v in verdicts.values()] == [True, True, False]  # 9x at x 3
    assert verdicts["manual_error_length high"]["margin"] == pytest.approx(
        9 * 0.1006 / (0.1 * 6.4582))
    assert not sensitivity.robust(report, "t_position_cut_tenfold")
    assert sensitivity.robust(report, "t_orientation_autonomous_reduces")  # not manual's
    text = (out / "sensitivity.md").read_text()
    assert "| t_position_cut_tenfold (sec. 5.2.1 (Table I)) | ✓ (0.16) | ✓ / ✗ | **no** |" in text
    for claim in report["claims"]:
        assert (out / tornado_file(claim["key"])).stat().st_size > 5_000
    # Only the manual trials ran again: 4 k_d + 2 manual rows, at each end.
    nominal = len(sensitivity.sensitivity_trials(quick=True))
    assert report["meta"]["trials"] == nominal + 2 * (4 + 2)


@pytest.mark.parametrize("estimate", sensitivity.ESTIMATES, ids=lambda e: e.key)
def test_every_estimate_gives_valid_scenarios_that_cross_process_boundaries(estimate):
    trials = [t for t in sensitivity.sensitivity_trials(quick=True) if estimate.concerns(t)]
    assert trials, estimate.key
    for _, value in estimate.ends():
        varied = estimate.apply(trials[0].scenario, value)
        assert varied != trials[0].scenario
        again = pickle.loads(pickle.dumps(varied))  # the YAML round trip validates it
        assert dataclasses.asdict(again)["motion"] == dataclasses.asdict(varied)["motion"]


def test_an_unknown_estimate_is_a_one_line_error(tmp_path, capsys):
    assert main(["sensitivity", "--only", "tool_lenght", "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("vfdrake sensitivity: error: --only: expected names among [")
    assert "'tool_lenght'" in err and not (tmp_path / "o").exists()


def _leak_matters(scenario):
    """The paper's figures with the scenarios' leaky servo; a tenth of them for the none
    rows with a pure PI (no leak)."""
    metrics = _paper_like(scenario)
    if "_none_" in scenario.name and scenario.servo.integral_leak_time_constant == float("inf"):
        metrics["mean_position_error_mm"] /= 10.0
        metrics["mean_orientation_error_deg"] /= 10.0
    return metrics


def test_hypotheses_report_every_table_figure_and_each_fit(monkeypatch, tmp_path):
    from vfdrake.experiments import hypotheses

    monkeypatch.setattr(sensitivity, "_run", _leak_matters)
    out = tmp_path / "out"
    assert main(["hypotheses", "--quick", "--seeds", "1", "--workers", "1",
                 "--out", str(out)]) == 0
    report = json.loads((out / "hypotheses.json").read_text())
    by_key = {h["key"]: h for h in report["hypotheses"]}
    assert by_key["a_servo_leak"]["fit"] == {"all": 0.0, "unfitted": 0.0, "none": 0.0}
    assert by_key["c_pure_pi"]["fit"]["none"] == pytest.approx(1.0)  # a factor 10
    assert by_key["c_pure_pi"]["fit"]["all"] == pytest.approx((4 / 12) ** 0.5)
    assert by_key["c_pure_pi"]["fit"]["unfitted"] == pytest.approx((3 / 11) ** 0.5)
    # (the stand-in trial sees only the leak: (b)'s pure PI gives (c)'s figures)
    assert by_key["b_kinematic_model_error"]["figures"] == by_key["c_pure_pi"]["figures"]
    text = (out / "hypotheses.md").read_text()
    assert "| translational none mean_position_error_mm | 6.458 | 6.458 | 0.6458 | 0.6458 |" \
        in text
    assert hypotheses.table_trials(quick=True, seeds=1)[0].group == "translational"


def test_hypotheses_keep_the_finished_trials_when_one_fails(monkeypatch, tmp_path):
    def failing_once(scenario):
        if scenario.name == "translational_none_seed0_c_pure_pi":
            raise RuntimeError("diverged")
        return _paper_like(scenario)

    monkeypatch.setattr(sensitivity, "_run", failing_once)
    assert main(["hypotheses", "--quick", "--seeds", "1", "--workers", "1",
                 "--out", str(tmp_path)]) == 1
    report = json.loads((tmp_path / "hypotheses.json").read_text())
    assert report["meta"]["failed"] == {
        "translational_none_seed0_c_pure_pi": "RuntimeError: diverged"}
    assert report["meta"]["complete"] is False
    assert "translational_none_seed0_a_servo_leak" in report["trials"]
    assert "translational_none_seed0_c_pure_pi" not in report["trials"]
    assert not (tmp_path / "hypotheses.md").exists()


def test_a_varied_trial_that_failed_leaves_its_row_out_not_the_nominal_one(monkeypatch,
                                                                          tmp_path):
    def failing_at_the_high_end(scenario):
        if scenario.name == "translational_manual_seed0_manual_error_length_high":
            raise RuntimeError("diverged")
        return _paper_like(scenario)

    monkeypatch.setattr(sensitivity, "_run", failing_at_the_high_end)
    assert main(["sensitivity", "--quick", "--workers", "1", "--only", "manual_error_length",
                 "--out", str(tmp_path)]) == 1
    report = json.loads((tmp_path / "sensitivity.json").read_text())
    high = report["variants"]["manual_error_length high"]
    assert high["verdicts"]["t_position_cut_tenfold"]["holds"] is None  # not decided
    assert high["tables"]["translational manual mean_position_error_mm"] is None
    assert report["meta"]["failed"] == {
        "translational_manual_seed0_manual_error_length_high": "RuntimeError: diverged"}
