"""The admittance laws (eqs. 6, 7, 15-18) through the compensator systems, and AdmittanceParams."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw

from vfdrake.config import AdmittanceParams, DifferentialIKParams
from vfdrake.core.admittance import CompensationMode
from vfdrake.core.fixtures import VirtualFixture, projection_matrices
from vfdrake.systems.controller.autonomous_compensator import AutonomousCompensator
from vfdrake.systems.controller.hybrid_compensator import HybridCompensator
from vfdrake.systems.controller.manual_compensator import ManualCompensator

wrenches = st.lists(st.floats(-20, 20, allow_nan=False), min_size=6, max_size=6).map(np.array)
errors = st.lists(st.floats(-0.05, 0.05, allow_nan=False), min_size=6, max_size=6).map(np.array)
# U: translation along y (the paper's translational fixture, sec. 5.1)
P_U_y, P_V_y = projection_matrices(VirtualFixture(linear=[[0, 1, 0]]).direction_matrix(
    RigidTransform(), RigidTransform()))


def twist(system, wrench, e_V, P_U=P_U_y, X_WC=None):
    """V_WC_command of ``system`` for fixed inputs (P_V = I - P_U)."""
    context = system.CreateDefaultContext()
    system.GetInputPort("wrench").FixValue(context, wrench)
    system.GetInputPort("P_U").FixValue(context, P_U.ravel())
    system.GetInputPort("P_V").FixValue(context, (np.eye(6) - P_U).ravel())
    system.GetInputPort("e_V").FixValue(context, e_V)
    if X_WC is not None:
        system.GetInputPort("X_WC").FixValue(context, X_WC)
    return system.GetOutputPort("V_WC_command").Eval(context)


def assert_moves_along_V_only_toward_the_fixture(V, e_V):
    """The part of V along V is a non-negative multiple of e_V (never away from U)."""
    along_V = P_V_y @ V
    s = (along_V @ e_V) / (e_V @ e_V)
    assert s >= 0.0
    np.testing.assert_allclose(along_V, s * e_V, atol=1e-12)


def in_V(e):
    """e projected onto V of the y fixture (what a deviation error can hold)."""
    return P_V_y @ e


@pytest.mark.parametrize("coupling", ["joint", "per_type"])
@given(wrench=wrenches, e=errors)
def test_manual_with_kd_zero_equals_no_compensation(coupling, wrench, e):
    params = AdmittanceParams(k_d=0.0, c_V=0.0, manual_coupling=coupling)
    none = AutonomousCompensator(AdmittanceParams(k_V=0.0, c_V=0.0))
    np.testing.assert_allclose(twist(ManualCompensator(params), wrench, in_V(e)),
                               twist(none, wrench, in_V(e)), atol=1e-12)


@given(wrenches, errors, st.floats(0.05, 0.95))
def test_eq17_drops_the_force_that_opposes_the_error(wrench, e, k_d):
    params = AdmittanceParams(k_d=k_d, c_V=0.0)
    weights, e_V = params.error_weights(), in_V(e)
    assume(np.linalg.norm(e_V) > 1e-4)
    opposing = (weights * e_V) @ (weights * params.admittance() * wrench) < 0
    assume(opposing)
    V = twist(ManualCompensator(params), wrench, e_V)
    assert_moves_along_V_only_toward_the_fixture(V, e_V)


@given(wrenches, errors, st.floats(0.05, 0.95))
def test_manual_corrects_rotation_and_translation_at_one_rate(wrench, e, k_d):
    """Any push: what manual adds along V is a non-negative multiple of e_V itself."""
    e_V = in_V(e)
    assume(np.linalg.norm(e_V) > 1e-4)
    V = twist(ManualCompensator(AdmittanceParams(k_d=k_d, c_V=0.0)), wrench, e_V)
    assert_moves_along_V_only_toward_the_fixture(V, e_V)


def test_eq17_in_numbers():
    params = AdmittanceParams(k_d=0.5, c_V=1.0)
    e_V = np.array([0, 0, 0, 0, 0, 0.005])  # TCP 5 mm below the fixture line
    toward = twist(ManualCompensator(params), np.array([0, 0, 0, 0, 10, 5.0]), e_V)
    away = twist(ManualCompensator(params), np.array([0, 0, 0, 0, 10, -5.0]), e_V)
    assert toward[5] > 0  # pushing up and along: moves up
    assert away[5] == pytest.approx(0.0, abs=1e-15)  # pushing down: the down part is dropped
    assert away[4] > 0


# U: translation along y and rotation about z; a deviation in both blocks.
P_U_yz = projection_matrices(VirtualFixture(linear=[[0, 1, 0]], angular=[[0, 0, 1]])
                             .direction_matrix(RigidTransform(), RigidTransform()))[0]
E_V_BOTH = np.array([0.02, -0.01, 0, 0.003, 0, -0.004])


def correction_rates(V, e_V, P_U):
    """(rotational, translational) rate along -e_V's blocks: (P_V V)_b . e_V,b / |e_V,b|^2,
    positive when the block's deviation shrinks."""
    along_V = V - P_U @ V
    return tuple(along_V[b] @ e_V[b] / (e_V[b] @ e_V[b]) for b in (slice(0, 3), slice(3, 6)))


