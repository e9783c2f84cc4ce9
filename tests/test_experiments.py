"""The quick reproduction of the paper's section 5 (3 seeds), checked against the paper's
claims.

Each claim of the paper (``vfdrake.experiments.claims.CLAIMS``: its words, the check that
decides it) is one test on the simulation's own results, the means over the seeds, with the
scenarios' manual compensation (eqs. 15-17 per rotational / translational block,
``manual_coupling: per_type``). Where the simulation honestly disagrees, the test is a
strict xfail whose reason gives the quick run's figures (claims.md of ``vfdrake reproduce
--quick`` prints them) and the cause (docs/fidelity.md); it would start failing (XPASS) the
day the model agrees. The extra row ``manual_joint`` (eq. 15 as one 6-D direction) is checked
as a plain fact of the simulation.
"""

import json

import numpy as np
import pytest

from vfdrake.experiments.claims import CLAIMS
from vfdrake.experiments.protocols import (
    GROUP_ROWS,
    MANUAL_JOINT,
    QUICK_KD_VALUES,
    QUICK_SEEDS,
    protocol_scenarios,
)
from vfdrake.experiments.reproduce import reproduce
from vfdrake.experiments.spread import INTERVAL_SUFFIX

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
    for group, rows in GROUP_ROWS.items():
        assert set(on_disk[group]) == set(rows)
    assert [row["k_d"] for row in on_disk["kd_sweep"]] == list(QUICK_KD_VALUES)
    rows = [*on_disk["kd_sweep"], *(row for group in GROUP_ROWS
                                    for row in on_disk[group].values())]
    for row in rows:
        assert row["n_seeds"] == QUICK_SEEDS and row["seeds"] == list(range(QUICK_SEEDS))
        for name in ("mean_position_error_mm", "mean_orientation_error_deg",
                     "mean_orientation_error_literal_deg"):
            low, high = row[name + INTERVAL_SUFFIX]
            assert low < row[name] < high  # three seeds never give equal figures here
            assert row[name] == pytest.approx(np.mean(row["per_seed"][name]))
    assert all((row["fault_code"], row["fault_name"], row["fault_time_s"]) == (0, "OK", None)
               for row in rows)  # no trial of the paper's protocols latches a fault
    meta = on_disk["meta"]
    assert meta["simulated_seconds"] > 0 and meta["quick"] is True
    assert meta["seeds"] == list(range(QUICK_SEEDS)) and "t-interval" in meta["interval"]
    assert meta["complete"] is True and meta["latched"] == {} and meta["failed"] == {}
    assert meta["not_finished"] == [] and meta["not_started"] == []
    assert not [p.name for p in out.iterdir() if p.name.endswith(".partial")]
    tables = (out / "tables.md").read_text()
    assert "| none | " in tables and " ± " in tables
    assert tables.count("| manual, eq. 15 as one 6-D direction |") == 4  # tables, readings
    assert "half angle and P_V e_r (eqs. 12-14 literally)" in tables
    claims = (out / "claims.md").read_text()
    assert all(claim.quote in claims for claim in CLAIMS)
    for name in ("fig5_kd_sweep_error", "fig6_translational_position",
                 "fig7_translational_orientation", "fig8_translational_error",
                 "fig10_rotational_tip_path", "fig11_rotational_error", "sec6_offset_error"):
        assert (out / f"{name}.png").stat().st_size > 10_000


def test_manual_trials_use_the_per_type_reading_and_the_extra_row_the_joint_one():
    for group, label, scenario in protocol_scenarios(quick=True):
        expected = "joint" if label == MANUAL_JOINT else "per_type"
        assert scenario.controller.manual_coupling == expected, scenario.name
        if label == MANUAL_JOINT:
            assert scenario.compensation == "manual" and group != "kd_sweep"


def test_the_literal_readings_change_only_the_orientation_of_a_fixture_with_angular_units(
        reproduction):
    """Eqs. 12-13 literally (the half angle) halve every orientation error; eq. 14 literally
    (P_V e_r) equals the swing-twist deviation when the fixture has no angular unit
    (Table I) and differs from it during the pivot (Table II)."""
    _, results = reproduction
    for group in GROUP_ROWS:
        for row in results[group].values():
            assert row["mean_orientation_error_half_angle_deg"] == pytest.approx(
                0.5 * row["mean_orientation_error_deg"])
    for row in results["translational"].values():
        assert row["mean_orientation_error_projection_deg"] == pytest.approx(
            row["mean_orientation_error_deg"], rel=1e-9)
    rotational = results["rotational"]["none"]
    assert rotational["max_orientation_reading_ratio"] > 1.001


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


QUICK_DISAGREES = {
    "kd_zero_no_compensation": (
        "quick: k_d = 0 starts at 5.57 mm at the grasp and ends at 3.05 mm (55 %): the leaky "
        "servo's gravity creep sinks the +z offset toward the target, a correction by no law "
        "(full run, 10 seeds: 0.71 mm at the end, docs/results/claims.md)"),
    "kd_orientation_not_influenced": (
        "quick: mean orientation 0.41, 0.38, 0.36 deg at k_d 0, 0.5, 0.9 but 0.55 deg at "
        "k_d = 1 (1.52x the lowest): with 1 - k_d = 0 the push moves the TCP only along e_V, "
        "another motion; up to 0.9 the claim holds"),
    "t_position_cut_tenfold": (
        "quick: none 1.42 mm against manual 0.137 (10.4x) and autonomous 0.187 mm (7.6x): "
        "'none' drifts by the leaky servo's creep, which grows with the trial's length, and "
        "--quick runs the translational trial at 0.2 of its length (full run: "
        "docs/fidelity.md)"),
    "r_orientation_similar": (
        "quick: Table II orientation manual 0.044 deg, autonomous 0.146 deg (3.3x): during "
        "the pivot the hand's moment drives manual's correction at |x| k_d / (1 - k_d), "
        "far above k_V = 5/s"),
    "r_none_keeps_growing": (
        "quick: rotational none's orientation error ends at 1.03 deg, 1.27x its mean of "
        "0.81 deg: it grows, then partly returns before the quick pivot ends"),
    "soft_guidance_allows_deviation": (
        "quick: manual position 0.137 mm with c_V = 0 and 0.168 mm with c_V = 0.5 (1.22x, "
        "not 1.5x): the hand's off-axis force (0.5 N rms, est) moves the TCP off the line "
        "slowly, and manual compensation pulls it back as the hand pushes"),
    "hybrid_gets_there_then_holds": (
        "quick: the 3 s offset trial ends as the hybrid hands over to autonomous (final "
        "2.2 mm from 19.6 mm; autonomous 0.14 mm)"),
}
"""The claims the quick run does not reproduce, with its figures (3 seeds) and the cause."""


@pytest.mark.parametrize("claim", [
    pytest.param(claim, id=claim.key, marks=[pytest.mark.xfail(
        strict=True, reason=QUICK_DISAGREES[claim.key])] if claim.key in QUICK_DISAGREES else [])
    for claim in CLAIMS])
def test_the_papers_claim(reproduction, claim):
    """The paper's words (``claim.quote``), decided by ``claim.check_text`` on the means over
    the quick run's seeds."""
    _, results = reproduction
    verdict = claim.evaluate(results)
    assert verdict.holds, f"sec. {claim.section}: {claim.quote!r}: {verdict.figures}"
