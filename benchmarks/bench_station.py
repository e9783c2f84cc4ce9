"""The PA10 station's cost against the bare plant it simulates, with issue 12's targets.

One interleaved run (benchmarks/harness.py: every variant once per round, the order
alternating; CPU time; ratios taken within each round, then their min and median):

- bare: the PA10 plant of ``MakePA10PlantConfig`` (with its SceneGraph) and
  JointVelocityServo holding zero velocity at the translational start pose;
- floor: bare + as many Python LeafSystems as the station has, doing nothing, then the
  same with as many of them as the station's have one holding a 200 Hz periodic event that
  does nothing: what the closed loop would cost if every Python stage took no time. The
  first row alone is large: each MultibodyPlant step with sampled output ports is an
  unrestricted update, after which Drake's Simulator asks every system for its witness
  functions, and for a Python system that question crosses pybind11 (~3 us a system a step);
- closed loop: ``MakePA10Station`` of models/scenarios/translational.yaml, Meshcat off, no
  loggers, at half, one and two times ``--seconds`` (cost per simulated second should not
  change: cost linear in simulated time).

Then, inside the closed loop, the exclusive CPU time of each LeafSystem's Python callbacks
(events, output ports, cache entries): every callback declared while the station is built
is wrapped in a ``time.process_time`` timer (about 0.25 us a reading), a nested callback's
time being taken off its caller's (the C++ its calls run, e.g. TcpPose's Jacobian, counts to
the caller); the rest of the run is Drake's C++ (plant, servo, framework, pybind11
crossings, the timers' own cost). The controller alone per 200 Hz tick inside a Simulator,
for the 6- and 7-DOF test arms, is bench_controller's figure (its loop through an ideal
robot less the same loop with a zero command, interleaved). Where ``valgrind`` is on PATH,
callgrind counts the instructions executed inside ``Simulator::AdvanceTo`` (with the Python
it calls) per simulated second, bare and closed loop, after ``WARM_SECONDS`` not counted
(start-up bias, grasp), both at once after the timings (``--simulate`` is that child run).
Prints the figures beside the targets; never fails on them. Use ``--seconds`` >= 1: the
hand grasps the handle at 0.5 s. The load average printed is that at the start and the end
of the whole run.

    python benchmarks/bench_station.py [--seconds 2] [--rounds 7] [--icount-seconds 0.5]
    python benchmarks/bench_station.py --seconds 1 --rounds 3 --icount-seconds 0.1  # quick
"""

import argparse
import collections
import contextlib
import dataclasses
import datetime
import functools
import glob
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types

import harness
import numpy as np
from bench_controller import controller_tick_us
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, ValueProducer
from pydrake.systems.primitives import ConstantVectorSource

from vfdrake.config import CONTROLLER_PERIOD
from vfdrake.resources import MODELS_DIR
from vfdrake.robots.pa10 import (
    PA10_SERVO_PERIOD,
    AddPA10,
    MakePA10PlantConfig,
)
from vfdrake.sim.scenario import LoadScenario
from vfdrake.sim.station import MakePA10Station
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo

TRANSLATIONAL = MODELS_DIR / "scenarios" / "translational.yaml"
TICKS_PER_SECOND = 1.0 / CONTROLLER_PERIOD
WARM_SECONDS = 0.5  # simulated before callgrind counts: the bias (0.25 s) and the grasp
ADVANCE_TO = "drake::systems::Simulator<double>::AdvanceTo(double const&)"
TARGET_RATIO = 2.0
TARGET_LINEARITY = 0.10  # cost per simulated second at 2x --seconds within 10 % of 0.5x
TARGET_CONTROLLER_US = 75.0


class IdleSystem(LeafSystem):
    """A Python LeafSystem without ports; with a ``period``, one periodic discrete update
    that does nothing."""

    def __init__(self, period=None):
        super().__init__()
        if period is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        pass


