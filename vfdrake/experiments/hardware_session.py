"""One session on the real robot (``vfdrake run SCENARIO --hardware``): safe start, the
real-time loop, safe stop.

Start: wait for the first robot status and F/T record (``HardwareStartupError`` naming what did
not arrive after ``hardware.realtime.startup_timeout``); the F/T chain biases at rest over
``preprocessing.bias_time`` (unless ``hardware.ft.keep_sensor_bias``); the arm is held (position
= measured, or zero velocity) until armed: by ``armed=True`` once the bias is taken, or by
``arm_request()`` returning true (the interactive R key / Meshcat button).

Stop: on the controller's latched fault, a SessionFault, the end of the duration, Ctrl-C,
SIGTERM or any exception, the hold command is published first (``HoldPublisher``: from then on
at 200 Hz, on a thread, until the process ends), then the session's result is built from the
measured states (metrics.json and the replay are the caller's, as for a simulated run).
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.metrics import trial_metrics
from vfdrake.hardware.realtime import SESSION_FAULT_REASONS, RealtimeLoop, StatusWatch
from vfdrake.systems.drivers.arm_interface import COMMAND_OFFSET

if TYPE_CHECKING:
    from vfdrake.sim.scenario import Scenario

LOGGED = ("robot_state", "e", "e_V", "wrench", "fault", "ft_records", "v_command")


class HardwareStartupError(RuntimeError):
    """The robot status or the F/T records did not arrive in time (exit code 1)."""


class HoldPublisher:
    """Publishes the arm's hold command (``ArmInterface.hold_message`` at the measured
    position) at once and then every period, on a daemon thread, until the process ends."""

    def __init__(self, lcm, channel: str, message: bytes, period: float = CONTROLLER_PERIOD):
        self._lcm, self._channel, self.message, self._period = lcm, channel, message, period
        self.count = 0
        self._stop = threading.Event()
        self.publish()
        self._thread = threading.Thread(target=self._run, name="vfdrake-hold", daemon=True)
        self._thread.start()

    def publish(self) -> None:
        """Publishes the hold command once."""
        self._lcm.Publish(self._channel, self.message)
        self.count += 1

    def stop(self) -> None:
        """Stops publishing (a notebook's or a test's; a session's holds until exit)."""
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            self.publish()


@dataclasses.dataclass
class HardwareResult:
    """A hardware session: its logs (as a TrialResult's), metrics and real-time figures.

    Attributes:
        name: the scenario's name.
        times (N,) s; robot_state (2n, N) measured [q; v]; e, e_V, wrench (6, N); fault (N,);
            v_command (n, N) rad/s, the controller's.
        metrics: eq. 19's over the session from the hand's grasp time on (trial_metrics),
            the fault fields (and ``fault_reason`` when latched), ``session_seconds``,
            ``armed``, ``realtime`` (RealtimeLoop.summary: TickTimes.summary's figures,
            ``warm_ticks``, ``primes``), ``lost_status``,
            ``status_received``, ``ft_records`` (received, lost, out of order, invalid),
            ``hold_published``.
        scenario: the Scenario.
        hold: the HoldPublisher holding the arm (None if no status ever came).
        interrupted: the exception that ended it (KeyboardInterrupt: Ctrl-C or SIGTERM;
            any other: a failure), or None.
    """

    name: str
    times: np.ndarray
    robot_state: np.ndarray
    e: np.ndarray
    e_V: np.ndarray
    wrench: np.ndarray
    fault: np.ndarray
    metrics: dict
    scenario: Scenario | None = None
    v_command: np.ndarray | None = None
    hold: HoldPublisher | None = None
    interrupted: BaseException | None = None

    @property
    def latched(self) -> bool:
        """Whether the session ended with a fault latched (the controller's or its own)."""
        return self.metrics["fault_code"] != 0

    def fault_fields(self) -> dict:
        """The fault fields, as a TrialResult's (``runner.FAULT_FIELDS``)."""
        return {key: self.metrics[key] for key in ("fault_code", "fault_name", "fault_time_s")}


def wait_for_first_data(lcm_buses: list, watch: StatusWatch, ft_ready, ft_name: str,
                        timeout: float, clock=time.monotonic) -> None:
    """Pumps LCM until the first robot status arrived and ``ft_ready()`` is true (None:
    no F/T record needed, the observer); HardwareStartupError naming what did not arrive
    (``ft_name``: the F/T source) after ``timeout`` s."""
    deadline = clock() + timeout
    ft_seen = ft_ready is None
    while clock() < deadline and not (watch.count and ft_seen):
        for lcm in lcm_buses:
            lcm.HandleSubscriptions(10)
        ft_seen = ft_seen or ft_ready()
    missing = ([] if watch.count else [f"robot status on LCM channel {watch.channel}"]) + (
        [] if ft_seen else [f"F/T record from {ft_name}"])
    if missing:
        raise HardwareStartupError(f"no {' and no '.join(missing)} within {timeout:g} s "
                                   f"(hardware.realtime.startup_timeout)")


def _ft_readiness(station):
    """(ft_ready, ft_name) for wait_for_first_data: the Net F/T started (asked again until
    it answers) and its socket readable, or a record counted on the lcmt_force_torque
    channel; (None, "") with the observer."""
    receiver = getattr(station, "ft_receiver", None)
    if receiver is None:
        return None, ""
    ft = station.scenario.hardware.ft
    if ft.kind == "netft":
        return (receiver.poll_start,
                f"the Net F/T at {ft.netft.address}:{ft.netft.port}")
    counter = StatusWatch(station.lcm[ft.lcm_bus], ft.lcm_channel)
    return (lambda: counter.count > 0), f"LCM channel {ft.lcm_channel}"


def run_session(scenario: Scenario, duration: float | None = None, armed: bool = False,
                arm_request: Callable[[], bool] | None = None, disable_gc: bool = True,
                lcm: dict | None = None) -> HardwareResult:
    """Runs ``scenario`` on the hardware its ``hardware:`` names; returns the HardwareResult.
    The arm is held (HoldPublisher) before this returns or raises, whatever the reason.

    Args:
        scenario: the Scenario (``hardware.arm_driver`` set).
        duration: s of session; None: scenario.duration.
        armed: arm once the start-up bias is taken (else only ``arm_request``).
        arm_request: None or a callable () -> bool polled each tick until armed: true arms
            (once the bias is taken).
        disable_gc: RealtimeLoop's.
        lcm: bus name -> DrakeLcmInterface (tests); None: from hardware.lcm_buses.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from vfdrake.hardware.station import TICK_SETTLED_OFFSET, MakeHardwareStation

    duration = scenario.duration if duration is None else duration
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeHardwareStation(scenario, lcm))
    loggers = {name: LogVectorOutput(station.GetOutputPort(name), builder, scenario.log_period)
               for name in LOGGED}
    diagram = builder.Build()
    hardware = scenario.hardware
    arm_lcm = station.lcm[hardware.arm_driver.lcm_bus]
    watch = StatusWatch(arm_lcm, station.arm.status_channel)
    buses = list(station.lcm.values())
    ft_ready, ft_name = _ft_readiness(station)
    hold = loop = simulator = twin = None
    state = {"armed": False}
    interrupted = None
    try:
        twin = _warm_twin(scenario)
        wait_for_first_data(buses, watch, ft_ready, ft_name, hardware.realtime.startup_timeout)
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        station_context = station.GetMyMutableContextFromRoot(context)
        hold_value = station.GetInputPort("hold").FixValue(station_context, [1.0])
        simulator.Initialize()
        bias_time = 0.0 if hardware.ft.keep_sensor_bias else scenario.preprocessing.bias_time
        fault_port = station.GetOutputPort("fault")

        def on_tick(t):
            if state["armed"]:
                return
            requested = arm_request is not None and arm_request()
            if (armed or requested) and t >= bias_time:  # never before the bias is taken
                state["armed"] = True
                hold_value.GetMutableData().set_value(np.array([0.0]))

        def stop(_t):
            return fault_port.Eval(station_context)[0] != 0.0

        loop = RealtimeLoop(simulator, buses, watch, hardware.realtime,
                            hardware.arm_driver.status_timeout, 2 * COMMAND_OFFSET,
                            disable_gc=disable_gc, settle_lag=TICK_SETTLED_OFFSET, warm=twin,
                            prime=lambda: station.Prime(station_context))
        loop.run(duration, stop=stop, on_tick=on_tick, armed=lambda: state["armed"])
    except BaseException as error:  # Ctrl-C, SIGTERM or a failure: held below, then results
        if simulator is None or isinstance(error, (SystemExit, GeneratorExit)):
            raise
        interrupted = error
    finally:
        hold = _hold(station, arm_lcm, watch)
        if twin is not None:
            twin.close()
    result = _result(scenario, station, loggers, simulator.get_context(), loop, watch, hold,
                     state["armed"])
    result.interrupted = interrupted
    return result


def _warm_twin(scenario: Scenario):
    """The session's WarmTwin when ``hardware.realtime.warm_period`` > 0, else None."""
    if scenario.hardware.realtime.warm_period <= 0.0:
        return None
    from vfdrake.hardware.warm_twin import WarmTwin

    return WarmTwin(scenario)


def write_session(result: HardwareResult, out) -> str:
    """Writes ``out``/metrics.json and the replay (from the measured states) when ``out`` is
    a directory (None: nothing); returns the metrics as JSON text."""
    import json

    from vfdrake.files import safe_file_name, write_atomically

    text = json.dumps({k: (v if v != float("inf") else None) for k, v in result.metrics.items()},
                      indent=2)
    if out is not None:
        write_atomically(out / "metrics.json", text)
        write_replay(result, out / f"{safe_file_name(result.name)}.html")
    return text


def write_replay(result: HardwareResult, path) -> None:
    """The session's Meshcat replay HTML at ``path``: the scenario's arm drawn at each
    logged measured state (a note on stderr if no Meshcat can be started)."""
    import sys

    try:
        from vfdrake.visualization.measured_replay import export_measured_replay
        export_measured_replay(result.scenario, result.times, result.robot_state, path)
    except RuntimeError as error:
        print(f"vfdrake: no Meshcat replay ({error})", file=sys.stderr)


def _hold(station, lcm, watch):
    """The HoldPublisher at the last measured position (None before any status)."""
    if watch.last_data is None:
        return None
    utime, q, _ = station.arm.decode_status(watch.last_data)
    return HoldPublisher(lcm, station.arm.command_channel, station.arm.hold_message(q, utime))


def _result(scenario, station, loggers, context, loop, watch, hold, armed):
    from vfdrake.core.safety import FAULT_REASONS
    from vfdrake.experiments.runner import fault_summary

    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    times = logs["e_V"].sample_times()
    data = {name: log.data() for name, log in logs.items()}
    fault_log = data["fault"][0]
    fields = fault_summary(times, fault_log)
    code = int(station.GetOutputPort("fault").Eval(station.GetMyContextFromRoot(context))[0])
    if code != fields["fault_code"]:  # latched after the last logged sample
        fields = fault_summary(np.append(times, context.get_time()), np.append(fault_log, code))
    if code != 0:
        fields["fault_reason"] = FAULT_REASONS.get(code, "")
    if loop is not None and loop.fault is not None:
        fields = {"fault_code": int(loop.fault), "fault_name": loop.fault.name,
                  "fault_time_s": float(context.get_time()),
                  "fault_reason": SESSION_FAULT_REASONS[loop.fault]}
    trial = times >= scenario.hand.grasp_time - 1e-9
    metrics = trial_metrics(times[trial], data["e_V"][:, trial]) if trial.any() else {}
    records = data["ft_records"][:, -1] if times.size else np.zeros(5)
    metrics.update(fields)
    metrics.update({
        "session_seconds": float(context.get_time()), "armed": armed,
        "realtime": (loop.summary(scenario.hardware.realtime.deadline)
                     if loop is not None else None),
        "lost_status": int(watch.lost), "status_received": int(watch.count),
        "ft_records": {"received": int(records[0]), "lost": int(records[1]),
                       "out_of_order": int(records[2]), "invalid": int(records[3])},
        "hold_published": hold is not None})
    return HardwareResult(scenario.name, times, data["robot_state"], data["e"], data["e_V"],
                          data["wrench"], fault_log.astype(int), metrics, scenario,
                          data["v_command"], hold)
