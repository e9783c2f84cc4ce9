"""Scenario dataclasses and their YAML loading (vfdrake.sim.scenario)."""

import pickle

import numpy as np
import pytest

from vfdrake.experiments.protocols import SCENARIO_DIR
from vfdrake.sim.scenario import LoadScenario, ParseScenario, Scenario


@pytest.mark.parametrize("name", ["kd_sweep", "translational", "rotational"])
def test_protocol_files_load_with_the_papers_target(name):
    scenario = LoadScenario(SCENARIO_DIR / f"{name}.yaml")
    X_WT = scenario.X_WT.GetDeterministicValue()
    np.testing.assert_allclose(X_WT.translation(), [0.621, 0.0, 0.548])
    assert scenario.name == name
    assert scenario.controller.c_V == 0.0  # hard guidance, paper section 5


def test_kd_sweep_starts_6_mm_above_the_target():
    scenario = LoadScenario(SCENARIO_DIR / "kd_sweep.yaml")
    np.testing.assert_allclose(scenario.start_offset, [0.0, 0.0, 0.006])


def test_inline_yaml_sets_nested_fields():
    scenario = ParseScenario("""
        duration: 2.5
        compensation: autonomous
        controller: {k_V: 3.0, c_V: [0, 0, 0, 0, 0, 0.5]}
        hand: {stiffness: 500.0, tremor_band_hz: [6.0, 10.0]}
        fixture: {angular: [[0, 0, 1]]}
    """)
    assert scenario.duration == 2.5 and scenario.compensation == "autonomous"
    assert scenario.controller.k_V == 3.0
    assert scenario.hand.stiffness == 500.0 and scenario.hand.tremor_band_hz == [6.0, 10.0]
    assert scenario.fixture.angular == [[0.0, 0.0, 1.0]]


@pytest.mark.parametrize("text, message", [
    ("{durration: 1.0}", "durration: unknown key"),
    ("{hand: {stifness: 1.0}}", "hand.stifness: unknown key"),
    ("{hand: {stiffness: soft}}", "hand.stiffness: expected a number"),
    ("{seed: 1.5}", "seed: expected an integer"),
    ("{controller: {c_U: [1, a]}}", "controller.c_U: expected"),
    ("{fixture: {linear: [[0, 1]]}}", "fixture.linear"),
    ("{compensation: magic}", "compensation: expected one of"),
    ("{hand: {mass: 0.0}}", "hand.mass"),
    ("{controller: {k_d: 2.0}}", "k_d"),
    ("{motion: {kind: circle}}", "motion.kind"),
])
def test_bad_keys_and_values_are_errors_naming_them(text, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[")):
        ParseScenario(text)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        LoadScenario(tmp_path / "nope.yaml")


def test_error_from_a_file_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("hand: {stifness: 1.0}\n")
    with pytest.raises(ValueError, match=r"bad\.yaml: hand\.stifness"):
        LoadScenario(path)


def test_scenario_pickles_through_yaml():
    scenario = LoadScenario(SCENARIO_DIR / "rotational.yaml")
    copy = pickle.loads(pickle.dumps(scenario))
    assert isinstance(copy, Scenario)
    assert copy.controller == scenario.controller and copy.motion == scenario.motion
    assert copy.X_WT.GetDeterministicValue().IsExactlyEqualTo(
        scenario.X_WT.GetDeterministicValue())


@pytest.mark.parametrize("content, message", [
    (None, "is a directory; expected a YAML file"),
    (b"\xff\xfe\x00binary", "not a UTF-8 text file"),
    (b"", "expected a mapping of Scenario fields .*, got an empty file"),
    (b"- a list\n", "expected a mapping of Scenario fields .*, got a list"),
])
def test_unreadable_or_empty_files_are_one_line_errors_naming_the_file(tmp_path, content, message):
    path = tmp_path / "scenario.yaml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    with pytest.raises(ValueError, match=f"^{path}: {message}") as error:
        LoadScenario(path)
    assert "\n" not in str(error.value)


def test_a_changed_scenario_is_checked_again_where_it_is_used():
    from vfdrake.config import validate
    scenario = ParseScenario("{}")
    scenario.hand.mass = -1.0  # configs are mutable; consumers validate what they get
    with pytest.raises(ValueError, match=r"^hand\.mass: expected a finite number > 0, got -1.0$"):
        validate(scenario, "")