def python_systems(diagram):
    """(number of Python LeafSystems in ``diagram``, how many of them have a periodic
    discrete update), nested diagrams included."""
    leaves, with_events = 0, 0
    for system in diagram.GetSystems():
        if isinstance(system, Diagram):
            inner = python_systems(system)
            leaves, with_events = leaves + inner[0], with_events + inner[1]
        elif not type(system).__module__.startswith("pydrake"):
            leaves += 1
            with_events += system.GetUniquePeriodicDiscreteUpdateAttribute() is not None
    return leaves, with_events


def make_bare(q0, servo_params, idle=()):
    """make() of plant + servo holding still at ``q0``, plus an IdleSystem per period (or
    None: no event) in ``idle``."""
    def make():
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MakePA10PlantConfig(), builder)
        AddPA10(plant)
        plant.Finalize()
        plant.SetDefaultPositions(q0)
        servo = builder.AddSystem(JointVelocityServo(plant, servo_params))
        hold = builder.AddSystem(ConstantVectorSource(np.zeros(plant.num_velocities())))
        builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
        builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
        builder.Connect(hold.get_output_port(), servo.GetInputPort("v_command"))
        for period in idle:
            builder.AddSystem(IdleSystem(period))
        diagram = builder.Build()

        def initialize(context):
            plant_context = plant.GetMyContextFromRoot(context)
            servo.SetInitialTorque(context, -plant.CalcGravityGeneralizedForces(plant_context))

        return diagram, initialize
    return make


def make_bare_like(scenario, idle=()):
    """make_bare at the start pose and with the servo of the station of ``scenario``."""
    return make_bare(MakePA10Station(scenario).q0, scenario.servo, idle)


def make_closed_loop(scenario):
    """make() of the station of ``scenario`` (no Meshcat, no loggers)."""
    def make():
        station = MakePA10Station(scenario)
        return station, None  # its default Context is the start state
    return make


def variants(scenario, seconds):
    """The interleaved run's variants: name -> harness variant."""
    systems, events = python_systems(MakePA10Station(scenario))
    idle = (None,) * systems
    ticking = (CONTROLLER_PERIOD,) * events + (None,) * (systems - events)
    table = {"bare": harness.simulation(make_bare_like(scenario), seconds),
             f"floor: bare + {systems} idle Python systems": harness.simulation(
                 make_bare_like(scenario, idle), seconds),
             f"floor: + {events} of them a no-op 200 Hz event": harness.simulation(
                 make_bare_like(scenario, ticking), seconds)}
    for scale in (0.5, 1.0, 2.0):
        table[closed_loop_name(scale * seconds)] = harness.simulation(
            make_closed_loop(scenario), scale * seconds)
    return table


def closed_loop_name(seconds):
    return f"closed loop, {seconds:g} s"


