"""Scenario dataclasses and their YAML loading (vfdrake.sim.scenario)."""

import dataclasses
import math
import pickle
import re
import typing

import numpy as np
import pytest
from pydrake.common.schema import Transform

from vfdrake.config import (
    AdmittanceParams,
    BoxWall,
    DifferentialIKParams,
    FixtureParams,
    FTPreprocessorParams,
    FTSensorParams,
    HandParams,
    JointVelocityServoParams,
    MotionParams,
    PlaneWall,
    SafetyParams,
    SensorFaultParams,
    ToolParams,
    VisualizationParams,
    validate,
)
from vfdrake.config.loading import MAX_MESSAGE
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.config.robot import RobotParams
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
    from vfdrake.config.checked import deferred_validation
    scenario = ParseScenario("{}")
    with pytest.raises(ValueError, match=r"^HandParams\.mass: expected"):
        scenario.hand.mass = -1.0  # an assignment validates
    assert scenario.hand.mass != -1.0  # and keeps the old value
    with deferred_validation():
        scenario.hand.mass = -1.0  # a config changed unchecked: consumers validate it
    with pytest.raises(ValueError,
                       match=r"^hand\.mass: expected a number in \[0.05, 20\] kg, got -1.0$"):
        validate(scenario, "")


# Malformed files (issue 13, class 4): one short line naming the file and the field, fast.
def _deep(levels):
    return "controller: " + "[" * levels + "]" * levels + "\n"


def _deep_block(levels):
    return "".join(" " * i + f"k{i}:\n" for i in range(levels)) + " " * levels + "1\n"


def _huge_list(items):
    return "start_offset: [" + ", ".join(["0.0"] * items) + "]\n"


_LAUGHS = "".join(f"_{n}: &{n} [" + ", ".join([f"*{p}" if p else "1"] * 10) + "]\n"
                  for p, n in zip(["", "a", "b", "c", "d"], "abcde")) + "name: *e\n"


@pytest.mark.parametrize("text, message", [
    (_deep(5000), r"nested deeper than 32 levels at line 1"),
    (_deep(40), r"nested deeper than 32 levels at line 1"),
    (_deep_block(50), r"nested deeper than 32 levels at line 33"),
    (_huge_list(2_000_000), r"larger than 1048576 bytes \(1 MiB\)"),
    (_huge_list(150_000), r"start_offset: more than 100000 values"),
    (_LAUGHS, r"name: more than 100000 values \(an alias counts at each use\)"),
    ("X_WT: {translation: [0.6, 0.0]}\n",
     r"X_WT\.translation: expected a list of 3 numbers, got \[0\.6, 0\.0\]$"),
    ("X_WT: {rotation: !Rpy {deg: [-90.0, 0.0]}}\n",
     r"X_WT\.rotation\.deg: expected a list of 3 numbers, got \[-90\.0, 0\.0\]$"),
    ("X_WT: {rotation: !AngleAxis {angle_deg: 10, axis: [0, 1]}}\n",
     r"X_WT\.rotation\.axis: expected a list of 3 numbers"),
    ("X_WT: {translation: [0, 0, 0], transl: [1, 2, 3]}\n",
     r"X_WT\.transl: unknown key \(expected one of \['base_frame', 'rotation', 'translation'\]\)$"),
    ("X_WT: {rotation: !Rpy {degrees: [0, 0, 0]}}\n",
     r"X_WT\.rotation\.degrees: unknown key \(expected one of \['deg'\]\)$"),
    ("X_WT: {rotation: {deg: [0, 0, 0]}}\n", r"X_WT\.rotation: expected !Rpy \{deg: "),
    ("X_WT: {rotation: !Rpy {deg: [.nan, 0, 0]}}\n",
     r"X_WT\.rotation\.deg: expected a list of 3 finite numbers, each in \[-360, 360\] deg"),
    ("X_WT: {translation: [.inf, 0, 0]}\n", r"X_WT\.translation: expected a list of 3 finite"),
    ("X_WT: {rotation: !AngleAxis {angle_deg: .nan, axis: [0, 0, 1]}}\n",
     r"X_WT\.rotation\.angle_deg: expected a number in \[-360, 360\] deg, got nan$"),
    ("name: a\nduration: 1.0\nseed: 1\nduration: 2.0\n",
     r"duration: duplicate key at lines 2 and 4; expected each key once$"),
    ("controller:\n  k_d: 0.5\n  k_V: 1.0\n  k_d: 0.9\n",
     r"controller\.k_d: duplicate key at lines 2 and 4; expected each key once$"),
    ("duration: !Seconds 3.0\n", r"duration: a tag \('!Seconds'\) on a scalar at line 1"),
    ("name: ['" + "x" * 5000 + "']\n", r"name: expected a string, got \['xxx.*\.\.\.$"),
    ("hand: {stiffness: [" + ", ".join(["1.0"] * 5000) + "]}\n",
     r"hand\.stiffness: expected a number, got \[1\.0, 1\.0, .*\.\.\.\]$"),
    ("sensor: {sample_period: 1e-9}\n", r"sensor\.sample_period: expected a number, got '1e-9' "
     r"\(a string in YAML: write the number without quotes, and an exponent with a dot, as "
     r"1\.0e-9\)$"),
    ("controller: {k_V: \"5\"}\n", r"controller\.k_V: expected a list of numbers or a number, "
     r"got '5' \(a string in YAML: write the number without quotes"),
    ("duration: .inf\n", r"duration: expected a number in \[0\.01, 3600\] s, got inf$"),
    ("start_offset: [.nan, 0, 0]\n", r"start_offset: expected a list of 3 finite numbers"),
    ("controller: {k_d: .nan}\n", r"controller\.k_d: expected a number in \[0, 1\], got nan$"),
])
def test_malformed_files_are_one_short_line_naming_the_file_and_field(tmp_path, text, message):
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        LoadScenario(path)
    text = str(error.value)
    assert text.startswith(f"{path}: ") and "\n" not in text and len(text) <= MAX_MESSAGE
    assert re.search(message, text[len(f"{path}: "):]), text


