"""AddCooperativeController closed loop on an ideal kinematic robot, 6- and 7-DOF test arms."""

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config import AdmittanceParams
from vfdrake.config.checked import deferred_validation
from vfdrake.core.fixtures import VirtualFixture, deviation_error
from vfdrake.core.status import WrenchStatus
from vfdrake.robots.arm import AddRobot
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.testing import ControllerLoop, MakeTestArm, TestArmParams

ALONG_Y = VirtualFixture(linear=[[0, 1, 0]])  # the paper's translational fixture (sec. 5.1)
# A 6-DOF offset of the target from the start pose: rotation (rad) and translation (m).
OFFSET = RigidTransform(RollPitchYaw(0.05, -0.04, 0.03), [0.01, 0.02, -0.015])


def Rig(dof, fixture, compensation, params=None, target_offset=OFFSET):
    """Arm + ideal robot + controller; the hand wrench and the target are fixed inputs."""
    return ControllerLoop(dof, fixture, compensation, params, target_offset)


DOFS = pytest.mark.parametrize("dof", [6, 7])


@DOFS
def test_autonomous_removes_a_6dof_offset_with_no_force(dof):
    rig = Rig(dof, VirtualFixture(), "autonomous")  # empty fixture: all of e is deviation
    assert np.linalg.norm(rig.output("e")) > 0.03
    rig.run_for(2.0)  # k_V = 5/s: 10 time constants
    assert np.linalg.norm(rig.output("e")) < 1e-4


@DOFS
def test_autonomous_keeps_the_free_direction_free(dof):
    rig = Rig(dof, ALONG_Y, "autonomous").run_for(2.0)
    assert np.linalg.norm(rig.output("e_V")) < 1e-4
    assert rig.output("e")[4] == pytest.approx(OFFSET.translation()[1], abs=1e-4)


@DOFS
def test_manual_corrects_only_while_the_user_pushes(dof):
    # Paper sec. 5.1: TCP 6 mm above the line of the y fixture, orientation on target.
    rig = Rig(dof, ALONG_Y, "manual", target_offset=RigidTransform([0, 0, -0.006]))
    e_V0 = rig.output("e_V")
    rig.run_for(0.5)
    np.testing.assert_array_equal(rig.output("e_V"), e_V0)  # no push: no motion at all
    rig.push([0, 0, 0, 0, 10.0, 0])  # along the fixture only
    rig.run_for(1.0)
    assert np.linalg.norm(rig.output("e_V")[3:]) < 0.05 * 0.006  # 95 % of 6 mm corrected
    assert rig.output("e")[4] < -0.02  # and it moved along +y


@DOFS
@pytest.mark.parametrize("compensation, tolerance", [
    # "none" drifts off the line by the second-order error of holding joint velocities for a
    # tick (about 1e-5 m per 50 mm here); the compensators hold it at a few um.
    ("none", 5e-5), ("manual", 5e-6), ("autonomous", 5e-6), ("hybrid", 5e-6)])
def test_hard_guidance_moves_only_along_the_fixture(dof, compensation, tolerance):
    rig = Rig(dof, ALONG_Y, compensation, target_offset=RigidTransform())
    rig.push([0.8, -0.5, 0.3, 6.0, 10.0, -4.0])  # off-axis force and torque
    rig.run_for(1.0)
    travel = rig.X_WC().translation() - rig.X_WC0.translation()
    assert travel[1] > 0.04  # ~ 10 N * 5 mm/s/N * 1 s
    e_V = deviation_error(ALONG_Y, rig.X_WT, rig.X_WC())
    assert np.linalg.norm(e_V[3:]) < tolerance  # m
    assert np.linalg.norm(e_V[:3]) < 2 * tolerance  # rad


@DOFS
def test_bad_status_stops_the_robot(dof):
    rig = Rig(dof, ALONG_Y, "autonomous")
    rig.diagram.GetInputPort("status").FixValue(rig.context, [float(WrenchStatus.SATURATED)])
    rig.push([0, 0, 0, 0, 10.0, 0])
    rig.run_for(0.5)
    np.testing.assert_array_equal(rig.output("v_command"), 0.0)
    assert rig.output("fault")[0] == WrenchStatus.SATURATED
    np.testing.assert_allclose(rig.X_WC().GetAsMatrix4(), rig.X_WC0.GetAsMatrix4(), atol=1e-15)


def test_v_command_changes_only_at_controller_ticks():
    rig = Rig(6, ALONG_Y, "autonomous")
    rig.push([0, 0, 0, 0, 10.0, 0])
    samples = []
    for t in np.arange(0.0, 0.05, 0.001):
        rig.simulator.AdvanceTo(t + 0.0005)
        samples.append(rig.output("v_command").copy())
    changes = [i for i in range(1, len(samples)) if not np.array_equal(samples[i], samples[i - 1])]
    assert changes and all(i % 5 == 0 for i in changes)  # every 5 ms, never in between


def test_the_controller_exposes_the_documented_ports():
    rig = Rig(6, ALONG_Y, "hybrid")
    inputs = [rig.controller.get_input_port(i).get_name()
              for i in range(rig.controller.num_input_ports())]
    outputs = [rig.controller.get_output_port(i).get_name()
               for i in range(rig.controller.num_output_ports())]
    assert inputs == ["wrench", "X_WT", "estimated_state", "status", "rearm", "fixture_in_world"]
    assert outputs == ["v_command", "V_WC_command", "e", "e_V", "fault", "X_WC", "V_WC_limited"]


