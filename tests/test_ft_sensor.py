"""FTSensor: the simulated mini45 on a small plant of the test's own.

Bounds asserted: without noise, C @ voltages equals the tool-on-sensor wrench within the
ADC's quantisation (|C| * LSB / 2 per axis, < 0.02 N, < 0.5 mN*m); white-noise sigma within
10 % of the configured figure over 4096 samples; drift within quantisation of rate * t
(t = sample index x period).
"""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    RevoluteJoint,
    SpatialInertia,
    WeldJoint,
)

from vfdrake.config import FTSensorParams
from vfdrake.config.checked import deferred_validation
from vfdrake.config.faults import SensorFaultParams
from vfdrake.robots import mini45
from vfdrake.systems.sensing.ft_sensor import FTSensor

PERIOD = 1.0 / 1538.0  # FTSensorParams default
QUANTISATION = np.abs(mini45.CALIBRATION).sum(axis=1) * mini45.ADC_LSB / 2
QUIET = dict(noise_std=[0.0] * 6, slow_noise_std=[0.0] * 6, initial_bias_std=[0.0] * 6,
             drift_rate=[0.0] * 6)
TOOL_MASS, P_SSCM, P_SC = 0.45, [0.0, 0.0, 0.07], [0.01, -0.02, 0.12]


def make_test_plant(time_step=1.0 / 1538.0):
    """A 2-DOF arm (yaw, pitch), a sensor body and a 0.45 kg tool with a TCP.

    Returns (plant, sensor_weld, S = tool body frame, C = tcp frame, tool body).
    """
    plant = MultibodyPlant(time_step)
    link_inertia = SpatialInertia.SolidCylinderWithMass(1.0, 0.03, 0.2, [0, 0, 1])
    link1 = plant.AddRigidBody("link1", link_inertia)
    link2 = plant.AddRigidBody("link2", link_inertia)
    sensor = plant.AddRigidBody("sensor", SpatialInertia.SolidCylinderWithMass(
        mini45.MASS, 0.0225, 0.0157, [0, 0, 1]))
    tool = plant.AddRigidBody("tool", SpatialInertia.SolidSphereWithMass(
        TOOL_MASS, 0.02).Shift(-np.array(P_SSCM)))
    plant.AddJoint(RevoluteJoint("yaw", plant.world_frame(), link1.body_frame(), [0, 0, 1]))
    plant.AddJoint(RevoluteJoint("pitch", link1.body_frame(), link2.body_frame(), [0, 1, 0]))
    plant.AddJoint(WeldJoint("flange_to_sensor", link2.body_frame(), sensor.body_frame(),
                             RigidTransform([0, 0, 0.2])))
    weld = plant.AddJoint(WeldJoint("sensor_to_tool", sensor.body_frame(), tool.body_frame(),
                                    RigidTransform([0, 0, 0.0157])))
    tcp = plant.AddFrame(FixedOffsetFrame("tcp", tool.body_frame(), RigidTransform(P_SC)))
    plant.Finalize()
    return plant, weld, tool.body_frame(), tcp, tool


class SensorBench:
    """An FTSensor with a fixed tool-on-sensor wrench, ticked by hand."""

    def __init__(self, faults=None, **params):
        _, weld, _, _, _ = make_test_plant()
        self.weld_index = int(weld.index())
        self.sensor = FTSensor(weld, FTSensorParams(**params), faults=faults)
        self.context = self.sensor.CreateDefaultContext()
        self.push(np.zeros(6))

    def push(self, wrench_on_sensor):
        """Sets the wrench the tool exerts on the sensor, [tau; f] at S in S."""
        forces = [SpatialForce.Zero()] * (self.weld_index + 1)
        forces[self.weld_index] = SpatialForce(-np.asarray(wrench_on_sensor, dtype=float))
        self.sensor.GetInputPort("reaction_forces").FixValue(self.context,
                                                             AbstractValue.Make(forces))

    def tick(self, count=1, samples_per_event=1):
        """``count`` events, ``samples_per_event`` sample periods apart."""
        for _ in range(count):
            self.context.SetTime(self.context.get_time() + samples_per_event * PERIOD)
            values = self.sensor.EvalUniquePeriodicDiscreteUpdate(self.context)
            self.context.SetDiscreteState(values)
        return self.volts()

    def volts(self):
        return self.sensor.GetOutputPort("voltages").Eval(self.context).copy()

    def samples(self):
        return self.sensor.GetOutputPort("ft_samples").Eval(self.context).copy()


def test_ports():
    sensor = SensorBench().sensor
    assert [sensor.get_input_port(i).get_name() for i in range(sensor.num_input_ports())] == [
        "reaction_forces", "seed"]
    assert sensor.GetOutputPort("voltages").size() == 6
    assert sensor.GetOutputPort("ft_samples").size() == 9


