"""Speed of the simulated station against the bare plant it simulates (issue 8).

Side by side in one run, each from a fresh Simulator, Meshcat off, no loggers:

- bare: the station's PA10 plant (SAP, 1/1538 s, with its SceneGraph) + JointVelocityServo
  holding zero velocity at the translational experiment's start pose: the floor;
- closed loop: ``MakePA10Station`` of models/scenarios/translational.yaml (F/T sensor,
  preprocessing, controller, surgeon), compensation as in the file;
- controller: ``AddCooperativeController`` alone on the same model, inputs fixed (a 5 N push
  along the fixture, target 6 mm away, joints swaying), ticked by a Simulator: time per
  200 Hz tick;
- ``vfdrake reproduce`` (full, or ``--quick`` with ``--quick-reproduce``) as a subprocess.

Prints ms of wall time per simulated second, the real-time factor, the ratio closed loop /
bare at 5, 10 and 20 s simulated (linear growth keeps ms / sim-s constant), the controller's
cost per tick, and the machine with its load average. Other processes may share the CPUs,
so each figure is the best of ``--repeat`` runs (as timeit does), given as wall time and as
this process's CPU time; ratios use CPU time, which waiting for a CPU does not inflate.
``--profile`` adds the closed loop's top functions by own time (pyinstrument), C++ time
being the share of the Simulator's own frame;
``--event-floor`` prices Python events that do nothing, added to the bare loop at the
station's rates (what the closed loop would cost if every Python stage were free).

    python benchmarks/bench_scale.py [--durations 5 10 20] [--repeat 3] [--event-floor]
        [--profile] [--skip-reproduce] [--quick-reproduce]
"""

import argparse
import collections
import functools
import json
import os
import pathlib
import platform
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.primitives import Adder, ConstantVectorSource, Sine

import vfdrake
from vfdrake.config import CONTROLLER_PERIOD
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.robots.pa10 import (
    PA10_SERVO_PERIOD,
    AddPA10,
    MakePA10Plant,
    MakePA10PlantConfig,
    SolveStartConfiguration,
)
from vfdrake.sim.scenario import LoadScenario
from vfdrake.sim.station import MakePA10Station
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo

REPO = pathlib.Path(__file__).resolve().parent.parent
TRANSLATIONAL = REPO / "models" / "scenarios" / "translational.yaml"
TARGETS = "targets: closed loop <= 1.5x bare, >= 20x real time; controller <= 100 us/tick; " \
          "reproduce <= 60 s"


def machine():
    """One line per fact: CPU model and count, Python, Drake, numpy."""
    lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    facts = dict(line.split(":", 1) for line in lscpu.splitlines() if ":" in line)
    from importlib.metadata import version
    return [f"CPU: {facts.get('Model name', '?').strip()}, {facts.get('CPU(s)', '?').strip()} "
            f"CPUs ({platform.machine()}, {platform.system()} {platform.release()})",
            f"Python {platform.python_version()}, drake {version('drake')}, "
            f"numpy {np.__version__}, vfdrake {vfdrake.__version__}",
            "load average (1, 5, 15 min) at start: "
            + ", ".join(f"{x:.2f}" for x in os.getloadavg())]


def _start_pose(scenario):
    """(X_WT, X_WC0): the scenario's target and the TCP's start pose."""
    X_WT = scenario.X_WT.GetDeterministicValue()
    return X_WT, RigidTransform(X_WT.rotation(), X_WT.translation() + scenario.start_offset)


def _add_plant(builder, scenario):
    """The station's plant recipe (vfdrake.sim.station), the arm at the scenario's start."""
    plant, _ = AddMultibodyPlant(MakePA10PlantConfig(), builder)
    model = AddPA10(plant)
    plant.Finalize()
    plant.SetDefaultPositions(SolveStartConfiguration(plant, model.C, _start_pose(scenario)[1]))
    return plant


