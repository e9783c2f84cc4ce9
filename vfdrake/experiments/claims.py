"""The paper's qualitative claims about its section 5 experiments, each a check on a
reproduction's results (``CLAIMS``; ``format_claims`` writes claims.md).

Each claim quotes the paper and states the check that decides it; the check's conditions are
ratios of simulated figures to a bound (``value < bound``), and a claim holds when every
condition does. Its ``margin`` is the largest ratio ``value / bound`` (or ``bound / value``
for ``value > bound``): below 1 the claim holds, and how far below says how robust it is (the
sensitivity report plots it). The words the paper uses are given fixed factors, chosen once
for every claim alike, never per result: "similar", "near", "same pattern" = within a factor
2; "of the same order" = within a factor 3; "reduced", "strongly reduced", "cut" = below 0.5x;
"by far", "on the contrary" = below 0.3x; "tenfold" = below 0.1x (Table I: 64x); "no
significant improvement" = at most 20 % lower; "no compensation" = the error ends at >= 90 %
of where it started; "allow deviations" = at least 1.5x larger.

Under the per-type reading of the manual law (``manual_coupling: per_type``, the
reproduction's), the claims that manual does not correct the other kind of error
(``t_orientation_manual_like_none``, ``r_position_manual_like_none_autonomous_reduces``,
``manual_misses_the_other_type``) and that the orientation is "not influenced by k_d"
(``kd_orientation_not_influenced``) are largely built into the law: a pure force corrects no
orientation and a pure moment no position (docs/fidelity.md, "the manual law's reading").
What the simulation decides there is only whether the hand's incidental forces and moments
are small enough.

Checks read the results.json dict of ``vfdrake.experiments.reproduce.reproduce`` (means over
the seeds); ``per_seed_verdicts`` applies them to each seed alone.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from vfdrake.experiments.protocols import GROUP_ROWS, MANUAL_SOFT
from vfdrake.experiments.spread import seed_view

POSITION, ORIENTATION = "mean_position_error_mm", "mean_orientation_error_deg"


@dataclasses.dataclass(frozen=True)
class Verdict:
    """A claim's verdict on one set of results.

    Args:
        holds: whether every condition holds; None (not decided) when a row it needs did
            not run or ended latched.
        margin: the largest ratio of a condition's value to its bound (< 1: holds); nan
            when not evaluated.
        figures: the simulated figures the verdict rests on, in words.
    """

    holds: bool | None
    margin: float
    figures: str


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    Args:
        key: a short identifier (test ids, file names).
        section: the paper's section.
        quote: the paper's words.
        check_text: the check, in words.
        check: results dict -> Verdict (use ``evaluate``: a row that did not run, or
            ended with the controller's fault latched, gives holds None).
    """

    key: str
    section: str
    quote: str
    check_text: str
    check: Callable[[dict], Verdict]

    def evaluate(self, results: dict) -> Verdict:
        """The claim's verdict on ``results``; holds None (not decided) when a row it needs
        did not run or ended with the controller's fault latched."""
        try:
            return self.check(results)
        except _Missing as missing:
            return Verdict(None, math.nan, f"not decided: {missing}")


class _Missing(LookupError):
    """A row or metric a check needs is not in the results."""


class _Conditions:
    """The conditions of one claim, each a ratio to a bound that must stay below 1."""

    def __init__(self):
        self.ratios, self.texts = [], []

    def below(self, value, bound, text):
        """Requires ``value < bound``."""
        return self._add(_ratio(value, bound), text)

    def above(self, value, bound, text):
        """Requires ``value > bound``."""
        return self._add(_ratio(bound, value), text)

    def _add(self, ratio, text):
        self.ratios.append(ratio)
        if text not in self.texts:  # conditions on the same figures say them once
            self.texts.append(text)
        return self

    def verdict(self):
        margin = max(self.ratios)
        return Verdict(margin < 1.0, margin, "; ".join(self.texts))


