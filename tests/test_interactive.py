"""Be the surgeon: LiveHandTarget, the Meshcat controls (keys, sliders, gamepad, buttons) and
an interactive session driven headless through Meshcat's own API, faster than real time."""

import json
import math

import msgpack
import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from vfdrake import resources
from vfdrake.cli import main
from vfdrake.experiments import interactive
from vfdrake.experiments.interactive import InteractiveSession
from vfdrake.sim.live_hand_target import LiveHandTarget
from vfdrake.sim.scenario import LoadScenario, ParseScenario
from vfdrake.testing import ALONG_Y_SCENARIO
from vfdrake.visualization import teleop
from vfdrake.visualization.hand_target_visualizer import HAND_PATH
from vfdrake.visualization.replay import quiet_meshcat

PERIOD = 0.005
X_WH0 = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.6, 0.0, 0.5])


# ---------------------------------------------------------------- the browser, simulated


def send(meshcat, message):
    """What the Meshcat page sends over its websocket (Meshcat's own test hook)."""
    meshcat._InjectWebsocketMessage(msgpack.packb(message))


def press(meshcat, code, times=1):
    """Presses the key ``code`` (a KeyboardEvent.code) ``times`` times, as the Meshcat page
    does for the controls bound to it: a button's click, or its slider moved one step."""
    buttons = {key: label for label, key in (
        teleop.STOP, teleop.REARM, teleop.RESET, *teleop.COMPENSATION_BUTTONS.values())}
    for _ in range(times):
        if code in buttons:
            send(meshcat, {"type": "button", "name": buttons[code]})
            continue
        axis, sign = next((axis, sign) for axis in teleop.HAND_AXES for key, sign in (
            (axis.increment_key, 1.0), (axis.decrement_key, -1.0)) if key == code)
        value = meshcat.GetSliderValue(axis.label) + sign * teleop.HAND_STEP
        send(meshcat, {"type": "slider", "name": axis.label, "value": value})


def drag(meshcat, label, value):
    """Drags the slider ``label`` to ``value``."""
    send(meshcat, {"type": "slider", "name": label, "value": value})


def gamepad(meshcat, axes):
    send(meshcat, {"type": "gamepad", "name": "",
                   "gamepad": {"index": 0, "button_values": [0.0] * 16, "axes": list(axes)}})


@pytest.fixture
def meshcat():
    meshcat = quiet_meshcat()
    yield meshcat
    meshcat.DeleteAddedControls()


# ---------------------------------------------------------------- LiveHandTarget


def hand_after(command, ticks, p_WP=None, max_linear_speed=0.1, max_angular_speed=1.0):
    hand = LiveHandTarget(X_WH0, PERIOD, p_WP, max_linear_speed=max_linear_speed,
                          max_angular_speed=max_angular_speed)
    context = hand.CreateDefaultContext()
    if command is not None:
        hand.GetInputPort("offset").FixValue(context, command)
    path = []
    for _ in range(ticks):
        before = RigidTransform(hand.GetOutputPort("X_WH").Eval(context))
        context.get_mutable_discrete_state().SetFrom(
            hand.EvalUniquePeriodicDiscreteUpdate(context))
        path.append((before, RigidTransform(hand.GetOutputPort("X_WH").Eval(context)),
                     hand.GetOutputPort("V_WH").Eval(context).copy()))
    return hand, context, path


def test_the_hand_target_moves_straight_to_the_command_at_bounded_speed():
    command = np.array([0.0, 0.0, 0.2, 0.03, -0.04, 0.0])  # 0.2 rad yaw; 50 mm
    hand, context, path = hand_after(command, 120)
    speeds = [np.linalg.norm(V[3:]) for _, _, V in path]
    assert max(speeds) == pytest.approx(0.1)  # m/s: 50 mm take 0.5 s (100 ticks)
    for before, after, V in path:
        np.testing.assert_allclose(V[3:], (after.translation() - before.translation()) / PERIOD,
                                   atol=1e-12)
        direction = after.translation() - X_WH0.translation()
        np.testing.assert_allclose(np.cross(direction, command[3:]), 0.0, atol=1e-12)
    np.testing.assert_allclose(hand.GetOutputPort("offset").Eval(context), command, atol=1e-15)
    expected = RigidTransform(RotationMatrix.MakeZRotation(0.2) @ X_WH0.rotation(),
                              X_WH0.translation() + command[3:])
    assert hand.GetOutputPort("X_WH").Eval(context).IsNearlyEqualTo(expected, 1e-12)
    np.testing.assert_array_equal(path[-1][2], 0.0)  # arrived: at rest


