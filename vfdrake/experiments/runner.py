"""Running one trial: ``simulate`` a scenario into a ``TrialResult`` (logs and eq. 19 metrics).

``simulate`` is the one way to run a trial; ``run_trial`` is its metrics (the sweep's
default trial) and ``run_live`` draws it in Meshcat at real-time rate. Every number comes
from a simulation of the station (``vfdrake.sim.station``).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import TYPE_CHECKING

import numpy as np

from vfdrake.core.fixtures import projection_and_errors
from vfdrake.core.metrics import (
    path_metrics,
    projected_deviation,
    reading_metrics,
    region_metrics,
    trial_metrics,
)

if TYPE_CHECKING:
    import os

    from pydrake.geometry import Meshcat
    from pydrake.systems.framework import Context, DiagramBuilder
    from pydrake.systems.primitives import VectorLogSink

    from vfdrake.sim.scenario import Scenario
    from vfdrake.sim.station import PA10Station


@dataclasses.dataclass
class TrialResult:
    """One simulated trial: its logs (columns are samples, every scenario.log_period) and
    metrics. Arrays: times (N,) s; ``guidance`` (k, N) or None: a path's logged ``progress``
    [s (m); fraction] or a region's ``signed_distance`` (m), whose figures
    (``vfdrake.core.metrics.path_metrics`` / ``region_metrics``) join ``metrics``;
    robot_state (2n, N), the plant's [q; v]; e and e_V
    (6, N), the pose and deviation errors [e_r; e_p] in W [rad; m] of the plant's TCP (the
    controller's own; with a scenario ``model_error``, computed from the simulated TCP, the
    controller's belief differing); p_WC (3, N) m and
    rpy_WC (3, N) rad, the TCP pose; F_H_W and wrench (6, N), the true hand wrench at the
    grasp and the F/T chain's estimate at C [N*m; N]. ``metrics``: ``trial_metrics``
    (eq. 19) and ``reading_metrics`` (the orientation error under each reading of eqs.
    12-14, vfdrake.core.metrics) over the trial proper, from the hand's grasp on, then the
    three fault fields.

    The controller's fault latch (its ``fault`` output, a vfdrake.core.safety.ControllerFault
    code, logged over the whole run): ``fault`` (N,) the code at each sample; ``fault_code``
    the code at the end of the run (0: the controller ended armed), ``fault_name`` its
    ControllerFault name ("OK" when 0), ``fault_time_s`` the time of the first logged sample
    showing that fault (None when 0): it has the log period's resolution, the latch happened
    at most one ``scenario.log_period`` earlier. A run that ended latched is a real run (its
    metrics are those of a stopped robot), not a failed one.

    ``sim_seconds`` and ``wall_seconds``: the simulated and the wall-clock time of the run, s.
    """

    name: str
    times: np.ndarray
    robot_state: np.ndarray
    e: np.ndarray
    e_V: np.ndarray
    p_WC: np.ndarray
    rpy_WC: np.ndarray
    F_H_W: np.ndarray
    wrench: np.ndarray
    metrics: dict
    sim_seconds: float
    wall_seconds: float
    fault_code: int = 0
    fault_name: str = "OK"
    fault_time_s: float | None = None
    fault: np.ndarray | None = None
    guidance: np.ndarray | None = None

    @property
    def latched(self) -> bool:
        """Whether the run ended with the controller's fault latched."""
        return self.fault_code != 0

    def fault_fields(self) -> dict:
        """``FAULT_FIELDS`` -> this trial's values (as in ``metrics``)."""
        return {"fault_code": self.fault_code, "fault_name": self.fault_name,
                "fault_time_s": self.fault_time_s}


LOGGED_OUTPUTS = ("robot_state", "e", "e_V", "F_H_W", "wrench")
"""The station outputs a trial logs (at the scenario's log_period), besides ``fault``."""
GUIDANCE_OUTPUTS = {"progress": path_metrics, "signed_distance": region_metrics}
"""A guided fixture's station output (logged when present) -> its metrics function."""
FAULT_FIELDS = ("fault_code", "fault_name", "fault_time_s")
"""The fault fields of a trial's metrics, results.json rows and sweep rows (see
TrialResult): int, str and float seconds or None."""