class BlockTimer:
    """Exclusive CPU time and calls of the Python callbacks of the LeafSystems built inside
    ``instrumenting()``, by system class; also each class's module and periodic event rates
    (Hz, as declared)."""

    def __init__(self):
        self.seconds = collections.Counter()
        self.calls = collections.Counter()
        self.rates = collections.defaultdict(set)
        self.modules = {}
        self._nested = []

    @contextlib.contextmanager
    def instrumenting(self):
        """Wraps the callbacks given to every LeafSystem.Declare* and ValueProducer."""
        originals = {name: getattr(LeafSystem, name) for name in dir(LeafSystem)
                     if name.startswith("Declare")}
        producer_init = ValueProducer.__init__
        for name, original in originals.items():
            setattr(LeafSystem, name, self._declaring(name, original))
        ValueProducer.__init__ = self._producing(producer_init)
        try:
            yield self
        finally:
            for name, original in originals.items():
                setattr(LeafSystem, name, original)
            ValueProducer.__init__ = producer_init

    def reset(self):
        self.seconds.clear()
        self.calls.clear()

    def _declaring(self, name, original):
        def declare(system, *args, **kwargs):
            label = self._label(type(system))
            if name.startswith("DeclarePeriodic"):
                self.rates[label].add(round(1.0 / kwargs.get("period_sec", args[0])))
            return original(system, *self._wrap(label, args), **self._wrap(label, kwargs))
        return declare

    def _producing(self, original):
        def init(producer, *args, **kwargs):
            calc = kwargs.get("calc", args[-1] if args else None)
            label = self._label(type(calc.__self__)) if hasattr(calc, "__self__") else \
                calc.__qualname__.split(".")[0]
            original(producer, *self._wrap(label, args), **self._wrap(label, kwargs))
        return init

    def _label(self, cls):
        self.modules[cls.__name__] = cls.__module__
        return cls.__name__

    def _wrap(self, label, values):
        """``values`` (a tuple or dict) with each Python function among them timed."""
        def wrap(value):
            plain = (types.FunctionType, types.MethodType, functools.partial)
            return self._timed(value, label) if isinstance(value, plain) else value
        if isinstance(values, dict):
            return {key: wrap(value) for key, value in values.items()}
        return [wrap(value) for value in values]

    def _timed(self, function, label):
        def callback(*args):
            start = time.process_time()
            self._nested.append(0.0)
            try:
                return function(*args)
            finally:
                elapsed = time.process_time() - start
                self.seconds[label] += elapsed - self._nested.pop()
                self.calls[label] += 1
                if self._nested:
                    self._nested[-1] += elapsed
        return callback


@dataclasses.dataclass
class BlockProfile:
    """The instrumented closed loop: per block (system class) the median over runs of its
    callbacks' calls and exclusive CPU seconds; the median CPU seconds of AdvanceTo; the
    classes' modules and declared event rates (Hz)."""

    seconds: float
    blocks: dict
    cpu: float
    modules: dict
    rates: dict

    def per_tick_us(self, spent):
        return 1e6 * spent / (self.seconds * TICKS_PER_SECOND)

    def controller(self):
        """Labels of the controller's blocks (vfdrake.systems.controller)."""
        return [label for label in self.blocks
                if self.modules[label].startswith("vfdrake.systems.controller")]


def profile_blocks(scenario, seconds, runs=3):
    """BlockProfile of ``runs`` instrumented closed loops of ``seconds`` each."""
    timer = BlockTimer()
    rows, totals = collections.defaultdict(list), []
    for _ in range(runs):
        with timer.instrumenting():
            simulator = harness.start_simulator(make_closed_loop(scenario))
        timer.reset()
        totals.append(harness.timed(lambda: simulator.AdvanceTo(seconds), seconds).cpu)
        for label, spent in timer.seconds.items():
            rows[label].append((timer.calls[label], spent))
    blocks = {label: tuple(statistics.median(column) for column in zip(*values))
              for label, values in rows.items()}
    return BlockProfile(seconds, blocks, statistics.median(totals), timer.modules,
                        dict(timer.rates))


def callgrind_instructions(names, seconds):
    """{name: instructions executed inside Simulator::AdvanceTo per simulated second} over
    ``seconds`` after WARM_SECONDS, for each variant name (bare, closed_loop), each run by
    this script's ``--simulate`` under callgrind, all at once (counts ignore the load)."""
    with tempfile.TemporaryDirectory() as directory:
        runs = {name: subprocess.Popen(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={directory}/{name}.out",
             f"--toggle-collect={ADVANCE_TO}", f"--dump-before={ADVANCE_TO}",
             sys.executable, __file__, "--simulate", name, "--seconds", str(seconds)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=dict(os.environ, PYTHONMALLOC="malloc")) for name in names}
        for name, run in runs.items():
            if run.wait() != 0:
                raise RuntimeError(f"callgrind of {name}: exit code {run.returncode}")
        # the dump with the highest part number holds the second AdvanceTo alone
        return {name: max(_dump_part(path) for path in glob.glob(f"{directory}/{name}.out*"))[1]
                / seconds for name in names}


