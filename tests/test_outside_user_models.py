"""vfdrake's blocks in someone else's diagram, written as an outside user would: the user's
own builder and plant (a free body, two arms as two model instances), public names only, a
compensation law installed as a package's entry point (issue 26, "Done when", part b).
"""

import pathlib

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource

import vfdrake
from vfdrake.systems import ExternalWrenchObserver, InverseDynamicsDriver

ARM = pathlib.Path(vfdrake.__file__).resolve().parents[1] / "models/test_arms/test_arm6.urdf"
Q0 = np.array([0.0, 0.6, 1.0, 0.0, 0.8, 0.0])  # rad: away from the arm's singularities
PUSH = np.array([0.0, 0.0, 0.0, 0.0, 5.0, 0.0])  # N along W y, at C


def user_plant(builder):
    """Two 6-DOF arms (model instances "left", "right") and a free 1 kg box."""
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    arms = {}
    for name, y in (("left", 0.0), ("right", 1.0)):
        parser = Parser(plant, name)
        arm = parser.AddModels(str(ARM))[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm),
                         RigidTransform([0.0, y, 0.0]))
        arms[name] = arm
    plant.AddRigidBody("box", plant.AddModelInstance("box"),
                       SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
    tcp = plant.AddFrame(FixedOffsetFrame(
        "left_tcp", plant.GetFrameByName("link6", arms["left"]), RigidTransform([0, 0, 0.1])))
    plant.Finalize()
    assert plant.num_positions() != plant.num_velocities()  # the free body: nq = nv + 1
    return plant, arms, tcp


def control_plant():
    """The left arm alone, for Drake's InverseDynamicsController (as MakeHardwareStation
    builds one per arm)."""
    plant = MultibodyPlant(time_step=0.001)
    arm = Parser(plant).AddModels(str(ARM))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm))
    plant.Finalize()
    return plant


def build(compensation, model_instance=True):
    builder = DiagramBuilder()
    plant, arms, tcp = user_plant(builder)
    left, right = arms["left"], arms["right"]
    builder.Connect(builder.AddSystem(ConstantVectorSource(  # the other arm: limp
        np.zeros(plant.num_actuated_dofs(right)))).get_output_port(),
        plant.get_actuation_input_port(right))
    controller = vfdrake.AddCooperativeController(
        builder, plant, tcp, vfdrake.VirtualFixture(linear=[[0.0, 1.0, 0.0]]), compensation,
        model_instance=left if model_instance else None)
    arm_model = control_plant()
    driver = builder.AddSystem(InverseDynamicsDriver(arm_model))
    builder.Connect(controller.GetOutputPort("v_command"), driver.GetInputPort("v_command"))
    builder.Connect(plant.get_state_output_port(left), driver.GetInputPort("estimated_state"))
    builder.Connect(driver.GetOutputPort("actuation"), plant.get_actuation_input_port(left))
    builder.Connect(plant.get_state_output_port(left),
                    controller.GetInputPort("estimated_state"))
    builder.Connect(builder.AddSystem(ConstantVectorSource(PUSH)).get_output_port(),
                    controller.GetInputPort("wrench"))
    builder.Connect(builder.AddSystem(ConstantVectorSource([float(vfdrake.WrenchStatus.OK)]))
                    .get_output_port(), controller.GetInputPort("status"))
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, left, Q0)
    X_WT = tcp.CalcPoseInWorld(context)
    builder.Connect(builder.AddSystem(ConstantValueSource(AbstractValue.Make(X_WT)))
                    .get_output_port(), controller.GetInputPort("X_WT"))
    observer = builder.AddSystem(ExternalWrenchObserver(plant, tcp, model_instance=left))
    builder.Connect(plant.get_state_output_port(left), observer.GetInputPort("robot_state"))
    builder.Connect(plant.get_net_actuation_output_port(left),
                    observer.GetInputPort("torque_measured"))
    diagram = builder.Build()
    return diagram, plant, arms, controller, observer, (driver, arm_model)


def test_a_floating_body_without_a_model_instance_is_a_clear_error():
    with pytest.raises(ValueError, match=r"AddCooperativeController.model_instance: the plant "
                                         r"has nq=19 != nv=18 .*pass the arm's model instance"):
        build("autonomous", model_instance=False)


@pytest.fixture
def installed_law(tmp_path, monkeypatch):
    from test_extending import install_law_package
    monkeypatch.syspath_prepend(str(install_law_package(tmp_path)))
    return "half_rate"


def test_the_arm_follows_the_push_in_a_plant_with_a_free_body_and_a_second_arm(
        installed_law):
    diagram, plant, arms, controller, observer, (driver, model) = build(installed_law)
    assert controller.GetInputPort("estimated_state").size() == 12  # the left arm's [q; v]
    assert controller.GetOutputPort("v_command").size() == 6
    # the observer reads the left arm's 12 states and 6 actuators (the plant has 19 + 18)
    assert observer.GetInputPort("robot_state").size() == 12
    assert observer.GetInputPort("torque_measured").size() == 6
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, arms["left"], Q0)
    plant.SetPositions(plant_context, arms["right"], -Q0)  # the other arm elsewhere, limp
    model_context = model.CreateDefaultContext()
    model.SetPositions(model_context, Q0)
    driver.Hold(context, model_context)
    tcp = plant.GetFrameByName("left_tcp")
    start = tcp.CalcPoseInWorld(plant_context).translation()
    simulator.AdvanceTo(0.5)  # the box falls freely meanwhile
    box = plant.GetBodyByName("box")
    assert box.EvalPoseInWorld(plant_context).translation()[2] < -1.0  # g t^2 / 2 = 1.2 m
    assert controller.GetOutputPort("fault").Eval(
        controller.GetMyContextFromRoot(context))[0] == 0
    moved = tcp.CalcPoseInWorld(plant_context).translation() - start
    # pushed 5 N along the fixture (W y): the TCP moves along it (12.4 mm) and stays on the
    # line (0.4 um measured)
    assert moved[1] > 0.01, moved
    assert np.abs(moved[[0, 2]]).max() < 1e-5, moved
    # nothing pushes the arm itself (the wrench goes to the controller alone): the observer,
    # on the left arm's own dynamics, reads ~0 (0.01 N*m, 0 N measured) and status OK
    observer_context = observer.GetMyContextFromRoot(context)
    assert observer.GetOutputPort("status").Eval(observer_context)[0] == 0
    wrench = observer.GetOutputPort("wrench").Eval(observer_context)
    assert np.abs(wrench[3:]).max() < 0.3 and np.abs(wrench[:3]).max() < 0.05, wrench
