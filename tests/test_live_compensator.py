"""LiveCompensator: each live setting applies exactly the law a batch run builds for it."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.math import RigidTransform

from vfdrake.config import CONTROLLER_PERIOD, AdmittanceParams
from vfdrake.core.admittance import AUTONOMOUS, MANUAL
from vfdrake.core.compensation_law import CompensationLaw
from vfdrake.core.fixtures import VirtualFixture, projection_matrices
from vfdrake.systems.controller.compensations import make_compensator, make_law
from vfdrake.systems.controller.live_compensator import LIVE_COMPENSATIONS, LiveCompensator

P_U, P_V = projection_matrices(VirtualFixture(linear=[[0, 1, 0]]).direction_matrix(
    RigidTransform(), RigidTransform()))
PARAMS = AdmittanceParams(c_V=0.0, k_d=0.9, k_V=5.0, manual_coupling="per_type")
vectors = st.lists(st.floats(-20, 20, allow_nan=False), min_size=6, max_size=6).map(np.array)


def context_of(system, wrench, e_V):
    context = system.CreateDefaultContext()
    for name, value in (("wrench", wrench), ("P_U", P_U.ravel()), ("P_V", P_V.ravel()),
                        ("e_V", e_V), ("X_WC", RigidTransform())):
        system.GetInputPort(name).FixValue(context, value)
    return context


def outputs(system, context):
    return [system.GetOutputPort(name).Eval(context)
            for name in ("V_WC_command", "V_WC_correction")]


def tick(system, context):
    """One controller tick of ``system``'s periodic update; returns its stored ``mode``."""
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).value())
    return int(system.GetOutputPort("mode").Eval(context)[0])


@pytest.mark.parametrize("name", ["none", "manual", "autonomous"])
@given(wrench=vectors, e=vectors)
def test_each_live_setting_equals_the_named_compensator(name, wrench, e):
    e_V = P_V @ e * 1e-3
    live = LiveCompensator(PARAMS, compensation="none")
    context = context_of(live, wrench, e_V)
    live.set_settings(context, compensation=name)
    named = make_compensator(name, PARAMS, CONTROLLER_PERIOD)
    for got, expected in zip(outputs(live, context),
                             outputs(named, context_of(named, wrench, e_V))):
        np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("name", ["none", "manual", "autonomous"])
@given(wrench=vectors, e=vectors)
def test_each_live_setting_applies_the_registered_pure_law(name, wrench, e):
    """The law a live setting applies is the registry's CompensationLaw, evaluated on the
    numbers alone (no system built, no context passed)."""
    e_V = P_V @ e * 1e-3
    live = LiveCompensator(PARAMS, compensation="none")
    context = context_of(live, wrench, e_V)
    live.set_settings(context, compensation=name)
    law = make_law(name, PARAMS, CONTROLLER_PERIOD)
    assert isinstance(law, CompensationLaw)
    for got, expected in zip(outputs(live, context), law.twists(wrench, P_U, P_V, e_V, None)):
        np.testing.assert_array_equal(got, expected)


def test_hybrid_is_a_system_not_a_pure_law():
    with pytest.raises(TypeError, match="'hybrid': expected a CompensationLaw, its factory "
                                        "builds a system"):
        make_law("hybrid", PARAMS, CONTROLLER_PERIOD)


@given(wrench=vectors, e=vectors, k_d=st.floats(0, 1), k_V=st.floats(0, 50),
       c_V=st.floats(0, 1))
def test_live_gains_equal_a_compensator_built_with_them(wrench, e, k_d, k_V, c_V):
    e_V = P_V @ e * 1e-3
    live = LiveCompensator(PARAMS, compensation="manual")
    context = context_of(live, wrench, e_V)
    for name in ("manual", "autonomous"):
        live.set_settings(context, compensation=name, k_d=k_d, k_V=k_V, c_V=c_V)
        named = make_compensator(name, dataclasses.replace(PARAMS, k_d=k_d, k_V=k_V, c_V=c_V),
                                 CONTROLLER_PERIOD)
        np.testing.assert_array_equal(outputs(live, context)[0],
                                      outputs(named, context_of(named, wrench, e_V))[0])


