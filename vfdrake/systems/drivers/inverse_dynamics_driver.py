"""Joint velocity control through Drake's InverseDynamicsController, for torque-controlled arms
(iiwa, Panda): the velocity command is integrated into a desired state and tracked."""

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LinearSystem,
    MatrixGain,
    Multiplexer,
    Saturation,
)

from vfdrake.config import JointVelocityServoParams, validated
from vfdrake.systems.drivers.joint_velocity_servo import (
    actuated_velocities,
    command_selection,
    controlled_joints,
)
from vfdrake.systems.port_names import RenamedPorts


class InverseDynamicsDriver(RenamedPorts, Diagram):
    """The velocity command, integrated, tracked by Drake's InverseDynamicsController.

    .. pydrake_system::

        name: InverseDynamicsDriver
        input_ports:
        - v_command
        - estimated_state
        output_ports:
        - actuation

    - ``v_command`` (m): velocities (rad/s, or m/s) of the controlled ``joints``, in that
      order, as JointVelocityServo's.
    - ``estimated_state`` (nq + nv): the plant's state [q; v].
    - ``actuation`` (nu): actuator torques (N·m, or N), within the effort limits, for the
      plant's actuation input.

    The desired velocity v_d is ``v_command`` on the controlled joints and 0 on the others
    (a gripper's fingers: held where they start); the desired positions q_d integrate it
    every ``period`` (a discrete LinearSystem x + period u, DiscreteTimeIntegrator's numbers,
    started at ``SetDefaultHold``'s positions in every default Context, or by ``Hold`` in
    one Context). The controller computes
    ``tau = M(q) (K_p (q_d - q) + K_d (v_d - v)) + C(q, v) v - tau_g(q)`` from the plant's
    own model (the simulated plant: an exact model), with the critically damped gains
    K_p = w^2, K_d = 2 w, w = 2 pi ``bandwidth_hz``; no integral action (gravity is in the
    model). Only ``bandwidth_hz`` and ``period`` of the JointVelocityServoParams are used:
    dead time, integral leak and friction belong to the PA10's velocity servo. Everything
    runs in Drake's C++ blocks.

    The plant must be fully actuated (one actuator per joint velocity): in a plant with free
    bodies, a gripper's or other arms' instances, the driver takes a control plant of the arm
    alone (as MakeHardwareStation's drivers do) whose ``estimated_state`` is the simulated
    plant's ``get_state_output_port(arm)`` and whose ``actuation`` feeds its
    ``get_actuation_input_port(arm)``.
    """

    RENAMED_INPUTS = {"robot_state": "estimated_state"}  # Drake's names; old ones deprecated
    RENAMED_OUTPUTS = {"torque": "actuation"}

    def __init__(self, plant: MultibodyPlant, params: JointVelocityServoParams | None = None,
                 joints: Sequence[Joint] | None = None):
        """
        Args:
            plant: the finalized, fully actuated MultibodyPlant it drives (also its model).
            params: JointVelocityServoParams, for ``bandwidth_hz`` and ``period``.
            joints: the controlled joints, as JointVelocityServo's (None: every joint).
        """
        super().__init__()
        params = validated(JointVelocityServoParams() if params is None else params,
                           JointVelocityServoParams, "InverseDynamicsDriver.params")
        actuated = actuated_velocities(plant)
        n = plant.num_velocities()
        if len(actuated) != n or plant.num_positions() != n:
            raise ValueError(
                "plant: expected one actuator per joint velocity and nq == nv (the "
                "InverseDynamicsDriver needs a fully actuated arm: for a plant with free "
                "bodies or other arms pass a control plant of the arm alone, as "
                "MakeHardwareStation does, and wire the arm's get_state_output_port(arm) and "
                "get_actuation_input_port(arm); or use the joint_velocity_servo driver)")
        self.joints = controlled_joints(plant, joints)
        self._plant = plant
        # v_command -> v_d (nv): the actuators' selection mapped back to velocities.
        to_velocities = plant.MakeActuationMatrix() @ command_selection(actuated, self.joints)
        omega = 2 * np.pi * params.bandwidth_hz
        builder = DiagramBuilder()
        expand = builder.AddNamedSystem("v_desired", MatrixGain(to_velocities))
        self._integrator = builder.AddNamedSystem("q_desired", LinearSystem(
            A=np.eye(n), B=params.period * np.eye(n), C=np.eye(n), D=np.zeros((n, n)),
            time_period=params.period))
        desired = builder.AddNamedSystem("desired_state", Multiplexer([n, n]))
        controller = builder.AddNamedSystem("inverse_dynamics", InverseDynamicsController(
            plant, np.full(n, omega**2), np.zeros(n), np.full(n, 2 * omega), False))
        limits = plant.GetEffortUpperLimits()
        saturation = builder.AddNamedSystem("saturation", Saturation(-limits, limits))
        builder.Connect(expand.get_output_port(), self._integrator.get_input_port())
        builder.Connect(self._integrator.get_output_port(), desired.get_input_port(0))
        builder.Connect(expand.get_output_port(), desired.get_input_port(1))
        builder.Connect(desired.get_output_port(), controller.get_input_port_desired_state())
        builder.Connect(controller.get_output_port_control(), saturation.get_input_port())
        builder.ExportInput(expand.get_input_port(), "v_command")
        builder.ExportInput(controller.get_input_port_estimated_state(), "estimated_state")
        builder.ExportOutput(saturation.get_output_port(), "actuation")
        builder.BuildInto(self)

    def SetDefaultHold(self, plant_context: Context) -> None:
        """Makes every default Context of this driver start with the desired positions at
        the plant's positions in ``plant_context`` (read once, now)."""
        self._integrator.configure_default_state(self._plant.GetPositions(plant_context))

    def Hold(self, root_context: Context, plant_context: Context) -> None:
        """Starts the desired positions at the plant's positions in ``plant_context``, so
        that the arm is held where it is.

        Args:
            root_context: the root context of this driver or of a Diagram that contains it.
            plant_context: the plant's context holding the start positions.
        """
        context = self.GetMyMutableContextFromRoot(root_context)
        self.GetMutableSubsystemContext(self._integrator, context).SetDiscreteState(
            self._plant.GetPositions(plant_context))
