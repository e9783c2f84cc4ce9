"""RobotParams (a scenario's robot: field) and AddRobot: the PA10, the test arms, model
directives, Drake's iiwa14 / Panda / UR3e (DRAKE_MODELS), bad input named by its field, and
every scenario file: it loads, its robot builds, its start pose is reachable."""

import pathlib

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from vfdrake.config.robot import RobotParams
from vfdrake.experiments.protocols import SCENARIO_DIR
from vfdrake.robots.arm import DRAKE_MODELS_ENV, AddRobot, SolveRobotStart
from vfdrake.robots.pa10 import PA10_SERVO_PERIOD, TOOL_TIP_X_EC, MakePA10Plant
from vfdrake.sim.scenario import LoadScenario, ParseScenario
from vfdrake.testing import (
    DRAKE_MODELS_SKIP_REASON,
    TOOL_LENGTH,
    TestArmParams,
    have_drake_models,
)

HAVE_DRAKE_MODELS = have_drake_models()
SKIP_REASON = DRAKE_MODELS_SKIP_REASON
needs_drake_models = pytest.mark.skipif(not HAVE_DRAKE_MODELS, reason=SKIP_REASON)


def _built(params, X_EC=None):
    plant = MultibodyPlant(PA10_SERVO_PERIOD)
    model = AddRobot(plant, params, X_EC)
    plant.Finalize()
    return plant, model


def _X_WC(plant, model, q=None):
    context = plant.CreateDefaultContext()
    if q is not None:
        plant.SetPositions(context, q)
    return model.C.CalcPoseInWorld(context)


@pytest.mark.parametrize("fields, message", [
    (dict(model="iiwa"), r"^RobotParams.model: expected 'pa10' or a package:// or file:// URL "
                         r"of a .urdf, .sdf, .dmd.yaml file, got 'iiwa'"),
    (dict(model="http://x/arm.urdf"), r"^RobotParams.model: expected 'pa10' or a package://"),
    (dict(model="package://x/arm.obj"), r"^RobotParams.model: expected"),
    (dict(flange_frame="link6"), r"^RobotParams.flange_frame: expected '' for the built-in PA10"),
    (dict(joints=["S1"]), r"^RobotParams.joints: expected \[\] for the built-in PA10"),
    (dict(model="package://vfdrake/a.urdf", joints=["j1", "j1"]),
     r"^RobotParams.joints: expected a list of distinct joint names"),
    (dict(model="package://vfdrake/a.urdf", joints=["j1", "j2"], home_positions=[0.0]),
     r"^RobotParams.home_positions: expected a list of 2 finite numbers, each in \[-10, 10\] "
     r"rad \(or m\), one per controlled joint"),
    (dict(model="package://vfdrake/a.urdf", start_positions=[float("nan")]),
     r"^RobotParams.start_positions: expected a list of finite numbers"),
    (dict(driver="position"), r"^RobotParams.driver: expected one of \('joint_velocity_servo', "
                              r"'inverse_dynamics'\), got 'position'"),
    (dict(wrench_source="mini45"), r"^RobotParams.wrench_source: expected one of"),
    (dict(model="package://vfdrake/a.dmd.yaml", base_frame="base"),
     r"^RobotParams.base_frame: expected '' for a model directives file"),
])
def test_bad_fields_are_named_with_the_expected_form(fields, message):
    with pytest.raises(ValueError, match=message):
        RobotParams(**fields)


def test_a_scenario_names_the_robot_field_and_checks_the_tool_tip():
    with pytest.raises(ValueError, match=r"^<string>: robot.joints: expected \[\] for the built"):
        ParseScenario("robot: {joints: [S1]}")
    with pytest.raises(ValueError, match=r"^<string>: robot.X_EC.translation: expected a list "):
        ParseScenario("robot: {X_EC: {translation: [0.0, 0.1]}}")
    with pytest.raises(ValueError, match=r"^<string>: tcp: expected 'flange' for a robot "
                                         r"without the F/T tool"):
        ParseScenario("tcp: tool_tip\nrobot: {model: package://vfdrake/test_arms/"
                      "test_arm7.urdf, wrench_source: observer}")
    with pytest.raises(ValueError, match=r"^<string>: robot.X_EC: expected identity with tcp: "):
        ParseScenario("tcp: tool_tip\nrobot: {X_EC: {translation: [0.0, 0.0, 0.1]}}")