def simulate(scenario: Scenario, meshcat: Meshcat | None = None, realtime_rate: float = 0.0,
             duration: float | None = None,
             replay_path: str | os.PathLike | None = None) -> TrialResult:
    """Runs ``scenario`` and returns its TrialResult: the one way to run a trial.

    Args:
        scenario: vfdrake.sim.scenario.Scenario.
        meshcat: a pydrake.geometry.Meshcat to draw the run in (robot and fixture scene,
            30 Hz); None draws nothing unless ``replay_path`` is given.
        realtime_rate: target simulated seconds per wall second; 0 runs as fast as possible.
        duration: simulated seconds, > scenario.hand.grasp_time; None: scenario.duration.
        replay_path: if given, the run is recorded (not drawn live) and written there as an
            offline Meshcat replay HTML (``vfdrake.visualization.replay.export_replay``);
            with no ``meshcat``, this process's replay Meshcat draws it (started once,
            quietly, ``replay.replay_meshcat``; skipped with a note on stderr if that fails).
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    duration = _checked_duration(scenario, duration)
    check_realtime_rate(realtime_rate)
    start = time.perf_counter()
    builder = DiagramBuilder()
    station, loggers = add_logged_station(builder, scenario)
    meshcat = _add_meshcat(builder, station, meshcat, replay_path)
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()  # its default state: the trial's start
    simulator.set_target_realtime_rate(realtime_rate)
    recording = meshcat is not None and replay_path is not None
    if recording:  # imported here: the visualization needs pydrake.geometry
        from vfdrake.visualization.replay import export_replay, start_replay_recording
        start_replay_recording(meshcat)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    if recording:
        export_replay(meshcat, replay_path)
    return logged_result(scenario, station, loggers, context, time.perf_counter() - start)


def add_logged_station(builder: DiagramBuilder, scenario: Scenario, compensation=None,
                       ) -> tuple[PA10Station, dict[str, VectorLogSink]]:
    """Adds the station of ``scenario`` (named "station"; ``compensation`` as in
    MakePA10Station) to ``builder``, with a logger (every scenario.log_period) on each of
    LOGGED_OUTPUTS and ``fault``; returns (station, {output name: its VectorLogSink})."""
    from pydrake.systems.primitives import LogVectorOutput

    from vfdrake.sim.station import MakePA10Station

    station = builder.AddNamedSystem(
        "station", MakePA10Station(scenario, compensation=compensation))
    guidance = [name for name in GUIDANCE_OUTPUTS if station.HasOutputPort(name)]
    loggers = {name: LogVectorOutput(station.GetOutputPort(name), builder, scenario.log_period)
               for name in (*LOGGED_OUTPUTS, "fault", *guidance)}
    return station, loggers


def logged_result(scenario: Scenario, station: PA10Station, loggers: dict[str, VectorLogSink],
                  context: Context, wall_seconds: float) -> TrialResult:
    """The TrialResult of a run of ``add_logged_station``'s diagram, from its root
    ``context`` (simulated up to its time) and the run's wall time (s)."""
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    return _trial_result(scenario, station, logs, context.get_time(), wall_seconds)


def check_realtime_rate(realtime_rate: float) -> None:
    """ValueError naming ``realtime_rate`` unless it is a number >= 0."""
    if isinstance(realtime_rate, bool) or not (
            isinstance(realtime_rate, (int, float)) and realtime_rate >= 0):
        raise ValueError(f"realtime_rate: expected a number >= 0 (0: as fast as possible), "
                         f"got {realtime_rate!r}")


def _checked_duration(scenario, duration):
    duration = scenario.duration if duration is None else duration
    grasp = scenario.hand.grasp_time
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) \
            or not duration > grasp:
        raise ValueError(f"duration: expected a number of seconds > hand.grasp_time "
                         f"({grasp:g} s; the trial starts at the grasp), got {duration!r}")
    return float(duration)


def _add_meshcat(builder, station, meshcat, replay_path):
    """Draws the station in ``meshcat`` (None, for a replay: this process's replay Meshcat,
    ``replay.replay_meshcat``); returns it."""
    if meshcat is None and replay_path is None:
        return None
    if meshcat is None:
        try:
            from vfdrake.visualization.replay import replay_meshcat
            meshcat = replay_meshcat()
        except RuntimeError as error:
            print(f"vfdrake: no Meshcat replay ({error})", file=sys.stderr)
            return None
    from vfdrake.visualization.diagrams import AddStationVisualization

    AddStationVisualization(builder, station, meshcat)
    return meshcat


def _trial_result(scenario, station, logs, duration, wall_seconds):
    from pydrake.math import RollPitchYaw

    times = logs["e_V"].sample_times()
    data = {name: log.data() for name, log in logs.items()}
    fault_log = data.pop("fault")[0]
    fault = fault_summary(logs["fault"].sample_times(), fault_log)
    guidance = {name: data.pop(name) for name in GUIDANCE_OUTPUTS if name in data}
    q = data["robot_state"][:station.plant.num_positions()]
    poses = [station.X_WC(q[:, i]) for i in range(q.shape[1])]
    if not scenario.model_error.is_zero:  # the true TCP's errors, not the controller's belief
        data["e"], data["e_V"] = _true_errors(scenario, poses)
    trial = _from_grasp(times, scenario.hand.grasp_time)
    metrics = trial_metrics(times[trial], data["e_V"][:, trial])  # inf: never settles
    metrics.update(reading_metrics(data["e_V"][:, trial], _literal_deviation(
        scenario, [X for X, keep in zip(poses, trial) if keep], data["e"][:, trial])))
    for name, values in guidance.items():
        metrics.update(GUIDANCE_OUTPUTS[name](times[trial], values[:, trial]))
    return TrialResult(
        name=scenario.name, times=times, **data,
        p_WC=np.column_stack([X.translation() for X in poses]),
        rpy_WC=np.column_stack([RollPitchYaw(X.rotation()).vector() for X in poses]),
        metrics={**metrics, **fault}, sim_seconds=duration, wall_seconds=wall_seconds,
        **fault, fault=fault_log.astype(int), guidance=next(iter(guidance.values()), None))


