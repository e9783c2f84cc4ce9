"""The two-process rehearsal: ``vfdrake rehearse`` plays the robot side (the 7-DOF test arm
behind Drake's LCM-simulated iiwa or the Panda's messages, the mini45 as a Net F/T, the
surgeon), ``vfdrake run --hardware`` is the controller, LCM over tcpq://127.0.0.1 through
the project's relay; this test process listens on the same bus to see the arm held.

Real time on a shared machine: the scenario allows 20 consecutive deadline misses and
0.2 s of robot-status age (a loaded CI box stalls a process for tens of ms)."""

import dataclasses
import json
import os
import pathlib
import re
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from vfdrake.experiments.runner import simulate
from vfdrake.hardware.tcpq_relay import TcpqRelay
from vfdrake.sim.scenario import ParseScenario
from vfdrake.testing import DRAKE_MODELS_SKIP_REASON, have_drake_models

ROOT = pathlib.Path(__file__).resolve().parents[1]
ARM7 = (ROOT / "models/scenarios/test_arm7_translational.yaml").read_text()
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _scenario_text(url, kind="iiwa", duration=3.0, wrench_source="ft_sensor", base=ARM7,
                   mode=None):
    mode = mode or ("velocity" if kind == "panda" else "position")
    text = re.sub(r"(?m)^duration: .*$", f"duration: {duration}", base)
    text = re.sub(r"(?m)^  wrench_source: .*$", f"  wrench_source: {wrench_source}", text)
    return text + f"""
hardware:
  lcm_buses: {{default: {{lcm_url: "{url}"}}}}
  arm_driver: {{kind: {kind}, control_mode: {mode}, status_timeout: 0.2}}
  ft: {{netft: {{address: 127.0.0.1, port: {_free_udp_port()}}}}}
  realtime: {{max_consecutive_misses: 20, startup_timeout: 20.0}}
"""


