"""The controller's kinematic model apart from the plant (scenario ``model_error``, issue 15's
hypothesis (b)): config checks, the station's two models, the true TCP's metrics."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from vfdrake.config.model_error import KinematicModelErrorParams
from vfdrake.core.fixtures import deviation_error
from vfdrake.experiments import hypotheses, runner
from vfdrake.robots.pa10 import AddPA10
from vfdrake.sim.scenario import LoadScenario, ParseScenario
from vfdrake.sim.station import MakePA10Station

TRANSLATIONAL = "models/scenarios/translational.yaml"
OFFSETS = [0.002, -0.001, 0.0015, 0.0, 0.001, -0.002]  # rad


def with_error(scenario, **error):
    return dataclasses.replace(scenario, model_error=KinematicModelErrorParams(**error))


@pytest.mark.parametrize("error, message", [
    ({"joint_offsets": [0.1] * 6}, r"model_error.joint_offsets: expected a list of finite "
                                   r"numbers, each in \[-0.02, 0.02\] rad"),
    ({"tool_length_error": 0.5}, r"model_error.tool_length_error: expected a number in"),
    ({"link_length_errors": ["a"]}, r"model_error.link_length_errors\[0\]: expected a number"),
])
def test_bad_errors_are_named(error, message):
    with pytest.raises(ValueError, match=message):
        ParseScenario("name: x\nmodel_error: " + str(error).replace("'", "") + "\n")


def test_link_lengths_are_for_the_pa10_only():
    with pytest.raises(ValueError, match=r"model_error.link_length_errors: expected \[\] unless"):
        with_error(LoadScenario("models/scenarios/test_arm7_translational.yaml"),
                   link_length_errors=[0.001] * 7).check("")


def test_no_error_keeps_the_plant_as_the_controllers_model():
    station = MakePA10Station(LoadScenario(TRANSLATIONAL))
    assert station.controller_plant is station.plant


def test_the_controller_sees_the_offset_joints_and_its_own_links():
    lengths = [0.0003, -0.0002, 0.0004, 0.0, 0.0001, -0.0003]
    scenario = with_error(LoadScenario(TRANSLATIONAL), joint_offsets=OFFSETS,
                          link_length_errors=lengths, tool_length_error=0.0005)
    station = MakePA10Station(scenario)
    assert station.controller_plant is not station.plant
    simulator = Simulator(station)
    simulator.AdvanceTo(0.02)
    context = simulator.get_context()
    q = station.GetOutputPort("robot_state").Eval(context)[:6]
    model = MultibodyPlant(0.0)  # the model by hand: AddPA10 with the errors, q + offsets
    frames = AddPA10(model, RigidTransform([0.0, 0.0, 0.0005]), link_length_errors=lengths)
    model.Finalize()
    model_context = model.CreateDefaultContext()
    model.SetPositions(model_context, q + OFFSETS)
    believed = station.GetOutputPort("X_WC").Eval(context)
    np.testing.assert_allclose(believed.GetAsMatrix34(),
                               frames.C.CalcPoseInWorld(model_context).GetAsMatrix34(),
                               atol=1e-12)
    offset = np.linalg.norm(believed.translation() - station.X_WC(q).translation())
    assert 1e-3 < offset < 5e-3  # mm-sized: joint offsets of 1-2 mrad at ~1 m


def test_a_trials_errors_are_the_true_tcps():
    exact = dataclasses.replace(LoadScenario(TRANSLATIONAL), compensation="autonomous")
    scenario = with_error(exact, joint_offsets=OFFSETS)
    result = runner.simulate(scenario, duration=1.0)
    fixture = scenario.fixture.to_fixture()
    X_WT = scenario.X_WT.GetDeterministicValue()
    q = result.robot_state[:6, -1]
    X_WC = MakePA10Station(scenario).X_WC(q)
    np.testing.assert_allclose(result.e_V[:, -1], deviation_error(fixture, X_WT, X_WC),
                               atol=1e-12)
    # autonomous compensation corrects the believed deviation: the true TCP ends further
    # off the fixture than without the model error (0.52 against 0.19 mm when written)
    exact = runner.simulate(exact, duration=1.0)
    assert np.linalg.norm(result.e_V[3:, -1]) > 2 * np.linalg.norm(exact.e_V[3:, -1])


def test_hypothesis_b_draws_one_error_per_seed_within_the_bounds():
    scenario = LoadScenario(TRANSLATIONAL)
    first, again = (hypotheses.kinematic_model_error(scenario) for _ in range(2))
    other = hypotheses.kinematic_model_error(dataclasses.replace(scenario, seed=1))
    assert first.model_error == again.model_error != other.model_error
    assert first.servo.integral_leak_time_constant == math.inf
    first.model_error.check("model_error")  # within the config's bounds


def test_hypothesis_b_variants_scale_the_same_draw():
    scenario = LoadScenario(TRANSLATIONAL)
    nominal = hypotheses.kinematic_model_error(scenario).model_error
    variants = {h.key: h.apply(scenario).model_error for h in hypotheses.HYPOTHESES
                if h.key.startswith("b_model_error_x")}
    assert len(variants) == len(hypotheses.MODEL_ERROR_SCALES)
    for scale, error in zip(hypotheses.MODEL_ERROR_SCALES, variants.values()):
        np.testing.assert_allclose(error.joint_offsets, scale * np.array(nominal.joint_offsets))
        np.testing.assert_allclose(error.link_length_errors,
                                   scale * np.array(nominal.link_length_errors))
        assert error.tool_length_error == pytest.approx(scale * nominal.tool_length_error)
        error.check("model_error")
