"""vfdrake studies: its trials, the hybrid's switch time, its outputs on a tiny real run."""

import json
import types

import numpy as np
import pytest

from vfdrake.cli import main
from vfdrake.experiments import studies


def test_study_trials_cover_every_row_once():
    trials = studies.study_scenarios(quick=True)
    labels = [(study, label) for study, label, _ in trials]
    assert len(labels) == len(set(labels)) == 3 + 3 + 2 * len(studies.C_V_VALUES) + 2 + len(
        studies.HYBRID_THRESHOLDS)
    names = [scenario.name for *_, scenario in trials]
    assert len(names) == len(set(names))
    by_label = {(study, label): scenario for study, label, scenario in trials}
    assert by_label["graded", "manual_cV0.25"].controller.c_V == 0.25
    assert by_label["graded", "autonomous_cV0.75"].compensation == "autonomous"
    hybrid = by_label["hybrid", "hybrid_above1.5"]
    assert hybrid.compensation == "hybrid"
    assert (hybrid.controller.hybrid_manual_above, hybrid.controller.hybrid_autonomous_below) \
        == (1.5, 0.75)
    assert by_label["path", "autonomous"].path.enabled
    assert by_label["region", "none"].region.enabled


def test_seeded_trials_and_bad_seeds():
    trials = studies.seeded_study_trials(quick=True, seeds=2)
    assert {trial.seed for trial in trials} == {0, 1}
    assert trials[0].scenario.name.endswith("_seed0")
    with pytest.raises(ValueError, match="--seeds"):
        studies.seeded_study_trials(seeds=0)


def test_switch_time_replays_the_hybrid_law():
    from vfdrake.sim.scenario import ParseScenario

    scenario = ParseScenario("compensation: hybrid\ncontroller: {hybrid_manual_above: 1.0, "
                             "hybrid_autonomous_below: 0.5, manual_error_length: 0.01}")
    times = np.arange(0.0, 3.0, 0.01)
    error = np.clip(0.02 - 0.01 * times, 0.0, None)  # 20 mm falling 10 mm/s: 5 mm at 1.5 s
    e_V = np.zeros((6, times.size))
    e_V[5] = error
    result = types.SimpleNamespace(times=times, e_V=e_V)
    assert studies.switch_time(result, scenario) == pytest.approx(1.51, abs=0.011)
    e_V[5] = 0.02
    assert studies.switch_time(result, scenario) is None


def test_bad_options_are_one_line_errors(capsys):
    assert main(["studies", "--seeds", "0", "--out", "/tmp/never-written"]) == 1
    assert main(["studies", "--workers", "2", "--dask", "127.0.0.1:1"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("vfdrake studies: error:") for line in lines)


@pytest.mark.slow
def test_a_tiny_run_writes_every_output(tmp_path, monkeypatch):
    monkeypatch.setattr(studies, "QUICK_TIME_SCALE", dict.fromkeys(studies.STUDY_FILES, 0.04))
    results = studies.studies(tmp_path, quick=True, workers=1, replay=False, seeds=1,
                              progress=lambda *args: None)
    assert results["meta"]["complete"]
    assert set(results["path"]) == {"none", "manual", "autonomous"}
    assert "path_progress_rate_mm_s" in results["path"]["autonomous"]
    assert "region_worst_excursion_mm" in results["region"]["none"]
    assert "switch_time_s" in results["hybrid"]["hybrid_above2.5"]
    on_disk = json.loads((tmp_path / "results.json").read_text())
    assert on_disk["graded"].keys() == results["graded"].keys()
    claims = (tmp_path / "claims.md").read_text()
    assert all(claim.quote in claims for claim in studies.CLAIMS)
    assert "Curved path" in (tmp_path / "tables.md").read_text()
    for name in ("studies_path_deviation.png", "studies_region_distance.png",
                 "studies_sweeps.png"):
        assert (tmp_path / name).stat().st_size > 1000
