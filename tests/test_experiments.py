"""The quick reproduction of the paper's section 5, checked against the paper's claims.

Each claim of the paper's sections 5-6 is one test on the simulation's own results. Where
the simulation honestly disagrees, the test is a strict xfail whose reason says why (see
the README's discussion); it would start failing (XPASS) the day the model agrees.
"""

import json

import numpy as np
import pytest

from vfdrake import experiments


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    results = experiments.reproduce(out, quick=True, workers=2, replay=False,
                                    progress=lambda done, total, label: None)
    return out, results


def position(results, group, compensation):
    return results[group][compensation]["mean_position_error_mm"]


def orientation(results, group, compensation):
    return results[group][compensation]["mean_orientation_error_deg"]


def test_outputs_follow_the_results_schema(reproduction):
    out, results = reproduction
    on_disk = json.loads((out / "results.json").read_text())
    for group in ("translational", "rotational"):
        for compensation in ("none", "manual", "autonomous"):
            row = on_disk[group][compensation]
            assert {"mean_position_error_mm", "mean_orientation_error_deg"} <= set(row)
            assert np.isfinite(row["mean_position_error_mm"])
    assert [row["k_d"] for row in on_disk["kd_sweep"]] == list(experiments.QUICK_KD_VALUES)
    assert on_disk["meta"]["simulated_seconds"] > 0 and on_disk["meta"]["quick"] is True
    assert "| none |" in (out / "tables.md").read_text()
    for name in ("fig5_kd_sweep_error", "fig6_translational_position",
                 "fig7_translational_orientation", "fig8_translational_error",
                 "fig10_rotational_tip_path", "fig11_rotational_error"):
        assert (out / f"{name}.png").stat().st_size > 10_000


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


def test_rotational_both_compensations_cut_the_orientation_error(reproduction):
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert orientation(results, "rotational", compensation) < 0.5 * orientation(
            results, "rotational", "none")


def test_both_compensations_cut_the_position_error_against_none(reproduction):
    """Holds in the quick run; tenfold only in the full run (see below)."""
    _, results = reproduction
    for group in ("translational", "rotational"):
        for compensation in ("manual", "autonomous"):
            assert position(results, group, compensation) < position(results, group, "none")


QUICK_TRIAL_IS_SHORT = (
    "quick: none 1.43 mm against manual 0.153 mm (9.3x) and autonomous 0.177 mm (8.1x). "
    "'none' drifts by the leaky servo's creep, which grows with the trial's length, and "
    "--quick runs the translational trial at 0.2 of its length; the full run holds the "
    "claim (none 5.42, manual 0.100, autonomous 0.197 mm: 54x and 27x)")
NONE_ORIENTATION_RETURNS = (
    "quick: rotational none's orientation error peaks at 1.21 deg and ends at 1.02 deg, "
    "1.23x its mean of 0.83 deg: it grows, then partly returns before the pivot ends; in "
    "the full run it grows to the end (final 7.12 deg, 1.85x its mean of 3.86 deg), still "
    "short of the 2x of a steady growth from zero")
MANUAL_LAW_HOLDS_ALL_OF_E_V = (
    "eqs. 15-17 taken literally move C only along D_e = (1-k_d) P_U gamma + k_d |gamma| e_V, "
    "which holds the whole e_V: any push along U corrects rotation and translation errors "
    "alike, in any error weighting (diagnostic: with 1 mm weighted like 1 rad, manual's mean "
    "orientation error stays ~10x below none's). The paper's decoupling is not a property of "
    "the equations; the real implementation may have differed (the scenarios keep "
    "manual_coupling 'joint'; with 'per_type', eq. 15 per 3-D block, the full run gives "
    "translational manual 0.106 mm / 0.652 deg and rotational manual 2.45 mm / 0.021 deg, "
    "the paper's pattern)")
MANUAL_CORRECTS_ALL_OF_E_V = (
    "quick: translational orientation none 0.311, manual 0.064, autonomous 0.107 deg "
    "(full: 0.870, 0.039, 0.078): manual is lowest, not near none; " + MANUAL_LAW_HOLDS_ALL_OF_E_V)
MANUAL_OUTPACES_K_V = (
    "quick: rotational position none 1.85, manual 0.201, autonomous 0.395 mm (full: 4.66, "
    "0.106, 0.287): manual is lowest, not near none; " + MANUAL_LAW_HOLDS_ALL_OF_E_V +
    "; here the pivot torque alone drives the position correction (also with a soft 30 N/m "
    "hand), and manual's rate |x| k_d / (1 - k_d) (~45/s at 10 N, k_d 0.9) outpaces "
    "k_V = 5/s, so manual, not autonomous, is lowest")


@pytest.mark.xfail(strict=True, reason=QUICK_TRIAL_IS_SHORT)
def test_translational_compensations_cut_position_error_tenfold(reproduction):
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert position(results, "translational", compensation) <= 0.1 * position(
            results, "translational", "none")


@pytest.mark.xfail(strict=True, reason=MANUAL_CORRECTS_ALL_OF_E_V)
def test_translational_autonomous_has_the_lowest_orientation_error_manual_near_none(
        reproduction):
    _, results = reproduction
    none, manual, autonomous = (orientation(results, "translational", c)
                                for c in ("none", "manual", "autonomous"))
    assert autonomous < 0.5 * manual
    assert 0.5 * none < manual < 2.0 * none


@pytest.mark.xfail(strict=True, reason=MANUAL_OUTPACES_K_V)
def test_rotational_autonomous_has_by_far_the_lowest_position_error_manual_near_none(
        reproduction):
    _, results = reproduction
    none, manual, autonomous = (position(results, "rotational", c)
                                for c in ("none", "manual", "autonomous"))
    assert autonomous < 0.3 * manual
    assert 0.5 * none < manual < 2.0 * none


@pytest.mark.xfail(strict=True, reason=NONE_ORIENTATION_RETURNS)
def test_rotational_none_orientation_error_keeps_growing(reproduction):
    """Paper 5.2.2: "the [orientation] error continuously increased when no compensation
    was executed"; a steady growth from zero ends at twice its mean."""
    _, results = reproduction
    none = results["rotational"]["none"]
    assert none["final_orientation_error_deg"] > 1.5 * none["mean_orientation_error_deg"]
