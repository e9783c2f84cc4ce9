"""A hardware session in one process over memq://
(vfdrake.experiments.hardware_session): the start-up
wait and its timeouts, held until armed, the hold on every exit path, the real-time latches;
the scenario's hardware: field and the CLI's one-line errors."""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_iiwa_command
from pydrake.lcm import DrakeLcm

from vfdrake.cli import main
from vfdrake.config.hardware import RealtimeParams
from vfdrake.experiments import hardware_session as session
from vfdrake.experiments.hardware_session import HardwareStartupError, run_session
from vfdrake.hardware import realtime
from vfdrake.hardware.realtime import SessionFault, StatusWatch, TickTimes
from vfdrake.sim.scenario import ParseScenario
from vfdrake.testing import iiwa_status_message

ROOT = pathlib.Path(__file__).resolve().parents[1]
ARM7 = (ROOT / "models/scenarios/test_arm7_translational.yaml").read_text()
Q0 = [0.0, 0.8, 0.0, 1.5, 0.0, 0.84, 0.0]


def _scenario(ft="{kind: lcm, netft: {stale_timeout: 0.5}}",
              realtime="{startup_timeout: 0.2, max_consecutive_misses: 1000}", duration=0.3,
              base=ARM7):
    return ParseScenario(base.replace("duration: 12.0", f"duration: {duration}") + f"""
hardware:
  lcm_buses: {{default: {{lcm_url: "memq://"}}}}
  arm_driver: {{kind: iiwa, status_timeout: 0.2}}
  ft: {ft}
  realtime: {realtime}
""")


def _status(utime, q=Q0):
    return iiwa_status_message(q, utime).encode()


def _wrench(utime, fz=0.0):
    message = lcmt_force_torque()
    message.timestamp = utime
    message.fx, message.fy, message.fz, message.tx, message.ty, message.tz = 0, 0, fz, 0, 0, 0
    return message.encode()


class FakeRobot:
    """The robot side, played from the session's own loop (its ``arm_request`` hook is
    polled each tick until armed): one status and one F/T message per tick, until
    ``silent_after`` ticks; ``fail`` (an exception) raised at tick ``fail_at``."""

    def __init__(self, lcm, silent_after=math.inf, fz=0.0, fail=None, fail_at=20, arm_at=None):
        self.lcm, self.silent_after, self.fz = lcm, silent_after, fz
        self.fail, self.fail_at, self.arm_at = fail, fail_at, arm_at
        self.ticks = 0
        self.commands = []
        lcm.Subscribe("IIWA_COMMAND", self.commands.append)

    def publish(self):
        utime = 5000 * self.ticks
        self.lcm.Publish("IIWA_STATUS", _status(utime))
        self.lcm.Publish("FT_SENSOR", _wrench(utime, self.fz))

    def __call__(self):
        self.ticks += 1
        if self.fail is not None and self.ticks == self.fail_at:
            raise self.fail
        if self.ticks < self.silent_after:
            self.publish()
        return self.arm_at is not None and self.ticks >= self.arm_at


@pytest.fixture
def publish_at_startup(monkeypatch):
    """Makes the session's start-up wait see what ``publish()`` sends (memq delivers only
    to the subscribers that exist when a message is published)."""
    calls = []
    wait = session.wait_for_first_data

    def wait_after_publishing(*args, **kwargs):
        for publish in calls:
            publish()
        return wait(*args, **kwargs)

    monkeypatch.setattr(session, "wait_for_first_data", wait_after_publishing)
    return calls


def _session(publish_at_startup, scenario, robot_kwargs=None, **kwargs):
    lcm = DrakeLcm("memq://")
    robot = FakeRobot(lcm, **(robot_kwargs or {}))
    publish_at_startup.append(robot.publish)
    result = run_session(scenario, arm_request=robot, lcm={"default": lcm}, **kwargs)
    result.hold.stop()
    return result, robot


def _held_at_measured(result):
    message = lcmt_iiwa_command.decode(result.hold.message)
    np.testing.assert_allclose(message.joint_position, Q0)
    assert result.hold.count >= 1
    assert result.metrics["hold_published"] is True