def test_per_type_force_push_corrects_position_only():
    wrench = np.array([0, 0, 0, 0, 10.0, 0])  # along the translational unit, no torque
    per_type = twist(ManualCompensator(AdmittanceParams(manual_coupling="per_type")), wrench,
                     E_V_BOTH, P_U=P_U_yz)
    np.testing.assert_array_equal(per_type[:3], 0.0)  # orientation left as it is
    assert correction_rates(per_type, E_V_BOTH, P_U_yz)[1] > 1.0  # position: > 1/s
    joint = twist(ManualCompensator(AdmittanceParams()), wrench, E_V_BOTH, P_U=P_U_yz)
    assert correction_rates(joint, E_V_BOTH, P_U_yz)[0] > 0.1  # (joint corrects both)


def test_per_type_torque_corrects_orientation_only():
    wrench = np.array([0, 0, 0.5, 0, 0, 0])  # about the angular unit, no force
    per_type = twist(ManualCompensator(AdmittanceParams(manual_coupling="per_type")), wrench,
                     E_V_BOTH, P_U=P_U_yz)
    np.testing.assert_array_equal(per_type[3:], 0.0)  # position left as it is
    assert correction_rates(per_type, E_V_BOTH, P_U_yz)[0] > 1.0  # orientation: > 1/s
    joint = twist(ManualCompensator(AdmittanceParams()), wrench, E_V_BOTH, P_U=P_U_yz)
    assert correction_rates(joint, E_V_BOTH, P_U_yz)[1] > 0.1


@given(wrenches, errors, st.floats(0.05, 0.95))
def test_per_type_eq17_filters_each_block_alone(wrench, e, k_d):
    """With c_U = c_V = 1 the law passes the effective push unchanged: V = A gamma_e, with
    gamma_e,b = P_U,b gamma_b where e_V,b . gamma_b < 0, else gamma_b, per block b."""
    params = AdmittanceParams(k_d=k_d, c_V=1.0, manual_coupling="per_type")
    e_V = e - P_U_yz @ e
    V = twist(ManualCompensator(params), wrench, e_V, P_U=P_U_yz)
    gamma_e = wrench.copy()
    for b in (slice(0, 3), slice(3, 6)):
        if e_V[b] @ wrench[b] < 0:
            gamma_e[b] = P_U_yz[b, b] @ wrench[b]
    np.testing.assert_allclose(V, params.admittance() * gamma_e, rtol=1e-9, atol=1e-12)


@given(wrenches, errors, st.floats(0.05, 0.95))
def test_per_type_moves_each_block_along_V_only_toward_the_fixture(wrench, e, k_d):
    e_V = e - P_U_yz @ e
    assume(min(np.linalg.norm(e_V[:3]), np.linalg.norm(e_V[3:])) > 1e-4)
    params = AdmittanceParams(k_d=k_d, c_V=0.0, manual_coupling="per_type")
    V = twist(ManualCompensator(params), wrench, e_V, P_U=P_U_yz)
    along_V = V - P_U_yz @ V
    for b in (slice(0, 3), slice(3, 6)):
        s = along_V[b] @ e_V[b] / (e_V[b] @ e_V[b])
        assert s >= 0.0
        np.testing.assert_allclose(along_V[b], s * e_V[b], atol=1e-12)


def test_manual_corrects_only_while_pushed():
    e_V = np.array([0.02, 0, 0, 0.003, 0, -0.004])
    system = ManualCompensator(AdmittanceParams())
    np.testing.assert_array_equal(twist(system, np.zeros(6), e_V), np.zeros(6))
    V = twist(system, np.array([0, 0, 0, 0, 10.0, 0]), e_V)
    weights = AdmittanceParams().error_weights()
    assert (weights * e_V) @ (weights * V) > 0  # the push is redirected toward U


@given(wrenches)
def test_c_V_one_is_isotropic(wrench):
    params = AdmittanceParams(c_U=0.7, c_V=1.0, k_V=0.0)
    np.testing.assert_allclose(twist(AutonomousCompensator(params), wrench, np.zeros(6)),
                               0.7 * params.admittance() * wrench, atol=1e-12)


@given(wrenches, errors)
def test_c_V_zero_gives_no_motion_along_V_from_force(wrench, e):
    for system in (AutonomousCompensator(AdmittanceParams(c_V=0.0, k_V=0.0)),
                   ManualCompensator(AdmittanceParams(c_V=0.0, k_d=0.0))):
        np.testing.assert_allclose(P_V_y @ twist(system, wrench, in_V(e)), 0, atol=1e-12)