def _dump_part(path):
    """(part number, instruction total) of one callgrind dump."""
    text = pathlib.Path(path).read_text()
    part = re.search(r"^part:\s*(\d+)", text, re.MULTILINE)
    total = re.search(r"^(?:summary|totals):\s*(\d+)", text, re.MULTILINE)
    return int(part.group(1)) if part else 0, int(total.group(1)) if total else 0


def simulate_once(name, scenario, seconds):
    """``--simulate``: WARM_SECONDS, then ``seconds`` more, of variant ``name``."""
    make = make_bare_like(scenario) if name == "bare" else make_closed_loop(scenario)
    simulator = harness.start_simulator(make)
    simulator.AdvanceTo(WARM_SECONDS)
    simulator.AdvanceTo(WARM_SECONDS + seconds)


def print_header(scenario, rounds, load_start):
    print(f"bench_station: {TRANSLATIONAL.name} (compensation {scenario.compensation}), Meshcat "
          f"off, no loggers; plant, servo and the mini45's samples at "
          f"{1 / PA10_SERVO_PERIOD:.0f} Hz; hand, F/T sensor event, F/T preprocessor and "
          f"controller at {TICKS_PER_SECOND:.0f} Hz")
    print(f"date: {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}; "
          f"{rounds} interleaved rounds, CPU time")
    print("\n".join(harness.machine()))
    print(harness.load_line(load_start, os.getloadavg()))


def print_table(comparison):
    print(f"\n  {'variant':44s} {'CPU ms/sim-s':>15s} {'wall ms/sim-s':>15s} "
          f"{'ratio to bare':>15s}")
    print(f"  {'':44s} {'min':>7s} {'median':>7s} {'min':>7s} {'median':>7s} "
          f"{'min':>7s} {'median':>7s}")
    for name in comparison.rounds[0]:
        print(f"  {name:44s} " + " ".join(f"{x:7.1f}" for x in (
            *comparison.stat(name, "cpu_ms_per_sim_s"),
            *comparison.stat(name, "wall_ms_per_sim_s")))
            + " " + " ".join(f"{x:7.2f}" for x in comparison.ratio(name, "bare")))


def print_blocks(profile, bare_ms):
    """The per-block table of a BlockProfile; ``bare_ms``: the bare loop's CPU ms/sim-s."""
    seconds, total = profile.seconds, profile.cpu
    print(f"\n  inside the closed loop ({seconds:g} s, median of 3 instrumented runs, "
          f"{1e3 * total / seconds:.0f} CPU ms/sim-s with the timers): exclusive CPU time "
          "of each LeafSystem's Python callbacks, us per 200 Hz tick")
    print(f"  {'block':30s} {'events Hz':>9s} {'calls/sim-s':>11s} {'us/call':>8s} "
          f"{'us/tick':>8s} {'ms/sim-s':>8s} {'share':>6s}")

    def row(label, spent, calls=None):
        hz = "/".join(str(rate) for rate in sorted(profile.rates.get(label, ()))) or "-"
        counts = (f"{hz:>9s} {calls / seconds:11.0f} {1e6 * spent / calls:8.1f}" if calls
                  else f"{'':9s} {'':11s} {'':8s}")
        print(f"  {label:30s} {counts} {profile.per_tick_us(spent):8.1f} "
              f"{1e3 * spent / seconds:8.1f} {100 * spent / total:5.1f}%")

    for label, (calls, spent) in sorted(profile.blocks.items(), key=lambda item: -item[1][1]):
        row(label, spent, calls)
    python = sum(spent for _, spent in profile.blocks.values())
    row("controller (**)", sum(profile.blocks[label][1] for label in profile.controller()))
    row("all Python callbacks", python)
    row("the rest: Drake C++ (*)", total - python)
    print(f"  (*) plant, servo, framework, pybind11, the timers (the bare loop alone: "
          f"{bare_ms:.1f} CPU ms/sim-s); (**) {' + '.join(profile.controller())}")