def test_a_session_that_runs_its_duration_held_ends_ok_and_holds(publish_at_startup):
    result, robot = _session(publish_at_startup, _scenario())
    assert result.metrics["fault_code"] == 0 and result.interrupted is None
    assert result.metrics["armed"] is False
    assert result.metrics["realtime"]["ticks"] == 60  # 0.3 s at 200 Hz
    for data in robot.commands:  # never armed: every command was the measured position
        np.testing.assert_allclose(lcmt_iiwa_command.decode(data).joint_position, Q0)
    assert len(robot.commands) >= 50
    _held_at_measured(result)


@pytest.mark.parametrize("prime_lead", [0.0, 0.0007])
def test_a_session_with_a_warm_twin_ticks_it_between_its_own_ticks(publish_at_startup,
                                                                   prime_lead):
    result, robot = _session(publish_at_startup, _scenario(
        realtime="{startup_timeout: 0.2, max_consecutive_misses: 1000, spin: 0.005, "
                 f"warm_period: 0.0005, prime_lead: {prime_lead}}}"))
    realtime_figures = result.metrics["realtime"]
    ticks = realtime_figures["ticks"]
    assert result.metrics["fault_code"] == 0 and ticks == 60
    assert realtime_figures["warm_ticks"] >= ticks
    primes = realtime_figures["primes"]
    assert ticks - 1 <= primes <= ticks if prime_lead else primes == 0
    # One command a tick and the hold's: the twin's own (as many again) stay on its bus, and
    # priming sends none.
    assert 50 <= len(robot.commands) <= ticks + 3
    _held_at_measured(result)


def test_silent_robot_status_latches_stale_robot_status_and_holds(publish_at_startup):
    result, _ = _session(publish_at_startup, _scenario(duration=2.0), {"silent_after": 20})
    assert result.metrics["fault_name"] == "STALE_ROBOT_STATUS"
    assert result.metrics["fault_code"] == SessionFault.STALE_ROBOT_STATUS
    assert "status stopped arriving" in result.metrics["fault_reason"]
    assert 0.1 < result.metrics["fault_time_s"] < 2.0  # silent from 0.1 s, 0.2 s allowed
    _held_at_measured(result)


def test_a_saturated_lcm_wrench_latches_the_controller_and_holds(publish_at_startup):
    scenario = _scenario(ft="{kind: lcm, netft: {saturation_counts: 1000000, "
                            "stale_timeout: 0.5}}")
    result, _ = _session(publish_at_startup, scenario, {"fz": 5.0}, armed=True)  # 1e6 counts = 1 N
    assert result.metrics["fault_name"] == "SATURATED"
    _held_at_measured(result)


def test_missed_deadlines_latch_once_armed(publish_at_startup):
    scenario = _scenario(realtime="{deadline: 0.0001, max_consecutive_misses: 2, "
                                  "startup_timeout: 0.2}")
    result, _ = _session(publish_at_startup, scenario, {"arm_at": 10})
    assert result.metrics["fault_name"] == "MISSED_DEADLINES"
    assert result.metrics["realtime"]["deadline_misses"] >= 10  # counted while held too
    _held_at_measured(result)


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
def test_an_exception_or_interrupt_in_the_loop_holds_and_keeps_the_results(
        publish_at_startup, error):
    result, _ = _session(publish_at_startup, _scenario(), {"fail": error})
    assert result.interrupted is error
    assert result.times.size > 0 and result.metrics["realtime"]["ticks"] > 0
    _held_at_measured(result)


def test_no_robot_and_no_sensor_is_a_startup_error_naming_both():
    with pytest.raises(HardwareStartupError, match=r"no robot status on LCM channel "
                       r"IIWA_STATUS and no F/T record from LCM channel FT_SENSOR within 0.2 s"):
        run_session(_scenario(), lcm={"default": DrakeLcm("memq://")})


def test_a_robot_without_its_sensor_is_a_startup_error_naming_the_sensor(publish_at_startup):
    lcm = DrakeLcm("memq://")
    publish_at_startup.append(lambda: lcm.Publish("IIWA_STATUS", _status(0)))
    with pytest.raises(HardwareStartupError, match=r"^no F/T record from LCM channel FT_SENSOR"):
        run_session(_scenario(), lcm={"default": lcm})


def test_the_status_watch_counts_lost_status_by_its_time_stamps():
    lcm = DrakeLcm("memq://")
    watch = StatusWatch(lcm, "S", clock=iter(range(100)).__next__)
    for utime in (0, 5000, 10000, 25000, 30000, 0):  # two lost, then a restarted sender
        lcm.Publish("S", _status(utime))
    lcm.HandleSubscriptions(0)
    assert (watch.count, watch.lost) == (6, 2)
    assert watch.age(10.0) == 5.0


