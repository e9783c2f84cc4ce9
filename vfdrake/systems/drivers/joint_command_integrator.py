"""JointCommandIntegrator: the controller's joint velocity command as a position command for a
position-controlled arm (the iiwa), never more than a bounded step from the measured position."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class JointCommandIntegrator(LeafSystem):
    """Integrates a joint velocity command into a position command, tick by tick, bounded.

    Each tick (period h, at ``offset`` after the controller's ticks so that it integrates the
    command of the tick just computed), per joint:

        q_c <- clip(q_c + h v_c, q_m - b, q_m + b)       (armed)
        q_c <- q_m,  velocity <- 0                        (hold > 0.5, or the first tick)

    with v_c the velocity command, q_m the measured position and b = ``max_step``: however
    the command or the measurement jumps, the arm is never sent a position farther than b
    from where it is. "Hold" is the arm's stop: position = measured, velocity zero.

    .. pydrake_system::

        name: JointCommandIntegrator
        input_ports:
        - v_command
        - position_measured
        - hold
        output_ports:
        - position
        - velocity

    Ports:
        v_command (n): joint velocities, rad/s (the controller's ``v_command``).
        position_measured (n): the arm's measured joint positions, rad.
        hold (1): > 0.5 holds (unconnected: armed).
        position (n): the position command q_c, rad (discrete state, changes at ticks).
        velocity (n): the velocity command, v_c while armed, 0 while held, rad/s (for a
            velocity-mode driver; discrete state).
    """

    def __init__(self, num_joints: int, period: float, max_step: float, offset: float = 0.0):
        """
        Args:
            num_joints: n, the arm's joints.
            period: tick period h, s (the controller's, 0.005 s).
            max_step: b, the largest |q_c - q_m| per joint, rad, > 0.
            offset: s, the ticks' offset in [0, period) (after the controller's ticks).
        """
        super().__init__()
        if not (isinstance(num_joints, int) and num_joints > 0):
            raise ValueError(f"num_joints: expected a positive integer, got {num_joints!r}")
        if not max_step > 0.0:
            raise ValueError(f"max_step: expected a number > 0 rad, got {max_step!r}")
        if not 0.0 <= offset < period:
            raise ValueError(f"offset: expected a number in [0, period = {period:g}) s, "
                             f"got {offset!r}")
        self._n, self._h, self._b = num_joints, float(period), float(max_step)
        self._v = self.DeclareVectorInputPort("v_command", num_joints)
        self._q = self.DeclareVectorInputPort("position_measured", num_joints)
        self._hold = self.DeclareVectorInputPort("hold", 1)
        self._groups = (self.DeclareDiscreteState(num_joints),  # q_c
                        self.DeclareDiscreteState(num_joints),  # velocity
                        self.DeclareDiscreteState(1))  # 1 once the first tick has run
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._tick)
        self.DeclareStateOutputPort("position", self._groups[0])
        self.DeclareStateOutputPort("velocity", self._groups[1])

    def _tick(self, context, discrete_state):
        q_group, v_group, started_group = self._groups
        q_m = self._q.Eval(context)
        held = self._hold.HasValue(context) and self._hold.Eval(context)[0] > 0.5
        q_c = discrete_state.get_mutable_vector(q_group)
        velocity = discrete_state.get_mutable_vector(v_group)
        if held or context.get_discrete_state(started_group).GetAtIndex(0) == 0.0:
            q_c.SetFromVector(q_m)
            velocity.SetZero()
        else:
            v = self._v.Eval(context)
            q = context.get_discrete_state(q_group).get_value()
            q_c.SetFromVector(np.clip(q + self._h * v, q_m - self._b, q_m + self._b))
            velocity.SetFromVector(v)
        discrete_state.get_mutable_vector(started_group).SetAtIndex(0, 1.0)
