"""The simulated ATI mini45: strain-gauge voltages from the plant's reaction force."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.config import FTSensorParams, validated
from vfdrake.config.faults import SensorFaultParams
from vfdrake.robots import mini45
from vfdrake.systems.seed_source import seed_of

# Samples per block of pre-drawn offsets (bias + drift + noise); block b's white noise and
# slow-noise innovations come from the seed sequence [seed, 1, b], so a sample's offset
# depends only on (seed, sample index). The blocks drawn so far are a memo of that pure
# function, kept per Context in a cache entry (_Offsets).
_NOISE_BLOCK = 4096
_RAIL = min(-mini45.ADC_MIN_COUNT, mini45.ADC_MAX_COUNT)
# Unrounded counts below this stay below the rail after rounding to the nearest count.
_UNROUNDED_RAIL = _RAIL - 0.5
# The state, and the window cache in the same layout: the counters (the ft_samples output),
# the latest voltages, the time of the last event (the start time before the first; in the
# window: now), the number of the last sample synthesised, the reaction force at that time
# and the start time t0 (recorded at initialization; sample n is at t0 + n period). The
# event stores the window as it is.
_COUNTERS, _VOLTS, _TIME, _NUMBER, _REACTION = slice(0, 9), slice(9, 15), 15, 16, slice(17, 23)
_START = 23
_STATE_SIZE = 24


class FTSensor(LeafSystem):
    """A six-axis F/T sensor (mini45) on a weld joint of a MultibodyPlant.

    The measured wrench is the wrench the tool exerts on the sensor: the negative of the
    plant's reaction force ``F_CJc_Jc`` at the weld (the force the parent side exerts on the
    child). S, the sensor's measuring frame, is the weld's child frame Jc. Each sample n, at
    time t0 + n x ``sample_period`` (1538 Hz by default; t0 the start time, recorded by the
    Simulator's initialization, 0 in a context never initialized):

        v = C^-1 (w_S + bias0 + drift_rate * t + white + slow),  then a 16-bit ADC on +-10 V,

    with C the calibration matrix, ``bias0`` a seeded offset, ``t`` the sample's time since
    the start (sample index x period, from the first sample at one period), ``white`` and
    ``slow`` (AR(1)) seeded noise. All of it is a pure function of (seed, sample index),
    drawn in blocks ahead of use, so equal seeds give equal runs. The seed is the optional
    ``seed`` input's (``vfdrake.systems.seed_source``: connect ``MakeSeedSource(seed)`` and
    ``SetRandomContext`` draws a new one), or ``params.seed`` while it is unconnected. A
    sample is *saturated* when ``|w_S|`` exceeds the calibration range on any axis or a
    gauge is at the ADC's rail; *non-finite* when the reaction force is NaN/inf (its
    voltages are then NaN and it is left out of the sum).

    No Python runs per sample. The block has one periodic event, every ``update_period``
    (200 Hz by default), and its outputs are computed when read: the samples taken since the
    last event (times in (t_u, t]) are synthesised together, sample n from the reaction force
    interpolated linearly between its value at the last event, ``w(t_u)``, and its value
    now, ``w(t)`` (the first window, with no earlier value, holds ``w(t)``). Each sample
    keeps its own noise, drift, quantisation and saturation test; only the 1538 Hz variation
    of the force inside one window is replaced by the line through its ends. A consumer
    ticking with the event (the FTPreprocessor) reads exactly the samples of its tick.

    ``faults`` (SensorFaultParams) inject NaN, saturated, frozen or spiking samples at given
    times, for rehearsing a fault: see :class:`vfdrake.config.faults.SensorFaultParams`. A
    sample's time (for the faults) is its sample number x period, from the start; after a
    freeze the noise sequence resumes where it stopped (the sample index counts samples
    taken).

    .. pydrake_system::

        name: FTSensor
        input_ports:
        - reaction_forces
        - seed (optional)
        output_ports:
        - voltages
        - ft_samples

    Ports:
        reaction_forces (abstract, list of SpatialForce, one per joint, N*m and N): the
            plant's ``get_reaction_forces_output_port()``.
        seed (1, optional): the noise's seed (``seed_of``: integer part modulo 2**32),
            e.g. from ``MakeSeedSource``; unconnected: ``params.seed``.
        voltages (6, V): the latest sample of the six gauges, ADC-quantised.
        ft_samples (9): cumulative counters since start: the sum of the finite samples'
            voltages (6, V), the number of samples taken, of saturated samples and of
            non-finite samples. A consumer takes differences between its ticks.
    """

    def __init__(self, sensor_weld, params=None, calibration=None, faults=None):
        """
        Args:
            sensor_weld: the WeldJoint between sensor and tool (tool as child; its child
                frame is S).
            params: FTSensorParams; defaults to the mini45 figures of the sheet.
            calibration: 6x6 calibration matrix C, wrench = C @ voltages; defaults to
                ``mini45.CALIBRATION``.
            faults: a list of SensorFaultParams, the faults to inject (None: none).
        """
        super().__init__()
        if not (hasattr(sensor_weld, "type_name") and sensor_weld.type_name() == "weld"):
            raise TypeError(f"sensor_weld must be a pydrake WeldJoint, got {sensor_weld!r}")
        params = validated(FTSensorParams() if params is None else params, FTSensorParams,
                           "FTSensor.params")
        calibration = mini45.CALIBRATION if calibration is None else np.asarray(calibration)
        if calibration.shape != (6, 6) or not np.all(np.isfinite(calibration)):
            raise ValueError("calibration must be a finite 6x6 array (wrench = C @ volts)")
        self._joint_index = int(sensor_weld.index())
        self._params = params
        self._period = params.sample_period
        self._gauge_from_wrench = np.linalg.solve(calibration, np.eye(6))
        self._range = np.array(params.calibration_range)
        self._noise = _NoiseModel(params, self._gauge_from_wrench)
        self._inverse_lsb = 1.0 / mini45.ADC_LSB
        # One matrix product per window gives both the gauge counts (columns 0-5, minus the
        # offsets) and the wrench in units of the calibration range (columns 6-11, scaled to
        # the counts' rail), so that one reduction tests the rail and the range together.
        self._wrench_to_checked = np.vstack([
            self._gauge_from_wrench * self._inverse_lsb,
            np.diag(-_UNROUNDED_RAIL / self._range)]).T.copy()

        self._fault_windows = _fault_windows(faults, params.sample_period)

        self._reaction = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._seed = self.DeclareVectorInputPort("seed", 1)
        self._state = self.DeclareDiscreteState(_STATE_SIZE)
        self._offsets = self.DeclareCacheEntry(
            "the noise of the seed", ValueProducer(
                allocate=AbstractValue.Make(_Offsets(self._noise, params.seed)).Clone,
                calc=self._calc_offsets), {self._seed.ticket()})
        self._window = self.DeclareCacheEntry(
            "the samples since the last event", ValueProducer(
                allocate=AbstractValue.Make(np.zeros(_STATE_SIZE)).Clone,
                calc=self._calc_window),
            {self.time_ticket(), self.xd_ticket(), self._reaction.ticket(),
             self._offsets.ticket()})
        for name, part in (("voltages", _VOLTS), ("ft_samples", _COUNTERS)):
            self.DeclareVectorOutputPort(name, part.stop - part.start, self._output(part),
                                         {self._window.ticket()})
        # The first event one period in: a discrete plant's sampled reaction forces are zero
        # until its first step.
        self.DeclarePeriodicDiscreteUpdateEvent(params.update_period, params.update_period,
                                                self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._record_start)

    def _record_start(self, context, discrete_state):
        """At initialization before the first sample: the start time t0 (sample n is at
        t0 + n period)."""
        state = discrete_state.get_mutable_value(self._state)
        if state[_NUMBER] == 0:
            state[_START] = state[_TIME] = context.get_time()

    def _calc_offsets(self, context, abstract_value):
        seed = (seed_of(self._seed.Eval(context)[0]) if self._seed.HasValue(context)
                else self._params.seed)
        abstract_value.set_value(_Offsets(self._noise, seed))

    def _output(self, part):
        def calc(context, output):
            output.SetFromVector(self._window.Eval(context)[part])
        return calc

    def _update(self, context, discrete_state):
        discrete_state.set_value(self._state, self._window.Eval(context))

    def _calc_window(self, context, abstract_value):
        """The state with the samples up to now: counters, latest voltages, the time now,
        the last sample's number and the reaction force now."""
        result = abstract_value.get_mutable_value()
        state = context.get_discrete_state(self._state).value()
        result[:] = state
        reaction = self._reaction.Eval(context)[self._joint_index].get_coeffs()
        result[_REACTION] = reaction
        t = context.get_time()
        result[_TIME] = t
        t0 = state[_START]
        first = int(state[_NUMBER]) + 1
        end = math.floor((t - t0) / self._period + 1e-6) + 1  # samples t0 + n period <= t
        if end <= first:
            return
        result[_NUMBER] = end - 1
        wrenches = self._wrenches(first, end, t, state[_REACTION], reaction, state[_TIME], t0)
        offsets = self._offsets.Eval(context)
        if self._fault_windows:
            self._measure_with_faults(result, offsets, np.arange(first, end), wrenches)
        else:
            self._measure(result, offsets, wrenches)

    def _wrenches(self, first, end, t, start, reaction, t_u, t0):
        """The reaction forces of samples first.. end - 1 (rows), interpolated from
        ``start`` at the last event (t_u; t0 before the first) to ``reaction`` now (t)."""
        if t_u > t0 and all(map(math.isfinite, start.tolist())):  # a force to interpolate
            period, span = self._period, t - t_u
            fraction = np.array([(n * period + t0 - t_u) / span for n in range(first, end)])
            return start + fraction[:, None] * (reaction - start)
        return reaction[None, :].repeat(end - first, axis=0)

    def _measure_with_faults(self, result, offsets, numbers, wrenches):
        """_measure for the samples ``numbers`` with the fault windows applied: frozen
        samples are not taken, NaN ones measured as a non-finite force, spikes added, and
        scheduled saturation puts the gauges at the rail."""
        taken = np.ones(len(numbers), dtype=bool)
        rail = np.zeros(len(numbers), dtype=bool)
        for window in self._fault_windows:
            inside = (numbers >= window.first) & (numbers < window.end)
            if window.kind == "freeze":
                taken &= ~inside
            elif window.kind == "nan":
                wrenches[inside] = np.nan
            elif window.kind == "spike":  # the reaction is minus the measured wrench
                wrenches[inside] -= window.wrench
            else:
                rail |= inside
        if taken.any():
            self._measure(result, offsets, wrenches[taken], rail[taken])

    def _measure(self, result, offsets, wrenches, rail=None):
        """Takes one sample per row of ``wrenches`` (reaction forces, [tau; f] at S in S),
        adding them to the counters in ``result`` and leaving the last one's voltages there;
        rows where ``rail`` is set have every gauge at the ADC's rail on its own side.
        ``offsets``: the _Offsets of the seed."""
        count = len(wrenches)
        index = int(result[6])
        # -wrench: the tool on the sensor is minus the sensor on the tool.
        checked = offsets.rows(index, count) - wrenches @ self._wrench_to_checked
        result[6] = index + count
        if rail is None and np.abs(checked).max() < _UNROUNDED_RAIL:  # the hot path
            volts = np.rint(checked[:, :6]) * mini45.ADC_LSB  # (NaN fails the test above)
            result[:6] += volts.sum(axis=0)
            result[_VOLTS] = volts[-1]
            return
        finite = np.isfinite(wrenches).all(axis=1)
        counts = np.clip(np.rint(checked[:, :6]), mini45.ADC_MIN_COUNT, mini45.ADC_MAX_COUNT)
        if rail is not None:
            counts[rail] = np.where(checked[rail, :6] < 0, mini45.ADC_MIN_COUNT,
                                    mini45.ADC_MAX_COUNT)
        in_range = np.abs(checked).max(axis=1) < _UNROUNDED_RAIL
        saturated = finite & (~in_range | (rail if rail is not None else False))
        volts = counts * mini45.ADC_LSB
        result[:6] += volts[finite].sum(axis=0)
        result[7] += saturated.sum()
        result[8] += count - finite.sum()
        result[_VOLTS] = volts[-1] if finite[-1] else np.nan


