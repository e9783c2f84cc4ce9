"""DifferentialIK and JointVelocitySolver: tracking, damping, limits, fault latch, TcpPose."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from vfdrake.config import DifferentialIKParams, PlaneWall, SafetyParams
from vfdrake.core.safety import ControllerFault
from vfdrake.core.status import WrenchStatus
from vfdrake.core.velocity_solver import JointVelocitySolver
from vfdrake.systems.controller.diff_ik import DifferentialIK
from vfdrake.systems.controller.tcp_pose import TcpPose
from vfdrake.testing import Q_START, MakeTestArm

PERIOD = 0.005


def jacobian(plant, tcp, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    world = plant.world_frame()
    return plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, tcp, np.zeros(3), world, world)


def solver(plant, **params):
    return JointVelocitySolver(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(),
                               plant.GetVelocityUpperLimits(), DifferentialIKParams(**params),
                               PERIOD)


def tick(system, context, V, J, q, status=WrenchStatus.OK, rearm=None):
    """One controller tick of DifferentialIK; returns (v_command, fault) after it."""
    system.GetInputPort("V_WC_command").FixValue(context, V)
    system.GetInputPort("J_WC").FixValue(context, J.ravel())
    system.GetInputPort("robot_state").FixValue(context, np.concatenate((q, 0 * q)))
    system.GetInputPort("status").FixValue(context, [float(status)])
    if rearm is not None:
        system.GetInputPort("rearm").FixValue(context, [rearm])
    context.get_mutable_discrete_state().SetFrom(system.EvalUniquePeriodicDiscreteUpdate(context))
    return (system.GetOutputPort("v_command").Eval(context),
            system.GetOutputPort("fault").Eval(context)[0])


@pytest.mark.parametrize("dof", [6, 7])
def test_tracks_the_twist_exactly_away_from_singularities(dof):
    plant, tcp = MakeTestArm(dof)
    J = jacobian(plant, tcp, Q_START[dof])
    V = np.array([0.05, -0.02, 0.1, 0.02, -0.03, 0.01])
    v = solver(plant).solve(J, V, Q_START[dof])
    np.testing.assert_allclose(J @ v, V, atol=1e-12)
    if dof == 7:  # the least-norm solution: no motion in the null space
        null = np.linalg.svd(J)[2][-1]
        assert abs(null @ v) < 1e-12


def test_damping_rises_only_near_singularities():
    plant, tcp = MakeTestArm(6)
    s = solver(plant, singular_value_threshold=0.05, max_damping=0.05)
    assert s.damping_squared(0.2) == 0.0 and s.damping_squared(0.05) == 0.0
    assert 0.0 < s.damping_squared(0.03) < s.damping_squared(0.0) == pytest.approx(0.05 ** 2)
    # The straight-up arm (elbow and wrist stretched) is singular: bounded, finite answer.
    q_singular = np.zeros(6)
    J = jacobian(plant, tcp, q_singular)
    assert np.linalg.svd(J, compute_uv=False)[-1] < 1e-9
    v = s.solve(J, np.array([0, 0, 0, 0, 0, 0.05]), q_singular)  # along the stretched arm
    assert np.all(np.isfinite(v)) and np.linalg.norm(v) < 1.0


@pytest.mark.parametrize("dof", [6, 7])
@pytest.mark.parametrize("s_min", [1.0, 0.2, 0.051, 0.049, 0.01, 1e-6, 0.0])
def test_solution_is_the_damped_least_squares_formula_at_any_conditioning(dof, s_min):
    """Whichever branch runs (inverse with its trace test, or eigen-decomposition), v is
    J^T (J J^T + lambda^2 I)^-1 V with lambda from the exact smallest singular value."""
    rng = np.random.default_rng(dof)
    U, _, Wt = np.linalg.svd(rng.normal(size=(6, dof)))
    singular_values = np.array([2.0, 1.5, 1.0, 0.7, 0.5, s_min])
    J = U @ np.diag(singular_values) @ Wt[:6]
    V = rng.normal(size=6)
    s = solver(MakeTestArm(dof)[0], singular_value_threshold=0.05, max_damping=0.05)
    expected = J.T @ np.linalg.solve(J @ J.T + s.damping_squared(s_min) * np.eye(6), V)
    np.testing.assert_allclose(s._damped_least_squares(J, V), expected, rtol=1e-9, atol=1e-9)


def test_velocity_limits_scale_the_whole_command_keeping_its_direction():
    plant, tcp = MakeTestArm(6)
    J = jacobian(plant, tcp, Q_START[6])
    V = np.array([0, 0, 0, 0.5, -1.0, 0.8])  # far too fast
    free = np.linalg.solve(J, V)
    v = solver(plant, velocity_limit_scale=0.5).solve(J, V, Q_START[6])
    limits = 0.5 * plant.GetVelocityUpperLimits()
    assert np.all(np.abs(v) <= limits + 1e-12)
    assert np.max(np.abs(v) / limits) == pytest.approx(1.0)  # one joint at its limit
    scale = v @ free / (free @ free)
    np.testing.assert_allclose(v, scale * free, atol=1e-12)  # same direction
    np.testing.assert_allclose(J @ v, scale * V, atol=1e-12)


def test_never_moves_further_into_a_joint_limit():
    plant, tcp = MakeTestArm(6)
    q = Q_START[6].copy()
    q[2] = plant.GetPositionUpperLimits()[2] - 0.01  # elbow just inside its upper limit
    J = jacobian(plant, tcp, q)
    for V in np.eye(6) * 0.05:  # try every direction, both ways
        for sign in (1, -1):
            v = solver(plant).solve(J, sign * V, q)
            assert v[2] <= 1e-15  # never toward the upper limit
            assert q[2] + PERIOD * v[2] <= plant.GetPositionUpperLimits()[2]


def test_a_joint_at_its_limit_is_frozen_and_the_others_take_over():
    plant, tcp = MakeTestArm(7)
    q = Q_START[7].copy()
    q[0] = plant.GetPositionUpperLimits()[0]  # base yaw at its limit
    J = jacobian(plant, tcp, q)
    V = np.linalg.svd(J)[0][:, 0] * 0.05  # a twist the free solution makes with joint 0
    free = np.linalg.lstsq(J, V, rcond=None)[0]
    V = V if free[0] > 0 else -V
    v = solver(plant).solve(J, V, q)
    assert v[0] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(J @ v, V, atol=1e-6)  # the redundant arm still makes it


# No acceleration limits to speak of: the command follows the twist at the first tick.
NO_RAMP = SafetyParams(max_linear_acceleration=1e3, max_angular_acceleration=1e3,
                       max_joint_acceleration=1e4)


def make_diff_ik(dof=6, safety=NO_RAMP):
    plant, tcp = MakeTestArm(dof)
    system = DifferentialIK(plant, DifferentialIKParams(), PERIOD, safety)
    return system, system.CreateDefaultContext(), jacobian(plant, tcp, Q_START[dof])


def test_v_command_is_state_and_changes_only_at_ticks():
    system, context, J = make_diff_ik()
    V = np.array([0, 0, 0.1, 0, 0.02, 0])
    np.testing.assert_array_equal(system.GetOutputPort("v_command").Eval(context), 0.0)
    assert not system.HasDirectFeedthrough(0, 0)  # no input reaches v_command between ticks
    v, fault = tick(system, context, V, J, Q_START[6])
    np.testing.assert_allclose(J @ v, V, atol=1e-12)
    assert fault == WrenchStatus.OK


def test_bad_status_stops_and_latches_until_rearmed():
    system, context, J = make_diff_ik()
    V, q = np.array([0, 0, 0, 0.02, 0, 0]), Q_START[6]
    assert np.any(tick(system, context, V, J, q)[0])
    v, fault = tick(system, context, V, J, q, status=WrenchStatus.STALE)
    assert not np.any(v) and fault == WrenchStatus.STALE
    v, fault = tick(system, context, V, J, q)  # status OK again: still latched
    assert not np.any(v) and fault == WrenchStatus.STALE
    v, fault = tick(system, context, V, J, q, status=WrenchStatus.SATURATED, rearm=1.0)
    assert not np.any(v) and fault == WrenchStatus.STALE  # no re-arm while unhealthy
    v, fault = tick(system, context, V, J, q, rearm=1.0)  # held: the edge was spent
    assert not np.any(v) and fault == WrenchStatus.STALE
    tick(system, context, V, J, q, rearm=0.0)
    v, fault = tick(system, context, V, J, q, rearm=1.0)  # a new rising edge, status OK
    assert np.any(v) and fault == WrenchStatus.OK


def test_non_finite_twist_latches_non_finite_command():
    system, context, J = make_diff_ik()
    v, fault = tick(system, context, np.full(6, np.nan), J, Q_START[6])
    assert not np.any(v) and fault == ControllerFault.NON_FINITE_COMMAND


def test_the_correction_input_is_capped_and_ramped():
    system, context, J = make_diff_ik(safety=SafetyParams())
    system.GetInputPort("V_WC_correction").FixValue(context, [0, 0, 0, 1.0, 0, 0])
    v, fault = tick(system, context, np.array([0, 0, 0, 1.0, 0, 0]), J, Q_START[6])
    rise = SafetyParams().correction_max_linear_acceleration * PERIOD
    np.testing.assert_allclose(J @ v, [0, 0, 0, rise, 0, 0], atol=1e-12)
    np.testing.assert_allclose(system.GetOutputPort("V_WC_limited").Eval(context), J @ v,
                               atol=1e-15)


def test_walls_need_the_tcp_pose():
    plant, tcp = MakeTestArm(6)
    safety = SafetyParams(planes=[PlaneWall(point=[0, 0, 0], normal=[0, 0, -1])])
    system = DifferentialIK(plant, DifferentialIKParams(), PERIOD, safety)
    context = system.CreateDefaultContext()
    with pytest.raises(ValueError, match="walls need the X_WC input connected"):
        tick(system, context, np.zeros(6), jacobian(plant, tcp, Q_START[6]), Q_START[6])


@pytest.mark.parametrize("dof", [6, 7])
def test_tcp_pose_matches_the_plant(dof):
    plant, tcp = MakeTestArm(dof)
    system = TcpPose(plant, tcp)
    context = system.CreateDefaultContext()
    q = Q_START[dof]
    system.GetInputPort("robot_state").FixValue(context, np.concatenate((q, 0 * q)))
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q)
    X_WC = system.GetOutputPort("X_WC").Eval(context)
    np.testing.assert_allclose(X_WC.GetAsMatrix4(),
                               tcp.CalcPoseInWorld(plant_context).GetAsMatrix4(), atol=1e-14)
    np.testing.assert_allclose(system.GetOutputPort("J_WC").Eval(context).reshape(6, dof),
                               jacobian(plant, tcp, q), atol=1e-14)


def test_a_floating_plant_is_rejected():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia

    plant = MultibodyPlant(0.0)
    plant.AddRigidBody("free", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    plant.Finalize()
    with pytest.raises(ValueError, match=r"DifferentialIK.model_instance: the plant has nq=7 "
                                         r"!= nv=6 \(a floating body.*pass the arm's model"):
        DifferentialIK(plant)
    with pytest.raises(ValueError, match=r"DifferentialIK.model_instance: expected an arm "
                                         r".*nq == nv\), got 'DefaultModelInstance' with nq=7"):
        DifferentialIK(plant, model_instance=plant.GetModelInstanceByName(
            "DefaultModelInstance"))