@pytest.mark.parametrize("wrench", [
    [0.0, 0.0, 0.0, 0.0, 0.0, -4.4],
    [0.3, -0.2, 0.1, 12.0, -7.0, 25.0],
    [-4.0, 3.0, 2.0, -100.0, 120.0, -250.0],
])
def test_noiseless_voltages_give_back_the_wrench_within_quantisation(wrench):
    bench = SensorBench(**QUIET)
    bench.push(wrench)
    volts = bench.tick()
    assert np.all(np.abs(volts) < mini45.ADC_FULL_SCALE)
    np.testing.assert_array_less(np.abs(mini45.wrench_from_voltages(volts) - wrench),
                                 QUANTISATION + 1e-12)
    samples = bench.samples()
    np.testing.assert_allclose(samples[:6], volts)
    np.testing.assert_array_equal(samples[6:], [1, 0, 0])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_torque_offsets_land_on_their_own_axes(axis):
    """Regression for a peer that wrote the y and z torque offsets both into x."""
    bias_std = [0.0] * 6
    bias_std[axis] = 0.05
    bench = SensorBench(**{**QUIET, "initial_bias_std": bias_std})
    measured = mini45.wrench_from_voltages(bench.tick())
    others = np.delete(np.arange(6), axis)
    assert abs(measured[axis]) > 10 * QUANTISATION[axis]
    np.testing.assert_array_less(np.abs(measured[others]), QUANTISATION[others] + 1e-12)


def test_equal_seeds_repeat_exactly_and_different_seeds_differ():
    runs = [SensorBench(seed=seed).tick(50) for seed in (3, 3, 4)]
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_white_noise_sigma_matches_the_datasheet():
    bench = SensorBench(**{**QUIET, "noise_std": mini45.NOISE_STD})
    measured = np.array([mini45.wrench_from_voltages(bench.tick()) for _ in range(4096)])
    np.testing.assert_allclose(measured.std(axis=0), mini45.NOISE_STD, rtol=0.1)


def test_slow_noise_survives_averaging():
    bench = SensorBench(**{**QUIET, "slow_noise_std": mini45.SLOW_NOISE_STD})
    means = [mini45.wrench_from_voltages(np.mean([bench.tick() for _ in range(154)], axis=0))
             for _ in range(60)]  # 60 means of 0.1 s
    fz_spread = np.std(np.array(means)[:, 5])
    assert 0.3 * mini45.SLOW_NOISE_STD[5] < fz_spread < 2.0 * mini45.SLOW_NOISE_STD[5]


def test_bias_drifts_at_the_configured_rate():
    rate = [0.0, 0.0, 1e-4, 0.0, 0.0, 0.2 / 60]
    bench = SensorBench(**{**QUIET, "drift_rate": rate})
    samples = bench.context.get_mutable_discrete_state(0).get_mutable_value()
    samples[6] = round(600.0 / PERIOD) - 1  # the next sample is the one at t = 600 s
    measured = mini45.wrench_from_voltages(bench.tick())
    np.testing.assert_array_less(np.abs(measured - np.array(rate) * 600.0),
                                 QUANTISATION + 1e-9)
    assert measured[5] == pytest.approx(2.0, abs=QUANTISATION[5])


def test_overload_and_adc_rail_count_as_saturated():
    bench = SensorBench(**QUIET)
    bench.push([0, 0, 0, 0, 0, 300.0])  # beyond the 290 N Fz range, gauges not yet at rail
    bench.tick()
    assert bench.samples()[7] == 1
    bench.push([0, 0, 0, 0, 0, 2000.0])  # gauges at the ADC rail
    volts = bench.tick()
    assert bench.samples()[7] == 2
    assert np.abs(volts).max() == pytest.approx(mini45.ADC_FULL_SCALE, abs=2 * mini45.ADC_LSB)


def test_non_finite_reaction_gives_nan_voltages_outside_the_sum():
    bench = SensorBench(**QUIET)
    bench.push([0, 0, 0, 0, 0, 10.0])
    bench.tick()
    before = bench.samples()
    bench.push([0, 0, 0, np.nan, 0, 10.0])
    assert np.all(np.isnan(bench.tick()))
    after = bench.samples()
    np.testing.assert_array_equal(after[:6], before[:6])
    np.testing.assert_array_equal(after[6:], [2, 0, 1])


def test_bad_arguments_are_named():
    plant, _, _, _, _ = make_test_plant()
    with pytest.raises(TypeError, match="sensor_weld"):
        FTSensor(plant.GetJointByName("yaw"))
    _, weld, _, _, _ = make_test_plant()
    with pytest.raises(ValueError, match="calibration"):
        FTSensor(weld, calibration=np.eye(5))
    with pytest.raises(ValueError, match="seed"):
        FTSensorParams(seed=-1)