def test_the_default_is_the_pa10_as_before():
    plant, model = _built(RobotParams())
    reference, pa10 = MakePA10Plant()
    assert plant.num_positions() == reference.num_positions() == 6
    assert [joint.name() for joint in model.joints] == ["S1", "S2", "E1", "E2", "W1", "W2"]
    assert model.E.name() == pa10.E.name() and model.S.name() == pa10.S.name()
    assert model.sensor_weld.name() == pa10.sensor_weld.name()
    assert _X_WC(plant, model).IsExactlyEqualTo(pa10.C.CalcPoseInWorld(
        reference.CreateDefaultContext()))
    plant, model = _built(RobotParams(), TOOL_TIP_X_EC)  # the scenario's tcp: tool_tip
    reference, pa10 = MakePA10Plant(TOOL_TIP_X_EC)
    assert _X_WC(plant, model).IsExactlyEqualTo(pa10.C.CalcPoseInWorld(
        reference.CreateDefaultContext()))


@pytest.mark.parametrize("dof", [6, 7])
def test_a_test_arm_with_the_f_t_tool_and_with_the_observer(dof):
    plant, model = _built(TestArmParams(dof))
    assert model.velocity_indices().tolist() == list(range(dof))
    assert model.E.name() == f"link{dof}" and model.C.name() == "tcp"
    X_EC = model.C.CalcPose(plant.CreateDefaultContext(), model.E)
    np.testing.assert_allclose(X_EC.translation(), [0, 0, TOOL_LENGTH], atol=1e-15)
    assert model.S.name() == "tool_handle" and model.sensor_weld.name() == "mini45_to_tool"
    assert model.handle.name() == "tool_handle"
    X_ES = model.S.CalcPose(plant.CreateDefaultContext(), model.E)
    np.testing.assert_allclose(X_ES.translation(), [0, 0, 0.0157], atol=1e-15)  # the mini45
    np.testing.assert_allclose(plant.GetDefaultPositions(), TestArmParams(dof).home_positions)
    plant, model = _built(TestArmParams(dof, wrench_source="observer"))
    assert model.S is None and model.sensor_weld is None
    assert model.handle.name() == f"link{dof}"  # the hand grasps the TCP's body
    assert not plant.HasModelInstanceNamed("mini45_handle")


def test_base_weld_joint_subset_and_start_positions():
    X_WB = RigidTransform([0.2, -0.1, 0.05])
    params = TestArmParams(7, X_WB=Transform(X_WB), joints=["joint1", "joint2", "joint3",
                                                            "joint4", "joint5", "joint6"],
                           home_positions=[0.1] * 6, start_positions=[0.2] * 6)
    plant, model = _built(params)
    assert [joint.name() for joint in model.joints] == [f"joint{i}" for i in range(1, 7)]
    assert model.E.name() == "link6"  # the last controlled joint's child link
    base = plant.GetFrameByName("base_link").CalcPoseInWorld(plant.CreateDefaultContext())
    assert base.IsExactlyEqualTo(X_WB)
    q0 = SolveRobotStart(plant, model, RigidTransform())  # start_positions: no IK
    np.testing.assert_array_equal(q0, [0.2] * 6 + [0.0])


def test_the_start_pose_is_solved_from_the_home_pose():
    plant, model = _built(TestArmParams(7))
    target = _X_WC(plant, model, plant.GetDefaultPositions() + 0.05)
    q0 = SolveRobotStart(plant, model, target)
    assert _X_WC(plant, model, q0).IsNearlyEqualTo(target, 1e-9)


@pytest.mark.parametrize("fields, message", [
    (dict(model="package://vfdrake/test_arms/none.urdf"),
     r"^robot.model: 'package://vfdrake/test_arms/none.urdf': .*"),
    (dict(flange_frame="link9"), r"^robot.flange_frame: the model has no frame 'link9'; "
                                 r"expected one of its links \[.*'link7'\] or its other frames"),

    (dict(base_frame="nowhere"), r"^robot.base_frame: the model has no frame 'nowhere'"),
    (dict(model_instance="iiwa"), r"^robot.model_instance: expected one of \['test_arm7'\], "
                                  r"got 'iiwa'"),
    (dict(joints=["joint1", "joint9"], home_positions=[]),
     r"^robot.joints: 'joint9' is not a joint of the model; expected some of \["),
    (dict(home_positions=[0.0, 0.0]), r"^robot.home_positions: expected one position per "
                                      r"controlled joint \(7: \['joint1'"),
    (dict(home_positions=[3.0, 0, 0, 0, 0, 0, 0]),
     r"^robot.home_positions: joint1 = 3.0 is outside its limits \[-2.88, 2.88\] rad"),
    (dict(start_positions=[0, 0, 0, 0, 0, 0, -3.0]),
     r"^robot.start_positions: joint7 = -3.0 is outside its limits"),
])
def test_names_the_model_does_not_have_are_one_line_errors_naming_the_field(fields, message):
    with pytest.raises(ValueError, match=message) as error:
        _built(TestArmParams(7, **fields))
    assert "\n" not in str(error.value)


