"""The paper's section 5 protocols: their trials, row labels and the paper's published values.

- 5.1, the k_d sweep: manual compensation from a 6 mm offset along z (models/scenarios/
  kd_sweep.yaml), k_d in ``KD_VALUES``.
- 5.2.1, translational: fixture along world y, none / manual (k_d 0.9) / autonomous (k_V 5)
  (models/scenarios/translational.yaml).
- 5.2.2, rotational: TCP at the tool tip, 45 deg inclination, a 360 deg pivot back and forth
  about world z, fixture angular about world z (models/scenarios/rotational.yaml).

The manual trials read eqs. 15-17 per rotational / translational block (the scenarios'
``manual_coupling: per_type``, as the paper's secs. 4.2 and 6 describe); the translational
and rotational protocols also run eq. 15 literally (one 6-D direction, ``joint``) as the
extra row ``MANUAL_JOINT``.

Rows that are not in the paper: ``MANUAL_JOINT`` (above); in Table I ``MANUAL_SOFT``, manual
compensation with soft guidance c_V = ``SOFT_GUIDANCE_C_V`` (sec. 5: "any soft guidance
level, 0 < c_V < 1, would allow deviations along the non-preferred subspace"); and the group
"offset" (models/scenarios/offset.yaml), the section 6 proposal: manual, autonomous and the
hybrid switch from 20 mm off the fixture.

Every trial runs over several seeds (``seeded_trials``: the scenario's seed, then the next
ones; the seed drives the hand's tremor and imprecision and the sensor's noise).

The paper's values (``PAPER_TABLE_I``, ``PAPER_TABLE_II``) are only printed beside the
simulated ones. The quick protocols run each trial shorter with its motion scaled in time
and amplitude by the same factor (``QUICK_TIME_SCALE``), so the hand's speeds and forces
are those of the full run.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, NamedTuple

from vfdrake.resources import MODELS_DIR

if TYPE_CHECKING:
    from vfdrake.sim.scenario import Scenario

SCENARIO_DIR = MODELS_DIR / "scenarios"
"""The protocols' scenario files (repository root ``models/scenarios/``)."""

KD_VALUES = (0.0, 0.3, 0.6, 0.9, 1.0)
QUICK_KD_VALUES = (0.0, 0.5, 0.9, 1.0)
"""The quick sweep's k_d: 1.0 kept, so that "higher values [than 0.9] produced no
significant improvement" is checked on the quick run too."""
SEEDS = 10
"""Seeds per trial of the full reproduction (``vfdrake reproduce``)."""
QUICK_SEEDS = 3
"""Seeds per trial of ``vfdrake reproduce --quick``."""
MAX_SEEDS = 1000
"""The most seeds ``seeded_trials`` accepts."""
MANUAL_JOINT = "manual_joint"
"""The extra row of Tables I and II: manual compensation with eq. 15 as one 6-D direction."""
MANUAL_SOFT = "manual_soft"
"""The extra row of Table I: manual compensation with soft guidance, c_V = SOFT_GUIDANCE_C_V."""
SOFT_GUIDANCE_C_V = 0.5
"""c_V of the MANUAL_SOFT row: midway between hard guidance (0) and none (1); no source."""
HYBRID = "hybrid"
"""The hybrid switch of the paper's section 6 (manual above the error threshold, autonomous
below), a row of the "offset" group."""
PAPER_ROWS = ("none", "manual", "autonomous")
"""The rows the paper's Tables I and II have."""
GROUP_ROWS = {"translational": (*PAPER_ROWS, MANUAL_JOINT, MANUAL_SOFT),
              "rotational": (*PAPER_ROWS, MANUAL_JOINT),
              "offset": ("manual", "autonomous", HYBRID)}
"""Per table group, its rows in order: the scenario's compensation, or an extra row."""
TABLE_GROUPS = tuple(GROUP_ROWS)
"""The groups of rows (Tables I, II and the section 6 offset trials); plus "kd_sweep"."""
ROW_LABELS = {"none": "none", "manual": "manual", "autonomous": "autonomous",
              MANUAL_JOINT: "manual, eq. 15 as one 6-D direction",
              MANUAL_SOFT: f"manual, soft guidance c_V = {SOFT_GUIDANCE_C_V:g}",
              HYBRID: "hybrid (sec. 6: manual above the threshold, autonomous below)"}
QUICK_TIME_SCALE = {"kd_sweep": 0.5, "translational": 0.2, "rotational": 0.15, "offset": 0.5}
"""Per protocol: the quick trial's length (after the grasp) and motion, as a fraction."""

PAPER_TABLE_I = {"none": (6.4582, 0.3044), "manual": (0.1006, 0.3492),
                 "autonomous": (0.1012, 0.0831)}
"""Paper, Table I (translational): (mean position error mm, mean orientation error deg)."""
PAPER_TABLE_II = {"none": (3.1758, 2.4977), "manual": (3.4864, 0.0440),
                  "autonomous": (0.435, 0.0495)}