def _ratio(value, bound):
    if bound > 0:
        return value / bound
    return 0.0 if value < bound else math.inf


def _factor(a, b):
    """``a / b`` for a figure's text (inf when b is 0)."""
    return a / b if b else math.inf


def _row(results, group, label):
    if group == "kd_sweep":
        rows = {row["k_d"]: row for row in results.get("kd_sweep", [])}
    else:
        rows = results.get(group, {})
    if label not in rows:
        raise _Missing(f"{group} {label}")
    return rows[label]


def _get(results, group, label, name=POSITION):
    row = _row(results, group, label)
    if row.get("fault_code"):  # a stopped robot's figures decide no claim
        raise _Missing(f"{group} {label} ended with the controller's fault latched "
                       f"({row.get('fault_name')})")
    value = row.get(name)
    if value is None:
        raise _Missing(f"{group} {label} {name}")
    return value


def _kd_values(results):
    values = sorted(row["k_d"] for row in results.get("kd_sweep", []))
    if len(values) < 2:
        raise _Missing("the k_d sweep")
    return values


def _kd_zero_no_compensation(results):
    initial = _get(results, "kd_sweep", 0.0, "initial_position_error_mm")
    final = _get(results, "kd_sweep", 0.0, "final_position_error_mm")
    return _Conditions().above(final, 0.9 * initial, (
        f"k_d = 0: position error {initial:.2f} mm at the grasp, {final:.2f} mm at the end "
        f"({_factor(final, initial):.0%})")).verdict()


def _kd_faster(results):
    ks = [k for k in _kd_values(results) if k <= 0.9]
    means = [_get(results, "kd_sweep", k) for k in ks]
    conditions = _Conditions()
    for (k0, m0), (k1, m1) in zip(zip(ks, means), zip(ks[1:], means[1:])):
        conditions.below(m1, m0, f"k_d {k0:g} -> {k1:g}: {m0:.2f} -> {m1:.2f} mm")
    return conditions.verdict()


def _kd_no_gain_above_09(results):
    best = _get(results, "kd_sweep", 0.9)
    zero = _get(results, "kd_sweep", 0.0)
    conditions = _Conditions().below(best, 0.5 * zero, (
        f"mean position k_d 0.9: {best:.2f} mm against k_d 0: {zero:.2f} mm"))
    for k in (k for k in _kd_values(results) if k > 0.9):
        value = _get(results, "kd_sweep", k)
        conditions.above(value, 0.8 * best, f"k_d {k:g}: {value:.2f} mm")
    return conditions.verdict()


def _kd_orientation_values(results):
    return {k: _get(results, "kd_sweep", k, ORIENTATION) for k in _kd_values(results)}


def _kd_orientation_not_influenced(results):
    values = _kd_orientation_values(results)
    text = ", ".join(f"k_d {k:g}: {v:.2f}" for k, v in values.items())
    return _Conditions().below(max(values.values()), 1.5 * min(values.values()),
                               f"mean orientation {text} deg").verdict()


def _kd_orientation_deviates(results):
    values = _kd_orientation_values(results)
    none = _get(results, "translational", "none", ORIENTATION)
    return _Conditions().above(min(values.values()), 0.5 * none, (
        f"lowest mean orientation of the sweep {min(values.values()):.3f} deg against "
        f"Table I none's {none:.3f} deg")).verdict()


def _pair(results, group, name, *labels):
    return [_get(results, group, label, name) for label in labels]


def _t_position_same_order(results):
    manual, autonomous = _pair(results, "translational", POSITION, "manual", "autonomous")
    return _Conditions().below(max(manual, autonomous), 3.0 * min(manual, autonomous), (
        f"Table I position manual {manual:.3f} mm, autonomous {autonomous:.3f} mm "
        f"({_factor(max(manual, autonomous), min(manual, autonomous)):.2f}x)")).verdict()