def test_a_sample_depends_only_on_seed_and_index_across_noise_blocks():
    from_start = SensorBench()
    from_start.tick(4100)  # past the first 4096-sample block
    jumped = SensorBench()
    jumped.context.get_mutable_discrete_state(0).get_mutable_value()[6] = 4099
    np.testing.assert_array_equal(jumped.tick(), from_start.volts())


# --- Scheduled faults: sample n is at n * PERIOD; a fault covers [start, start + duration) ---

def samples_3_and_4(kind, **kwargs):
    """A fault on samples 3 and 4 (start on sample 3's time, end on sample 5's: excluded)."""
    return [SensorFaultParams(kind=kind, start=3 * PERIOD, duration=2 * PERIOD, **kwargs)]


def run_samples(bench, count=6):
    """(voltages, ft_samples) after each of ``count`` samples."""
    history = [(bench.tick(), bench.samples()) for _ in range(count)]
    return [volts for volts, _ in history], [samples for _, samples in history]


def test_scheduled_nan_samples_are_counted_non_finite_and_left_out_of_the_sum():
    clean = run_samples(SensorBench())
    volts, samples = run_samples(SensorBench(faults=samples_3_and_4("nan")))
    assert all(np.isnan(volts[i]).all() for i in (2, 3))
    np.testing.assert_array_equal([s[6:] for s in samples],
                                  [[1, 0, 0], [2, 0, 0], [3, 0, 1], [4, 0, 2], [5, 0, 2],
                                   [6, 0, 2]])
    np.testing.assert_array_equal(samples[3][:6], clean[1][1][:6])  # the sum skips them
    np.testing.assert_array_equal(volts[4], clean[0][4])  # then the same samples again