def _true_errors(scenario, poses):
    """(e, e_V), each (6, N): the pose and deviation errors of the plant's TCP at each
    logged pose of ``poses`` from the scenario's fixed target (what an external tracker
    measures when the controller's model is not the plant)."""
    fixture = scenario.fixture.to_fixture()
    X_WT = scenario.X_WT.GetDeterministicValue()
    errors = [projection_and_errors(fixture, X_WT, X_WC)[1:] for X_WC in poses]
    return (np.column_stack([e for e, _ in errors]),
            np.column_stack([e_V for _, e_V in errors]))


def _literal_deviation(scenario, poses, e):
    """Eq. 14 read literally, ``P_V e`` (6, N), at each logged pose X_WC of ``poses`` (the
    target is the scenario's fixed X_WT)."""
    fixture = scenario.fixture.to_fixture()
    X_WT = scenario.X_WT.GetDeterministicValue()
    P_V = np.array([np.eye(6) - fixture.projection(X_WT, X_WC) for X_WC in poses])
    return projected_deviation(e, P_V.reshape(-1, 6, 6))


def fault_summary(times, codes) -> dict:
    """The fault fields (``FAULT_FIELDS``) of a logged ``fault`` output: ``codes`` (N,)
    ControllerFault codes at ``times`` (N,) s. ``fault_code`` is the last sample's code,
    ``fault_time_s`` the time of the first sample of the final run of that code (with the
    latch never re-armed, as in the station: the first sample with a fault), None when 0."""
    from vfdrake.core.safety import ControllerFault

    codes = np.asarray(codes).ravel()
    code = int(codes[-1]) if codes.size else 0
    if code == 0:
        return {"fault_code": 0, "fault_name": ControllerFault.OK.name, "fault_time_s": None}
    others = np.flatnonzero(codes != code)
    first = others[-1] + 1 if others.size else 0
    try:
        name = ControllerFault(code).name
    except ValueError:
        name = f"UNKNOWN_FAULT_{code}"
    return {"fault_code": code, "fault_name": name, "fault_time_s": float(times[first])}


def fault_fields(values: dict) -> dict:
    """The fault fields of a metrics dict (a trial function's result), normalised: a trial
    without them reports none (0, "OK", None)."""
    code = values.get("fault_code", 0)
    code = 0 if code is None else int(code)
    time_s = values.get("fault_time_s")
    return {"fault_code": code, "fault_name": str(values.get("fault_name", "OK" if code == 0
                                                            else f"FAULT_{code}")),
            "fault_time_s": None if time_s is None else float(time_s)}


def error_line(error: BaseException) -> str:
    """A trial's exception as one line, ``'<ExceptionType>: <message>'`` (its whitespace,
    newlines included, folded): how a failed trial is reported everywhere."""
    return " ".join(f"{type(error).__name__}: {error}".split())


def describe_fault(name: str, fields: dict) -> str:
    """One line naming a latched trial, its fault and time, e.g. ``trial x ended with the
    controller's fault latched: SATURATED (code 1), logged from t = 0.02 s``."""
    time_s = fields.get("fault_time_s")
    when = "" if time_s is None else f", logged from t = {time_s:g} s"
    return (f"trial {name} ended with the controller's fault latched: "
            f"{fields.get('fault_name')} (code {fields.get('fault_code')}){when}")


def _from_grasp(times, grasp_time):
    """Samples of the trial proper: from the hand's grasp on (the start-up bias before)."""
    return times >= grasp_time - 1e-9


def run_trial(scenario: Scenario) -> dict[str, float]:
    """The metrics (eq. 19, ``TrialResult.metrics``) of one simulated trial: the default
    trial of ``vfdrake.experiments.sweep`` (``"vfdrake.experiments.runner:run_trial"``)."""
    return simulate(scenario).metrics


def run_live(scenario: Scenario, meshcat: Meshcat | None = None,
             duration: float | None = None) -> TrialResult:
    """Runs ``scenario`` live in Meshcat at real-time rate, printing the Meshcat URL first.

    This is what ``vfdrake run SCENARIO.yaml --meshcat`` calls.

    Args:
        scenario: the trial.
        meshcat: the Meshcat to run in; None starts one.
        duration: simulated seconds, as in ``simulate`` (None: the scenario's).

    Returns:
        ``simulate``'s TrialResult.
    """
    from pydrake.geometry import Meshcat

    meshcat = meshcat or Meshcat()
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    return simulate(scenario, meshcat, realtime_rate=1.0, duration=duration)