def test_drakes_private_templates_aliases_and_merge_keys_still_load():
    scenario = ParseScenario("_hand: &hand {mass: 1.5, damping: 10.0}\n"
                             "hand: {<<: *hand, mass: 2.0}\n"
                             "X_WT: {rotation: !AngleAxis {angle_deg: 90.0, axis: [0, 0, 1]}}\n")
    assert (scenario.hand.mass, scenario.hand.damping) == (2.0, 10.0)


@pytest.mark.parametrize("translation, rpy, message", [
    ([np.nan, 0.0, 0.0], [0.0, 0.0, 0.0], r"^Scenario\.X_WT\.translation: expected a list of 3"),
    ([0.0, np.inf, 0.0], [0.0, 0.0, 0.0], r"^Scenario\.X_WT\.translation: expected"),
    ([0.0, 0.0, 0.0], [0.0, -np.inf, 0.0], r"^Scenario\.X_WT\.rotation\.deg: expected"),
    ([0.0, 0.0, 0.0], [np.nan, 0.0, 0.0], r"^Scenario\.X_WT\.rotation\.deg: expected"),
])
def test_a_non_finite_target_pose_is_refused_with_its_dotted_path(translation, rpy, message):
    X_WT = Transform()
    X_WT.translation = translation
    X_WT.set_rotation_rpy_deg(rpy)
    with pytest.raises(ValueError, match=message):
        Scenario(X_WT=X_WT)


def test_a_huge_value_is_quoted_short():
    with pytest.raises(ValueError) as error:
        FTSensorParams(noise_std=[0.0] * 1_000_000)
    assert len(str(error.value)) < 200 and str(error.value).endswith("...]")


# Config values (issue 13, class 3): every numeric field of every config is a finite number in
# a stated range. Each probe goes into each numeric field (a list field: its first item); the
# probes a field's documented range admits are listed in ADMITTED, every other one must be a
# ValueError starting with the field's dotted path and saying what was expected.
CONFIG_CLASSES = [AdmittanceParams, DifferentialIKParams, SafetyParams, PlaneWall, BoxWall,
                  FTSensorParams, FTPreprocessorParams, ToolParams, JointVelocityServoParams,
                  HandParams, MotionParams, FixtureParams, VisualizationParams, SensorFaultParams,
                  ExternalWrenchObserverParams, RobotParams, Scenario]
PROBES = {"nan": math.nan, "+inf": math.inf, "-inf": -math.inf, "1e-9": 1e-9, "1e9": 1e9,
          "string": "1.0", "bool": True, "huge int": 10**12, "-1": -1}