def test_scheduled_saturation_puts_the_gauges_at_the_rail_and_counts_it():
    bench = SensorBench(faults=samples_3_and_4("saturation"), **QUIET)
    bench.push([0.0, 0.0, 0.0, 2.0, -3.0, 10.0])
    volts, samples = run_samples(bench)
    rail = mini45.ADC_LSB * np.array([mini45.ADC_MIN_COUNT, mini45.ADC_MAX_COUNT])
    for i in (2, 3):
        assert set(volts[i]) <= set(rail) and np.abs(volts[i]).max() >= mini45.ADC_FULL_SCALE - 1e-3
    np.testing.assert_array_equal([s[7] for s in samples], [0, 0, 1, 2, 2, 2])
    np.testing.assert_array_equal([s[6] for s in samples], [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(volts[4], volts[0])  # a steady push: back to the reading


def test_scheduled_freeze_stops_the_sample_counter_and_the_outputs():
    clean = run_samples(SensorBench())
    volts, samples = run_samples(SensorBench(faults=samples_3_and_4("freeze")))
    np.testing.assert_array_equal([s[6] for s in samples], [1, 2, 2, 2, 3, 4])
    np.testing.assert_array_equal(samples[3], samples[1])  # nothing taken, nothing summed
    np.testing.assert_array_equal(volts[3], volts[1])  # the last sample is held
    np.testing.assert_array_equal(volts[4], clean[0][2])  # the noise resumes where it stopped


def test_scheduled_spike_adds_its_wrench_to_the_measured_one():
    spike = [0.2, 0.0, -0.1, 0.0, 40.0, -25.0]
    bench = SensorBench(faults=samples_3_and_4("spike", wrench=spike), **QUIET)
    push = np.array([0.0, 0.1, 0.0, 5.0, 0.0, 12.0])
    bench.push(push)
    volts, samples = run_samples(bench)
    for i, expected in enumerate([push, push, push + spike, push + spike, push, push]):
        np.testing.assert_array_less(np.abs(mini45.wrench_from_voltages(volts[i]) - expected),
                                     QUANTISATION + 1e-12)
    np.testing.assert_array_equal(samples[-1][6:], [6, 0, 0])


def test_a_large_spike_saturates():
    faults = samples_3_and_4("spike", wrench=[0, 0, 0, 0, 0, 400.0])  # beyond Fz's 290 N
    _, samples = run_samples(SensorBench(faults=faults, **QUIET))
    np.testing.assert_array_equal([s[7] for s in samples], [0, 0, 1, 2, 2, 2])


def test_outside_the_fault_windows_a_sensor_with_faults_is_bit_identical():
    clean, faulty = SensorBench(seed=5), SensorBench(seed=5, faults=[SensorFaultParams(
        kind="nan", start=1.0, duration=0.1)])
    np.testing.assert_array_equal(faulty.tick(200), clean.tick(200))
    np.testing.assert_array_equal(faulty.samples(), clean.samples())


def test_overlapping_faults_freeze_wins_then_nan():
    faults = samples_3_and_4("spike", wrench=[0, 0, 0, 0, 0, 5.0]) + samples_3_and_4("nan")
    _, samples = run_samples(SensorBench(faults=faults))
    np.testing.assert_array_equal(samples[3][6:], [4, 0, 2])
    faults += samples_3_and_4("freeze")
    _, samples = run_samples(SensorBench(faults=faults))
    np.testing.assert_array_equal(samples[3][6:], [2, 0, 0])


def test_bad_faults_are_named():
    _, weld, _, _, _ = make_test_plant()
    with pytest.raises(TypeError, match="FTSensor.faults: expected a list"):
        FTSensor(weld, faults=SensorFaultParams())
    fault = SensorFaultParams()
    with deferred_validation():
        fault.kind = "glitch"  # changed after construction, unchecked
    with pytest.raises(ValueError, match=r"FTSensor.faults\[0\].kind: expected one of"):
        FTSensor(weld, faults=[fault])
    with pytest.raises(ValueError, match="SensorFaultParams.duration: expected "):
        SensorFaultParams(duration=0.0)


# --- Many samples per event (the default: 1538 Hz samples, one event at 200 Hz) ---

def ramp(n):
    """A wrench on the sensor rising linearly with the sample number n from the end of the
    first 8-sample window (held before it, as the first window reads it)."""
    return np.array([0.01, -0.02, 0.005, 1.0, -2.0, 3.0]) + 0.05 * max(n, 8)


def run_ramp(samples_per_event, events, **params):
    bench = SensorBench(**params)
    history = []
    for k in range(1, events + 1):
        bench.push(ramp(k * samples_per_event))
        bench.tick(samples_per_event=samples_per_event)
        history.append(bench.samples())
    return bench, history


@pytest.mark.parametrize("faults", [None, samples_3_and_4("nan"), samples_3_and_4("freeze"),
                                    samples_3_and_4("saturation"),
                                    samples_3_and_4("spike", wrench=[0, 0, 0, 0, 5.0, 0])])
def test_a_window_of_samples_equals_the_samples_taken_one_by_one(faults):
    """A force linear in time is what the window's interpolation assumes: then every sample
    of the window equals the one a 1538 Hz event would have taken (sums within rounding)."""
    one_by_one, singles = run_ramp(1, 40, seed=7, faults=faults)
    windowed, windows = run_ramp(8, 5, seed=7, faults=faults)
    np.testing.assert_array_equal(windows[-1][6:], singles[-1][6:])
    np.testing.assert_allclose(windows[-1][:6], singles[-1][:6], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(windowed.volts(), one_by_one.volts())
    for k, window in enumerate(windows):  # the same at every event in between
        np.testing.assert_array_equal(window[6:], singles[8 * k + 7][6:])


def test_the_first_window_holds_the_force_it_reads():
    """No earlier force to interpolate from: all of the first window's samples read it."""
    bench = SensorBench(**QUIET)
    bench.push([0.0, 0.0, 0.0, 0.0, 0.0, 20.0])
    bench.tick(samples_per_event=8)
    mean = bench.samples()[:6] / bench.samples()[6]
    assert bench.samples()[6] == 8
    assert mini45.wrench_from_voltages(mean)[5] == pytest.approx(20.0, abs=QUANTISATION[5])


def test_the_outputs_between_events_count_the_samples_up_to_now():
    bench = SensorBench(**QUIET)
    bench.tick(samples_per_event=8)
    bench.context.SetTime(bench.context.get_time() + 3.5 * PERIOD)
    assert bench.samples()[6] == 11  # 8 summed at the event, 3 more read on demand
    assert np.isfinite(bench.volts()).all()


def test_update_period_is_checked():
    with pytest.raises(ValueError, match="update_period: expected a period >= sample_period"):
        FTSensorParams(update_period=PERIOD / 2)


def test_a_long_read_between_events_spans_noise_blocks():
    """Outputs read long after the last event (here 9000 samples, three 4096-sample noise
    blocks) still give every sample its own offset."""
    push = [0.05, 0.0, -0.02, 3.0, 1.0, -8.0]
    one_by_one, windowed = SensorBench(seed=2), SensorBench(seed=2)
    for bench in (one_by_one, windowed):
        bench.push(push)
    one_by_one.tick(9000)
    windowed.context.SetTime(9000 * PERIOD)
    np.testing.assert_array_equal(windowed.samples()[6:], one_by_one.samples()[6:])
    np.testing.assert_allclose(windowed.samples()[:6], one_by_one.samples()[:6], rtol=1e-12)
    np.testing.assert_array_equal(windowed.volts(), one_by_one.volts())
