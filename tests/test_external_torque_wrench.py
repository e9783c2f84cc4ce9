"""ExternalTorqueWrench: an arm's own external-torque estimate (the iiwa's torque_external)
mapped to the hand's wrench at C; and the hardware station's observer path that uses it."""

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from vfdrake.config import ExternalWrenchObserverParams
from vfdrake.core.status import WrenchStatus
from vfdrake.systems.sensing.external_torque_wrench import ExternalTorqueWrench
from vfdrake.testing import Q_START, MakeTestArm

NO_DEADBAND = ExternalWrenchObserverParams(deadband_force=0.0, deadband_torque=0.0)


def _tick(system, q, tau):
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, np.concatenate([q, 0 * q]))
    system.GetInputPort("torque_external").FixValue(context, tau)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return (system.GetOutputPort("wrench").Eval(context),
            system.GetOutputPort("status").Eval(context)[0])


def test_the_joint_torques_of_a_wrench_at_the_tcp_give_that_wrench_back():
    plant, tcp = MakeTestArm(7)
    q = Q_START[7]
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    world = plant.world_frame()
    J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, tcp, np.zeros(3),
                                          world, world)
    F = np.array([0.2, -0.1, 0.05, 3.0, -4.0, 5.0])  # [tau; f] at C in W
    wrench, status = _tick(ExternalTorqueWrench(plant, tcp, NO_DEADBAND), q, J.T @ F)
    assert status == WrenchStatus.OK
    np.testing.assert_allclose(wrench, F, atol=2e-3)  # damped least squares, ~1e-4 here


def test_a_non_finite_torque_gives_zero_and_non_finite():
    plant, tcp = MakeTestArm(7)
    tau = np.zeros(7)
    tau[2] = np.nan
    wrench, status = _tick(ExternalTorqueWrench(plant, tcp), Q_START[7], tau)
    assert status == WrenchStatus.NON_FINITE
    np.testing.assert_array_equal(wrench, np.zeros(6))
