"""PA10-6C model: kinematics, limits, inertias, frames, sensor weld and the start-pose solver."""

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.robots.pa10 import (
    PA10_JOINT_NAMES,
    PA10_NOMINAL_Q,
    PA10_SERVO_PERIOD,
    PAPER_X_WT,
    TOOL_TIP_X_EC,
    AddPA10,
    MakePA10Plant,
    SolveStartConfiguration,
)


@pytest.fixture(scope="module")
def pa10():
    plant, model = MakePA10Plant()
    return plant, model, plant.CreateDefaultContext()


def _X_WE(pa10, q):
    plant, model, context = pa10
    plant.SetPositions(context, q)
    return model.E.CalcPoseInWorld(context)


def _deg(*q):
    return np.deg2rad(q)


# q, expected p_WE (m), expected R_WE: from the link lengths 317 / 450 / 480 / 70 mm by hand.
FK_CASES = [
    (_deg(0, 0, 0, 0, 0, 0), [0, 0, 1.317], RotationMatrix()),
    (_deg(0, 90, 0, 0, 0, 0), [1.0, 0, 0.317], RotationMatrix.MakeYRotation(np.pi / 2)),
    (_deg(90, 90, 0, 0, 0, 0), [0, 1.0, 0.317],
     RotationMatrix.MakeZRotation(np.pi / 2) @ RotationMatrix.MakeYRotation(np.pi / 2)),
    (_deg(0, 0, 90, 0, 0, 0), [0.55, 0, 0.767], RotationMatrix.MakeYRotation(np.pi / 2)),
    (_deg(0, 0, 0, 0, 90, 0), [0.07, 0, 1.247], RotationMatrix.MakeYRotation(np.pi / 2)),
    (_deg(0, 0, 0, 90, 90, 0), [0, 0.07, 1.247],
     RotationMatrix.MakeZRotation(np.pi / 2) @ RotationMatrix.MakeYRotation(np.pi / 2)),
    (_deg(0, -90, 90, 0, 0, 45), [-0.45, 0, 0.317 + 0.48 + 0.07],
     RotationMatrix.MakeZRotation(np.pi / 4)),
]


@pytest.mark.parametrize("q, p_WE, R_WE", FK_CASES)
def test_forward_kinematics_matches_link_lengths(pa10, q, p_WE, R_WE):
    X_WE = _X_WE(pa10, q)
    np.testing.assert_allclose(X_WE.translation(), p_WE, atol=1e-12)
    np.testing.assert_allclose(X_WE.rotation().matrix(), R_WE.matrix(), atol=1e-12)


def test_joints_and_limits_read_from_urdf(pa10):
    plant, model, _ = pa10
    joints = [plant.get_joint(i) for i in plant.GetJointIndices(model.instance)
              if plant.get_joint(i).num_velocities() == 1]
    assert tuple(j.name() for j in joints) == PA10_JOINT_NAMES
    np.testing.assert_allclose(np.rad2deg(plant.GetPositionUpperLimits()),
                               [177, 91, 137, 255, 165, 360], atol=1e-3)
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), -plant.GetPositionUpperLimits())
    np.testing.assert_allclose(plant.GetVelocityUpperLimits(),
                               [1, 1, 2, 2 * np.pi, 2 * np.pi, 2 * np.pi], rtol=1e-5)
    np.testing.assert_allclose(plant.GetEffortUpperLimits(), [200, 200, 80, 15, 15, 10])


def test_reflected_rotor_inertia_gear_ratio_50(pa10):
    plant, _, _ = pa10
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    assert [a.default_gear_ratio() for a in actuators] == [50.0] * 6
    np.testing.assert_allclose([a.default_reflected_inertia() for a in actuators],
                               [0.75, 0.75, 0.2125, 0.00575, 0.00575, 0.00575])


def test_total_mass(pa10):
    plant, model, context = pa10
    bodies = plant.GetBodyIndices(model.instance)
    mass = sum(plant.get_body(b).default_mass() for b in bodies)
    assert mass == pytest.approx(3.04 + 9.78 + 11.92 + 4.31 + 3.45 + 1.46 + 0.24 + 0.0917 + 0.45)


def test_frames_sensor_15_7_mm_beyond_flange_and_tcp_default_identity(pa10):
    plant, model, context = pa10
    plant.SetPositions(context, PA10_NOMINAL_Q)
    X_ES = model.S.CalcPose(context, model.E)
    np.testing.assert_allclose(X_ES.GetAsMatrix4(), RigidTransform([0, 0, 0.0157]).GetAsMatrix4(),
                               atol=1e-15)
    np.testing.assert_allclose(model.C.CalcPose(context, model.E).GetAsMatrix4(), np.eye(4),
                               atol=1e-15)
    assert model.C.name() == "tcp" and model.C.body().name() == "tool_handle"
    assert model.sensor_weld.name() == "mini45_to_tool"
    assert model.sensor_weld.child_body().name() == "tool_handle"


