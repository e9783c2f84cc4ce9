"""Be the surgeon: a scenario run live in Meshcat at real time, the hand target moved by you.

``run_interactive`` is what ``vfdrake run SCENARIO.yaml --meshcat --interactive`` calls, and
what a notebook calls; ``InteractiveSession`` is the same session one step at a time.

You move the hand's *target* (keys, sliders, a gamepad: ``vfdrake.visualization.teleop``),
not a force: the simulated hand's impedance (SimulatedSurgeon) stays between the target and
the handle, so the F/T sensor measures a push and the controller answers it as in any trial.
In Drake terms:

- the target is a ``LiveHandTarget`` (``vfdrake.sim.live_hand_target``) feeding the
  station's ``X_WH`` and ``V_WH`` inputs; its ``offset`` command is a fixed input value,
  set from the controls between two ``AdvanceTo`` calls (every ``poll_period`` of
  simulated time);
- the compensation and its gains k_d, k_V, c_V are a parameter of the controller's
  ``LiveCompensator`` (``set_settings``), set the same way; re-arm pulses the station's
  ``rearm`` input high for one poll period;
- reset restores the whole context saved at the start (time 0, the state; the live
  settings are kept) and restarts the replay and the logs;
- Stop ends the session: its TrialResult (metrics from the grasp on, as ``vfdrake run``)
  and, with ``replay_path``, the replay of the session since the last reset.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import TYPE_CHECKING

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config import CONTROLLER_PERIOD
from vfdrake.core.checks import require_choice, require_period, require_positive
from vfdrake.experiments import runner
from vfdrake.sim.live_hand_target import LiveHandTarget
from vfdrake.systems.controller.live_compensator import (
    LIVE_COMPENSATIONS,
    LIVE_GAINS,
    LiveCompensator,
)
from vfdrake.visualization.diagrams import AddStationVisualization
from vfdrake.visualization.hand_target_visualizer import HandTargetVisualizer
from vfdrake.visualization.replay import export_replay, start_replay_recording
from vfdrake.visualization.teleop import TeleopControls, key_map

if TYPE_CHECKING:
    import os

    from vfdrake.sim.scenario import Scenario

POLL_PERIOD = 0.05
"""s of simulated time between two reads of the controls (20 Hz at real time)."""
RATE_WINDOW_S = 0.5
"""Wall seconds over which the achieved real-time rate shown is measured."""
CAMERA_OFFSET = np.array([0.3, -0.4, 0.2])
"""m, in W: where the camera starts, from the TCP's start (which it looks at): near enough
to see the fixture, the wrench arrows and the hand target."""


def check_scenario(scenario: Scenario) -> None:
    """ValueError naming the field unless ``scenario`` can run as a session: its
    ``compensation`` one of LIVE_COMPENSATIONS (the ones switched live)."""
    require_choice("compensation", scenario.compensation, LIVE_COMPENSATIONS)


class InteractiveSession:
    """A scenario's station with a live hand target and live compensation, drawn in Meshcat.

    Args:
        scenario: the Scenario (any; its ``duration`` and ``motion`` are not used: the
            session lasts until Stop and the hand goes where you move it). Its
            ``compensation`` must be one of LIVE_COMPENSATIONS.
        meshcat: the Meshcat to draw in and to read the controls from.
        realtime_rate: simulated seconds per wall second (1: real time; 0: as fast as
            possible, for tests).
        poll_period: s of simulated time between two reads of the controls.

    Attributes:
        station (PA10Station), hand (LiveHandTarget), compensator (LiveCompensator),
        controls (TeleopControls), simulator (Simulator), meshcat.
    """

    def __init__(self, scenario: Scenario, meshcat: Meshcat, realtime_rate: float = 1.0,
                 poll_period: float = POLL_PERIOD):
        check_scenario(scenario)
        runner.check_realtime_rate(realtime_rate)
        require_period("poll_period", poll_period)
        self.scenario, self.meshcat, self.poll_period = scenario, meshcat, poll_period
        self.simulator = Simulator(self._build())
        context = self.simulator.get_mutable_context()  # its default state: the start
        self._fix(self.hand, "offset", np.zeros(6))
        self._fix(self.station, "rearm", [0.0])
        self._start = context.Clone()
        self.controls = TeleopControls(
            meshcat, {gain: getattr(scenario.controller, gain) for gain in LIVE_GAINS})
        self.simulator.set_target_realtime_rate(realtime_rate)
        start_replay_recording(meshcat, live=True)
        self.simulator.Initialize()
        self._wall = time.perf_counter()
        self._rate_since = (self._wall, 0.0)
        self.realtime_rate: float | None = None
        """The achieved real-time rate over the last RATE_WINDOW_S (None before)."""

    def _build(self):
        """The diagram: the station with a LiveCompensator, the LiveHandTarget on its X_WH
        and V_WH, the loggers and the drawing (camera near the TCP)."""
        scenario, meshcat = self.scenario, self.meshcat
        self.compensator = LiveCompensator(scenario.controller, CONTROLLER_PERIOD,
                                           scenario.compensation)
        builder = DiagramBuilder()
        self.station, self._loggers = runner.add_logged_station(builder, scenario,
                                                                self.compensator)
        p_WC0 = self.station.X_WC0.translation()
        self.hand = builder.AddNamedSystem("live_hand_target", LiveHandTarget(
            self.station.X_WH0, scenario.hand.period, p_WP=p_WC0))  # turns about the TCP
        for name in ("X_WH", "V_WH"):
            builder.Connect(self.hand.GetOutputPort(name), self.station.GetInputPort(name))
        AddStationVisualization(builder, self.station, meshcat)
        drawing = builder.AddNamedSystem("hand_target_visualizer", HandTargetVisualizer(meshcat))
        builder.Connect(self.hand.GetOutputPort("X_WH"), drawing.GetInputPort("X_WH"))
        meshcat.SetCameraPose(p_WC0 + CAMERA_OFFSET, p_WC0)
        return builder.Build()

    @property
    def time(self) -> float:
        """The session's simulated time, s (0 at the start and after a reset)."""
        return self.simulator.get_context().get_time()

    def step(self) -> bool:
        """Reads the controls, applies them and advances ``poll_period``; returns False,
        advancing nothing, once Stop has been pressed."""
        commands = self.controls.poll(self.poll_period)
        if commands.stop:
            return False
        if commands.reset:
            self.reset()
            commands = dataclasses.replace(commands, hand_offset=np.zeros(6))
        self._apply(commands)
        self.simulator.AdvanceTo(self.time + self.poll_period)
        self._show()
        return True

    def reset(self) -> None:
        """Starts over from the scenario's start: time 0, the state the session began with
        (robot, hand target, controller latch), the live settings kept; the replay and the
        logs restart."""
        context = self.simulator.get_mutable_context()
        settings = self.compensator.settings(context)
        context.SetTimeStateAndParametersFrom(self._start)
        self.compensator.set_settings(context, **dataclasses.asdict(settings))
        for logger in self._loggers.values():
            logger.FindMutableLog(context).Clear()
        self.controls.reset_hand()
        start_replay_recording(self.meshcat, live=True)
        self.simulator.Initialize()
        self._rate_since = (time.perf_counter(), 0.0)

    def finish(self, replay_path: str | os.PathLike | None = None) -> runner.TrialResult:
        """Ends the session, removing its controls: its TrialResult (the logs since the
        last reset; metrics from the grasp on); with ``replay_path``, the session's replay
        is written there (``export_replay``: the live view then shows its animation).

        Raises:
            ValueError: the session ended before the hand's grasp (nothing to measure).
        """
        self.controls.close()
        grasp = self.scenario.hand.grasp_time
        if self.time < grasp:
            raise ValueError(f"the session ended at t = {self.time:g} s, before the hand's "
                             f"grasp (hand.grasp_time = {grasp:g} s): nothing to measure")
        if replay_path is not None:
            export_replay(self.meshcat, replay_path)
        return runner.logged_result(self.scenario, self.station, self._loggers,
                                    self.simulator.get_context(),
                                    time.perf_counter() - self._wall)

    def _fix(self, system, port, value):
        """Fixes the input ``port`` of ``system`` (unconnected in the diagram) to ``value``."""
        system.GetInputPort(port).FixValue(
            system.GetMyMutableContextFromRoot(self.simulator.get_mutable_context()), value)

    def _apply(self, commands):
        self._fix(self.hand, "offset", commands.hand_offset)
        self._fix(self.station, "rearm", [1.0 if commands.rearm else 0.0])
        if commands.compensation is not None or commands.gains:
            self.compensator.set_settings(self.simulator.get_mutable_context(),
                                          commands.compensation, **commands.gains)

    def _show(self):
        context = self.station.GetMyContextFromRoot(self.simulator.get_context())
        now = time.perf_counter()
        since_wall, since_sim = self._rate_since
        if now - since_wall >= RATE_WINDOW_S:
            self.realtime_rate = (self.time - since_sim) / (now - since_wall)
            self._rate_since = (now, self.time)
        self.controls.show(self.station.GetOutputPort("e_V").Eval(context),
                           self.compensator.settings(self.simulator.get_context()).compensation,
                           int(self.station.GetOutputPort("fault").Eval(context)[0]),
                           self.realtime_rate)