TINY = {"1e-9"}
ADMITTED = {
    ("AdmittanceParams", "c_U"): TINY, ("AdmittanceParams", "c_V"): TINY,
    ("AdmittanceParams", "k_V"): TINY, ("AdmittanceParams", "k_d"): TINY,
    ("DifferentialIKParams", "max_damping"): TINY,
    ("DifferentialIKParams", "joint_limit_margin"): TINY,
    ("PlaneWall", "point"): TINY | {"-1"}, ("PlaneWall", "normal"): TINY | {"-1"},
    ("BoxWall", "lower"): TINY | {"-1"}, ("BoxWall", "upper"): TINY,
    ("FTSensorParams", "noise_std"): TINY, ("FTSensorParams", "slow_noise_std"): TINY,
    ("FTSensorParams", "initial_bias_std"): TINY, ("FTSensorParams", "drift_rate"): TINY | {"-1"},
    **{("FTPreprocessorParams", name): TINY for name in (
        "bias_time", "deadband_force", "deadband_torque", "drift_force_threshold",
        "drift_torque_threshold", "drift_velocity_threshold", "drift_hold_time")},
    ("ToolParams", "mass"): TINY, ("ToolParams", "p_SScm"): TINY | {"-1"},
    ("JointVelocityServoParams", "coulomb_friction_fraction"): TINY,
    ("JointVelocityServoParams", "integral_leak_time_constant"): {"+inf"},
    ("JointVelocityServoParams", "nominal_positions"): TINY | {"-1"},
    **{("HandParams", name): TINY for name in (
        "stiffness", "rotational_stiffness", "rotational_damping", "tremor_force_rms",
        "tremor_torque_rms", "off_axis_force_rms", "wrist_torque_rms", "grasp_time",
        "tremor_band_hz", "imprecision_band_hz")},
    ("HandParams", "grasp_offset"): TINY | {"-1"},
    ("MotionParams", "axis"): TINY | {"-1"}, ("MotionParams", "amplitude"): TINY | {"-1"},
    ("FixtureParams", "linear"): TINY | {"-1"}, ("FixtureParams", "angular"): TINY | {"-1"},
    ("VisualizationParams", "trail_spacing"): TINY,
    ("Scenario", "start_offset"): TINY | {"-1"},
    ("SensorFaultParams", "start"): TINY, ("SensorFaultParams", "duration"): TINY,
    ("SensorFaultParams", "wrench"): TINY | {"-1"},
    **{("ExternalWrenchObserverParams", name): TINY for name in (
        "deadband_force", "deadband_torque", "max_damping")},
    # RobotParams' home/start positions: none is admitted for the default model, the PA10
}


def _numeric_fields(cls):
    """(field name, how to probe it) for every numeric field of ``cls``."""
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        kind = hints[field.name]
        if kind in (float, int):
            yield field.name, "scalar"
        elif kind == typing.Union[list[float], float]:  # a gain: a number or 6
            yield field.name, "scalar"
            yield field.name, "item"
        elif kind == list[float]:
            yield field.name, "item"
            yield field.name, "whole"
        elif kind == list[list[float]]:
            yield field.name, "unit"


def _probed(cls, name, how, probe):
    if how == "scalar" or how == "whole":
        return probe
    if how == "unit":
        return [[probe, 0.0, 1.0]]
    default = getattr(cls(), name)
    default = list(default) if isinstance(default, list) and default else [0.0] * 6
    return [probe] + default[1:]


FIELD_PROBES = [(cls, name, how, probe) for cls in CONFIG_CLASSES
                for name, how in _numeric_fields(cls) for probe in PROBES]


@pytest.mark.parametrize("cls, name, how, probe", FIELD_PROBES,
                         ids=[f"{c.__name__}.{n}-{h}-{p}" for c, n, h, p in FIELD_PROBES])
def test_every_numeric_field_refuses_values_outside_its_range(cls, name, how, probe):
    value = _probed(cls, name, how, PROBES[probe])
    if how != "whole" and probe in ADMITTED.get((cls.__name__, name), ()):
        validate(cls(**{name: value}))  # within the documented range: accepted
        return
    with pytest.raises(ValueError) as error:
        cls(**{name: value})
    message = str(error.value)
    assert message.startswith(f"{cls.__name__}.{name}") and "expected" in message, message
    assert "\n" not in message and len(message) < 300


def test_the_probes_reach_every_config_class_and_admitted_entries_are_fields():
    probed = {(cls.__name__, name) for cls, name, _, _ in FIELD_PROBES}
    assert {cls.__name__ for cls in CONFIG_CLASSES} == {c for c, _ in probed}
    assert set(ADMITTED) <= probed


@pytest.mark.parametrize("text, message", [
    ("preprocessing: {period: 0.01}", r"^preprocessing.period \(0.01 s\) disagrees with the "
     r"controller's period \(0.005 s, CONTROLLER_PERIOD\)"),
    ("sensor: {update_period: 0.01}", r"^sensor.update_period \(0.01 s\) disagrees with the "
     r"controller's period \(0.005 s"),
    ("robot: {wrench_source: observer, observer: {output_period: 0.01}}",
     r"^robot.observer.output_period \(0.01 s\) disagrees with the controller's period"),
    ("sensor: {sample_period: 0.0005}", r"^sensor.sample_period \(0.0005 s\) is shorter than "
     r"the plant's time_step \(servo.period, 0.000650195 s\)"),
])
def test_clocks_that_disagree_are_refused_when_the_station_is_built(text, message):
    from vfdrake.sim.station import MakeStation
    with pytest.raises(ValueError, match=message):
        MakeStation(ParseScenario(text))


def test_the_plant_steps_at_the_servo_period():
    from vfdrake.sim.station import MakeStation
    station = MakeStation(ParseScenario(
        "{servo: {period: 0.001, bandwidth_hz: 20.0}, sensor: {sample_period: 0.001}, "
        "X_WT: {translation: [0.621, 0.0, 0.548], rotation: !Rpy {deg: [-90.0, 0.0, -90.0]}}}"))
    assert station.plant.time_step() == 0.001