class NoOpEvent(LeafSystem):
    """A Python periodic discrete update that does nothing (or only evaluates its abstract
    input ``u``), to price the event itself.

    Input ``u`` (abstract, optional): evaluated at each event. Output ``y`` (1): its state.
    """

    def __init__(self, period, pulled_port=None):
        super().__init__()
        state = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("y", state)
        self._u = (None if pulled_port is None
                   else self.DeclareAbstractInputPort("u", pulled_port.Allocate()))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        if self._u is not None:
            self._u.Eval(context)
        return EventStatus.Succeeded()


# label -> no-op Python events added to the bare loop, each (period, whether it pulls the
# plant's reaction forces as FTSensor does). The station has FTSensor at 1538 Hz (pulling),
# and the surgeon, the F/T preprocessor and the controller at 200 Hz.
EVENT_FLOORS = {
    "+ no-op event 1538 Hz": ((PA10_SERVO_PERIOD, False),),
    "+ no-op 1538 Hz pulling reaction forces": ((PA10_SERVO_PERIOD, True),),
    "+ no-op event 500 Hz": ((0.002, False),),
    "+ no-op event 200 Hz": ((CONTROLLER_PERIOD, False),),
    "+ the station's four events, no-op": ((PA10_SERVO_PERIOD, True),
                                           (CONTROLLER_PERIOD, False),
                                           (CONTROLLER_PERIOD, False),
                                           (CONTROLLER_PERIOD, False)),
}


def make_bare(scenario, noop_events=()):
    """(diagram, initialize(context)) of plant + servo holding zero velocity, plus a
    ``NoOpEvent`` per (period, pulls reaction forces) in ``noop_events``."""
    builder = DiagramBuilder()
    plant = _add_plant(builder, scenario)
    servo = builder.AddNamedSystem("servo", JointVelocityServo(plant, scenario.servo))
    hold = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_velocities())))
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("robot_state"))
    builder.Connect(servo.GetOutputPort("torque"), plant.get_actuation_input_port())
    builder.Connect(hold.get_output_port(), servo.GetInputPort("v_command"))
    reaction_forces = plant.get_reaction_forces_output_port()
    for period, pulls in noop_events:
        noop = builder.AddSystem(NoOpEvent(period, reaction_forces if pulls else None))
        if pulls:
            builder.Connect(reaction_forces, noop.GetInputPort("u"))
    diagram = builder.Build()

    def initialize(context):
        plant_context = plant.GetMyContextFromRoot(context)
        servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))

    return diagram, initialize


def make_closed_loop(scenario):
    """(diagram, initialize(context)) of the station of ``scenario``."""
    station = MakePA10Station(scenario)
    return station, station.InitializeContext


def make_controller(scenario):
    """(diagram, initialize(context)) of the controller alone (its model plant is not
    simulated): a 5 N push along world y, target 6 mm above C, and joint positions that
    sway by 1 mrad about the start (a C++ Sine) so that every tick recomputes the TCP pose,
    errors and Jacobian as in the closed loop (fixed inputs would leave them cached)."""
    builder = DiagramBuilder()
    plant, model = MakePA10Plant()
    X_WT, X_WC0 = _start_pose(scenario)
    q0 = SolveStartConfiguration(plant, model.C, X_WC0)
    fixture = VirtualFixture(linear=scenario.fixture.linear, angular=scenario.fixture.angular,
                             frame=scenario.fixture.frame)
    controller = AddCooperativeController(builder, plant, model.C, fixture,
                                          scenario.compensation, scenario.controller,
                                          period=CONTROLLER_PERIOD)
    n = plant.num_velocities()
    sway = builder.AddSystem(Sine(np.r_[np.full(n, 1e-3), np.zeros(n)], np.full(2 * n, 3.0),
                                  np.zeros(2 * n)))
    start = builder.AddSystem(ConstantVectorSource(np.r_[q0, np.zeros(n)]))
    robot_state = builder.AddSystem(Adder(2, 2 * n))
    builder.Connect(sway.get_output_port(0), robot_state.get_input_port(0))
    builder.Connect(start.get_output_port(), robot_state.get_input_port(1))
    builder.Connect(robot_state.get_output_port(), controller.GetInputPort("robot_state"))
    diagram = builder.Build()
    X_WT_offset = RigidTransform(X_WT.rotation(), X_WT.translation() + [0.0, 0.0, 0.006])

    def initialize(context):
        controller_context = controller.GetMyContextFromRoot(context)
        controller.GetInputPort("wrench").FixValue(controller_context,
                                                   [0, 0, 0, 0, 5.0, 0])
        controller.GetInputPort("X_WT").FixValue(controller_context, X_WT_offset)
        controller.GetInputPort("status").FixValue(controller_context, [0.0])

    return diagram, initialize


