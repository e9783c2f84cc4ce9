"""MakePA10Station: the whole loop (plant, servo, F/T chain, surgeon, controller), short runs."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from vfdrake.sim.scenario import ParseScenario
from vfdrake.sim.station import STATION_OUTPUTS, MakePA10Station
from vfdrake.testing import ALONG_Y_SCENARIO

PUSH_ALONG_Y = ALONG_Y_SCENARIO + """
name: push
duration: 1.5
compensation: none
motion: {kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.05, period: 2.0}
hand: {grasp_time: 0.3, off_axis_force_rms: 0.0, wrist_torque_rms: 0.0}
"""


pytestmark = pytest.mark.slow  # simulates the PA10 station


@pytest.fixture(scope="module")
def pushed():
    """The station after 1.5 s of a hand pushing along +y (fixture along y, c_V = 0)."""
    station = MakePA10Station(ParseScenario(PUSH_ALONG_Y))
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(1.5)
    return station, context


def test_start_configuration_puts_the_tcp_on_the_target():
    station = MakePA10Station(ParseScenario(PUSH_ALONG_Y + "start_offset: [0.0, 0.0, 0.006]\n"))
    X_WC = station.X_WC(station.q0)
    np.testing.assert_allclose(X_WC.translation(), [0.621, 0.0, 0.554], atol=1e-8)


def test_named_outputs_have_their_documented_sizes(pushed):
    station, context = pushed
    sizes = {name: station.GetOutputPort(name).size() for name in STATION_OUTPUTS}
    assert sizes == {"robot_state": 12, "e": 6, "e_V": 6, "V_WC_command": 6,
                     "V_WC_limited": 6, "v_command": 6, "wrench": 6, "status": 1, "fault": 1,
                     "F_H_W": 6}
    X_WC = station.GetOutputPort("X_WC").Eval(context)
    q = station.GetOutputPort("robot_state").Eval(context)[:6]
    np.testing.assert_allclose(X_WC.GetAsMatrix34(), station.X_WC(q).GetAsMatrix34(), atol=1e-12)
    assert station.GetInputPort("rearm").size() == 1


def test_a_station_given_meshcat_draws_its_own_scene_graph():
    meshcat = Meshcat()
    station = MakePA10Station(ParseScenario(PUSH_ALONG_Y), meshcat=meshcat)
    simulator = Simulator(station)
    simulator.AdvanceTo(0.05)
    assert meshcat.HasPath("/drake/visualizer")
    query = station.GetOutputPort("query_object").Eval(simulator.get_context())
    assert query.inspector().num_geometries() > 0


def test_bad_meshcat_is_a_clear_error():
    with pytest.raises(TypeError, match="meshcat: expected a pydrake.geometry.Meshcat"):
        MakePA10Station(ParseScenario(PUSH_ALONG_Y), meshcat="http://localhost:7000")


def test_the_sensor_chain_measures_the_hands_push(pushed):
    station, context = pushed
    F_H_W = station.GetOutputPort("F_H_W").Eval(context)
    wrench = station.GetOutputPort("wrench").Eval(context)
    assert F_H_W[4] > 2.0  # the hand pushes along +y ...
    assert wrench[4] == pytest.approx(F_H_W[4], abs=0.1 * F_H_W[4] + 0.4)  # ... and it is felt
    assert station.GetOutputPort("status").Eval(context)[0] == 0.0


def test_hard_guidance_moves_the_tcp_along_the_fixture_only(pushed):
    station, context = pushed
    q = station.GetOutputPort("robot_state").Eval(context)[:6]
    p_WC = station.X_WC(q).translation()
    assert p_WC[1] > 0.005  # moved along y with the hand
    np.testing.assert_allclose(p_WC[[0, 2]], [0.621, 0.548], atol=2e-4)


def test_bad_scenario_type_is_a_clear_error():
    with pytest.raises(TypeError, match="Scenario"):
        MakePA10Station({"name": "x"})


def test_an_unreachable_start_names_X_WT_and_start_offset():
    # A minimal scenario: X_WT defaults to the identity, the PA10's base, which it cannot reach.
    with pytest.raises(ValueError, match=r"^X_WT, start_offset: the TCP's start .* cannot be "
                                         r"reached: .*unreachable.*; set X_WT to a pose"):
        MakePA10Station(ParseScenario("name: minimal\nduration: 1.0\n"))
