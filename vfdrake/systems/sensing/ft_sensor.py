"""The simulated ATI mini45: strain-gauge voltages from the plant's reaction force."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem

from vfdrake.config import FTSensorParams, validated
from vfdrake.config.faults import SensorFaultParams
from vfdrake.robots import mini45

# Samples per block of pre-drawn offsets (bias + drift + noise); block b's white noise and
# slow-noise innovations come from the seed sequence [seed, 1, b], so a sample's offset
# depends only on (seed, sample index).
_NOISE_BLOCK = 4096
_RAIL = min(-mini45.ADC_MIN_COUNT, mini45.ADC_MAX_COUNT)
# Unrounded counts below this stay below the rail after rounding to the nearest count.
_UNROUNDED_RAIL = _RAIL - 0.5
_NAN_WRENCH = np.full(6, np.nan)


class FTSensor(LeafSystem):
    """A six-axis F/T sensor (mini45) on a weld joint of a MultibodyPlant.

    The measured wrench is the wrench the tool exerts on the sensor: the negative of the
    plant's reaction force ``F_CJc_Jc`` at the weld (the force the parent side exerts on the
    child). S, the sensor's measuring frame, is the weld's child frame Jc. Each sample:

        v = C^-1 (w_S + bias0 + drift_rate * t + white + slow),  then a 16-bit ADC on +-10 V,

    with C the calibration matrix, ``bias0`` a seeded offset, ``t`` the sample's time
    (sample index x period, from the first sample at one period), ``white`` and ``slow``
    (AR(1)) seeded noise. All of it is a pure function of (seed, sample index), drawn in
    blocks ahead of use, so equal seeds give equal runs. A sample is *saturated* when ``|w_S|``
    exceeds the calibration range on any axis or a gauge is at the ADC's rail; *non-finite*
    when the reaction force is NaN/inf (its voltages are then NaN and it is left out of the
    sum).

    ``faults`` (SensorFaultParams) inject NaN, saturated, frozen or spiking samples at given
    times, for rehearsing a fault: see :class:`vfdrake.config.faults.SensorFaultParams`. A
    sample's time is its sample number x period; after a freeze the noise sequence resumes
    where it stopped (the sample index counts samples taken).

    One Python event per sample (default 1538 Hz). The outputs are discrete state, so a
    downstream block can average all samples since its last tick without its own fast event.

    .. pydrake_system::

        name: FTSensor
        input_ports:
        - reaction_forces
        output_ports:
        - voltages
        - ft_samples

    Ports:
        reaction_forces (abstract, list of SpatialForce, one per joint, N*m and N): the
            plant's ``get_reaction_forces_output_port()``.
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
        self._gauge_from_wrench = np.linalg.solve(calibration, np.eye(6))
        self._range = np.array(params.calibration_range)
        bias_rng = np.random.default_rng([params.seed, 0])
        self._bias_volts = self._gauge_from_wrench @ (
            np.array(params.initial_bias_std) * bias_rng.standard_normal(6))
        self._drift_volts_per_sample = (self._gauge_from_wrench @ np.array(params.drift_rate)
                                        * params.sample_period)
        self._slow_decay = np.exp(-params.sample_period / params.slow_noise_time_constant)
        self._slow_std_volts = self._gauge_from_wrench * np.array(params.slow_noise_std)
        # The slow noise starts from its stationary distribution; block b starts from
        # _slow_start[b] (the end of block b-1), so blocks chain without a restart.
        self._slow_start = {0: self._slow_std_volts @ bias_rng.standard_normal(6)}
        self._offset_block_index = -1
        self._offset_block = None
        self._inverse_lsb = 1.0 / mini45.ADC_LSB
        # One matrix-vector product per sample gives both the gauge counts (rows 0-5, minus
        # the offsets) and the wrench in units of the calibration range (rows 6-11, scaled to
        # the counts' rail), so that one reduction tests the rail and the range together.
        self._checked_from_wrench = np.vstack([
            self._gauge_from_wrench * self._inverse_lsb,
            np.diag(-_UNROUNDED_RAIL / self._range)])

        self._fault_windows = _fault_windows(faults, params.sample_period)

        self._reaction = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._voltages = self.DeclareDiscreteState(6)
        self._samples = self.DeclareDiscreteState(9)
        self.DeclareStateOutputPort("voltages", self._voltages)
        self.DeclareStateOutputPort("ft_samples", self._samples)
        # First sample one period in: a discrete plant's sampled reaction forces are zero
        # until its first step.
        # Without faults the event is the plain sample: no schedule check on the hot path.
        self.DeclarePeriodicDiscreteUpdateEvent(
            params.sample_period, params.sample_period,
            self._sample_with_faults if self._fault_windows else self._sample)

    def _offsets(self, sample_index):
        """Returns the gauge offset (bias + drift + noise) of one sample, in ADC counts,
        followed by six zeros (the range rows of ``_checked_from_wrench``)."""
        block, row = divmod(sample_index, _NOISE_BLOCK)
        if block != self._offset_block_index:
            self._offset_block = self._draw_offset_block(block)
            self._offset_block_index = block
        return self._offset_block[row]

    def _draw_offset_block(self, block):
        while block not in self._slow_start:  # chain the slow noise from the last known block
            self._draw_offset_block(max(b for b in self._slow_start if b < block))
        rng = np.random.default_rng([self._params.seed, 1, block])
        white = (rng.standard_normal((_NOISE_BLOCK, 6)) * self._params.noise_std
                 ) @ self._gauge_from_wrench.T
        innovations = (rng.standard_normal((_NOISE_BLOCK, 6)) * np.sqrt(1 - self._slow_decay**2)
                       ) @ self._slow_std_volts.T
        slow = _first_order_series(self._slow_start[block], self._slow_decay, innovations)
        self._slow_start[block + 1] = slow[-1]
        sample_numbers = np.arange(block * _NOISE_BLOCK, (block + 1) * _NOISE_BLOCK) + 1.0
        volts = (self._bias_volts + np.outer(sample_numbers, self._drift_volts_per_sample)
                 + white + slow)
        return np.hstack([volts * self._inverse_lsb, np.zeros_like(volts)])

    def _sample(self, context, discrete_state):
        # The hot path, one call per sample: kept to a dozen numpy calls.
        self._measure(discrete_state,
                      self._reaction.Eval(context)[self._joint_index].get_coeffs())

    def _sample_with_faults(self, context, discrete_state):
        number = round(context.get_time() / self._params.sample_period)  # the first is 1
        active = [window for window in self._fault_windows
                  if window.first <= number < window.end]
        if not active:
            return self._sample(context, discrete_state)
        kinds = {window.kind for window in active}
        if "freeze" in kinds:
            return  # no sample: counters and outputs keep their values
        if "nan" in kinds:  # measured as a non-finite reaction force is
            return self._measure(discrete_state, _NAN_WRENCH)
        wrench = self._reaction.Eval(context)[self._joint_index].get_coeffs()
        for window in active:
            if window.kind == "spike":  # the reaction is minus the measured wrench
                wrench = wrench - window.wrench
        self._measure(discrete_state, wrench, saturate="saturation" in kinds)

    def _measure(self, discrete_state, wrench, saturate=False):
        """Takes one sample of the reaction force ``wrench`` (the sensor on the tool, [tau; f]
        at S in S); ``saturate`` puts every gauge at the ADC's rail on its own side."""
        samples = discrete_state.get_mutable_value(self._samples)
        index = int(samples[6])
        samples[6] = index + 1.0
        # -wrench: the tool on the sensor is minus the sensor on the tool.
        checked = self._offsets(index) - self._checked_from_wrench @ wrench
        if saturate and np.all(np.isfinite(checked)):
            samples[7] += 1.0
            volts = np.where(checked[:6] < 0, mini45.ADC_MIN_COUNT,
                             mini45.ADC_MAX_COUNT) * mini45.ADC_LSB
        elif np.abs(checked).max() < _UNROUNDED_RAIL:  # NaN fails this test too
            volts = np.rint(checked[:6]) * mini45.ADC_LSB
        elif not np.all(np.isfinite(wrench)):
            samples[8] += 1.0
            discrete_state.set_value(self._voltages, np.full(6, np.nan))
            return
        else:
            samples[7] += 1.0
            volts = np.clip(np.rint(checked[:6]), mini45.ADC_MIN_COUNT,
                            mini45.ADC_MAX_COUNT) * mini45.ADC_LSB
        samples[:6] += volts
        discrete_state.set_value(self._voltages, volts)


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
