"""SimulatedSurgeon and the hand's motion/noise models (vfdrake.sim.hand_motion)."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity

from vfdrake.config import HandParams, MotionParams
from vfdrake.core.spatial import rotation_vector
from vfdrake.sim.hand_motion import BandLimitedNoise, VoluntaryMotion, back_and_forth
from vfdrake.sim.surgeon import SimulatedSurgeon

QUIET_HAND = HandParams(tremor_force_rms=0.0, tremor_torque_rms=0.0, off_axis_force_rms=0.0,
                        wrist_torque_rms=0.0, grasp_time=0.0)
P_BG = np.array([0.0, 0.0, 0.07])
HOLD = MotionParams("hold")


def make_surgeon(X_WB, V_WB=None, motion=None, config=QUIET_HAND, seed=0):
    """A surgeon grasping body 1 (body 0 is the world) at P_BG, its inputs fixed."""
    X_WG0 = RigidTransform(X_WB.rotation(), X_WB @ P_BG)
    motion = motion or VoluntaryMotion(HOLD, X_WG0)
    surgeon = SimulatedSurgeon(1, P_BG, motion, config, seed=seed)
    context = surgeon.CreateDefaultContext()
    surgeon.GetInputPort("body_poses").FixValue(context, [RigidTransform(), X_WB])
    V_WB = V_WB or SpatialVelocity.Zero()
    surgeon.GetInputPort("body_spatial_velocities").FixValue(
        context, [SpatialVelocity.Zero(), V_WB])
    return surgeon, context


def settle(surgeon, context, steps=400):
    """Runs the surgeon's periodic update ``steps`` times at fixed inputs."""
    for _ in range(steps):
        state = surgeon.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(state)
        context.SetTime(context.get_time() + QUIET_HAND.period)
    return surgeon.GetOutputPort("F_H_W").Eval(context)


def test_spring_pulls_grasp_point_toward_hand_target():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    motion = VoluntaryMotion(HOLD, RigidTransform([0.51, -0.02, 0.57]))
    surgeon, context = make_surgeon(X_WB, motion=motion)
    F = settle(surgeon, context)
    # Target minus grasp point: [0.01, -0.02, 0] m.
    np.testing.assert_allclose(F, [0, 0, 0, 3.0, -6.0, 0.0], atol=1e-6)


def test_hand_mass_lags_the_force_with_time_constant_mass_over_damping():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    motion = VoluntaryMotion(HOLD, RigidTransform([0.51, 0.0, 0.57]))
    surgeon, context = make_surgeon(X_WB, motion=motion)
    steps = 12
    elapsed = steps * QUIET_HAND.period
    F = settle(surgeon, context, steps=steps)
    tau = QUIET_HAND.mass / QUIET_HAND.damping  # 50 ms
    assert F[3] == pytest.approx(3.0 * (1.0 - np.exp(-elapsed / tau)), rel=1e-9)


def test_wrist_spring_turns_the_handle_toward_the_target_orientation():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    R_WH = RotationMatrix.MakeZRotation(0.1)
    motion = VoluntaryMotion(HOLD, RigidTransform(R_WH, X_WB @ P_BG))
    surgeon, context = make_surgeon(X_WB, motion=motion)
    F = settle(surgeon, context)
    np.testing.assert_allclose(F, [0, 0, 0.1 * QUIET_HAND.rotational_stiffness, 0, 0, 0],
                               atol=1e-6)


def test_damper_resists_the_grasp_point_velocity_including_rotation():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    V_WB = SpatialVelocity(w=[0.0, 1.0, 0.0], v=[0.0, 0.0, 0.1])
    surgeon, context = make_surgeon(X_WB, V_WB)
    F = settle(surgeon, context)
    # v_WG = v_WB + w x p_BG = [0.07, 0, 0.1].
    np.testing.assert_allclose(F, [0, -QUIET_HAND.rotational_damping, 0,
                                   -20.0 * 0.07, 0.0, -20.0 * 0.1], atol=1e-6)


def test_a_connected_live_target_replaces_the_motion():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    motion = VoluntaryMotion(HOLD, RigidTransform([0.51, -0.02, 0.57]))  # ignored
    surgeon, context = make_surgeon(X_WB, motion=motion)
    R_WH = RotationMatrix.MakeZRotation(0.1)
    surgeon.GetInputPort("X_WH").FixValue(context, RigidTransform(R_WH, [0.5, 0.01, 0.57]))
    F = settle(surgeon, context)  # V_WH unconnected: zero
    np.testing.assert_allclose(F, [0, 0, 0.1 * QUIET_HAND.rotational_stiffness, 0, 3.0, 0],
                               atol=1e-6)
    surgeon.GetInputPort("V_WH").FixValue(context, [0, 0, 0, 0.0, 0.0, 0.1])
    F = settle(surgeon, context)
    assert F[5] == pytest.approx(QUIET_HAND.damping * 0.1, rel=1e-6)


def test_applied_spatial_force_matches_logged_wrench():
    X_WB = RigidTransform(RollPitchYaw(0.3, -0.2, 0.1), [0.5, 0.1, 0.4])
    surgeon, context = make_surgeon(X_WB, config=HandParams(grasp_time=0.0), seed=3)
    F = settle(surgeon, context, steps=50)
    (force,) = surgeon.GetOutputPort("applied_spatial_force").Eval(context)
    assert int(force.body_index) == 1
    np.testing.assert_array_equal(force.p_BoBq_B, P_BG)
    np.testing.assert_allclose(force.F_Bq_W.get_coeffs(), F)
    assert np.linalg.norm(F) > 0.0