def _t_position_cut_tenfold(results):
    none, manual, autonomous = _pair(results, "translational", POSITION,
                                     "none", "manual", "autonomous")
    conditions = _Conditions()
    for name, value in (("manual", manual), ("autonomous", autonomous)):
        conditions.below(value, 0.1 * none, f"{name} {value:.3f} mm against none's "
                                            f"{none:.3f} mm ({_factor(none, value):.1f}x)")
    return conditions.verdict()


def _near(conditions, value, reference, text):
    """``value`` within a factor 2 of ``reference``."""
    return conditions.below(value, 2.0 * reference, text).above(value, 0.5 * reference, text)


def _t_orientation_manual_like_none(results):
    none, manual = _pair(results, "translational", ORIENTATION, "none", "manual")
    text = f"Table I orientation manual {manual:.3f} deg, none {none:.3f} deg"
    return _near(_Conditions(), manual, none, text).verdict()


def _t_orientation_autonomous_reduces(results):
    none, manual, autonomous = _pair(results, "translational", ORIENTATION,
                                     "none", "manual", "autonomous")
    text = (f"Table I orientation autonomous {autonomous:.3f} deg, manual {manual:.3f}, "
            f"none {none:.3f}")
    return (_Conditions().below(autonomous, 0.5 * manual, text)
            .below(autonomous, 0.5 * none, text).verdict())


def _r_position(results):
    none, manual, autonomous = _pair(results, "rotational", POSITION,
                                     "none", "manual", "autonomous")
    text = (f"Table II position none {none:.3f} mm, manual {manual:.3f}, "
            f"autonomous {autonomous:.3f}")
    conditions = _Conditions().below(autonomous, 0.3 * min(manual, none), text)
    return _near(conditions, manual, none, text).verdict()


def _r_orientation_both_reduce(results):
    none, manual, autonomous = _pair(results, "rotational", ORIENTATION,
                                     "none", "manual", "autonomous")
    text = (f"Table II orientation none {none:.3f} deg, manual {manual:.3f}, "
            f"autonomous {autonomous:.3f}")
    return (_Conditions().below(manual, 0.5 * none, text)
            .below(autonomous, 0.5 * none, text).verdict())


def _r_orientation_similar(results):
    manual, autonomous = _pair(results, "rotational", ORIENTATION, "manual", "autonomous")
    text = (f"Table II orientation manual {manual:.3f} deg, autonomous {autonomous:.3f} deg "
            f"({_factor(max(manual, autonomous), min(manual, autonomous)):.2f}x)")
    return _near(_Conditions(), manual, autonomous, text).verdict()


def _r_none_grows(results):
    mean = _get(results, "rotational", "none", ORIENTATION)
    final = _get(results, "rotational", "none", "final_orientation_error_deg")
    return _Conditions().above(final, 1.5 * mean, (
        f"Table II none orientation: final {final:.3f} deg, mean {mean:.3f} deg "
        f"({_factor(final, mean):.2f}x; a steady growth from zero ends at 2x its mean)")).verdict()


def _soft_guidance_allows_deviation(results):
    hard, soft = _pair(results, "translational", POSITION, "manual", MANUAL_SOFT)
    return _Conditions().above(soft, 1.5 * hard, (
        f"Table I manual position with c_V = 0: {hard:.3f} mm, soft guidance: {soft:.3f} mm "
        f"({_factor(soft, hard):.2f}x)")).verdict()


def _other_type(results, label, bound):
    """The error of the other type than the fixture's motion: Table I orientation and
    Table II position of ``label``, against none's, each below ``bound`` x (or above it,
    ``bound`` negative: above -bound x)."""
    conditions = _Conditions()
    for group, name, unit in (("translational", ORIENTATION, "deg"),
                              ("rotational", POSITION, "mm")):
        none, value = _pair(results, group, name, "none", label)
        text = f"{group} {label} {value:.3f} {unit} against none's {none:.3f}"
        if bound > 0:
            conditions.below(value, bound * none, text)
        else:
            conditions.above(value, -bound * none, text)
    return conditions.verdict()


