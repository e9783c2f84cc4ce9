"""The station on any arm (the scenario's ``robot:``, issue 14): the 7-DOF test arm offline with
each driver and wrench source, with an extra gripper joint, drawn in Meshcat as it is; Drake's
iiwa14, Panda and UR3e (DRAKE_MODELS) with none, manual and autonomous compensation, and the
pivots' full amplitude in the closed loop."""

import dataclasses
import json

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed
from pydrake.geometry import Meshcat

from vfdrake.cli import main
from vfdrake.config.robot import DRIVERS, WRENCH_SOURCES
from vfdrake.experiments.protocols import SCENARIO_DIR
from vfdrake.experiments.runner import simulate
from vfdrake.sim.scenario import LoadScenario, ParseScenario
from vfdrake.sim.station import MakePA10Station, MakeStation, PA10Station, Station
from vfdrake.testing import DRAKE_MODELS_SKIP_REASON, have_drake_models

ARM7 = SCENARIO_DIR / "test_arm7_translational.yaml"
FINGER_ARM = "package://vfdrake/test_arms/test_arm7_finger.dmd.yaml"
SHORT = 1.5  # s: the 0.5 s grasp, then 1 s of the hand's stroke


def _arm7(duration=SHORT, **robot):
    """The 7-DOF test arm's translational scenario, ``duration`` s, ``robot`` fields replaced."""
    scenario = LoadScenario(ARM7)
    return dataclasses.replace(scenario, duration=duration,
                               robot=dataclasses.replace(scenario.robot, **robot))


def _stroke_mm(trial):
    """The TCP's travel along the fixture (world y) and its largest distance from the line
    (x, z), mm."""
    p = 1e3 * trial.p_WC
    return np.ptp(p[1]), np.abs(p[[0, 2]] - p[[0, 2], :1]).max()


@pytest.mark.parametrize("driver", DRIVERS)
def test_run_on_the_7dof_test_arm_works_offline_with_each_driver(driver, tmp_path, capsys):
    path = tmp_path / "arm7.yaml"
    path.write_text(yaml_dump_typed(_arm7(driver=driver)))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fault_name"] == "OK"
    assert 0.0 < metrics["mean_position_error_mm"] < 0.5
    assert (out / "test_arm7_translational.html").stat().st_size > 100_000  # the replay


@pytest.fixture(scope="module", params=[(d, w) for d in DRIVERS for w in WRENCH_SOURCES],
                ids=lambda p: f"{p[0]}-{p[1]}")
def arm7_trial(request):
    driver, source = request.param
    scenario = _arm7(driver=driver, wrench_source=source)
    return MakePA10Station(scenario), simulate(scenario)


def test_the_station_builds_the_scenarios_arm_not_the_pa10(arm7_trial):
    station, trial = arm7_trial
    plant = station.plant
    assert plant.HasModelInstanceNamed("test_arm7")
    assert not plant.HasModelInstanceNamed("pa10_6c")
    source = station.scenario.robot.wrench_source
    assert station.HasSubsystemNamed("wrench_observer") == (source == "observer")
    assert station.HasSubsystemNamed("ft_sensor") == (source == "ft_sensor")
    assert station.GetOutputPort("v_command").size() == 7
    assert station.GetOutputPort("robot_state").size() == trial.robot_state.shape[0] == 14
    np.testing.assert_allclose(station.X_WC(station.q0).translation(), [0.55, -0.075, 0.3],
                               atol=1e-8)


def test_the_hand_moves_the_arm_along_the_fixture_only(arm7_trial):
    _, trial = arm7_trial
    assert trial.fault_name == "OK"
    along, across = _stroke_mm(trial)
    assert along > 3.0 and across < 0.6  # mm


def test_the_wrench_source_measures_the_hands_push(arm7_trial):
    _, trial = arm7_trial
    f_hand, f_measured = trial.F_H_W[3:, -1], trial.wrench[3:, -1]
    assert np.linalg.norm(f_hand) > 1.0
    np.testing.assert_allclose(f_measured, f_hand, atol=0.1 * np.linalg.norm(f_hand) + 0.4)


@pytest.mark.parametrize("driver", DRIVERS)
def test_an_extra_gripper_joint_is_held_and_the_controller_drives_the_arm_only(driver):
    scenario = _arm7(driver=driver, model=FINGER_ARM, model_instance="test_arm7")
    station = MakePA10Station(scenario)
    assert [joint.name() for joint in station.model.joints] == [f"joint{i}" for i in range(1, 8)]
    assert station.GetOutputPort("v_command").size() == 7
    trial = simulate(scenario)
    finger = station.plant.GetJointByName("finger_joint").position_start()
    assert trial.fault_name == "OK"
    assert np.abs(trial.robot_state[finger]).max() < 1e-3  # m: held where it started (0)
    along, across = _stroke_mm(trial)
    assert along > 3.0 and across < 0.6  # mm


