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

The paper's values (``PAPER_TABLE_I``, ``PAPER_TABLE_II``) are only printed beside the
simulated ones. The quick protocols run each trial shorter with its motion scaled in time
and amplitude by the same factor (``QUICK_TIME_SCALE``), so the hand's speeds and forces
are those of the full run.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from vfdrake.resources import MODELS_DIR

if TYPE_CHECKING:
    from vfdrake.sim.scenario import Scenario

SCENARIO_DIR = MODELS_DIR / "scenarios"
"""The protocols' scenario files (repository root ``models/scenarios/``)."""

KD_VALUES = (0.0, 0.3, 0.6, 0.9, 1.0)
QUICK_KD_VALUES = (0.0, 0.5, 0.9)
MANUAL_JOINT = "manual_joint"
"""The extra row of Tables I and II: manual compensation with eq. 15 as one 6-D direction."""
TABLE_ROWS = ("none", "manual", "autonomous", MANUAL_JOINT)
"""The rows of Tables I and II, in order: the scenario's compensation, or ``MANUAL_JOINT``."""
ROW_LABELS = {"none": "none", "manual": "manual", "autonomous": "autonomous",
              MANUAL_JOINT: "manual, eq. 15 as one 6-D direction"}
QUICK_TIME_SCALE = {"kd_sweep": 0.5, "translational": 0.2, "rotational": 0.15}
"""Per protocol: the quick trial's length (after the grasp) and motion, as a fraction."""

PAPER_TABLE_I = {"none": (6.4582, 0.3044), "manual": (0.1006, 0.3492),
                 "autonomous": (0.1012, 0.0831)}
"""Paper, Table I (translational): (mean position error mm, mean orientation error deg)."""
PAPER_TABLE_II = {"none": (3.1758, 2.4977), "manual": (3.4864, 0.0440),
                  "autonomous": (0.435, 0.0495)}
"""Paper, Table II (rotational), as Table I."""


def protocol_scenarios(quick: bool = False) -> list[tuple[str, float | str, Scenario]]:
    """The reproduction's trials: list of (group, label, Scenario), group one of
    "kd_sweep", "translational", "rotational"; label the k_d (kd_sweep) or a
    ``TABLE_ROWS`` entry. ``quick``: the shorter trials and ``QUICK_KD_VALUES``."""
    from vfdrake.sim.scenario import LoadScenario  # here: the labels need no pydrake

    kd_base = _quick_scaled(LoadScenario(SCENARIO_DIR / "kd_sweep.yaml"), quick, "kd_sweep")
    trials = [("kd_sweep", k_d, _kd_trial(kd_base, k_d))
              for k_d in (QUICK_KD_VALUES if quick else KD_VALUES)]
    for group in ("translational", "rotational"):
        base = _quick_scaled(LoadScenario(SCENARIO_DIR / f"{group}.yaml"), quick, group)
        trials += [(group, row, _table_trial(base, group, row)) for row in TABLE_ROWS]
    return trials


def _kd_trial(base, k_d):
    """The k_d sweep's trial at ``k_d``: manual compensation."""
    controller = dataclasses.replace(base.controller, k_d=k_d)
    return dataclasses.replace(base, name=f"kd_sweep_kd{k_d:g}", compensation="manual",
                               controller=controller)


def _table_trial(base, group, row):
    """The trial of a row of Tables I / II: ``MANUAL_JOINT`` is manual with
    ``manual_coupling`` "joint", any other row the compensation of that name."""
    name = f"{group}_{row}"
    if row != MANUAL_JOINT:
        return dataclasses.replace(base, name=name, compensation=row)
    joint = dataclasses.replace(base.controller, manual_coupling="joint")
    return dataclasses.replace(base, name=name, compensation="manual", controller=joint)


def _quick_scaled(scenario, quick, group):
    """The quick variant: duration (after the grasp), motion period and amplitude times the
    group's factor, which keeps the hand's speeds (and so its forces) those of the full
    trial; ``scenario`` itself when not ``quick``."""
    if not quick:
        return scenario
    factor = QUICK_TIME_SCALE[group]
    grasp = scenario.hand.grasp_time
    motion = dataclasses.replace(scenario.motion, period=factor * scenario.motion.period,
                                 amplitude=factor * scenario.motion.amplitude)
    return dataclasses.replace(scenario, motion=motion,
                               duration=grasp + factor * (scenario.duration - grasp))