def test_the_hand_target_turns_about_the_pivot_point_carried_by_the_translation():
    p_WP = np.array([0.7, 0.1, 0.4])  # e.g. the TCP's start
    hand, context, _ = hand_after([0, 0, math.pi / 2, 0.0, 0.0, 0.05], 500, p_WP=p_WP)
    X_WH = hand.GetOutputPort("X_WH").Eval(context)
    R = RotationMatrix.MakeZRotation(math.pi / 2)
    np.testing.assert_allclose(X_WH.translation(),
                               p_WP + [0, 0, 0.05] + R @ (X_WH0.translation() - p_WP),
                               atol=1e-12)
    np.testing.assert_allclose(X_WH.rotation().matrix(), (R @ X_WH0.rotation()).matrix(),
                               atol=1e-12)


@pytest.mark.parametrize("p_WP", [None, [0.7, 0.1, 0.4]])
def test_the_hand_target_twist_is_its_rate_of_motion(p_WP):
    _, _, path = hand_after([0.3, -0.2, 0.4, 0.01, 0, 0], 20, p_WP, max_angular_speed=2.0)
    before, after, V = path[10]
    R_delta = after.rotation() @ before.rotation().inverse()
    w = RollPitchYaw(R_delta).vector() / PERIOD  # small rotation: ~ its rotation vector
    np.testing.assert_allclose(V[:3], w, rtol=2e-2)
    assert np.linalg.norm(V[:3]) > 1.9  # turns at its cap, 2 rad/s
    v = (after.translation() - before.translation()) / PERIOD
    np.testing.assert_allclose(V[3:], v, atol=2e-2 * np.linalg.norm(v) + 1e-12)


@pytest.mark.parametrize("command", [None, [0, 0, 0, np.nan, 0, 0]])
def test_the_hand_target_holds_without_a_command_or_with_a_non_finite_one(command):
    hand, context, _ = hand_after(command, 10)
    assert hand.GetOutputPort("X_WH").Eval(context).IsExactlyEqualTo(X_WH0)


@pytest.mark.parametrize("kwargs, message", [
    ({"X_WH0": [0.6, 0, 0.5]}, "LiveHandTarget.X_WH0: expected a RigidTransform"),
    ({"period": 0.0}, "LiveHandTarget.period"),
    ({"max_linear_speed": -1.0}, "LiveHandTarget.max_linear_speed"),
    ({"p_WP": [0.1, 0.2]}, "LiveHandTarget.p_WP: expected a list of 3 finite numbers"),
])
def test_bad_hand_target_arguments_name_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LiveHandTarget(**{"X_WH0": X_WH0, "period": PERIOD, **kwargs})


# ---------------------------------------------------------------- the controls


GAINS = {"k_d": 0.9, "k_V": 5.0, "c_V": [0.0] * 6}


def test_keys_move_the_hand_target_one_step_per_press(meshcat):
    controls = teleop.TeleopControls(meshcat, GAINS)
    press(meshcat, "KeyW", 3)  # +x
    press(meshcat, "KeyQ", 2)  # -z
    press(meshcat, "KeyJ", 5)  # +yaw
    offset = controls.poll(0.05).hand_offset
    np.testing.assert_allclose(offset, [0, 0, math.radians(5), 0.003, 0, -0.002], atol=1e-15)
    press(meshcat, "KeyS")
    np.testing.assert_allclose(controls.poll(0.05).hand_offset[3], 0.002, atol=1e-15)


def test_a_gamepad_stick_moves_the_hand_target_at_its_speed(meshcat):
    controls = teleop.TeleopControls(meshcat, GAINS)
    assert not np.any(controls.poll(0.5).hand_offset)  # no gamepad yet
    gamepad(meshcat, [0.05, -1.0, 0.0, 0.0])  # left stick fully up, a little right (deadzone)
    np.testing.assert_allclose(controls.poll(0.5).hand_offset,
                               [0, 0, 0, 0.5 * teleop.GAMEPAD_SPEED[1] * 1e-3, 0, 0],
                               atol=1e-15)
    gamepad(meshcat, [0.0, -0.3, 0.0, 0.0])  # part way: 0.3 -> (0.3 - 0.15) / 0.85
    x = controls.poll(0.01).hand_offset[3]
    assert x == pytest.approx(0.025 + 0.01 * 50e-3 * 0.15 / 0.85, abs=1e-12)  # sub-step kept
    assert meshcat.GetSliderValue("hand x (mm)") == 25.0  # shown rounded to its step