def test_no_wrench_before_the_grasp():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    motion = VoluntaryMotion(HOLD, RigidTransform([0.51, 0.0, 0.57]))
    surgeon, context = make_surgeon(X_WB, motion=motion, config=HandParams(grasp_time=0.5))
    np.testing.assert_array_equal(settle(surgeon, context, steps=100), 0.0)  # 0.4 s
    assert np.linalg.norm(settle(surgeon, context, steps=50)) > 1.0


def test_same_seed_repeats_and_other_seed_differs():
    X_WB = RigidTransform([0.5, 0.0, 0.5])
    runs = [settle(*make_surgeon(X_WB, config=HandParams(grasp_time=0.0), seed=s), steps=100)
            for s in (7, 7, 8)]
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_tremor_is_band_limited_with_the_requested_rms():
    noise = BandLimitedNoise(0.2, [8.0, 12.0], 3, np.random.default_rng(0))
    t = np.arange(0.0, 20.0, 1e-3)
    signal = np.array([noise(ti) for ti in t])
    np.testing.assert_allclose(np.sqrt(np.mean(signal**2, axis=0)), 0.2, rtol=0.15)
    power = np.abs(np.fft.rfft(signal, axis=0)) ** 2
    freq = np.fft.rfftfreq(len(t), 1e-3)
    in_band = (freq >= 7.9) & (freq <= 12.1)
    assert power[in_band].sum() / power.sum() > 0.95


def test_sum_of_noises_is_their_pointwise_sum():
    a = BandLimitedNoise(0.2, [8.0, 12.0], 6, np.random.default_rng(1))
    b = BandLimitedNoise([0.1] * 3 + [0.5] * 3, [0.05, 0.5], 6, np.random.default_rng(2))
    for t in (0.0, 0.37, 5.1):
        np.testing.assert_allclose((a + b)(t), a(t) + b(t), atol=1e-12)


def test_linear_motion_goes_out_and_back_along_the_axis():
    X_WH0 = RigidTransform([0.6, 0.0, 0.5])
    linear = MotionParams("linear", axis=[0, 2, 0], amplitude=0.1, period=4.0)
    motion = VoluntaryMotion(linear, X_WH0)
    R_half, p_half, V_half = motion.pose_and_twist(2.0)
    np.testing.assert_allclose(p_half, [0.6, 0.1, 0.5], atol=1e-12)
    np.testing.assert_allclose(R_half, np.eye(3))
    np.testing.assert_allclose(V_half, 0.0, atol=1e-12)
    np.testing.assert_allclose(motion.pose_and_twist(4.0)[1], [0.6, 0.0, 0.5], atol=1e-12)


def test_pivot_keeps_the_pivot_point_fixed_and_twist_matches_pose_derivative():
    X_WH0 = RigidTransform(RollPitchYaw(0.0, np.pi / 4, 0.0), [0.7, 0.0, 0.4])
    point = np.array([0.6, 0.0, 0.3])
    motion = VoluntaryMotion(MotionParams("pivot", axis=[0, 0, 1], amplitude=2 * np.pi,
                                          period=10.0), X_WH0, point_W=point)
    p_HP_H = X_WH0.inverse() @ point
    h = 1e-6
    for t in (1.0, 3.3, 5.0, 8.1):
        R, p, V = motion.pose_and_twist(t)
        np.testing.assert_allclose(R @ p_HP_H + p, point, atol=1e-12)
        R_next, p_next, _ = motion.pose_and_twist(t + h)
        np.testing.assert_allclose(V[3:], (p_next - p) / h, atol=1e-5)
        np.testing.assert_allclose(rotation_vector(R_next @ R.T) / h, V[:3], atol=1e-5)
    R_turn, p_turn, _ = motion.pose_and_twist(5.0)  # a full turn: back at the start pose
    np.testing.assert_allclose(R_turn, X_WH0.rotation().matrix(), atol=1e-12)
    np.testing.assert_allclose(p_turn, X_WH0.translation(), atol=1e-12)
    assert back_and_forth(2.5, 2 * np.pi, 10.0)[0] == pytest.approx(np.pi)


@pytest.mark.parametrize("kwargs, field", [
    (dict(stiffness=-1.0), r"HandParams\.stiffness: expected a number in \[0, 10000\] N/m"),
    (dict(mass=0.0), r"HandParams\.mass: expected a number in \[0.05, 20\] kg"),
    (dict(tremor_band_hz=[12.0, 8.0]), r"HandParams\.tremor_band_hz: expected \[low, high\]"),
])
def test_bad_hand_config_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(HandParams(), **kwargs)


def test_bad_constructor_arguments_are_clear_errors():
    motion = VoluntaryMotion(HOLD, RigidTransform())
    with pytest.raises(ValueError, match="p_BG"):
        SimulatedSurgeon(1, [0.0, 0.1], motion)
    with pytest.raises(TypeError, match="HandParams"):
        SimulatedSurgeon(1, P_BG, motion, config={"stiffness": 1.0})
    with pytest.raises(ValueError, match=r"MotionParams\.kind: expected one of"):
        VoluntaryMotion(MotionParams("circle"), RigidTransform())
    with pytest.raises(TypeError, match=r"VoluntaryMotion\.motion: expected a MotionParams"):
        VoluntaryMotion("hold", RigidTransform())