class _NoiseModel:
    """The seed-independent constants of the gauge offsets (FTSensorParams, in volts)."""

    def __init__(self, params, gauge_from_wrench):
        self.gauge_from_wrench = gauge_from_wrench
        self.initial_bias_std = np.array(params.initial_bias_std)
        self.noise_std = params.noise_std
        self.drift_volts_per_sample = (gauge_from_wrench @ np.array(params.drift_rate)
                                       * params.sample_period)
        self.slow_decay = np.exp(-params.sample_period / params.slow_noise_time_constant)
        self.slow_std_volts = gauge_from_wrench * np.array(params.slow_noise_std)
        self.inverse_lsb = 1.0 / mini45.ADC_LSB


class _Offsets:
    """The gauge offsets (bias + drift + noise) of one seed, sample by sample: a pure
    function of (seed, sample index), drawn in blocks of _NOISE_BLOCK samples as they are
    needed and remembered (a memo, kept per Context in FTSensor's cache entry)."""

    def __init__(self, noise, seed):
        self._noise, self._seed = noise, seed
        bias_rng = np.random.default_rng([seed, 0])
        self._bias_volts = noise.gauge_from_wrench @ (
            noise.initial_bias_std * bias_rng.standard_normal(6))
        # The slow noise starts from its stationary distribution; block b starts from
        # _slow_start[b] (the end of block b-1), so blocks chain without a restart.
        self._slow_start = {0: noise.slow_std_volts @ bias_rng.standard_normal(6)}
        self._block_index = -1
        self._block = None

    def rows(self, first_index, count):
        """The offsets of samples first_index.. first_index + count - 1, in ADC counts,
        each row followed by six zeros (the range columns)."""
        block, row = divmod(first_index, _NOISE_BLOCK)
        if row + count <= _NOISE_BLOCK:  # the common case: one block
            return self._of_block(block)[row:row + count]
        parts = []
        while count > 0:
            part = self._of_block(block)[row:row + count]
            parts.append(part)
            count -= len(part)
            block, row = block + 1, 0
        return np.vstack(parts)

    def _of_block(self, block):
        if block != self._block_index:
            self._block = self._draw(block)
            self._block_index = block
        return self._block

    def _draw(self, block):
        while block not in self._slow_start:  # chain the slow noise from the last known block
            self._draw(max(b for b in self._slow_start if b < block))
        noise = self._noise
        rng = np.random.default_rng([self._seed, 1, block])
        white = (rng.standard_normal((_NOISE_BLOCK, 6)) * noise.noise_std
                 ) @ noise.gauge_from_wrench.T
        innovations = (rng.standard_normal((_NOISE_BLOCK, 6))
                       * np.sqrt(1 - noise.slow_decay**2)) @ noise.slow_std_volts.T
        slow = _first_order_series(self._slow_start[block], noise.slow_decay, innovations)
        self._slow_start[block + 1] = slow[-1]
        sample_numbers = np.arange(block * _NOISE_BLOCK, (block + 1) * _NOISE_BLOCK) + 1.0
        volts = (self._bias_volts + np.outer(sample_numbers, noise.drift_volts_per_sample)
                 + white + slow)
        return np.hstack([volts * noise.inverse_lsb, np.zeros_like(volts)])