def test_tick_times_summarise_latency_jitter_and_misses():
    times = TickTimes(10)
    for k in range(4):  # due every 5 ms; ends 1, 2, 3, 7 ms after
        due = 0.005 * k
        times.record(due, due + 0.0005, due + 0.001 * (k + 1 if k < 3 else 7))
    summary = times.summary(deadline=0.005)
    assert summary["ticks"] == 4 and summary["deadline_misses"] == 1
    assert summary["latency_ms"]["max"] == pytest.approx(7.0)
    assert summary["latency_ms"]["p50"] == pytest.approx(2.5)
    assert summary["wake_ms"]["max"] == pytest.approx(0.5)
    assert summary["advance_ms"]["p50"] == pytest.approx(2.0)
    assert summary["jitter_ms"]["max"] == pytest.approx(0.0, abs=1e-9)


class FakeTime:
    """A clock that moves 10 us per reading and by each sleep, and an LCM that counts
    its pumps: what RealtimeLoop does while it waits for a tick."""

    def __init__(self):
        self.now, self.sleeps, self.pumps = 0.0, [], []

    def clock(self):
        self.now += 1e-5
        return self.now

    def sleep(self, seconds):
        self.sleeps.append((self.now, seconds))
        self.now += seconds

    def HandleSubscriptions(self, timeout):
        self.pumps.append(self.now)


@pytest.mark.parametrize("spin", [0.0, 0.002, 0.005])
def test_the_loop_sleeps_to_spin_seconds_before_a_tick_then_pumps_lcm_to_it(monkeypatch,
                                                                             spin):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    loop = realtime.RealtimeLoop(None, [fake], None, RealtimeParams(spin=spin), 1.0, 0.0,
                                 clock=fake.clock)
    due = 0.010
    loop._wait_until(due)
    assert due <= fake.now < due + 1e-4
    assert all(start + seconds <= due - spin + 1e-9 for start, seconds in fake.sleeps)
    pumps_in_spin = [t for t in fake.pumps if t > due - spin]
    assert len(pumps_in_spin) >= (spin / 1e-5) * 0.9  # every clock reading, busy
    if spin == 0.0:
        assert fake.sleeps[-1][0] + fake.sleeps[-1][1] == pytest.approx(due, abs=2e-5)


class FakeTwin:
    """A warm twin whose tick takes ``cost`` s of the FakeTime clock."""

    def __init__(self, fake, cost=3e-4):
        self.fake, self.cost, self.ticks = fake, cost, []

    def tick(self, status):
        self.ticks.append((self.fake.now, status))
        self.fake.now += self.cost


@pytest.mark.parametrize("spin", [0.0025, 0.005])
def test_the_loop_ticks_the_warm_twin_as_it_spins_until_its_guard(monkeypatch, spin):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    twin, watch = FakeTwin(fake), type("Watch", (), {"last_data": b"newest status"})()
    params = RealtimeParams(spin=spin, warm_period=5e-4, warm_guard=1e-3)
    loop = realtime.RealtimeLoop(None, [fake], watch, params, 1.0, 0.0, clock=fake.clock,
                                 warm=twin)
    due = 0.010
    loop._wait_until(due)
    assert due <= fake.now < due + 1e-4  # the twin never delays the tick
    starts = [start for start, _ in twin.ticks]
    assert all(status == b"newest status" for _, status in twin.ticks)
    assert due - spin <= min(starts) and max(starts) < due - params.warm_guard
    assert min(np.diff(starts)) >= params.warm_period
    assert len(starts) >= 0.8 * (spin - params.warm_guard) / params.warm_period
    assert all(start + seconds <= due - spin + 1e-9 for start, seconds in fake.sleeps)
    assert loop.warm_ticks == len(starts)