def print_icount(icounts, seconds):
    if not icounts:
        print("\n  no instruction counts (valgrind not on PATH, or --icount-seconds 0)")
        return
    print(f"\n  callgrind: instructions inside Simulator::AdvanceTo (with the Python it calls) "
          f"per simulated second, {seconds:g} s counted after {WARM_SECONDS:g} s")
    for name, count in icounts.items():
        print(f"  {name.replace('_', ' '):44s} {count / 1e6:7.0f} M  "
              f"{count / icounts['bare']:7.2f}x bare")


def print_targets(comparison, seconds, controller, python_1538, icounts):
    """Issue 12's targets beside the measured figures."""
    rows = []
    low, median = comparison.ratio(closed_loop_name(seconds), "bare")
    rows.append((f"closed loop <= {TARGET_RATIO:g}x bare (per round)",
                 f"min {low:.2f}x, median {median:.2f}x"
                 + (f"; {icounts['closed_loop'] / icounts['bare']:.2f}x in instructions"
                    if icounts else ""), median <= TARGET_RATIO))
    low, median = comparison.ratio(closed_loop_name(2 * seconds), closed_loop_name(seconds / 2))
    rows.append((f"linear in sim. time ({2 * seconds:g} s / {seconds / 2:g} s per sim-s)",
                 f"min {low:.2f}, median {median:.2f}", abs(median - 1) <= TARGET_LINEARITY))
    for dof, (low, median) in controller.items():
        rows.append((f"controller <= {TARGET_CONTROLLER_US:g} us/tick in a Simulator, {dof}-DOF",
                     f"min {low:.0f} us, median {median:.0f} us", median <= TARGET_CONTROLLER_US))
    rows.append(("no Python event at 1538 Hz", ", ".join(python_1538) or "none",
                 not python_1538))
    print(f"\n  {'target (issue 12)':50s} {'measured':48s} met?")
    for target, measured, met in rows:
        print(f"  {target:50s} {measured:48s} {'met' if met else 'not met'}")
    print("  (met: judged on the median; `vfdrake reproduce` and its replays: "
          "bench_reproduce.py)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0,
                        help="simulated seconds per run (the closed loop also at 0.5x, 2x)")
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds")
    parser.add_argument("--icount-seconds", type=float, default=0.5,
                        help="simulated seconds counted by callgrind (0: skip)")
    parser.add_argument("--simulate", choices=["bare", "closed_loop"],
                        help="only simulate WARM_SECONDS + --seconds of one variant "
                             "(for valgrind or a profiler) and exit")
    args = parser.parse_args()
    scenario = LoadScenario(TRANSLATIONAL)
    if args.simulate:
        return simulate_once(args.simulate, scenario, args.seconds)
    load_start = os.getloadavg()
    comparison = harness.compare(variants(scenario, args.seconds), args.rounds)
    profile = profile_blocks(scenario, args.seconds)
    controller = {dof: controller_tick_us(dof, scenario.compensation, args.seconds, args.rounds)
                  for dof in (6, 7)}
    icounts = {}
    if shutil.which("valgrind") and args.icount_seconds > 0:
        icounts = callgrind_instructions(("bare", "closed_loop"), args.icount_seconds)
    print_header(scenario, args.rounds, load_start)
    print_table(comparison)
    print_blocks(profile, comparison.stat("bare", "cpu_ms_per_sim_s")[1])
    print_icount(icounts, args.icount_seconds)
    python_1538 = [label for label, rates in profile.rates.items()
                   if round(1 / PA10_SERVO_PERIOD) in rates]
    print_targets(comparison, args.seconds, controller, python_1538, icounts)


if __name__ == "__main__":
    main()