def test_live_hybrid_follows_the_hybrid_compensator_tick_by_tick():
    live = LiveCompensator(PARAMS, compensation="hybrid")
    hybrid = make_compensator("hybrid", PARAMS, CONTROLLER_PERIOD)
    wrench = np.array([0.0, 0.0, 0.0, 1.0, 3.0, -2.0])
    contexts = {system: context_of(system, wrench, np.zeros(6)) for system in (live, hybrid)}
    modes = []
    for error in [0.02, 0.008, 0.004, 0.008, 0.011, 0.007, 0.004]:  # m, along z (in V)
        for system, context in contexts.items():
            system.GetInputPort("e_V").FixValue(context, [0, 0, 0, 0, 0, error])
        np.testing.assert_array_equal(outputs(live, contexts[live]),
                                      outputs(hybrid, contexts[hybrid]))
        modes.append((tick(live, contexts[live]), tick(hybrid, contexts[hybrid])))
    assert [live_mode for live_mode, _ in modes] == [hybrid_mode for _, hybrid_mode in modes]
    assert {mode for mode, _ in modes} == {MANUAL, AUTONOMOUS}  # it did switch both ways


def test_hybrid_selected_anew_starts_as_a_new_hybrid_compensator():
    e_V = np.array([0, 0, 0, 0, 0, 0.001])  # near the fixture: 1 mm
    wrench = np.array([0.0, 0.0, 0.0, 1.0, 3.0, -2.0])
    live = LiveCompensator(PARAMS, compensation="hybrid")
    context = context_of(live, wrench, e_V)
    assert tick(live, context) == AUTONOMOUS
    live.set_settings(context, compensation="autonomous")
    assert tick(live, context) == MANUAL
    live.set_settings(context, compensation="hybrid")
    fresh = make_compensator("hybrid", PARAMS, CONTROLLER_PERIOD)
    fresh_context = context_of(fresh, wrench, e_V)
    np.testing.assert_array_equal(outputs(live, context), outputs(fresh, fresh_context))
    assert tick(live, context) == tick(fresh, fresh_context) == AUTONOMOUS


def test_settings_are_a_parameter_of_the_context_and_start_from_the_params():
    live = LiveCompensator(PARAMS, compensation="manual")
    context = live.CreateDefaultContext()
    other = live.CreateDefaultContext()
    live.set_settings(context, compensation="autonomous", k_V=2.0)
    assert live.settings(context) == dataclasses.replace(
        live.settings(other), compensation="autonomous", k_V=2.0)
    assert live.settings(other).compensation == "manual"
    assert (live.settings(other).k_d, live.settings(other).k_V) == (0.9, 5.0)
    assert set(LIVE_COMPENSATIONS) == {"none", "manual", "autonomous", "hybrid"}


@pytest.mark.parametrize("kwargs, message", [
    ({"compensation": "fast"}, "LiveCompensator.compensation: expected one of"),
    ({"k_d": 2.0}, "AdmittanceParams.k_d: expected a number in \\[0, 1\\]"),
    ({"c_V": [0.5] * 5}, "AdmittanceParams.c_V: expected"),
])
def test_bad_settings_raise_naming_the_field_and_change_nothing(kwargs, message):
    live = LiveCompensator(PARAMS)
    context = live.CreateDefaultContext()
    before = live.settings(context)
    with pytest.raises(ValueError, match=message):
        live.set_settings(context, **kwargs)
    assert live.settings(context) == before


def test_bad_start_compensation_is_a_clear_error():
    with pytest.raises(ValueError, match="LiveCompensator.compensation: expected one of"):
        LiveCompensator(PARAMS, compensation="my_law")