def _hybrid_gets_there(results):
    start = _get(results, "offset", "hybrid", "initial_position_error_mm")
    hybrid, autonomous = _pair(results, "offset", "final_position_error_mm",
                               "hybrid", "autonomous")
    text = (f"from {start:.1f} mm: final position hybrid {hybrid:.3f} mm, autonomous "
            f"{autonomous:.3f} mm")
    return (_Conditions().below(hybrid, 0.1 * start, text)
            .below(hybrid, 2.0 * autonomous, text).verdict())


CLAIMS = (
    Claim("kd_zero_no_compensation", "5.1", "No error compensation occurred when k_d = 0.",
          "k_d = 0: the final position error is >= 90 % of the error at the grasp",
          _kd_zero_no_compensation),
    Claim("kd_faster", "5.1",
          "Increasing the value of k_d yielded a faster compensation of the position error.",
          "the mean position error falls with each larger k_d up to 0.9", _kd_faster),
    Claim("kd_no_gain_above_0.9", "5.1",
          "A notable enhancement in performance occurred for values up to k_d = 0.9, while "
          "higher values produced no significant improvement.",
          "mean position at 0.9 below 0.5x that at 0; above 0.9 at most 20 % lower than at 0.9",
          _kd_no_gain_above_09),
    Claim("kd_orientation_not_influenced", "5.1",
          "the orientation components were not influenced by k_d during translational "
          "movements", "the sweep's mean orientation errors within a factor 1.5 of each other",
          _kd_orientation_not_influenced),
    Claim("kd_orientation_deviates", "5.1",
          "the end-effector orientation deviated considerably from the desired one despite "
          "the values of k_d",
          "every k_d's mean orientation error above 0.5x Table I none's",
          _kd_orientation_deviates),
    Claim("t_position_same_order", "5.2.1",
          "Both the manual and autonomous controllers exhibited a similar behavior relating to "
          "the position; i.e., both had a position error of the same order.",
          "Table I position: manual and autonomous within a factor 3", _t_position_same_order),
    Claim("t_position_cut_tenfold", "5.2.1 (Table I)",
          "Table I: none 6.4582 mm, manual 0.1006 mm, autonomous 0.1012 mm (64x)",
          "Table I position: manual and autonomous below 0.1x none", _t_position_cut_tenfold),
    Claim("t_orientation_manual_like_none", "5.2.1",
          "the orientation error behavior of the manual compensation looked very similar to "
          "the case in which no compensation at all occurred",
          "Table I orientation: manual within a factor 2 of none",
          _t_orientation_manual_like_none),
    Claim("t_orientation_autonomous_reduces", "5.2.1",
          "the error was strongly reduced when applying autonomous error compensation",
          "Table I orientation: autonomous below 0.5x manual and 0.5x none",
          _t_orientation_autonomous_reduces),
    Claim("r_position_manual_like_none_autonomous_reduces", "5.2.2",
          "in the cases of no compensation and manual compensation the position of the TCP "
          "presented strong deviations from the reference pivot point, both of them having "
          "the same patron. Autonomous compensation, on the contrary, reduced the position "
          "error.",
          "Table II position: manual within a factor 2 of none; autonomous below 0.3x both",
          _r_position),
    Claim("r_orientation_both_reduce", "5.2.2",
          "The orientation error was reduced [...] in both manual and autonomous compensation",
          "Table II orientation: manual and autonomous below 0.5x none",
          _r_orientation_both_reduce),
    Claim("r_orientation_similar", "5.2.2",
          "The orientation error was reduced in a similar manner in both manual and "
          "autonomous compensation",
          "Table II orientation: manual and autonomous within a factor 2",
          _r_orientation_similar),
    Claim("r_none_keeps_growing", "5.2.2",
          "the error continuously increased when no compensation was executed",
          "Table II none: final orientation error above 1.5x its mean", _r_none_grows),
    Claim("autonomous_corrects_the_other_type", "6",
          "while doing movements of one type, possible deviation error of the other type is "
          "automatically compensated",
          "autonomous below 0.5x none: Table I orientation, Table II position",
          lambda results: _other_type(results, "autonomous", 0.5)),
    Claim("manual_misses_the_other_type", "6, 7",
          "manual compensation does not necessarily compensate for all deviations, especially "
          "when the VF is translational and the deviation error is of orientation, or vice "
          "versa", "manual above 0.5x none: Table I orientation, Table II position",
          lambda results: _other_type(results, "manual", -0.5)),
    Claim("soft_guidance_allows_deviation", "5.2 (not measured in the paper)",
          "Any soft guidance level, 0 < c_V < 1, would allow deviations along the "
          "non-preferred subspace.",
          "Table I manual position with c_V = 0.5 above 1.5x that with c_V = 0",
          _soft_guidance_allows_deviation),
    Claim("hybrid_gets_there_then_holds", "6 (a proposal, not measured in the paper)",
          "the main objective of autonomous compensation is to keep the TCP inside the "
          "preferred subspace rather than getting the TCP into it. Once the preferred subspace "
          "is reached [...] autonomous compensation becomes active.",
          "offset trials: hybrid's final position below 0.1x its start and below 2x "
          "autonomous's", _hybrid_gets_there),
)
"""Every claim, in the paper's order (the last two are about rows not in the paper)."""