def test_buttons_switch_rearm_reset_and_stop_once_per_press(meshcat):
    controls = teleop.TeleopControls(meshcat, GAINS)
    press(meshcat, "Digit2")
    press(meshcat, "Digit4")  # of two in one poll, the later in LIVE_COMPENSATIONS
    press(meshcat, "KeyR")
    first, second = controls.poll(0.05), controls.poll(0.05)
    assert (first.compensation, first.rearm, first.reset, first.stop) == (
        "hybrid", True, False, False)
    assert (second.compensation, second.rearm) == (None, False)
    press(meshcat, "Backspace")
    press(meshcat, "Escape")
    third = controls.poll(0.05)
    assert third.reset and third.stop


def test_gain_sliders_report_only_what_moved(meshcat):
    controls = teleop.TeleopControls(meshcat, GAINS)
    assert controls.poll(0.05).gains == {}
    drag(meshcat, teleop.GAIN_SLIDERS["k_V"][0], 12.5)
    assert controls.poll(0.05).gains == {"k_V": 12.5}
    assert controls.poll(0.05).gains == {}


def test_read_outs_show_the_deviation_and_close_removes_every_control(meshcat):
    controls = teleop.TeleopControls(meshcat, GAINS)
    controls.show(np.array([math.radians(2.5), 0, 0, 0.003, 0.004, 0.0]), "autonomous", 1,
                  realtime_rate=0.98)
    shown = {name: meshcat.GetSliderValue(label) for name, (label, _) in teleop.READOUTS.items()}
    assert shown == pytest.approx({"position_mm": 5.0, "orientation_deg": 2.5,
                                   "compensation": 3.0, "fault": 1.0, "realtime_rate": 0.98})
    controls.close()
    assert meshcat.GetSliderNames() == [] and meshcat.GetButtonNames() == []


def test_the_key_map_lists_every_binding_once():
    keys = [keys for keys, _ in teleop.key_map()]
    assert len(keys) == len(teleop.HAND_AXES) + len(teleop.COMPENSATION_BUTTONS) + 3
    assert keys[:3] == ["W / S", "A / D", "E / Q"]
    codes = [code for axis in teleop.HAND_AXES for code in (axis.increment_key,
                                                             axis.decrement_key)]
    codes += [key for _, key in (teleop.STOP, teleop.REARM, teleop.RESET,
                                 *teleop.COMPENSATION_BUTTONS.values())]
    assert len(set(codes)) == len(codes)


# ---------------------------------------------------------------- a session, headless

SESSION = ALONG_Y_SCENARIO + """
name: session
compensation: none
start_offset: [0.0, 0.0, 0.006]
controller: {c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type}
hand: {grasp_time: 0.3}
faults: [{kind: saturation, start: 6.0, duration: 0.05}]
"""
"""The translational fixture along world y, the TCP starting 6 mm off it along z, no
compensation; a saturated sensor at 6 s latches the controller's fault."""


def snapshot(session):
    context = session.simulator.get_context()
    station = session.station.GetMyContextFromRoot(context)
    X_WH = session.hand.GetOutputPort("X_WH").Eval(session.hand.GetMyContextFromRoot(context))
    q = session.station.GetOutputPort("robot_state").Eval(station)[:6]
    return {"time": session.time, "X_WH": RigidTransform(X_WH),
            "p_WC": session.station.X_WC(q).translation(),
            "e_V": session.station.GetOutputPort("e_V").Eval(station).copy(),
            "wrench": session.station.GetOutputPort("wrench").Eval(station).copy(),
            "fault": int(session.station.GetOutputPort("fault").Eval(station)[0]),
            "settings": session.compensator.settings(context),
            "drawn": all(session.meshcat.HasPath(path) for path in (HAND_PATH, "/vfdrake/fixture"))}


def advance(session, seconds):
    """``seconds`` of steps (one poll period each)."""
    for _ in range(round(seconds / session.poll_period)):
        assert session.step()


@pytest.fixture(scope="module")
def session_run(tmp_path_factory):
    """Drives a session as a user would, at a test-only rate (as fast as possible); returns
    the snapshots after each stage, the session's TrialResult and its replay path."""
    meshcat = quiet_meshcat()
    session = InteractiveSession(ParseScenario(SESSION), meshcat, realtime_rate=0.0)
    shots = {"start": snapshot(session)}
    for stage, keys, seconds in (
            ("held", [], 1.0),                    # the hand holds still; nothing corrects
            ("pushed_along", [("KeyA", 30)], 2.0),    # +30 mm along y, along the fixture
            ("autonomous", [("Digit3", 1)], 1.5),     # switch to autonomous compensation
            ("pushed_across", [("KeyW", 20)], 1.5),   # +20 mm along x, across the fixture
            ("latched", [], 0.3),                 # the sensor saturates at 6 s
            ("rearmed", [("KeyR", 1)], 0.3),
            ("reset", [("Backspace", 1)], 0.05),
            ("after_reset", [], 0.75)):
        for key, times in keys:
            press(meshcat, key, times)
        advance(session, seconds)
        shots[stage] = snapshot(session)
    press(meshcat, "Escape")
    assert not session.step()
    replay = tmp_path_factory.mktemp("session") / "session.html"
    trial = session.finish(replay)
    yield shots, trial, replay
    meshcat.DeleteAddedControls()