class Rehearsal:
    """A relay, the rehearsal and the controller as subprocesses, and a listener on the
    arm's channels; ``run()`` returns the controller's CompletedProcess-like result."""

    def __init__(self, tmp_path, kind="iiwa", duration=3.0, faults=(),
                 wrench_source="ft_sensor", base=ARM7, mode=None):
        self.tmp_path, self.kind, self.faults, self.mode = tmp_path, kind, faults, mode
        self.wrench_source, self.base = wrench_source, base
        self.duration = duration
        self.out = tmp_path / "out"
        self.commands, self.status = [], []

    def run(self, signal_after=None):
        with TcpqRelay(max_duration=300.0) as relay:
            text = _scenario_text(relay.url, self.kind, self.duration, self.wrench_source,
                                  self.base, self.mode)
            self.scenario = ParseScenario(text)
            path = self.tmp_path / "scenario.yaml"
            path.write_text(text)
            self.listener = listener = DrakeLcm(relay.url)
            status_channel, command_channel = self.scenario.hardware.arm_driver.channels()
            listener.Subscribe(command_channel, self.commands.append)
            listener.Subscribe(status_channel, self.status.append)
            robot = subprocess.Popen(
                [sys.executable, "-m", "vfdrake.cli", "rehearse", str(path),
                 *sum((["--fault", fault] for fault in self.faults), [])],
                env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            try:
                controller = subprocess.Popen(
                    [sys.executable, "-m", "vfdrake.cli", "run", str(path), "--hardware",
                     "--armed", "--out", str(self.out)],
                    env=ENV, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                    text=True)
                self._pump(controller, signal_after)
                self.stdout, self.stderr = controller.communicate(timeout=60)
                self.returncode = controller.returncode
                end = time.monotonic() + 0.2  # the hold outlives the controller's loop
                while time.monotonic() < end:
                    listener.HandleSubscriptions(10)
            finally:
                robot.terminate()
                robot.wait(timeout=30)
        return self

    def _assert_position_hold(self, command_type, status_type, measured_field):
        """The last commands are one position, a received status's ``measured_field``,
        the command's utime that status's."""
        last = [command_type.decode(data) for data in self.commands[-5:]]
        for command in last:
            assert command.joint_position == last[-1].joint_position
        statuses = {status.utime: status for status in map(status_type.decode, self.status)}
        measured = getattr(statuses[last[-1].utime], measured_field)
        np.testing.assert_array_equal(last[-1].joint_position, measured)

    def _pump(self, controller, signal_after):
        """Listens on the bus until the controller exits (at most 120 s)."""
        start = time.monotonic()
        sent = False
        while controller.poll() is None and time.monotonic() - start < 120:
            self._listener_pump()
            if signal_after and not sent and self._armed_for(signal_after[1]):
                controller.send_signal(signal_after[0])
                sent = True

    def _listener_pump(self):
        self.listener.HandleSubscriptions(10)

    def _armed_for(self, seconds):
        """The controller has sent commands for about ``seconds`` s."""
        return len(self.commands) > 200 * seconds

    @property
    def metrics(self):
        return json.loads((self.out / "metrics.json").read_text())

    def assert_held(self):
        """The controller's last commands on the bus are one hold, sent again and again
        until the process ended: the iiwa's and the Panda's in position mode, the arm's
        measured position in a status it received (the command carries that status's
        utime); the Panda's in velocity mode, zero velocity. And the replay is written."""
        assert len(self.commands) > 10, "no commands seen on the bus"
        if self.kind == "panda" and self.mode != "position":
            for command in map(lcmt_panda_command.decode, self.commands[-5:]):
                assert command.num_joint_velocity > 0
                assert list(command.joint_velocity) == [0.0] * command.num_joint_velocity
        elif self.kind == "panda":
            self._assert_position_hold(lcmt_panda_command, lcmt_panda_status, "joint_position")
        else:
            self._assert_position_hold(lcmt_iiwa_command, lcmt_iiwa_status,
                                       "joint_position_measured")
        assert (self.out / f"{self.scenario.name}.html").stat().st_size > 10_000  # replay


@pytest.fixture
def rehearsal(tmp_path):
    return lambda **kwargs: Rehearsal(tmp_path, **kwargs)


def _simulated_mean_position_error_mm(scenario, kind="iiwa"):
    """The simulated run's mean |e_V| (mm). The rehearsal plays the Panda's velocity mode
    with the project's JointVelocityServo, so its simulated twin runs that drive (Drake's
    Panda scenario's own, inverse dynamics, is torque-controlled: 0.00096 mm against the
    servo's 0.0084 mm over 3 s, measured 2026-12-25)."""
    if kind == "panda":
        scenario = dataclasses.replace(scenario, robot=dataclasses.replace(
            scenario.robot, driver="joint_velocity_servo"))
    return simulate(scenario).metrics["mean_position_error_mm"]


def test_the_rehearsed_iiwa_tracks_the_translational_scenario_as_the_simulation(rehearsal):
    run = rehearsal(kind="iiwa").run()
    assert run.returncode == 0, run.stderr
    metrics = run.metrics
    assert metrics["fault_code"] == 0 and metrics["armed"] is True
    simulated = _simulated_mean_position_error_mm(run.scenario)
    assert metrics["mean_position_error_mm"] <= 2.0 * simulated, (metrics, simulated)
    assert metrics["realtime"]["ticks"] == 600
    assert metrics["ft_records"]["received"] > 1000
    assert json.loads(run.stdout) == metrics  # printed as written
    run.assert_held()


@pytest.mark.slow
def test_the_rehearsed_panda_tracks_the_translational_scenario_as_the_simulation(rehearsal):
    run = rehearsal(kind="panda").run()
    assert run.returncode == 0, run.stderr
    simulated = _simulated_mean_position_error_mm(run.scenario, "panda")
    assert run.metrics["mean_position_error_mm"] <= 2.0 * simulated, (run.metrics, simulated)
    run.assert_held()


@pytest.mark.slow
def test_the_rehearsed_panda_in_position_mode_tracks_as_the_simulation(rehearsal):
    """The Panda's position mode: JointCommandIntegrator's bounded positions, followed by the
    rehearsal's position loop around its velocity servo; the hold is the measured position."""
    run = rehearsal(kind="panda", mode="position").run()
    assert run.returncode == 0, run.stderr
    simulated = _simulated_mean_position_error_mm(run.scenario, "panda")
    assert run.metrics["mean_position_error_mm"] <= 2.0 * simulated, (run.metrics, simulated)
    run.assert_held()


@pytest.mark.slow
def test_the_rehearsed_iiwa_without_a_wrist_sensor_tracks_through_its_external_torque(
        rehearsal):
    """robot.wrench_source: observer on hardware: the hand's wrench from the iiwa's
    torque_external (the rehearsal adds the hand's J^T F) through J_WC."""
    run = rehearsal(kind="iiwa", wrench_source="observer").run()
    assert run.returncode == 0, run.stderr
    metrics = run.metrics
    assert metrics["ft_records"]["received"] == 0
    assert metrics["mean_position_error_mm"] < 0.5, metrics
    run.assert_held()


@pytest.mark.slow
@pytest.mark.skipif(not have_drake_models(), reason=DRAKE_MODELS_SKIP_REASON)
@pytest.mark.parametrize("kind, file, mode", [
    ("iiwa", "iiwa14_translational.yaml", None), ("panda", "panda_translational.yaml", None),
    ("panda", "panda_translational.yaml", "position")])
def test_drakes_iiwa14_and_panda_models_track_as_in_simulation(rehearsal, kind, file, mode):
    """With DRAKE_MODELS: Drake's own iiwa14 and Panda (with its hand) in place of the test
    arm (each scenario's observer becomes the arm's torque_external). The Panda's finger
    joints are not in its driver's status (a gripper is driven apart): the controller's
    model holds them at their defaults, the rehearsal's servo holds them where they are."""
    base = (ROOT / "models/scenarios" / file).read_text()
    source = re.search(r"(?m)^  wrench_source: (\S+)", base)
    run = rehearsal(kind=kind, base=base, mode=mode,
                    wrench_source=source.group(1) if source else "ft_sensor").run()
    assert run.returncode == 0, run.stderr
    simulated = _simulated_mean_position_error_mm(run.scenario, kind)
    assert run.metrics["mean_position_error_mm"] <= 2.0 * simulated, (run.metrics, simulated)
    run.assert_held()


FAULTS = [
    ("status:1.0:1:4", "SENSOR_FAULT"),
    ("missing:1.0", "STALE_ROBOT_STATUS"),
    ("late:1.0:2:0.5", "STALE_ROBOT_STATUS"),
    ("drop:1.0:1:0.5", "RECORDS_LOST"),
    ("freeze:1.0:1", "STALE"),
    ("delay:1.0:1:0.3", "STALE"),
    ("saturate:1.0:1", "SATURATED"),
]


@pytest.mark.parametrize("fault, name", [
    FAULTS[0], *[pytest.param(*fault, marks=pytest.mark.slow) for fault in FAULTS[1:]]])
def test_each_injected_fault_latches_with_its_reason_holds_and_exits_3(rehearsal, fault, name):
    run = rehearsal(faults=[fault]).run()
    assert run.returncode == 3, run.stderr
    metrics = run.metrics
    assert metrics["fault_name"] == name
    assert metrics["fault_reason"]
    assert f"{name} (code {metrics['fault_code']})" in run.stderr
    run.assert_held()


@pytest.mark.parametrize("number, code", [
    (signal.SIGTERM, 143), pytest.param(signal.SIGINT, 130, marks=pytest.mark.slow)])
def test_an_interrupted_session_holds_and_writes_its_results(rehearsal, number, code):
    run = rehearsal(duration=20.0).run(signal_after=(number, 1.5))
    assert run.returncode == code, run.stderr
    assert run.metrics["session_seconds"] < 19.0
    run.assert_held()