def test_autonomous_adds_kV_eV_without_force():
    e_V = in_V(np.array([0.01, -0.02, 0.03, 0.004, 0.5, -0.006]))
    V = twist(AutonomousCompensator(AdmittanceParams(k_V=5.0)), np.zeros(6), e_V)
    np.testing.assert_allclose(V, 5.0 * e_V, atol=1e-15)


def test_per_component_gains_act_in_the_tcp_frame():
    # c_V = 1 only along the TCP's x axis; the TCP's x axis points along world z.
    params = AdmittanceParams(c_V=[0, 0, 0, 1, 0, 0], k_V=0.0)
    X_WC = RigidTransform(RollPitchYaw(0, -np.pi / 2, 0), np.zeros(3))
    wrench = np.array([0, 0, 0, 3.0, 0, 4.0])
    V = twist(AutonomousCompensator(params), wrench, np.zeros(6), X_WC=X_WC)
    np.testing.assert_allclose(V, [0, 0, 0, 0, 0, 4.0 * params.linear_admittance], atol=1e-12)


def test_per_component_gains_need_X_WC():
    with pytest.raises(ValueError, match="X_WC"):
        twist(AutonomousCompensator(AdmittanceParams(k_V=[1, 2, 3, 1, 1, 1])),
              np.zeros(6), np.zeros(6))


def hybrid_mode_sequence(errors_m):
    """Stored modes of a HybridCompensator stepped once per error (position error in m)."""
    system = HybridCompensator(AdmittanceParams(), period=0.005)
    context = system.CreateDefaultContext()
    system.GetInputPort("wrench").FixValue(context, np.zeros(6))
    system.GetInputPort("P_U").FixValue(context, P_U_y.ravel())
    system.GetInputPort("P_V").FixValue(context, P_V_y.ravel())
    modes = []
    for error in errors_m:
        system.GetInputPort("e_V").FixValue(context, [0, 0, 0, 0, 0, error])
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).value())
        modes.append(int(system.GetOutputPort("mode").Eval(context)[0]))
    return modes


def test_hybrid_switches_with_hysteresis():
    # defaults: manual above 1 unit (10 mm), autonomous below 0.5 (5 mm)
    modes = hybrid_mode_sequence([0.02, 0.008, 0.004, 0.008, 0.009, 0.011, 0.007, 0.004])
    M, A = CompensationMode.MANUAL, CompensationMode.AUTONOMOUS
    assert modes == [M, M, A, A, A, M, M, A]


def test_hybrid_moves_on_its_own_only_when_near_the_fixture():
    system = HybridCompensator(AdmittanceParams())
    far, near = [0, 0, 0, 0, 0, 0.05], [0, 0, 0, 0, 0, 0.002]
    np.testing.assert_array_equal(twist(system, np.zeros(6), np.array(far)), 0.0)
    np.testing.assert_allclose(twist(system, np.zeros(6), np.array(near)),
                               5.0 * np.array(near))


def test_params_load_from_yaml_with_scalar_or_per_component_gains():
    params = yaml_load_typed(schema=AdmittanceParams, data="""
        c_V: [0, 0, 0, 0.5, 0.5, 0]
        k_V: 2.5
        manual_coupling: per_type
        diff_ik: {max_damping: 0.1}
    """)
    assert params.c_V == [0, 0, 0, 0.5, 0.5, 0] and params.k_V == 2.5
    assert params.manual_coupling == "per_type"
    assert params.diff_ik.max_damping == 0.1


@pytest.mark.parametrize("kwargs, message", [
    (dict(c_U=1.5), r"AdmittanceParams.c_U: expected a number or a list of 6"),
    (dict(c_V=[0, 1]), r"AdmittanceParams.c_V: expected a number or a list of 6"),
    (dict(k_d=-0.1), r"AdmittanceParams.k_d: expected a number in \[0, 1\]"),
    (dict(k_V=float("nan")), r"AdmittanceParams.k_V"),
    (dict(linear_admittance=0.0),
     r"AdmittanceParams.linear_admittance: expected a number in \[1e-06, 1\] m/\(N\*s\)"),
    (dict(hybrid_autonomous_below=2.0), r"hybrid_autonomous_below: expected a number <"),
    (dict(manual_coupling="block"), r"AdmittanceParams.manual_coupling: expected one of"),
])
def test_bad_params_raise_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        AdmittanceParams(**kwargs)


def test_bad_diff_ik_params_raise_naming_the_field():
    with pytest.raises(ValueError, match=r"DifferentialIKParams.velocity_limit_scale"):
        DifferentialIKParams(velocity_limit_scale=1.5)
