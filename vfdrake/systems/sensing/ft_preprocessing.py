"""The F/T preprocessing chain of the paper's section 2, as one 200 Hz block."""


import numpy as np
from pydrake.systems.framework import LeafSystem

from vfdrake.config import FTPreprocessorParams, ToolParams, validated
from vfdrake.core.spatial import cross3, deadband
from vfdrake.core.status import WrenchStatus
from vfdrake.robots import mini45
from vfdrake.robots.tool_identification import gravity_wrench_S

# Layout of the memory state group.
_LAST_SAMPLES = slice(0, 9)
_BIAS = slice(9, 15)
_FILTERED = slice(15, 21)
_TICK, _NOT_HELD_TIME, _STALE_TICKS = 21, 22, 23
_MEMORY_SIZE = 24


class FTPreprocessor(LeafSystem):
    """Turns mini45 samples into the hand's wrench at the TCP, in W, at 200 Hz.

    Each tick, in the paper's order: the mean voltage of the samples since the last tick
    (from ``FTSensor``'s cumulative counters), voltage-to-wrench (C @ V); start-up bias
    (mean over ``bias_time`` of the reading minus the tool's weight, nobody touching);
    drift compensation while not held (see FTPreprocessorParams); a first-order low-pass;
    tool-gravity compensation at the current orientation (tool mass and COM in S); the
    shift from S to C and the rotation into W; a continuous deadband.

    R_WS and p_SC come from the block's own model plant and context, fed by
    ``robot_state`` (the same port the controller takes), so the TCP is the model's frame.
    Quasi-static: the tool's inertia under acceleration is not compensated.

    Status (vfdrake.core.status.WrenchStatus, precedence NON_FINITE > SATURATED > STALE): a
    non-finite sample or state, any sample saturated since the last tick, or
    ``stale_cycles`` ticks without samples. While not OK the wrench output is zero and the
    filter and bias are frozen. Outputs are discrete state: they change at ticks and hold
    the values of the last tick (one period of delay for a block ticking at the same time).

    .. pydrake_system::

        name: FTPreprocessor
        input_ports:
        - ft_samples
        - robot_state
        output_ports:
        - wrench
        - status

    Ports:
        ft_samples (9): FTSensor's cumulative counters [voltage sum (6, V), samples,
            saturated samples, non-finite samples].
        robot_state (nq + nv): the model plant's [q; v], rad, m, rad/s, m/s.
        wrench (6): [tau; f] the hand applies to the tool, about C, expressed in W, N*m, N.
        status (1): WrenchStatus code as a float.
    """

    def __init__(self, plant, sensor_frame, tcp_frame, params=None, tool=None,
                 calibration=None):
        """
        Args:
            plant: finalized MultibodyPlant model of the robot (kept for kinematics).
            sensor_frame: the sensor's measuring frame S (FTSensor's weld child frame).
            tcp_frame: the TCP frame C.
            params: FTPreprocessorParams.
            tool: ToolParams (e.g. from ``identify_tool``).
            calibration: 6x6 matrix C, wrench = C @ volts; default ``mini45.CALIBRATION``.
        """
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("plant must be a finalized MultibodyPlant")
        self._params = validated(FTPreprocessorParams() if params is None else params,
                                 FTPreprocessorParams, "FTPreprocessor.params")
        self._tool = validated(ToolParams() if tool is None else tool, ToolParams,
                               "FTPreprocessor.tool")
        self._calibration = mini45.CALIBRATION if calibration is None else np.asarray(
            calibration, dtype=float)
        if self._calibration.shape != (6, 6):
            raise ValueError("calibration must be a 6x6 array (wrench = C @ volts)")
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._frame_S = sensor_frame
        self._frame_C = tcp_frame
        self._gravity_W = plant.gravity_field().gravity_vector()
        self._num_positions = plant.num_positions()
        p = self._params
        self._bias_ticks = max(1, int(round(p.bias_time / p.period)))
        self._filter_gain = 1.0 - np.exp(-2.0 * np.pi * p.filter_cutoff * p.period)
        self._drift_gain = (p.period / p.drift_time_constant
                            if p.drift_time_constant > 0 else 0.0)

        self._samples = self.DeclareVectorInputPort("ft_samples", 9)
        self._state = self.DeclareVectorInputPort(
            "robot_state", plant.num_positions() + plant.num_velocities())
        self._wrench = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(1)
        self._memory = self.DeclareDiscreteState(_MEMORY_SIZE)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclarePeriodicDiscreteUpdateEvent(p.period, 0.0, self._tick)

    def _tick(self, context, discrete_state):
        memory = discrete_state.get_mutable_vector(self._memory).get_mutable_value()
        samples = self._samples.Eval(context)
        x = self._state.Eval(context)
        new = samples - memory[_LAST_SAMPLES]
        memory[_LAST_SAMPLES] = samples
        if new[6] <= 0:
            memory[_STALE_TICKS] += 1
            if memory[_STALE_TICKS] >= self._params.stale_cycles:
                self._set_output(discrete_state, WrenchStatus.STALE, np.zeros(6))
            return
        memory[_STALE_TICKS] = 0
        mean_volts = new[:6] / new[6]  # the sensor sums finite samples only
        if new[8] > 0 or not (np.all(np.isfinite(mean_volts)) and np.all(np.isfinite(x))):
            self._set_output(discrete_state, WrenchStatus.NON_FINITE, np.zeros(6))
            return
        if new[7] > 0:
            self._set_output(discrete_state, WrenchStatus.SATURATED, np.zeros(6))
            return
        self._plant.SetPositionsAndVelocities(self._plant_context, x)
        R_WS = self._frame_S.CalcPoseInWorld(self._plant_context).rotation().matrix()
        hand_S = (self._calibration @ mean_volts
                  - gravity_wrench_S(self._tool, R_WS.T, self._gravity_W))
        if memory[_TICK] < self._bias_ticks:
            memory[_TICK] += 1
            memory[_BIAS] += (hand_S - memory[_BIAS]) / memory[_TICK]
            self._set_output(discrete_state, WrenchStatus.OK, np.zeros(6))
            return
        filtered = memory[_FILTERED]
        filtered += self._filter_gain * (hand_S - memory[_BIAS] - filtered)
        self._track_drift(memory, np.abs(x[self._num_positions:]).max(initial=0.0))
        self._set_output(discrete_state, WrenchStatus.OK, self._hand_wrench_W(filtered, R_WS))

    def _track_drift(self, memory, max_speed):
        """Moves the bias toward the residual while the handle is "not held"."""
        p = self._params
        filtered = memory[_FILTERED]
        torque, force = filtered[:3], filtered[3:]
        if (force @ force < p.drift_force_threshold**2
                and torque @ torque < p.drift_torque_threshold**2
                and max_speed < p.drift_velocity_threshold):
            memory[_NOT_HELD_TIME] += p.period
        else:
            memory[_NOT_HELD_TIME] = 0.0
        if memory[_NOT_HELD_TIME] >= p.drift_hold_time:
            step = self._drift_gain * filtered
            memory[_BIAS] += step
            memory[_FILTERED] -= step

    def _hand_wrench_W(self, hand_S, R_WS):
        """Shifts [tau; f] at S in S to C, rotates it into W and applies the deadband."""
        p_SC = self._frame_C.CalcPose(self._plant_context, self._frame_S).translation()
        force_S = hand_S[3:]
        torque_C_S = hand_S[:3] - cross3(p_SC, force_S)
        return np.concatenate([
            deadband(R_WS @ torque_C_S, self._params.deadband_torque),
            deadband(R_WS @ force_S, self._params.deadband_force)])

    def _set_output(self, discrete_state, status, wrench_W):
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(wrench_W)
        discrete_state.get_mutable_vector(self._status).SetAtIndex(0, float(status))
