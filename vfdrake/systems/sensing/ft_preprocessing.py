"""The F/T preprocessing chain of the paper's section 2, as one 200 Hz block."""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from vfdrake.config import FTPreprocessorParams, ToolParams, validated
from vfdrake.core.checks import require_number
from vfdrake.core.spatial import cross3_floats, deadband3
from vfdrake.core.status import WrenchStatus
from vfdrake.robots import mini45
from vfdrake.robots.tool_identification import gravity_wrench_S_of_rows
from vfdrake.systems.plant_context_cache import DeclarePlantContextCache

# Layout of the memory state group.
_LAST_SAMPLES = slice(0, 9)
_BIAS = slice(9, 15)
_FILTERED = slice(15, 21)
_TICK, _NOT_HELD_TIME, _STALE_TICKS = 21, 22, 23
_MEMORY_SIZE = 24
_ZERO_WRENCH = (0.0,) * 6


class FTPreprocessor(LeafSystem):
    """Turns mini45 samples into the hand's wrench at the TCP, in W, at 200 Hz.

    Each tick, in the paper's order: the mean voltage of the samples since the last tick
    (from ``FTSensor``'s cumulative counters), voltage-to-wrench (C @ V); start-up bias
    (mean over ``bias_time`` of the reading minus the tool's weight, nobody touching);
    drift compensation while not held (see FTPreprocessorParams); a first-order low-pass;
    tool-gravity compensation at the current orientation (tool mass and COM in S); the
    shift from S to C and the rotation into W; a continuous deadband.

    R_WS and p_SC come from the block's own model plant, fed by ``robot_state`` (the same
    port the controller takes), so the TCP is the model's frame. The model plant's context
    is a cache entry of this block's Context (one per Context); q comes from
    ``robot_state``, every other parameter of the model from ``plant``'s defaults.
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
                 calibration=None, offset: float = 0.0):
        """
        Args:
            plant: finalized MultibodyPlant model of the robot (kept for kinematics).
            sensor_frame: the sensor's measuring frame S (FTSensor's weld child frame).
            tcp_frame: the TCP frame C.
            params: FTPreprocessorParams.
            tool: ToolParams (e.g. from ``identify_tool``).
            calibration: 6x6 matrix C, wrench = C @ volts; default ``mini45.CALIBRATION``.
            offset: s, the ticks' phase in [0, params.period) (0: with the controller's).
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
        self._frame_S = sensor_frame
        self._frame_C = tcp_frame
        self._gravity_W = plant.gravity_field().gravity_vector().tolist()
        self._num_positions = plant.num_positions()
        p = self._params
        self._bias_ticks = max(1, int(round(p.bias_time / p.period)))
        self._filter_gain = 1.0 - np.exp(-2.0 * np.pi * p.filter_cutoff * p.period)
        self._drift_gain = (p.period / p.drift_time_constant
                            if p.drift_time_constant > 0 else 0.0)

        self._samples = self.DeclareVectorInputPort("ft_samples", 9)
        self._state = self.DeclareVectorInputPort(
            "robot_state", plant.num_positions() + plant.num_velocities())
        self._plant_context = DeclarePlantContextCache(
            self, plant, "the model plant's context at q", {self._state.ticket()},
            self._set_positions)
        self._wrench = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(1)
        self._memory = self.DeclareDiscreteState(_MEMORY_SIZE)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclareStateOutputPort("status", self._status)
        require_number("FTPreprocessor.offset", offset, 0.0, p.period, "s", open_high=True)
        self.DeclarePeriodicDiscreteUpdateEvent(p.period, offset, self._tick)

    def _set_positions(self, context, plant_context):
        """The model's q from ``robot_state``, when finite (MultibodyPlant would abort on a
        NaN; the tick then reads no kinematics)."""
        q = self._state.Eval(context)[:self._num_positions]
        if np.isfinite(q).all():
            self._plant.SetPositions(plant_context, q)

    def _tick(self, context, discrete_state):
        memory_array = discrete_state.get_mutable_value(self._memory)
        memory = memory_array.tolist()
        output = self._step(memory, self._samples.Eval(context), self._state.Eval(context),
                            context)
        memory_array[:] = memory
        if output is not None:
            status, wrench_W = output
            discrete_state.get_mutable_value(self._wrench)[:] = wrench_W
            discrete_state.get_mutable_value(self._status)[0] = float(status)

    def _step(self, memory, samples, x, context):
        """One tick on ``memory`` (the memory state as a list of floats, updated in place)
        from the sensor's counters and the state [q; v] (numpy) of ``context``: returns
        (status, wrench in W as 6 floats), or None to hold the outputs. Python floats
        throughout except the 6x6 calibration (numpy: the same product as before)."""
        samples = samples.tolist()
        new = [s - last for s, last in zip(samples, memory[_LAST_SAMPLES])]
        memory[_LAST_SAMPLES] = samples
        if new[6] <= 0:
            memory[_STALE_TICKS] += 1
            if memory[_STALE_TICKS] >= self._params.stale_cycles:
                return WrenchStatus.STALE, _ZERO_WRENCH
            return None
        memory[_STALE_TICKS] = 0
        mean_volts = [v / new[6] for v in new[:6]]  # the sensor sums finite samples only
        state = x.tolist()
        if new[8] > 0 or not all(map(math.isfinite, mean_volts + state)):
            return WrenchStatus.NON_FINITE, _ZERO_WRENCH
        if new[7] > 0:
            return WrenchStatus.SATURATED, _ZERO_WRENCH
        plant_context = self._plant_context.Eval(context)
        X_WS = self._frame_S.CalcPoseInWorld(plant_context).GetAsMatrix34().tolist()
        gravity_S = gravity_wrench_S_of_rows(self._tool, X_WS, self._gravity_W)
        hand_S = [w - g for w, g in zip((self._calibration @ mean_volts).tolist(), gravity_S)]
        bias = memory[_BIAS]
        if memory[_TICK] < self._bias_ticks:
            memory[_TICK] += 1
            memory[_BIAS] = [b + (h - b) / memory[_TICK] for b, h in zip(bias, hand_S)]
            return WrenchStatus.OK, _ZERO_WRENCH
        gain = self._filter_gain
        memory[_FILTERED] = [f + gain * (h - b - f)
                             for f, h, b in zip(memory[_FILTERED], hand_S, bias)]
        self._track_drift(memory, max(map(abs, state[self._num_positions:]), default=0.0))
        return WrenchStatus.OK, self._hand_wrench_W(memory[_FILTERED], X_WS, plant_context)

    def _track_drift(self, memory, max_speed):
        """Moves the bias toward the residual while the handle is "not held"."""
        p = self._params
        filtered = memory[_FILTERED]
        t0, t1, t2, f0, f1, f2 = filtered
        if (f0 * f0 + f1 * f1 + f2 * f2 < p.drift_force_threshold**2
                and t0 * t0 + t1 * t1 + t2 * t2 < p.drift_torque_threshold**2
                and max_speed < p.drift_velocity_threshold):
            memory[_NOT_HELD_TIME] += p.period
        else:
            memory[_NOT_HELD_TIME] = 0.0
        if memory[_NOT_HELD_TIME] >= p.drift_hold_time:
            steps = [self._drift_gain * f for f in filtered]
            memory[_BIAS] = [b + s for b, s in zip(memory[_BIAS], steps)]
            memory[_FILTERED] = [f - s for f, s in zip(filtered, steps)]

    def _hand_wrench_W(self, hand_S, X_WS, plant_context):
        """Shifts [tau; f] at S in S (6 floats) to C, rotates it into W (X_WS: the rows of
        [R_WS p_WS]) and applies the deadband; returns 6 floats."""
        p_SC = self._frame_C.CalcPose(plant_context, self._frame_S).translation().tolist()
        torque_C_S = [t - c for t, c in zip(hand_S[:3], cross3_floats(p_SC, hand_S[3:]))]
        return (deadband3(_rotate(X_WS, torque_C_S), self._params.deadband_torque)
                + deadband3(_rotate(X_WS, hand_S[3:]), self._params.deadband_force))


def _rotate(X_WS, vector_S):
    """R_WS @ vector_S on floats (X_WS: rows of at least three floats)."""
    x, y, z = vector_S
    return [row[0] * x + row[1] * y + row[2] * z for row in X_WS]
