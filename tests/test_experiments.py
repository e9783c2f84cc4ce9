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
    _, results = reproduction
    rows = sorted(results["kd_sweep"], key=lambda row: row["k_d"])
    assert rows[0]["k_d"] == 0.0 and rows[0]["position_settling_time_s"] is None  # never
    assert rows[0]["final_position_error_mm"] > 5.0  # k_d = 0 keeps the 6 mm offset
    settle = [row["position_settling_time_s"] for row in rows[1:]]
    assert all(t is not None for t in settle) and settle == sorted(settle, reverse=True)
    means = [row["mean_position_error_mm"] for row in rows]
    assert means == sorted(means, reverse=True)


def test_rotational_both_compensations_cut_the_orientation_error(reproduction):
    _, results = reproduction
    for compensation in ("manual", "autonomous"):
        assert orientation(results, "rotational", compensation) < 0.5 * orientation(
            results, "rotational", "none")


def test_rotational_none_error_keeps_growing(reproduction):
    _, results = reproduction
    none = results["rotational"]["none"]
    assert none["final_position_error_mm"] > 1.5 * none["mean_position_error_mm"]


def test_both_compensations_cut_the_position_error_against_none(reproduction):
    """Holds in the simulation, though less than tenfold (next test)."""
    _, results = reproduction
    for group in ("translational", "rotational"):
        for compensation in ("manual", "autonomous"):
            assert position(results, group, compensation) < position(results, group, "none")


SIMULATED_SERVO_IS_EXACT = (
    "the simulated PI velocity servo integrates the command exactly (its integral holds "
    "position) and the controller's model is the plant, so 'none' drifts only ~0.1-0.2 mm "
    "along a straight line, not the paper's 6.5 mm: there is little left to cut tenfold")
MANUAL_CORRECTS_ALL_OF_E_V = (
    "eqs. 15-17 taken literally move C only along D_e = (1-k_d) P_U gamma + k_d |gamma| e_V, "
    "which holds the whole e_V: any push along U corrects rotation and translation errors "
    "alike, in any error weighting (diagnostic: with 1 mm weighted like 1 rad, manual's mean "
    "orientation error stays ~10x below none's). The paper's decoupling is not a property of "
    "the equations; the real implementation may have differed")
MANUAL_OUTPACES_K_V = (
    MANUAL_CORRECTS_ALL_OF_E_V + "; here the pivot torque alone drives the position "
    "correction (also with a soft 30 N/m hand), and manual's rate |x| k_d / (1 - k_d) "
    "(~45/s at 10 N, k_d 0.9) outpaces k_V = 5/s, so manual, not autonomous, is lowest")


@pytest.mark.xfail(strict=True, reason=SIMULATED_SERVO_IS_EXACT)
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