def test_the_loop_primes_once_a_tick_after_the_twin_within_its_lead(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    twin, watch = FakeTwin(fake), type("Watch", (), {"last_data": b"newest status"})()
    primes = []

    def prime():
        primes.append(fake.now)
        fake.now += 2e-4

    params = RealtimeParams(spin=0.005, warm_period=5e-4, warm_guard=1e-3, prime_lead=7e-4)
    loop = realtime.RealtimeLoop(None, [fake], watch, params, 1.0, 0.0, clock=fake.clock,
                                 warm=twin, prime=prime)
    for due in (0.010, 0.015):
        loop._wait_until(due)
        assert due <= fake.now < due + 1e-4
    assert len(primes) == loop.primes == 2
    for due, primed in zip((0.010, 0.015), primes):
        assert due - params.prime_lead <= primed < due
        last_twin_tick = max(start for start, _ in twin.ticks if start < due)
        assert last_twin_tick + twin.cost <= primed  # the prime comes after the twin
    unprimed = realtime.RealtimeLoop(None, [fake], watch, RealtimeParams(spin=0.005), 1.0, 0.0,
                                     clock=fake.clock, prime=prime)
    unprimed._wait_until(fake.now + 0.005)  # prime_lead 0: never
    assert len(primes) == 2 and unprimed.primes == 0


def test_no_warm_twin_ticks_before_the_first_status_or_with_no_warm_period(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    twin, watch = FakeTwin(fake), type("Watch", (), {"last_data": None})()
    for params in (RealtimeParams(spin=0.005, warm_period=5e-4), RealtimeParams(spin=0.005)):
        loop = realtime.RealtimeLoop(None, [fake], watch, params, 1.0, 0.0, clock=fake.clock,
                                     warm=twin)
        loop._wait_until(fake.now + 0.01)
        watch.last_data = b"status"  # the second loop has warm_period 0: still none
    assert twin.ticks == [] and loop.warm_ticks == 0


@pytest.mark.parametrize("extra, message", [
    ("", "hardware.arm_driver.kind: expected 'iiwa' or 'panda' (the arm's LCM driver; "
         "--hardware needs one), got ''"),
    ("hardware: {arm_driver: {kind: iiwa}, lcm_buses: {default: {lcm_url: 'tcpq://h'}}}",
     "hardware.lcm_buses.default.lcm_url: expected an LCM URL"),
    ("hardware: {arm_driver: {kind: iiwa}, lcm_buses: {default: {lcm_url: 'udp://x:1'}}}",
     "unknown provider 'udp'"),
    ("hardware: {arm_driver: {kind: iiwa, lcm_bus: lab}}",
     "hardware.arm_driver.lcm_bus: expected one of hardware.lcm_buses (default), got 'lab'"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {spin: 0.01}}",
     "hardware.realtime.spin: expected a number in [0, 0.005] s"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {warm_period: -0.001}}",
     "hardware.realtime.warm_period: expected a number in [0, 0.005] s"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {warm_guard: 0.1}}",
     "hardware.realtime.warm_guard: expected a number in [0, 0.005] s"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {warm_period: 0.0005, spin: 0.001}}",
     "hardware.realtime.warm_period: expected 0, or spin greater than warm_guard (0.001 s"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {prime_lead: 0.0005}}",
     "hardware.realtime.prime_lead: expected at most spin (0 s: the loop primes while it "
     "spins), got 0.0005"),
    ("hardware: {arm_driver: {kind: iiwa}, realtime: {spin: 0.005, warm_period: 0.0005, "
     "prime_lead: 0.002}}",
     "hardware.realtime.prime_lead: expected at most warm_guard (0.001 s: the warm twin's "
     "last tick comes before the prime), got 0.002"),
    ("hardware: {arm_driver: {kind: iiwa, max_position_step: 0.5}}",
     "hardware.arm_driver.max_position_step: expected a number in (0, 0.1] rad"),
])
def test_run_hardware_refuses_a_bad_hardware_section_in_one_line(tmp_path, capsys, extra,
                                                                 message):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(ARM7 + extra)
    assert main(["run", str(scenario), "--hardware"]) == 1
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1


