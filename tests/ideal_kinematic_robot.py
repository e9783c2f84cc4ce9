"""Test rig for the controller: an ideal kinematic robot and the test arms under tests/models/."""

import pathlib

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.framework import BasicVector, LeafSystem

MODELS = pathlib.Path(__file__).parent / "models"
ROBOT_PERIOD = 0.001  # s; the controller's 5 ms divides it, so the integration is exact
TOOL_LENGTH = 0.1  # m, TCP beyond the flange along its z axis
# Regular start configurations (rad), away from singularities and limits.
Q_START = {
    6: np.array([0.1, 0.5, 1.0, 0.2, 0.8, 0.1]),
    7: np.array([0.1, 0.5, 0.1, -1.2, 0.1, 0.9, 0.1]),
}


def MakeTestArm(dof):
    """A finalized MultibodyPlant of the 6- or 7-DOF test arm and its TCP frame C."""
    plant = MultibodyPlant(time_step=0.0)
    instance = Parser(plant).AddModels(str(MODELS / f"test_arm{dof}.urdf"))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", instance))
    flange = plant.GetFrameByName(f"link{dof}", instance)
    tcp = plant.AddFrame(FixedOffsetFrame("tcp", flange, RigidTransform([0, 0, TOOL_LENGTH])))
    plant.Finalize()
    return plant, tcp


class IdealKinematicRobot(LeafSystem):
    """q integrates v_command exactly (zero-order hold at ROBOT_PERIOD).

    Ports: ``v_command`` (n, rad/s) in; ``robot_state`` (2n, [q (rad); v (rad/s)]) out, where v
    is the velocity being held.
    """

    def __init__(self, q0):
        super().__init__()
        n = len(q0)
        self._v = self.DeclareVectorInputPort("v_command", n)
        self._q = self.DeclareDiscreteState(np.asarray(q0, dtype=float))
        self.DeclareVectorOutputPort("robot_state", 2 * n, self._calc_state)
        self.DeclarePeriodicDiscreteUpdateEvent(ROBOT_PERIOD, 0.0, self._integrate)

    def _integrate(self, context, discrete_state):
        q = context.get_discrete_state(self._q).get_value()
        discrete_state.get_mutable_vector(self._q).SetFromVector(
            q + ROBOT_PERIOD * self._v.Eval(context))

    def _calc_state(self, context, output: BasicVector):
        output.SetFromVector(np.concatenate((
            context.get_discrete_state(self._q).get_value(), self._v.Eval(context))))
