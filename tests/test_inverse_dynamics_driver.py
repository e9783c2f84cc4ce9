"""InverseDynamicsDriver: Drake's InverseDynamicsController tracking the integrated velocity
command, on the 7-DOF test arm's discrete plant (1538 Hz): it holds the arm, tracks a
command on a subset of joints while holding the others, and refuses an under-actuated plant.

Bounds: held for 1 s under gravity, drift < 1e-6 rad; a 0.1 rad/s command on joints 1-6
tracked within 1e-3 rad/s after 0.2 s, joint 7 held within 1e-6 rad.
"""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from vfdrake.config.robot import RobotParams
from vfdrake.resources import MODELS_DIR
from vfdrake.robots.arm import AddRobot
from vfdrake.robots.pa10 import PA10_SERVO_PERIOD
from vfdrake.systems.drivers.inverse_dynamics_driver import InverseDynamicsDriver
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo
from vfdrake.testing import TestArmParams


def _arm(params=None):
    plant = MultibodyPlant(PA10_SERVO_PERIOD)
    AddRobot(plant, params or TestArmParams(7))
    plant.Finalize()
    return plant


def _run(driver_class, command, joints=None, seconds=0.5):
    """The arm driven from rest at home; returns (q0, q, v) at the end."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(_arm())
    joints = None if joints is None else [plant.GetJointByName(name) for name in joints]
    driver = builder.AddSystem(driver_class(plant, joints=joints))
    source = builder.AddSystem(ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), driver.GetInputPort("v_command"))
    builder.Connect(plant.get_state_output_port(), driver.GetInputPort("estimated_state"))
    builder.Connect(driver.GetOutputPort("actuation"), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    q0 = plant.GetPositions(plant_context).copy()
    driver.Hold(context, plant_context)
    simulator.AdvanceTo(seconds)
    return q0, plant.GetPositions(plant_context), plant.GetVelocities(plant_context)


@pytest.mark.parametrize("driver_class", [InverseDynamicsDriver, JointVelocityServo])
def test_hold_keeps_the_arm_where_it_starts(driver_class):
    q0, q, _ = _run(driver_class, np.zeros(7), seconds=1.0)
    assert np.abs(q - q0).max() < 1e-6


def test_tracks_the_command_of_a_subset_and_holds_the_other_joints():
    joints = [f"joint{i}" for i in range(1, 7)]
    q0, q, v = _run(InverseDynamicsDriver, np.full(6, 0.1), joints, seconds=0.3)
    np.testing.assert_allclose(v[:6], 0.1, atol=1e-3)
    np.testing.assert_allclose(q[:6] - q0[:6], 0.1 * 0.3, atol=2e-3)  # tracks the position
    assert abs(q[6] - q0[6]) < 1e-6


def test_ports_and_an_under_actuated_plant_is_refused(tmp_path):
    plant = _arm()
    driver = InverseDynamicsDriver(plant, joints=[plant.GetJointByName("joint2")])
    assert driver.GetInputPort("v_command").size() == 1
    assert driver.GetInputPort("estimated_state").size() == 14
    assert driver.GetOutputPort("actuation").size() == 7
    urdf = (MODELS_DIR / "test_arms" / "test_arm7.urdf").read_text()
    path = tmp_path / "wrist_passive.urdf"  # joint7 without its transmission
    path.write_text("\n".join(line for line in urdf.splitlines()
                              if 'name="joint7_transmission"' not in line))
    passive = _arm(RobotParams(model=f"file://{path}", joints=[f"joint{i}" for i in range(1, 7)]))
    assert passive.num_actuators() == 6
    with pytest.raises(ValueError, match="plant: expected one actuator per joint velocity"):
        InverseDynamicsDriver(passive)
    JointVelocityServo(passive)  # the servo drives the actuated joints it has