@pytest.mark.slow
def test_keys_moved_the_hand_target_as_commanded(session_run):
    shots, _, _ = session_run
    X_WH0 = shots["start"]["X_WH"]
    for stage, offset in (("held", [0, 0, 0]), ("pushed_along", [0, 0.03, 0]),
                          ("pushed_across", [0.02, 0.03, 0])):
        X_WH = shots[stage]["X_WH"]
        np.testing.assert_allclose(X_WH.translation() - X_WH0.translation(), offset,
                                   atol=1e-12)
        np.testing.assert_allclose(X_WH.rotation().matrix(), X_WH0.rotation().matrix(),
                                   atol=1e-12)


@pytest.mark.slow
def test_the_tcp_followed_the_hand_along_the_fixture_not_across_it(session_run):
    shots, _, _ = session_run
    start, along, across = (shots[s]["p_WC"] for s in ("held", "pushed_along", "autonomous"))
    assert along[1] - start[1] > 0.02  # most of the 30 mm along y in 2 s
    assert abs(along[0] - start[0]) < 5e-4  # not along x
    pushed = shots["pushed_across"]
    assert pushed["wrench"][3] > 3.0  # the sensor feels the push along x (N) ...
    assert abs(pushed["p_WC"][0] - across[0]) < 5e-4  # ... and the TCP does not move along x
    assert abs(pushed["p_WC"][1] - across[1]) < 2e-3


@pytest.mark.slow
def test_switching_to_autonomous_took_the_tcp_back_to_the_fixture(session_run):
    shots, _, _ = session_run
    position_error = {stage: 1e3 * np.linalg.norm(shot["e_V"][3:])
                      for stage, shot in shots.items()}
    assert shots["pushed_along"]["settings"].compensation == "none"
    assert position_error["pushed_along"] > 5.0  # mm: none leaves the 6 mm offset
    assert shots["autonomous"]["settings"].compensation == "autonomous"
    assert position_error["autonomous"] < 0.5


@pytest.mark.slow
def test_rearm_cleared_the_latched_fault(session_run):
    shots, _, _ = session_run
    assert shots["pushed_across"]["fault"] == 0
    assert shots["latched"]["fault"] == 1  # SATURATED
    assert shots["rearmed"]["fault"] == 0


@pytest.mark.slow
def test_reset_started_over_keeping_the_live_settings(session_run):
    shots, _, _ = session_run
    reset, start = shots["reset"], shots["start"]
    assert reset["time"] == pytest.approx(0.05)
    assert reset["X_WH"].IsExactlyEqualTo(start["X_WH"])
    np.testing.assert_allclose(reset["p_WC"], start["p_WC"], atol=5e-4)  # back from 30 mm
    assert reset["settings"].compensation == "autonomous"
    assert 1e3 * np.linalg.norm(shots["after_reset"]["e_V"][3:]) < 5.0  # correcting again


@pytest.mark.slow
def test_stop_gives_the_session_since_the_reset_and_its_replay(session_run):
    shots, trial, replay = session_run
    assert trial.times[0] == 0.0 and trial.sim_seconds == pytest.approx(0.8)
    assert trial.times[-1] == pytest.approx(0.8)
    assert trial.fault_code == 0 and 0.0 < trial.metrics["mean_position_error_mm"] < 6.5
    assert replay.read_text().startswith("<!DOCTYPE html>")
    assert shots["after_reset"]["drawn"]  # the hand target beside the fixture scene


