"""The claims' checks (vfdrake.experiments.claims) and the spread over seeds
(vfdrake.experiments.spread) on hand-made results; and the paper's section 6 claims about the
laws themselves, on the ideal kinematic robot (vfdrake.testing.ControllerLoop)."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from vfdrake.config import AdmittanceParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.experiments.claims import CLAIMS_BY_KEY, format_claims, per_seed_verdicts
from vfdrake.experiments.protocols import PAPER_TABLE_I, PAPER_TABLE_II
from vfdrake.experiments.report import cell
from vfdrake.experiments.spread import aggregate, seed_view
from vfdrake.testing import ControllerLoop

POSITION, ORIENTATION = "mean_position_error_mm", "mean_orientation_error_deg"


def _paper_results():
    """The paper's Tables I and II as a results dict (one 'seed')."""
    def rows(table):
        return {label: aggregate([(0, {POSITION: p, ORIENTATION: o})])
                for label, (p, o) in table.items()}
    return {"translational": rows(PAPER_TABLE_I), "rotational": rows(PAPER_TABLE_II),
            "kd_sweep": [], "meta": {"seeds": [0]}}


TABLE_CLAIMS = ("t_position_same_order", "t_position_cut_tenfold",
                "t_orientation_manual_like_none", "t_orientation_autonomous_reduces",
                "r_position_manual_like_none_autonomous_reduces", "r_orientation_both_reduce",
                "r_orientation_similar", "autonomous_corrects_the_other_type",
                "manual_misses_the_other_type")


@pytest.mark.parametrize("key", TABLE_CLAIMS)
def test_every_table_claim_holds_on_the_papers_own_tables(key):
    """The words' factors (claims module docstring) are no stricter than the paper's own
    figures: each claim about Tables I and II holds on them."""
    verdict = CLAIMS_BY_KEY[key].evaluate(_paper_results())
    assert verdict.holds is True and verdict.margin < 1.0, verdict.figures


def test_a_claim_whose_rows_did_not_run_is_not_decided():
    verdict = CLAIMS_BY_KEY["kd_faster"].evaluate(_paper_results())
    assert verdict.holds is None and math.isnan(verdict.margin)
    assert verdict.figures.startswith("not decided: the k_d sweep")
    assert "| 5.1 | No error compensation occurred when k_d = 0. |" in format_claims(
        _paper_results())


def test_a_claim_fails_when_a_figure_crosses_its_bound_and_the_margin_says_by_how_much():
    results = _paper_results()
    results["translational"]["autonomous"][POSITION] = 0.9  # none 6.46: 7.2x, not tenfold
    verdict = CLAIMS_BY_KEY["t_position_cut_tenfold"].evaluate(results)
    assert verdict.holds is False
    assert verdict.margin == pytest.approx(0.9 / (0.1 * 6.4582))
    assert "autonomous 0.900 mm against none's 6.458 mm (7.2x)" in verdict.figures


def test_aggregate_gives_means_t_intervals_and_the_seeds():
    runs = [(2, {POSITION: 3.0, "position_settling_time_s": math.inf, "fault_code": 0}),
            (0, {POSITION: 1.0, "position_settling_time_s": 1.5, "fault_code": 0}),
            (1, {POSITION: 2.0, "position_settling_time_s": 2.5, "fault_code": 1,
                 "fault_name": "SATURATED", "fault_time_s": 0.02})]
    row = aggregate(runs)
    assert row["seeds"] == [0, 1, 2] and row["n_seeds"] == 3
    assert row[POSITION] == 2.0
    half = 4.3027 * 1.0 / math.sqrt(3)  # t_{0.975, 2} s / sqrt(n), s = 1
    np.testing.assert_allclose(row[POSITION + "_ci95"], [2.0 - half, 2.0 + half], atol=1e-4)
    assert row["per_seed"]["position_settling_time_s"] == [1.5, 2.5, None]
    assert row["position_settling_time_s"] == 2.0  # over the seeds that settled
    assert (row["fault_code"], row["fault_name"], row["latched_seeds"]) == (1, "SATURATED", [1])
    assert seed_view(row, 2) == {POSITION: 3.0, "position_settling_time_s": None}
    assert seed_view(row, 7) is None
    assert cell(row, "position_settling_time_s", 2).startswith("2.00 ± ")
    assert "(2 of 3 seeds) (latched: SATURATED)" in cell(row, "position_settling_time_s", 2)


def test_per_seed_verdicts_decide_each_seed_alone():
    results = _paper_results()
    second = {label: (p, o) for label, (p, o) in PAPER_TABLE_I.items()}
    second["manual"] = (5.0, second["manual"][1])  # seed 1: manual not below 0.1x none
    for label, (p, o) in second.items():
        results["translational"][label] = aggregate([
            (0, {POSITION: PAPER_TABLE_I[label][0], ORIENTATION: PAPER_TABLE_I[label][1]}),
            (1, {POSITION: p, ORIENTATION: o})])
    results["meta"]["seeds"] = [0, 1]
    verdicts = per_seed_verdicts(CLAIMS_BY_KEY["t_position_cut_tenfold"], results)
    assert [v.holds for v in verdicts] == [True, False]


# --- Section 6, the laws themselves: the test arm on an ideal kinematic robot ---

ALONG_Y = VirtualFixture(linear=[[0.0, 1.0, 0.0]])
OFF_THE_LINE = RigidTransform([0.0, 0.0, 0.005])  # the target 5 mm off, along z


def _deviation_after(compensation, wrench, seconds=0.5):
    rig = ControllerLoop(6, ALONG_Y, compensation, AdmittanceParams(k_V=5.0),
                         target_offset=OFF_THE_LINE)
    q0 = rig.q()
    rig.push(wrench)
    rig.run_for(seconds)
    return np.linalg.norm(rig.output("e_V")[3:]), np.linalg.norm(rig.q() - q0)


def test_manual_compensation_takes_place_only_while_the_user_applies_a_force():
    """Sec. 6: "the compensation takes place as long as an input force induced by the user
    is applied [...] if no movement is induced by the user in such direction, the
    compensation does not occur"; and, for a target far away, "the robot waits until the
    user compensates the error himself/herself"."""
    still, moved = _deviation_after("manual", np.zeros(6))
    assert still == pytest.approx(0.005, rel=1e-6) and moved == 0.0
    pushed, _ = _deviation_after("manual", [0, 0, 0, 0, 5.0, 0])  # 5 N along the line
    assert pushed < 0.5 * 0.005


def test_autonomous_compensation_corrects_without_any_force():
    """Sec. 4.2 / 6: "an automatic compensation of the deviation error can be achieved
    independent of the applied forces"; for a target far away "the robot would automatically
    begin to compensate for the error"."""
    deviation, moved = _deviation_after("autonomous", np.zeros(6))
    assert moved > 0.0 and deviation < 0.5 * 0.005  # k_V = 5/s: 0.5 s is 2.5 time constants


def test_a_row_that_ended_latched_decides_no_claim():
    results = _paper_results()
    results["translational"]["manual"].update(fault_code=1, fault_name="SATURATED")
    verdict = CLAIMS_BY_KEY["t_position_cut_tenfold"].evaluate(results)
    assert verdict.holds is None
    assert "translational manual ended with the controller's fault latched (SATURATED)" in (
        verdict.figures)
