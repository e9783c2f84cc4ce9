"""The quick reproduction of the paper's section 5, checked against the paper's claims.

Each claim of the paper's sections 5-6 is one test on the simulation's own results, with
the scenarios' manual compensation (eqs. 15-17 per rotational / translational block,
``manual_coupling: per_type``). Where the simulation honestly disagrees, the test is a
strict xfail whose reason gives the measured figures and the cause (docs/fidelity.md); it
would start failing (XPASS) the day the model agrees. The extra row ``manual_joint`` (eq. 15
as one 6-D direction) is checked as a plain fact of the simulation.
"""

import json

import numpy as np
import pytest

from vfdrake.experiments.protocols import MANUAL_JOINT, QUICK_KD_VALUES, protocol_scenarios
from vfdrake.experiments.reproduce import reproduce

pytestmark = pytest.mark.slow  # simulates the PA10 station


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    results = reproduce(out, quick=True, workers=2, replay=False,
                        progress=lambda done, total, label: None)
    return out, results


def position(results, group, compensation):
    return results[group][compensation]["mean_position_error_mm"]


def orientation(results, group, compensation):
    return results[group][compensation]["mean_orientation_error_deg"]


def test_outputs_follow_the_results_schema(reproduction):
    out, _ = reproduction
    on_disk = json.loads((out / "results.json").read_text())
    for group in ("translational", "rotational"):
        assert set(on_disk[group]) == {"none", "manual", "autonomous", MANUAL_JOINT}
        for row in on_disk[group].values():
            assert {"mean_position_error_mm", "mean_orientation_error_deg"} <= set(row)
            assert np.isfinite(row["mean_position_error_mm"])
    assert [row["k_d"] for row in on_disk["kd_sweep"]] == list(QUICK_KD_VALUES)
    assert on_disk["meta"]["simulated_seconds"] > 0 and on_disk["meta"]["quick"] is True
    rows = [*on_disk["kd_sweep"], *on_disk["translational"].values(),
            *on_disk["rotational"].values()]
    assert all((row["fault_code"], row["fault_name"], row["fault_time_s"]) == (0, "OK", None)
               for row in rows)  # no trial of the paper's protocols latches a fault
    meta = on_disk["meta"]
    assert meta["complete"] is True and meta["latched"] == {} and meta["failed"] == {}
    assert meta["not_finished"] == [] and meta["not_started"] == []
    assert not [p.name for p in out.iterdir() if p.name.endswith(".partial")]
    tables = (out / "tables.md").read_text()
    assert "| none |" in tables
    assert tables.count("| manual, eq. 15 as one 6-D direction |") == 2
    for name in ("fig5_kd_sweep_error", "fig6_translational_position",
                 "fig7_translational_orientation", "fig8_translational_error",
                 "fig10_rotational_tip_path", "fig11_rotational_error"):
        assert (out / f"{name}.png").stat().st_size > 10_000


def test_manual_trials_use_the_per_type_reading_and_the_extra_row_the_joint_one():
    for group, label, scenario in protocol_scenarios(quick=True):
        expected = "joint" if label == MANUAL_JOINT else "per_type"
        assert scenario.controller.manual_coupling == expected, scenario.name
        if label == MANUAL_JOINT:
            assert scenario.compensation == "manual" and group != "kd_sweep"


def test_kd_sweep_larger_kd_corrects_faster(reproduction):
    """k_d = 0 corrects nothing (it never settles; its error changes only by the servo's
    gravity creep, which here happens to sink the 6 mm offset along z), larger k_d settles
    sooner and ends lower."""
    _, results = reproduction
    rows = sorted(results["kd_sweep"], key=lambda row: row["k_d"])
    assert rows[0]["k_d"] == 0.0 and rows[0]["position_settling_time_s"] is None  # never
    assert rows[0]["final_position_error_mm"] > 10 * rows[-1]["final_position_error_mm"]
    settle = [row["position_settling_time_s"] for row in rows[1:]]
    assert all(t is not None for t in settle) and settle == sorted(settle, reverse=True)
    means = [row["mean_position_error_mm"] for row in rows]
    assert means == sorted(means, reverse=True)