"""Paper, Table II (rotational), as Table I."""


class Trial(NamedTuple):
    """One trial of the reproduction: its group ("kd_sweep" or a ``TABLE_GROUPS`` entry),
    label (the k_d, or a ``GROUP_ROWS`` entry), seed and scenario."""

    group: str
    label: float | str
    seed: int
    scenario: Scenario


def protocol_scenarios(quick: bool = False) -> list[tuple[str, float | str, Scenario]]:
    """The reproduction's trials, one seed (the scenario files'): list of (group, label,
    Scenario), group "kd_sweep" or a ``TABLE_GROUPS`` entry; label the k_d (kd_sweep) or a
    ``GROUP_ROWS`` entry. ``quick``: the shorter trials and ``QUICK_KD_VALUES``."""
    from vfdrake.sim.scenario import LoadScenario  # here: the labels need no pydrake

    kd_base = _quick_scaled(LoadScenario(SCENARIO_DIR / "kd_sweep.yaml"), quick, "kd_sweep")
    trials = [("kd_sweep", k_d, _kd_trial(kd_base, k_d))
              for k_d in (QUICK_KD_VALUES if quick else KD_VALUES)]
    for group, rows in GROUP_ROWS.items():
        base = _quick_scaled(LoadScenario(SCENARIO_DIR / f"{group}.yaml"), quick, group)
        trials += [(group, row, _table_trial(base, group, row)) for row in rows]
    return trials


def seeded_trials(quick: bool = False, seeds: int | None = None) -> list[Trial]:
    """Every trial of ``protocol_scenarios`` once per seed, seed-major (all trials of the
    first seed, then the next), so that an interrupted run has whole tables for its first
    seeds. The seeds are the scenario's own and the ``seeds - 1`` following integers; each
    trial is named ``<scenario name>_seed<seed>``.

    Args:
        quick: the quick trials.
        seeds: seeds per trial, an integer in [1, MAX_SEEDS]; None: QUICK_SEEDS if quick,
            else SEEDS.

    Raises:
        ValueError: ``seeds`` is not such an integer (message names ``--seeds``).
    """
    count = check_seeds(seeds, quick)
    base = protocol_scenarios(quick)
    return [Trial(group, label, scenario.seed + i, dataclasses.replace(
                scenario, seed=scenario.seed + i, name=f"{scenario.name}_seed{scenario.seed + i}"))
            for i in range(count) for group, label, scenario in base]


def check_seeds(seeds: int | None, quick: bool = False) -> int:
    """The number of seeds to run: ``seeds``, or the default for ``quick`` when None;
    ValueError naming ``--seeds`` unless an integer in [1, MAX_SEEDS]."""
    if seeds is None:
        return QUICK_SEEDS if quick else SEEDS
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        raise ValueError(f"--seeds: expected an integer in [1, {MAX_SEEDS}], got {seeds!r}")
    return seeds


def _kd_trial(base, k_d):
    """The k_d sweep's trial at ``k_d``: manual compensation."""
    controller = dataclasses.replace(base.controller, k_d=k_d)
    return dataclasses.replace(base, name=f"kd_sweep_kd{k_d:g}", compensation="manual",
                               controller=controller)


def _table_trial(base, group, row):
    """The trial of a row of ``group``: ``MANUAL_JOINT`` is manual with ``manual_coupling``
    "joint", ``MANUAL_SOFT`` manual with c_V = SOFT_GUIDANCE_C_V, any other row the
    compensation of that name."""
    extra = {MANUAL_JOINT: {"manual_coupling": "joint"}, MANUAL_SOFT: {"c_V": SOFT_GUIDANCE_C_V}}
    name = f"{group}_{row}"
    if row not in extra:
        return dataclasses.replace(base, name=name, compensation=row)
    controller = dataclasses.replace(base.controller, **extra[row])
    return dataclasses.replace(base, name=name, compensation="manual", controller=controller)


def _quick_scaled(scenario, quick, group):
    """The quick variant: duration (after the grasp), motion period and amplitude times the
    group's factor, which keeps the hand's speeds (and so its forces) those of the full
    trial; ``scenario`` itself when not ``quick``."""
    if not quick:
        return scenario
    return time_scaled(scenario, QUICK_TIME_SCALE[group])


def time_scaled(scenario: Scenario, factor: float) -> Scenario:
    """``scenario`` with its duration after the grasp, its motion's period and amplitude
    times ``factor`` (the hand's speeds, and so its forces, unchanged)."""
    grasp = scenario.hand.grasp_time
    motion = dataclasses.replace(scenario.motion, period=factor * scenario.motion.period,
                                 amplitude=factor * scenario.motion.amplitude)
    return dataclasses.replace(scenario, motion=motion,
                               duration=grasp + factor * (scenario.duration - grasp))