def test_the_old_state_port_name_is_a_deprecated_alias():
    rig = Rig(6, ALONG_Y, "none")
    with pytest.warns(DeprecationWarning, match="'robot_state' is now 'estimated_state'"):
        port = rig.controller.GetInputPort("robot_state")
    assert port.get_index() == rig.controller.GetInputPort("estimated_state").get_index()
    assert rig.controller.HasInputPort("robot_state")


def test_bad_arguments_raise_clear_errors():
    plant, tcp = MakeTestArm(6)
    builder = DiagramBuilder()
    names = r"\('none', 'manual', 'autonomous', 'hybrid'"
    with pytest.raises(ValueError, match=rf"compensation: expected one of {names}"):
        AddCooperativeController(builder, plant, tcp, ALONG_Y, "automatic")
    with pytest.raises(ValueError, match="plant: expected a finalized MultibodyPlant"):
        AddCooperativeController(builder, MultibodyPlant(0.0), tcp, ALONG_Y, "none")
    other_plant, other_tcp = MakeTestArm(7)
    with pytest.raises(ValueError, match="tcp_frame: expected a Frame of `plant`"):
        AddCooperativeController(builder, plant, other_tcp, ALONG_Y, "none")
    with pytest.raises(TypeError, match="fixture: expected a VirtualFixture"):
        AddCooperativeController(builder, plant, tcp, [[0, 1, 0]], "none")
    with pytest.raises(TypeError, match="params: expected an AdmittanceParams"):
        AddCooperativeController(builder, plant, tcp, ALONG_Y, "none", params={"k_V": 1})
    with pytest.raises(ValueError, match=r"period: expected a period in \[1e-05, 1\] s"):
        AddCooperativeController(builder, plant, tcp, ALONG_Y, "none", period=0.0)


def _finger_arm():
    """The 7-DOF test arm with the one-finger test gripper on its flange (8 joints, the
    finger's last) as a controller model, and its RobotModel."""
    plant = MultibodyPlant(0.0)
    model = AddRobot(plant, TestArmParams(
        7, model="package://vfdrake/test_arms/test_arm7_finger.dmd.yaml",
        model_instance="test_arm7", wrench_source="observer"))
    plant.Finalize()
    return plant, model


def test_the_controller_acts_on_the_given_joints_only():
    plant, model = _finger_arm()
    assert plant.num_velocities() == 8 and len(model.joints) == 7
    builder = DiagramBuilder()
    controller = AddCooperativeController(builder, plant, model.C, VirtualFixture(),
                                          "autonomous", joints=model.joints)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = controller.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    q = plant.GetDefaultPositions()
    q[7] = 0.01  # the finger, m
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q)
    X_WC = model.C.CalcPoseInWorld(plant_context)
    controller.GetInputPort("X_WT").FixValue(context, RigidTransform(
        X_WC.rotation(), X_WC.translation() + [0.0, 0.0, 0.01]))
    controller.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, np.zeros(8)]))
    controller.GetInputPort("wrench").FixValue(context, np.zeros(6))
    controller.GetInputPort("status").FixValue(context, [float(WrenchStatus.OK)])
    simulator.AdvanceTo(0.006)  # two ticks
    v = controller.GetOutputPort("v_command").Eval(context)
    assert v.shape == (7,) and np.linalg.norm(v) > 1e-4  # moving toward the target
    J = plant.CalcJacobianSpatialVelocity(plant_context, JacobianWrtVariable.kV, model.C,
                                          np.zeros(3), plant.world_frame(), plant.world_frame())
    np.testing.assert_allclose(controller.GetOutputPort("V_WC_limited").Eval(context),
                               J[:, :7] @ v, atol=1e-12)
    assert J[:, 7] @ J[:, 7] == 0.0  # (the finger does not move C)


def test_bad_joint_selections_are_clear_errors():
    plant, model = _finger_arm()
    builder = DiagramBuilder()
    arm = list(model.joints)
    for joints, message in [
            (arm[:5], r"AddCooperativeController.joints: expected at least 6 distinct joints"),
            (arm[:6] + arm[:1], r"expected at least 6 distinct joints"),
            (arm[:6] + ["joint7"], r"AddCooperativeController.joints: 'joint7' is not a joint "
                                   r"of the model plant")]:
        with pytest.raises(ValueError, match=message):
            AddCooperativeController(builder, plant, model.C, ALONG_Y, "none", joints=joints)


def test_a_bad_yaml_loaded_config_is_rejected_naming_the_field():
    """yaml_load_typed refuses it; one changed unchecked is refused by the controller."""
    plant, tcp = MakeTestArm(6)
    for data, message in [
            ("{safety: {max_linear_speed: -1}}", "safety.max_linear_speed: expected"),
            ("{safety: {planes: [{point: [0, 1]}]}}",
             r"safety.planes\[0\].point: expected a list of 3"),
            ("{diff_ik: {velocity_limit_scale: 2}}", "diff_ik.velocity_limit_scale: expected"),
            ("{k_d: 3}", "k_d: expected")]:
        with pytest.raises(ValueError, match=message.split(".")[-1]):
            yaml_load_typed(schema=AdmittanceParams, data=data)
        with deferred_validation():
            params = yaml_load_typed(schema=AdmittanceParams, data=data)
        with pytest.raises(ValueError, match="params." + message):
            AddCooperativeController(DiagramBuilder(), plant, tcp, ALONG_Y, "none", params)