def run_interactive(scenario: Scenario, meshcat: Meshcat | None = None,
                    replay_path: str | os.PathLike | None = None, realtime_rate: float = 1.0,
                    max_duration: float | None = None) -> runner.TrialResult:
    """Runs ``scenario`` as an interactive session until Stop (the button or Esc), then
    returns its TrialResult; what ``vfdrake run SCENARIO.yaml --meshcat --interactive`` calls.

    Prints the Meshcat URL and the key map first. From a notebook::

        from pydrake.geometry import StartMeshcat
        meshcat = StartMeshcat()
        trial = run_interactive(LoadScenario("models/scenarios/translational.yaml"),
                                meshcat, replay_path="session.html")

    Args:
        scenario: as InteractiveSession.
        meshcat: None starts one.
        replay_path: if given, the session's replay HTML is written there at Stop.
        realtime_rate: as InteractiveSession (1: real time).
        max_duration: s of simulated time after which the session stops by itself (None:
            only at Stop).
    """
    if max_duration is not None:
        require_positive("max_duration", max_duration)
    meshcat = meshcat or Meshcat()
    session = InteractiveSession(scenario, meshcat, realtime_rate)
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    print("vfdrake: you are the surgeon; keys (with the Meshcat page focused):\n" + "\n".join(
        f"  {keys:<10} {action}" for keys, action in key_map()), file=sys.stderr, flush=True)
    while (max_duration is None or session.time < max_duration) and session.step():
        pass
    print(f"vfdrake: session stopped at t = {session.time:.2f} s, real-time rate "
          f"{session.simulator.get_actual_realtime_rate():.2f} on average (since the start "
          f"or the last reset)", file=sys.stderr, flush=True)
    return session.finish(replay_path)