Timing = collections.namedtuple("Timing", ["wall", "cpu"])
"""Seconds of wall-clock and of this process's CPU time."""


def best_timing(make, scenario, duration, repeat):
    """The least wall and the least CPU time of ``repeat`` runs of ``timed_run``."""
    runs = [timed_run(make, scenario, duration) for _ in range(repeat)]
    return Timing(min(r.wall for r in runs), min(r.cpu for r in runs))


def timed_run(make, scenario, duration, profiler=None):
    """Timing of ``duration`` simulated seconds of ``make(scenario)``, from a fresh
    Simulator (construction and Initialize not counted)."""
    diagram, initialize = make(scenario)
    simulator = Simulator(diagram)
    initialize(simulator.get_mutable_context())
    simulator.Initialize()
    if profiler is not None:
        profiler.start()
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    timing = Timing(time.perf_counter() - wall, time.process_time() - cpu)
    if profiler is not None:
        profiler.stop()
    return timing


def time_reproduce(quick):
    """(Timing, meta) of ``vfdrake reproduce`` into a temporary directory (CPU time of all
    its processes; meta from its results.json), or (None, the error) when it fails."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "vfdrake.cli", "reproduce", "--out", out]
        wall, cpu = time.perf_counter(), _children_cpu()
        result = subprocess.run(command + (["--quick"] if quick else []),
                                capture_output=True, text=True)
        timing = Timing(time.perf_counter() - wall, _children_cpu() - cpu)
        if result.returncode != 0:
            return None, (result.stderr.strip().splitlines() or ["exit code nonzero"])[-1]
        return timing, json.loads((pathlib.Path(out) / "results.json").read_text())["meta"]


def _children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _name(frame):
    return f"{frame.function}  {pathlib.Path(frame.file_path or '?').name}:{frame.line_no}"


def _simulator_frame(profiler):
    """The profiled frame of ``timed_run``: its own time is Drake's C++ (AdvanceTo), its
    children are the Python callbacks that Drake calls."""
    frame = profiler.last_session.root_frame()
    while frame.function != "timed_run":
        frame = max(frame.children, key=lambda child: child.time)
    return frame


def profile_breakdown(profiler, count=12):
    """Two lists of (share of AdvanceTo's wall, seconds, name), largest first: the Python
    callbacks that Drake calls, inclusive of what they call (plus "Drake C++" for the rest),
    and the functions with most own time."""
    simulator = _simulator_frame(profiler)
    total = simulator.time
    callbacks = collections.Counter({"Drake C++ (plant, servo, framework)":
                                     simulator.total_self_time})
    own = collections.Counter()

    def visit(frame):
        own[_name(frame)] += frame.total_self_time
        for child in frame.children:
            if child.function != "[self]":
                visit(child)

    for child in simulator.children:
        if child.function != "[self]":
            callbacks[_name(child)] += child.time
            visit(child)
    return [[(t / total, t, n) for n, t in c.most_common(count)] for c in (callbacks, own)]


def print_row(label, duration, timing, floor=None):
    """One line: ms per simulated second (wall, CPU), real-time factor (wall), and the
    ratio to ``floor`` (CPU time, the figure least disturbed by other processes)."""
    ratio = f"   {timing.cpu / floor.cpu:5.2f}x bare" if floor else ""
    print(f"  {label:40s} {duration:4.0f} s  {1000 * timing.wall / duration:7.1f} wall "
          f"{1000 * timing.cpu / duration:7.1f} cpu ms/sim-s   real-time factor "
          f"{duration / timing.wall:5.1f}{ratio}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[5.0, 10.0, 20.0],
                        help="simulated seconds of the bare and closed-loop runs")
    parser.add_argument("--controller-seconds", type=float, default=5.0,
                        help="simulated seconds of the controller-alone run (200 ticks/s)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="runs per figure; the best is printed")
    parser.add_argument("--profile", action="store_true",
                        help="profile 5 s of the closed loop with pyinstrument")
    parser.add_argument("--event-floor", action="store_true",
                        help="also price no-op Python events added to the bare loop")
    parser.add_argument("--skip-reproduce", action="store_true")
    parser.add_argument("--quick-reproduce", action="store_true",
                        help="time `vfdrake reproduce --quick` instead of the full run")
    args = parser.parse_args()
    scenario = LoadScenario(TRANSLATIONAL)
    print("\n".join(machine()))
    print(f"scenario {TRANSLATIONAL.name}: compensation {scenario.compensation}, "
          f"plant and servo at {1 / PA10_SERVO_PERIOD:.0f} Hz, controller at "
          f"{1 / CONTROLLER_PERIOD:.0f} Hz; Meshcat off")
    print(TARGETS)
    for duration in args.durations:
        bare = best_timing(make_bare, scenario, duration, args.repeat)
        print_row("bare", duration, bare)
        print_row("closed loop", duration,
                  best_timing(make_closed_loop, scenario, duration, args.repeat), floor=bare)

    if args.event_floor:
        duration = args.durations[0]
        bare = best_timing(make_bare, scenario, duration, args.repeat)
        print("bare loop plus Python events that do nothing:")
        print_row("bare", duration, bare)
        for label, events in EVENT_FLOORS.items():
            make = functools.partial(make_bare, noop_events=events)
            print_row(label, duration, best_timing(make, scenario, duration, args.repeat),
                      floor=bare)

    ticks = round(args.controller_seconds / CONTROLLER_PERIOD)
    timing = best_timing(make_controller, scenario, args.controller_seconds, args.repeat)
    print(f"  controller: {1e6 * timing.wall / ticks:.1f} us/tick wall, "
          f"{1e6 * timing.cpu / ticks:.1f} us/tick cpu ({ticks} ticks, compensation "
          f"{scenario.compensation}, incl. the Simulator's event dispatch)")

    if not args.skip_reproduce:
        timing, meta = time_reproduce(args.quick_reproduce)
        label = "vfdrake reproduce" + (" --quick" if args.quick_reproduce else "")
        if timing is None:
            print(f"  {label}: failed: {meta}")
        else:
            print(f"  {label}: {timing.wall:.1f} s wall, {timing.cpu:.1f} s cpu of all its "
                  f"processes; {meta['simulated_seconds']:.1f} s simulated in "
                  f"{len(meta['trial_wall_seconds'])} trials, "
                  f"{sum(meta['trial_wall_seconds'].values()):.1f} s of trial wall time")

    if args.profile:
        from pyinstrument import Profiler

        profiler = Profiler(interval=0.0005)
        timing = timed_run(make_closed_loop, scenario, 5.0, profiler)
        callbacks, own = profile_breakdown(profiler)
        print(f"closed loop, 5 s simulated, profiled ({timing.wall:.2f} s wall with the "
              "profiler)")
        for title, rows in (("callbacks from Drake, inclusive", callbacks),
                            ("functions by own time", own)):
            print(f"  {title}:")
            for share, seconds, name in rows:
                print(f"    {100 * share:5.1f} %  {seconds:6.3f} s  {name}")


if __name__ == "__main__":
    main()
