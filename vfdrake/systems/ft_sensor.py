"""The simulated ATI mini45: strain-gauge voltages from the plant's reaction force."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem

from vfdrake import mini45

# Samples per block of pre-drawn noise; block b is drawn from the seed sequence
# [seed, 1, b], so a sample's noise depends only on (seed, sample index).
_NOISE_BLOCK = 4096


class FTSensor(LeafSystem):
    """A six-axis F/T sensor (mini45) on a weld joint of a MultibodyPlant.

    The measured wrench is the wrench the tool exerts on the sensor: the negative of the
    plant's reaction force ``F_CJc_Jc`` at the weld (the force the parent side exerts on the
    child). S, the sensor's measuring frame, is the weld's child frame Jc. Each sample:

        v = C^-1 (w_S + bias0 + drift_rate * t + white + slow),  then a 16-bit ADC on +-10 V,

    with C the calibration matrix, ``bias0`` a seeded offset, ``white`` and ``slow`` (AR(1))
    seeded noise. Noise is a pure function of (seed, sample index), so equal seeds give
    equal runs. A sample is *saturated* when ``|w_S|`` exceeds the calibration range on any
    axis or a gauge is at the ADC's rail; *non-finite* when the reaction force is NaN/inf
    (its voltages are then NaN and it is left out of the sum).

    One Python event per sample (default 1538 Hz). The outputs are discrete state, so a
    downstream block can average all samples since its last tick without its own fast event.

    @system
    name: FTSensor
    input_ports:
    - reaction_forces
    output_ports:
    - voltages
    - ft_samples
    @endsystem

    Ports:
        reaction_forces (abstract, list of SpatialForce, one per joint, N*m and N): the
            plant's ``get_reaction_forces_output_port()``.
        voltages (6, V): the latest sample of the six gauges, ADC-quantised.
        ft_samples (9): cumulative counters since start: the sum of the finite samples'
            voltages (6, V), the number of samples taken, of saturated samples and of
            non-finite samples. A consumer takes differences between its ticks.
    """

    def __init__(self, sensor_weld, params=None, calibration=None):
        """
        Args:
            sensor_weld: the WeldJoint between sensor and tool (tool as child; its child
                frame is S).
            params: FTSensorParams; defaults to the mini45 figures of the sheet.
            calibration: 6x6 calibration matrix C, wrench = C @ voltages; defaults to
                ``mini45.CALIBRATION``.
        """
        super().__init__()
        if not (hasattr(sensor_weld, "type_name") and sensor_weld.type_name() == "weld"):
            raise TypeError(f"sensor_weld must be a pydrake WeldJoint, got {sensor_weld!r}")
        params = params if params is not None else mini45.FTSensorParams()
        params.validate()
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
        self._drift_volts = self._gauge_from_wrench @ np.array(params.drift_rate)
        self._slow_decay = np.exp(-params.sample_period / params.slow_noise_time_constant)
        self._slow_std_volts = self._gauge_from_wrench * np.array(params.slow_noise_std)
        self._noise_block_index = -1
        self._white_block = self._slow_block = None

        self._reaction = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._voltages = self.DeclareDiscreteState(6)
        self._samples = self.DeclareDiscreteState(9)
        # The slow noise starts from its stationary distribution.
        self._slow = self.DeclareDiscreteState(
            self._slow_std_volts @ bias_rng.standard_normal(6))
        self.DeclareStateOutputPort("voltages", self._voltages)
        self.DeclareStateOutputPort("ft_samples", self._samples)
        # First sample one period in: a discrete plant's sampled reaction forces are zero
        # until its first step.
        self.DeclarePeriodicDiscreteUpdateEvent(
            params.sample_period, params.sample_period, self._sample)

    def _noise(self, sample_index):
        """Returns (white, slow innovation) gauge-noise voltages of one sample."""
        block, row = divmod(sample_index, _NOISE_BLOCK)
        if block != self._noise_block_index:
            rng = np.random.default_rng([self._params.seed, 1, block])
            gauge_T = self._gauge_from_wrench.T
            self._white_block = (rng.standard_normal((_NOISE_BLOCK, 6))
                                 * self._params.noise_std) @ gauge_T
            innovation_scale = np.sqrt(1.0 - self._slow_decay**2)
            self._slow_block = (rng.standard_normal((_NOISE_BLOCK, 6))
                                * innovation_scale) @ self._slow_std_volts.T
            self._noise_block_index = block
        return self._white_block[row], self._slow_block[row]

    def _sample(self, context, discrete_state):
        samples = discrete_state.get_mutable_vector(self._samples).get_mutable_value()
        slow = discrete_state.get_mutable_vector(self._slow).get_mutable_value()
        wrench = -self._reaction.Eval(context)[self._joint_index].get_coeffs()
        white, slow_innovation = self._noise(int(samples[6]))
        slow[:] = self._slow_decay * slow + slow_innovation
        samples[6] += 1.0
        if not np.all(np.isfinite(wrench)):
            samples[8] += 1.0
            discrete_state.get_mutable_vector(self._voltages).SetFromVector(np.full(6, np.nan))
            return
        volts = (self._gauge_from_wrench @ wrench + self._bias_volts
                 + self._drift_volts * context.get_time() + white + slow)
        counts = np.clip(np.rint(volts / mini45.ADC_LSB), mini45.ADC_MIN_COUNT,
                         mini45.ADC_MAX_COUNT)
        if (np.any(np.abs(wrench) > self._range) or counts.max() >= mini45.ADC_MAX_COUNT
                or counts.min() <= mini45.ADC_MIN_COUNT):
            samples[7] += 1.0
        volts = counts * mini45.ADC_LSB
        samples[:6] += volts
        discrete_state.get_mutable_vector(self._voltages).SetFromVector(volts)