def test_start_positions_set_the_start_and_the_tcp_pose_follows():
    start = [0.1, 0.7, 0.0, 1.6, 0.0, 0.8, 0.0]
    station = MakePA10Station(_arm7(start_positions=start))
    np.testing.assert_array_equal(station.q0, start)
    np.testing.assert_array_equal(station.plant.GetDefaultPositions(), start)
    np.testing.assert_allclose(station.X_WC0.GetAsMatrix34(),
                               station.X_WC(start).GetAsMatrix34(), atol=1e-15)
    assert np.linalg.norm(station.X_WC0.translation() - [0.55, -0.075, 0.3]) > 0.01


def test_replays_draw_the_arm_the_scenario_names():
    meshcat = Meshcat()
    simulate(_arm7(duration=0.6), meshcat)
    assert meshcat.HasPath("/drake/visualizer/test_arm7/link7")
    assert meshcat.HasPath("/drake/visualizer/mini45_handle/tool_handle")
    assert not meshcat.HasPath("/drake/visualizer/pa10_6c")


def test_the_generic_names_are_the_pa10_station():
    assert Station is PA10Station and MakeStation is MakePA10Station


def test_faults_need_the_f_t_sensor():
    text = ARM7.read_text().replace("wrench_source: ft_sensor", "wrench_source: observer")
    with pytest.raises(ValueError, match=r"faults: expected \[\] with robot.wrench_source: "
                                         r"observer"):
        ParseScenario(text + "faults: [{kind: nan, start: 1.0}]\n")


# Drake's arms: the scenario files, shortened (QUICK) for the comparison of the compensations.
DRAKE_ARM_SCENARIOS = [f"{arm}_{kind}" for kind in ("translational", "pivot")
                       for arm in ("iiwa14", "panda", "ur3e")]
QUICK = 0.25  # of each trial (after the grasp) and of its motion's period and amplitude
needs_drake_models = pytest.mark.skipif(not have_drake_models(), reason=DRAKE_MODELS_SKIP_REASON)


def _scaled(scenario, scale):
    """``scenario`` with its trial and motion shortened by ``scale`` (same hand speeds)."""
    grasp = scenario.hand.grasp_time
    motion = dataclasses.replace(scenario.motion, period=scale * scenario.motion.period,
                                 amplitude=scale * scenario.motion.amplitude)
    return dataclasses.replace(scenario, duration=grasp + scale * (scenario.duration - grasp),
                               motion=motion)


@pytest.mark.slow
@needs_drake_models
@pytest.mark.parametrize("name", DRAKE_ARM_SCENARIOS)
def test_drake_arms_compare_none_manual_and_autonomous(name):
    scenario = _scaled(LoadScenario(SCENARIO_DIR / f"{name}.yaml"), QUICK)
    metrics = {}
    for compensation in ("none", "manual", "autonomous"):
        trial = simulate(dataclasses.replace(scenario, compensation=compensation))
        assert trial.fault_name == "OK", compensation
        metrics[compensation] = trial.metrics
    position = {key: value["mean_position_error_mm"] for key, value in metrics.items()}
    orientation = {key: value["mean_orientation_error_deg"] for key, value in metrics.items()}
    assert position["manual"] < position["none"] and position["autonomous"] < position["none"]
    assert orientation["autonomous"] < orientation["none"]


def _pivot_angle(station, trial):
    """The TCP's rotation about world z from its start pose (rad), at each logged sample."""
    R0 = station.X_WC0.rotation().matrix()
    nq = station.plant.num_positions()
    angles = []
    for q in trial.robot_state[:nq].T:
        R = station.X_WC(q).rotation().matrix() @ R0.T
        angles.append(np.arctan2(R[1, 0], R[0, 0]))
    return np.unwrap(angles)


@pytest.mark.slow
@needs_drake_models
@pytest.mark.parametrize("arm", ["iiwa14", "panda", "ur3e"])
def test_drake_arms_pivot_through_the_scenarios_full_amplitude(arm):
    scenario = LoadScenario(SCENARIO_DIR / f"{arm}_pivot.yaml")
    station = MakePA10Station(scenario)
    trial = simulate(scenario)
    assert trial.fault_name == "OK"
    turned = _pivot_angle(station, trial)
    amplitude = scenario.motion.amplitude
    assert np.abs(turned).max() > 0.85 * abs(amplitude)  # the hand lags a little
    assert np.abs(turned[-1]) < 0.1 * abs(amplitude)  # and back
    plant, q = station.plant, trial.robot_state[station.model.position_indices()]
    lower = plant.GetPositionLowerLimits()[station.model.position_indices()]
    upper = plant.GetPositionUpperLimits()[station.model.position_indices()]
    assert np.minimum(q - lower[:, None], upper[:, None] - q).min() > np.radians(4.0)