def test_run_hardware_without_a_robot_exits_1_naming_what_did_not_arrive(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(ARM7 + """
hardware:
  arm_driver: {kind: panda}
  ft: {netft: {address: 127.0.0.1, port: 9}}
  realtime: {startup_timeout: 0.2}
""")
    run = subprocess.run([sys.executable, "-m", "vfdrake.cli", "run", str(scenario),
                          "--hardware", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 1
    assert run.stderr.strip().splitlines()[-1] == (
        "vfdrake run: error: no robot status on LCM channel PANDA_STATUS and no F/T record "
        "from the Net F/T at 127.0.0.1:9 within 0.2 s (hardware.realtime.startup_timeout)")
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_the_ft_chain_ticks_after_the_command_is_sent_and_the_loop_advances_through_it():
    """The station's wrench source updates at FT_CHAIN_OFFSET, after the command is on the
    wire: a record that came before a tick is not yet counted when that tick's command
    is published, and is by TICK_SETTLED_OFFSET (where the loop advances next)."""
    from pydrake.systems.analysis import Simulator

    from vfdrake.hardware.station import (
        FT_CHAIN_OFFSET,
        TICK_SETTLED_OFFSET,
        MakeHardwareStation,
    )
    from vfdrake.systems.drivers.arm_interface import COMMAND_OFFSET

    assert FT_CHAIN_OFFSET > 2 * COMMAND_OFFSET and TICK_SETTLED_OFFSET > FT_CHAIN_OFFSET
    lcm = DrakeLcm("memq://")
    station = MakeHardwareStation(_scenario(), {"default": lcm})
    commands = []
    lcm.Subscribe("IIWA_COMMAND", commands.append)
    simulator = Simulator(station)
    context = station.GetMyContextFromRoot(simulator.get_context())
    station.GetInputPort("hold").FixValue(simulator.get_mutable_context(), [1.0])
    simulator.Initialize()
    simulator.AdvanceTo(TICK_SETTLED_OFFSET)  # tick 0
    lcm.HandleSubscriptions(0)
    received = station.GetOutputPort("ft_records")
    for k in range(1, 4):
        sent, counted = len(commands), received.Eval(context)[0]
        lcm.Publish("IIWA_STATUS", _status(5000 * k))
        lcm.Publish("FT_SENSOR", _wrench(5000 * k))
        simulator.AdvanceTo(0.005 * k + 2 * COMMAND_OFFSET)
        lcm.HandleSubscriptions(0)
        assert len(commands) == sent + 1  # this tick's command is out...
        assert received.Eval(context)[0] == counted  # ... before its record is counted
        simulator.AdvanceTo(0.005 * k + TICK_SETTLED_OFFSET)
        assert received.Eval(context)[0] == counted + 1


class RecordingSimulator:
    """Records the times a RealtimeLoop advances to (on a FakeTime clock)."""

    def __init__(self, fake):
        self.fake, self.advances, self.time = fake, [], 0.0

    def get_context(self):
        return self

    def get_time(self):
        return self.time

    def AdvanceTo(self, t):
        self.advances.append((t, self.fake.now))
        self.time = t
        self.fake.now += 1e-4  # each advance takes 0.1 ms


def test_the_loop_times_the_tick_to_its_command_then_advances_through_the_rest(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    simulator = RecordingSimulator(fake)
    watch = StatusWatch(DrakeLcm("memq://"), "S", clock=fake.clock)
    watch.last_arrival = math.inf  # never stale
    loop = realtime.RealtimeLoop(simulator, [fake], watch, RealtimeParams(), 1.0, 2e-4,
                                 clock=fake.clock, settle_lag=6e-4)
    assert loop.run(0.02) is None
    targets = [t for t, _ in simulator.advances]
    np.testing.assert_allclose(targets, [0.005 * k + lag for k in range(1, 5)
                                         for lag in (2e-4, 6e-4)])
    due, start, end = loop.times.times[:, :loop.times.count]
    np.testing.assert_allclose(end - start, 1e-4 + 1e-5, atol=2e-6)  # the first advance only


class StallingSimulator(RecordingSimulator):
    """A RecordingSimulator whose fourth advance stalls 12 ms (the host taking the core)."""

    def AdvanceTo(self, t):
        super().AdvanceTo(t)
        if len(self.advances) == 4:
            self.fake.now += 0.012


def test_a_tick_that_starts_late_counts_its_lateness_then_the_schedule_moves(monkeypatch):
    fake = FakeTime()
    monkeypatch.setattr(realtime.time, "sleep", fake.sleep)
    watch = StatusWatch(DrakeLcm("memq://"), "S", clock=fake.clock)
    watch.last_arrival = math.inf  # never stale
    loop = realtime.RealtimeLoop(StallingSimulator(fake), [fake], watch,
                                 RealtimeParams(max_consecutive_misses=1000), 1.0, 2e-4,
                                 clock=fake.clock, settle_lag=6e-4)
    assert loop.run(0.03) is None
    due, start, end = loop.times.times[:, :loop.times.count]
    late = end - due
    assert late[2] > 0.007  # due at 15 ms, started after the 12 ms stall: a miss, not hidden
    assert loop.times.summary(0.005)["deadline_misses"] == 1
    assert loop.times.summary(0.005)["latency_ms"]["max"] > 5.0
    assert due[3] - start[2] == pytest.approx(0.005, abs=1e-4)  # due from the late start on
    np.testing.assert_allclose(np.diff(due[3:]), 0.005, atol=1e-9)
    np.testing.assert_array_less(late[3:], 0.001)


def test_the_meshcat_arm_button_arms_a_held_session(publish_at_startup, monkeypatch, capsys):
    """``run --hardware --meshcat``: the session stays held until the "Arm (R)" button is
    clicked (as the Meshcat page sends it), then arms."""
    import msgpack

    from vfdrake import cli
    from vfdrake.visualization.replay import quiet_meshcat

    meshcats = []
    monkeypatch.setattr("pydrake.geometry.Meshcat",
                        lambda: meshcats.append(quiet_meshcat()) or meshcats[-1])
    request = cli._meshcat_arm_button()
    assert "(held until you press Arm or R)" in capsys.readouterr().out
    lcm = DrakeLcm("memq://")
    robot = FakeRobot(lcm)
    publish_at_startup.append(robot.publish)
    armed_at = []

    def arm_request():
        robot()
        if robot.ticks == 30:  # the user clicks
            meshcats[0]._InjectWebsocketMessage(
                msgpack.packb({"type": "button", "name": "Arm (R)"}))
        if request():
            armed_at.append(robot.ticks)
        return request()

    result = run_session(_scenario(), arm_request=arm_request, lcm={"default": lcm})
    result.hold.stop()
    meshcats[0].DeleteAddedControls()
    assert armed_at[0] == 30  # not before the click
    assert result.metrics["armed"] is True


def test_an_arm_model_with_a_gripper_runs_its_fingers_at_their_defaults(publish_at_startup):
    """A robot model with joints beyond the arm's (the test arm with its one-finger gripper,
    Drake's Panda with its hand): the driver reports the arm's seven joints, the controller's
    model holds the finger at its default position, at rest."""
    from vfdrake.hardware.station import MakeHardwareStation

    finger_arm = ("model: package://vfdrake/test_arms/test_arm7_finger.dmd.yaml\n"
                  "  model_instance: test_arm7")
    scenario = _scenario(base=ARM7.replace(
        "model: package://vfdrake/test_arms/test_arm7.urdf", finger_arm))
    station = MakeHardwareStation(scenario, {"default": DrakeLcm("memq://")})
    assert station.plant.num_positions() == 8 and len(station.model.joints) == 7
    D, x0 = station.model.arm_state_in_plant(station.plant)
    state = D @ np.arange(1.0, 15.0) + x0  # the arm's q = 1..7, v = 8..14
    finger = station.plant.GetJointByName("finger_joint")
    assert state[finger.position_start()] == 0.0 and state[8 + finger.velocity_start()] == 0.0
    arm_q = [state[joint.position_start()] for joint in station.model.joints]
    arm_v = [state[8 + joint.velocity_start()] for joint in station.model.joints]
    assert arm_q == list(range(1, 8)) and arm_v == list(range(8, 15))
    torques = station.model.arm_velocities_in_plant(station.plant).T @ np.arange(1.0, 9.0)
    assert torques.tolist() == [1.0 + joint.velocity_start() for joint in station.model.joints]
    result, _ = _session(publish_at_startup, scenario)
    assert result.metrics["fault_code"] == 0 and result.metrics["realtime"]["ticks"] == 60
    assert result.robot_state.shape[0] == 14  # the arm's measured [q; v]
    _held_at_measured(result)


def test_the_ft_chain_takes_off_the_identified_tools_weight_or_the_models():
    from vfdrake.config import ToolParams
    from vfdrake.hardware.station import MakeHardwareStation

    identified = ToolParams(mass=0.3, p_SScm=[0.0, 0.01, 0.05])
    given = _scenario(ft="{kind: lcm, tool: {mass: 0.3, p_SScm: [0.0, 0.01, 0.05]}}")
    assert MakeHardwareStation(given, {"default": DrakeLcm("memq://")}).tool == identified
    station = MakeHardwareStation(_scenario(), {"default": DrakeLcm("memq://")})
    assert station.tool == station.model.tool_params(station.plant) != identified