def test_kd_sweep_orientation_is_not_influenced_by_kd(reproduction):
    """Paper 5.1: "the orientation components were not influenced by k_d during
    translational movements" (per block, a force push corrects position only). The quick
    sweep's k_d are 0, 0.5 and 0.9; in the full run k_d 0 to 0.9 give 0.61-0.69 deg and
    k_d = 1 1.27 deg (the push then moves the TCP only along e_V: another motion)."""
    _, results = reproduction
    orientations = [row["mean_orientation_error_deg"] for row in results["kd_sweep"]]
    assert max(orientations) < 1.5 * min(orientations)


def test_translational_compensations_cut_the_position_error_against_none(reproduction):
    """Holds in the quick run; tenfold only in the full run (see below)."""
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert position(results, "translational", compensation) < position(
            results, "translational", "none")


def test_translational_autonomous_has_the_lowest_orientation_error_manual_near_none(
        reproduction):
    _, results = reproduction
    none, manual, autonomous = (orientation(results, "translational", c)
                                for c in ("none", "manual", "autonomous"))
    assert autonomous < 0.5 * manual
    assert 0.5 * none < manual < 2.0 * none


def test_rotational_autonomous_has_by_far_the_lowest_position_error_manual_near_none(
        reproduction):
    _, results = reproduction
    none, manual, autonomous = (position(results, "rotational", c)
                                for c in ("none", "manual", "autonomous"))
    assert autonomous < 0.3 * min(manual, none)
    assert 0.5 * none < manual < 2.0 * none


def test_rotational_both_compensations_cut_the_orientation_error(reproduction):
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert orientation(results, "rotational", compensation) < 0.5 * orientation(
            results, "rotational", "none")


def test_joint_reading_corrects_the_other_type_of_deviation_too(reproduction):
    """A fact of the simulation, not a claim of the paper: with eq. 15 as one 6-D direction
    (manual_joint) a push of either kind corrects both kinds of deviation, so the
    translational push also holds orientation and the pivot's moment also holds position,
    unlike the per-type reading (and unlike the paper's Tables I and II)."""
    _, results = reproduction
    assert orientation(results, "translational", MANUAL_JOINT) < 0.5 * orientation(
        results, "translational", "manual")
    assert position(results, "rotational", MANUAL_JOINT) < 0.5 * position(
        results, "rotational", "manual")
    for group, same in (("translational", position), ("rotational", orientation)):
        assert 0.5 < same(results, group, MANUAL_JOINT) / same(results, group, "manual") < 2.0


QUICK_TRIAL_IS_SHORT = (
    "quick: none 1.43 mm against manual 0.151 mm (9.4x) and autonomous 0.177 mm (8.1x). "
    "'none' drifts by the leaky servo's creep, which grows with the trial's length, and "
    "--quick runs the translational trial at 0.2 of its length; the full run holds the "
    "claim (none 5.42, manual 0.106, autonomous 0.197 mm: 51x and 27x)")
NONE_ORIENTATION_RETURNS = (
    "quick: rotational none's orientation error peaks at 1.21 deg and ends at 1.02 deg, "
    "1.23x its mean of 0.83 deg: it grows, then partly returns before the pivot ends; in "
    "the full run it grows to the end (final 7.12 deg, 1.85x its mean of 3.86 deg), "
    "still short of the 2x of a steady growth from zero")


@pytest.mark.xfail(strict=True, reason=QUICK_TRIAL_IS_SHORT)
def test_translational_compensations_cut_position_error_tenfold(reproduction):
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert position(results, "translational", compensation) <= 0.1 * position(
            results, "translational", "none")


@pytest.mark.xfail(strict=True, reason=NONE_ORIENTATION_RETURNS)
def test_rotational_none_orientation_error_keeps_growing(reproduction):
    """Paper 5.2.2: "the [orientation] error continuously increased when no compensation
    was executed"; a steady growth from zero ends at twice its mean."""
    _, results = reproduction
    none = results["rotational"]["none"]
    assert none["final_orientation_error_deg"] > 1.5 * none["mean_orientation_error_deg"]