CLAIMS_BY_KEY = {claim.key: claim for claim in CLAIMS}


def per_seed_verdicts(claim: Claim, results: dict) -> list[Verdict]:
    """``claim`` on each seed of ``results`` alone (``meta.seeds``; a seed whose rows did
    not all finish gives holds None)."""
    return [claim.evaluate(_seed_results(results, seed))
            for seed in results.get("meta", {}).get("seeds", [])]


def _seed_results(results, seed):
    """``results`` with every row replaced by its value for ``seed`` (rows without it left
    out)."""
    view = {"kd_sweep": [{"k_d": row["k_d"], **metrics} for row in results.get("kd_sweep", [])
                         if (metrics := seed_view(row, seed)) is not None]}
    for group in GROUP_ROWS:
        view[group] = {label: metrics for label, row in results.get(group, {}).items()
                       if (metrics := seed_view(row, seed)) is not None}
    return view


def format_claims(results: dict) -> str:
    """claims.md: every claim, its check, its verdict on the means over the seeds, on how
    many seeds alone it holds, its margin and the figures it rests on."""
    seeds = results.get("meta", {}).get("seeds", [])
    lines = ["### The paper's claims on this run", "",
             f"Checked on the means over {len(seeds)} seed(s) and on each seed alone; margin: "
             "the claim's largest ratio of a figure to its bound (below 1 it holds), on the "
             "means and its range over the seeds. The factors behind the words are in "
             "vfdrake/experiments/claims.py.", "",
             "| sec. | claim (the paper's words) | check | holds (means) | seeds holding "
             "| margin (means) | margin over the seeds | figures (means) |",
             "|---|---|---|---|---|---|---|---|"]
    for claim in CLAIMS:
        verdict = claim.evaluate(results)
        per_seed = per_seed_verdicts(claim, results)
        holding = f"{sum(v.holds is True for v in per_seed)} of {len(per_seed)}"
        margins = [v.margin for v in per_seed if v.holds is not None]
        spread = f"{min(margins):.2f}-{max(margins):.2f}" if margins else "—"
        lines.append(f"| {claim.section} | {claim.quote} | {claim.check_text} "
                     f"| {_holds(verdict.holds)} | {holding} | {verdict.margin:.2f} "
                     f"| {spread} | {verdict.figures} |")
    return "\n".join(lines + [""])


def _holds(holds):
    return {True: "yes", False: "**no**", None: "not decided"}[holds]