def test_a_file_url_without_an_absolute_path_says_how_to_write_it():
    with pytest.raises(ValueError, match=r"model: expected a file URL with an absolute path, "
                                         r"file:///abs/path .*package://vfdrake/test_arms/"):
        RobotParams(model="file://models/test_arms/test_arm7.urdf")


def test_a_joint_without_an_actuator_is_refused(tmp_path):
    urdf = (pathlib.Path(SCENARIO_DIR).parent / "test_arms" / "test_arm6.urdf").read_text()
    path = tmp_path / "passive.urdf"
    path.write_text(urdf.split("  <!-- One actuator per joint")[0] + "</robot>\n")
    with pytest.raises(ValueError, match=r"robot.joints: the model 'file://.*passive.urdf' has "
                                         r"no actuated 1-DOF joint"):
        _built(RobotParams(model=f"file://{path}"))
    with pytest.raises(ValueError, match=r"robot.joints: 'joint1' is not an actuated 1-DOF joint"):
        _built(RobotParams(model=f"file://{path}", joints=["joint1"]))


def test_model_directives_place_the_arm(tmp_path):
    path = tmp_path / "arm.dmd.yaml"
    path.write_text("""directives:
- add_model:
    name: arm
    file: package://vfdrake/test_arms/test_arm6.urdf
- add_weld:
    parent: world
    child: arm::base_link
    X_PC:
      translation: [0.0, 0.5, 0.0]
""")
    plant, model = _built(RobotParams(model=f"file://{path}"))
    assert plant.GetModelInstanceName(model.instance) == "arm" and len(model.joints) == 6
    base = plant.GetFrameByName("base_link", model.instance).CalcPoseInWorld(
        plant.CreateDefaultContext())
    np.testing.assert_array_equal(base.translation(), [0.0, 0.5, 0.0])


def test_drake_models_must_name_a_directory(monkeypatch, tmp_path):
    monkeypatch.setenv(DRAKE_MODELS_ENV, str(tmp_path / "missing"))
    with pytest.raises(ValueError, match=r"^DRAKE_MODELS='.*missing': not a directory; expected "
                                         r"a local checkout of https://github.com/RobotLocomotion"):
        _built(TestArmParams(7))


DRAKE_ARMS = {  # model file -> (flange frame, the controlled joints, all the plant's velocities)
    "iiwa_description/urdf/iiwa14_no_collision.urdf": ("iiwa_link_ee_kuka", 7, 7),
    "franka_description/urdf/panda_arm_hand.urdf": ("panda_link8", 7, 9),
    "ur_description/urdf/ur3e_cylinders_collision.urdf": ("ur_tool0", 6, 6),
}


@needs_drake_models
@pytest.mark.parametrize("path", DRAKE_ARMS)
def test_drake_models_arms_build_from_the_local_checkout(path):
    flange, controlled, velocities = DRAKE_ARMS[path]
    joints = [f"panda_joint{i}" for i in range(1, 8)] if "panda" in path else []
    plant, model = _built(RobotParams(model=f"package://drake_models/{path}",
                                      flange_frame=flange, joints=joints))
    assert len(model.joints) == controlled and plant.num_velocities() == velocities
    assert model.S is not None and model.E.name() == flange


SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=[path.stem for path in SCENARIOS])
def test_every_scenario_file_loads_its_robot_builds_and_its_start_is_reachable(path):
    scenario = LoadScenario(path)
    if scenario.robot.model.startswith("package://drake_models/") and not HAVE_DRAKE_MODELS:
        pytest.skip(SKIP_REASON)
    plant, model = _built(scenario.robot,
                          TOOL_TIP_X_EC if scenario.tcp == "tool_tip" else None)
    X_WT = scenario.X_WT.GetDeterministicValue()
    X_WC0 = RigidTransform(X_WT.rotation(), X_WT.translation() + scenario.start_offset)
    q0 = SolveRobotStart(plant, model, X_WC0)
    assert _X_WC(plant, model, q0).IsNearlyEqualTo(X_WC0, 1e-8)


def test_the_offline_arm_scenario_is_there():
    assert LoadScenario(SCENARIO_DIR / "test_arm7_translational.yaml").robot.model == (
        "package://vfdrake/test_arms/test_arm7.urdf")