@pytest.mark.slow
def test_in_the_pivot_scenario_turning_the_hand_pivots_the_tool_about_its_tip(meshcat):
    scenario = LoadScenario(resources.MODELS_DIR / "scenarios" / "rotational.yaml")
    session = InteractiveSession(scenario, meshcat, realtime_rate=0.0)
    advance(session, 0.5)
    press(meshcat, "KeyJ", 30)  # +30 deg of yaw, about world z through the tool tip
    advance(session, 3.0)
    station = session.station.GetMyContextFromRoot(session.simulator.get_context())
    X_WC = session.station.X_WC(session.station.GetOutputPort("robot_state").Eval(station)[:6])
    X_WC0 = session.station.X_WC0
    turn = RollPitchYaw(X_WC.rotation() @ X_WC0.rotation().inverse()).vector()
    assert math.degrees(turn[2]) == pytest.approx(30.0, abs=2.0)
    np.testing.assert_allclose(turn[:2], 0.0, atol=math.radians(0.5))
    np.testing.assert_allclose(X_WC.translation(), X_WC0.translation(), atol=1e-3)  # the tip
    session.finish()


def test_a_session_needs_a_live_compensation(meshcat, compensation_registry):
    compensation_registry.register("my_law", lambda params, period: None)  # not a live one
    scenario = ParseScenario(ALONG_Y_SCENARIO + "compensation: hybrid\n")
    scenario.compensation = "my_law"
    with pytest.raises(ValueError, match="compensation: expected one of \\('none', 'manual'"):
        InteractiveSession(scenario, meshcat)


@pytest.mark.slow
def test_a_session_stopped_before_the_grasp_says_so(meshcat):
    session = InteractiveSession(ParseScenario(SESSION), meshcat, realtime_rate=0.0)
    session.step()
    with pytest.raises(ValueError, match="before the hand's grasp"):
        session.finish()


# ---------------------------------------------------------------- the command


def test_interactive_needs_meshcat(tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(SESSION)
    assert main(["run", str(scenario), "--interactive"]) == 2
    assert "--interactive needs --meshcat" in capsys.readouterr().err


@pytest.mark.slow
def test_run_interactive_writes_the_sessions_metrics_and_replay(monkeypatch, tmp_path, capsys):
    polls = []
    poll = teleop.TeleopControls.poll

    def stop_after_a_second(self, dt):  # a user pressing Stop 1 s (20 polls) in
        polls.append(dt)
        if len(polls) == 20:
            press(self._meshcat, "Escape")
        return poll(self, dt)

    monkeypatch.setattr(teleop.TeleopControls, "poll", stop_after_a_second)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(SESSION)
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--meshcat", "--interactive", "--out", str(out)]) == 0
    printed = capsys.readouterr()
    url, metrics = printed.out.split("\n", 1)
    assert url.startswith("Meshcat: http")
    assert json.loads(metrics) == json.loads((out / "metrics.json").read_text())
    assert (out / "session.html").exists()
    assert "W / S" in printed.err and "real-time rate" in printed.err
    assert interactive.POLL_PERIOD * len(polls) == pytest.approx(1.0)


def test_another_arm_is_pushed_along_its_fixture_by_the_keys(meshcat):
    """Any scenario: the 7-DOF test arm (issue 14's robot field) follows the hand along y."""
    scenario = LoadScenario(resources.MODELS_DIR / "scenarios" / "test_arm7_translational.yaml")
    session = InteractiveSession(scenario, meshcat, realtime_rate=0.0)
    advance(session, 0.6)
    press(meshcat, "KeyA", 20)  # +y (A; D is -y), along the fixture
    advance(session, 2.0)
    station = session.station.GetMyContextFromRoot(session.simulator.get_context())
    q = session.station.GetOutputPort("robot_state").Eval(station)[:7]
    moved = session.station.X_WC(q).translation() - session.station.X_WC0.translation()
    assert moved[1] > 0.005 and abs(moved[0]) < 5e-4 and abs(moved[2]) < 5e-4
    assert session.finish().fault_code == 0


@pytest.mark.slow
def test_pushing_by_hand_along_a_path_fixture_slides_the_tool_along_the_curve(meshcat):
    scenario = LoadScenario(resources.MODELS_DIR / "scenarios" / "path_arc.yaml")
    session = InteractiveSession(scenario, meshcat, realtime_rate=0.0)
    assert meshcat.HasPath("/vfdrake/guidance/path")
    advance(session, 0.5)
    press(meshcat, "KeyA", 30)  # the hand 30 mm along +y: the arc's tangent at its start
    advance(session, 2.5)
    station = session.station.GetMyContextFromRoot(session.simulator.get_context())
    s, fraction = session.station.GetOutputPort("progress").Eval(station)
    assert s > 0.01 and fraction == pytest.approx(s / session.station.guided_fixture.path.length)
    e_V = session.station.GetOutputPort("e_V").Eval(station)
    assert np.linalg.norm(e_V[3:]) < 1e-3  # on the curve, within a millimetre
    session.finish()