def test_custom_X_EC_places_tcp_at_tool_tip():
    X_EC = TOOL_TIP_X_EC @ RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.01, 0, 0])
    plant, model = MakePA10Plant(X_EC)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, PA10_NOMINAL_Q)
    np.testing.assert_allclose(model.C.CalcPose(context, model.E).GetAsMatrix4(),
                               X_EC.GetAsMatrix4(), atol=1e-14)


def test_plant_period_is_1538_hz(pa10):
    plant, _, _ = pa10
    assert plant.time_step() == PA10_SERVO_PERIOD == pytest.approx(1 / 1538)


def test_bad_arguments_raise_clear_errors(pa10):
    plant, model, _ = pa10
    with pytest.raises(ValueError, match="before plant.Finalize"):
        AddPA10(plant)
    with pytest.raises(TypeError, match="X_EC must be a pydrake.math.RigidTransform"):
        AddPA10(MultibodyPlant(PA10_SERVO_PERIOD), X_EC=np.eye(4))
    with pytest.raises(TypeError, match="plant must be a MultibodyPlant"):
        AddPA10("plant")
    with pytest.raises(ValueError, match=r"q_guess must be a finite vector of shape \(6,\)"):
        SolveStartConfiguration(plant, model.C, PAPER_X_WT, q_guess=np.zeros(5))
    with pytest.raises(TypeError, match="X_WC_desired must be a pydrake.math.RigidTransform"):
        SolveStartConfiguration(plant, model.C, [0.6, 0, 0.5])


def _static_sensor_wrench(plant, model, q):
    """F_CJc_Jc at the sensor weld after one step at rest at q, gravity-compensating actuation.

    The discrete plant's output ports are sampled: they read zero until the first step.
    """
    simulator = Simulator(plant)
    context = simulator.get_mutable_context()
    plant.SetPositions(context, q)
    plant.get_actuation_input_port().FixValue(context, -plant.CalcGravityGeneralizedForces(context))
    simulator.AdvanceTo(PA10_SERVO_PERIOD)
    reactions = plant.get_reaction_forces_output_port().Eval(context)
    return reactions[int(model.sensor_weld.index())], model.S.CalcPoseInWorld(context)


@pytest.mark.parametrize("q", [np.zeros(6), PA10_NOMINAL_Q])
def test_sensor_weld_reaction_holds_the_tool_against_gravity(pa10, q):
    plant, model, _ = pa10
    F_S_S, X_WS = _static_sensor_wrench(plant, model, q)
    f_W = np.array([0, 0, 0.45 * 9.81])  # the sensor holds the 0.45 kg tool up
    f_S = X_WS.rotation().inverse() @ f_W
    tau_S = np.cross([0, 0, 0.070], f_S)  # about S, tool COM 70 mm out along z_S
    np.testing.assert_allclose(F_S_S.translational(), f_S, atol=1e-6)
    np.testing.assert_allclose(F_S_S.rotational(), tau_S, atol=1e-6)


def test_start_pose_solver_reaches_paper_pose(pa10):
    plant, model, context = pa10
    q = SolveStartConfiguration(plant, model.C, PAPER_X_WT)
    plant.SetPositions(context, q)
    X_WC = model.C.CalcPoseInWorld(context)
    assert np.linalg.norm(X_WC.translation() - PAPER_X_WT.translation()) < 1e-6
    assert (X_WC.rotation().inverse() @ PAPER_X_WT.rotation()).ToAngleAxis().angle() < 1e-6
    assert np.all(q >= plant.GetPositionLowerLimits())
    assert np.all(q <= plant.GetPositionUpperLimits())


@pytest.mark.parametrize("X_WC", [RigidTransform([2.0, 0, 0.5]), RigidTransform([0.2, 0, -0.3])])
def test_start_pose_solver_refuses_unreachable_pose(pa10, X_WC):
    plant, model, _ = pa10
    with pytest.raises(ValueError, match="unreachable within the joint limits"):
        SolveStartConfiguration(plant, model.C, X_WC)


def test_visual_geometry_registers_with_scene_graph():
    plant, scene_graph = AddMultibodyPlantSceneGraph(DiagramBuilder(), PA10_SERVO_PERIOD)
    AddPA10(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kIllustration) == 11
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 0  # no contact geometry