class _FaultWindow:
    """A SensorFaultParams as the sample numbers it covers, ``first <= n < end`` (sample n
    at n * period), and its spike wrench as an array."""

    __slots__ = ("kind", "first", "end", "wrench")

    def __init__(self, fault, period):
        # (a start on a sample's time, up to rounding, includes that sample)
        self.kind = fault.kind
        self.first = max(1, math.ceil(fault.start / period - 1e-6))
        self.end = math.ceil((fault.start + fault.duration) / period - 1e-6)
        self.wrench = np.asarray(fault.wrench, dtype=float)


def _fault_windows(faults, period):
    """The _FaultWindows of ``faults`` (None or a list of SensorFaultParams), checked."""
    if faults is None:
        return []
    if not isinstance(faults, (list, tuple)):
        raise TypeError(f"FTSensor.faults: expected a list of SensorFaultParams, "
                        f"got {type(faults).__name__}")
    return [_FaultWindow(validated(fault, SensorFaultParams, f"FTSensor.faults[{i}]"), period)
            for i, fault in enumerate(faults)]


def _first_order_series(start, decay, innovations):
    """Returns x_k = decay * x_(k-1) + innovations_k (k = 1..N, rows), from x_0 = start.

    Vectorised as x_k = decay^k (x_0 + sum_j decay^-j e_j), in chunks short enough that
    decay^-j stays below 1e6.
    """
    chunk = max(1, int(np.log(1e6) / -np.log(decay))) if decay < 1 else len(innovations)
    # (decay >= exp(-1): FTSensorParams keeps the time constant >= the sample period.)
    series = np.empty_like(innovations)
    value = np.asarray(start, dtype=float)
    for begin in range(0, len(innovations), chunk):
        part = innovations[begin:begin + chunk]
        powers = decay ** np.arange(1, len(part) + 1)[:, None]
        series[begin:begin + len(part)] = powers * (value + np.cumsum(part / powers, axis=0))
        value = series[begin + len(part) - 1]
    return series
