"""Interleaved timing shared by the benchmarks: variants run round by round, ratios per round.

The machine is shared, so a figure taken alone can move by tens of percent between runs.
``compare`` runs every variant once per round, the order alternating (forward, then
backward), so that a change of load hits all variants alike; each round's ratio to the
reference variant is then much steadier than either figure. It reports, per variant, the
min and median of CPU (this process and its waited-for children) and wall seconds, per
simulated second, and the min and median of the per-round ratio of CPU per simulated second
to the reference. Benchmarks print the figures; nothing here asserts a budget.

A variant is a callable returning a ``Sample``; ``simulation(make, seconds)`` makes one
that times ``Simulator.AdvanceTo`` of a freshly built diagram.
"""

import dataclasses
import os
import platform
import resource
import statistics
import subprocess
import time
from importlib.metadata import version

from pydrake.systems.analysis import Simulator


@dataclasses.dataclass(frozen=True)
class Sample:
    """One timed run: CPU and wall seconds, and the simulated seconds they bought."""

    cpu: float
    wall: float
    simulated: float

    @property
    def cpu_ms_per_sim_s(self):
        return 1e3 * self.cpu / self.simulated

    @property
    def wall_ms_per_sim_s(self):
        return 1e3 * self.wall / self.simulated


def cpu_seconds():
    """CPU seconds (user + system) of this process and of its waited-for children."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def timed(function, simulated):
    """Runs ``function()`` and returns its Sample (``simulated`` seconds)."""
    cpu, wall = cpu_seconds(), time.perf_counter()
    function()
    return Sample(cpu_seconds() - cpu, time.perf_counter() - wall, simulated)


def start_simulator(make):
    """A Simulator of ``make()`` = (diagram, initialize(root context) or None), initialized."""
    diagram, initialize = make()
    simulator = Simulator(diagram)
    if initialize is not None:
        initialize(simulator.get_mutable_context())
    simulator.Initialize()
    return simulator


def simulation(make, seconds):
    """A variant: ``seconds`` of simulated time of ``make()``'s diagram, from a fresh
    Simulator (building, Initialize and the context set-up are not timed)."""
    def run():
        simulator = start_simulator(make)
        return timed(lambda: simulator.AdvanceTo(seconds), seconds)
    return run


@dataclasses.dataclass
class Comparison:
    """The samples of ``compare``: ``rounds[i][name]`` is variant ``name``'s Sample in
    round i; ``reference`` the variant the ratios divide by; load averages (1, 5, 15 min)
    at the start and the end."""

    rounds: list
    reference: str
    load_start: tuple
    load_end: tuple

    def samples(self, name):
        return [round_[name] for round_ in self.rounds]

    def stat(self, name, field):
        """(min, median) over rounds of the Sample attribute ``field`` of ``name``, e.g.
        ``cpu_ms_per_sim_s``, ``wall_ms_per_sim_s``, ``cpu``, ``wall``."""
        return _min_median(getattr(s, field) for s in self.samples(name))

    def ratio(self, name, to=None):
        """(min, median) over rounds of CPU per simulated second of ``name`` / ``to``
        (default: the reference) within the same round."""
        to = to or self.reference
        return _min_median(r[name].cpu_ms_per_sim_s / r[to].cpu_ms_per_sim_s
                           for r in self.rounds)

    def per_round(self, function):
        """(min, median) over rounds of ``function(round)``, a round being a dict
        name -> Sample."""
        return _min_median(function(r) for r in self.rounds)


def _min_median(values):
    values = list(values)
    return min(values), statistics.median(values)


def compare(variants, rounds, reference=None, warmup=True):
    """Times ``variants`` (dict name -> callable returning a Sample) ``rounds`` times each,
    interleaved, the order reversed every other round; ``warmup`` runs each once untimed
    first. Returns a Comparison (reference: the first variant unless named)."""
    names = list(variants)
    if warmup:
        for name in names:
            variants[name]()
    load_start = os.getloadavg()
    samples = []
    for index in range(rounds):
        order = names if index % 2 == 0 else names[::-1]
        samples.append({name: variants[name]() for name in order})
    return Comparison(samples, reference or names[0], load_start, os.getloadavg())


def format_load(load):
    return ", ".join(f"{x:.2f}" for x in load)


def machine():
    """Lines naming the machine and the software: CPU, Python, drake, numpy, vfdrake."""
    lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    facts = {key.strip(): value.strip() for key, _, value in
             (line.partition(":") for line in lscpu.splitlines())}
    hypervisor = facts.get("Hypervisor vendor")
    return [f"machine: {facts.get('Model name', platform.processor())}, {os.cpu_count()} CPUs"
            + (f" ({hypervisor} VM)" if hypervisor else "")
            + f", {platform.system()} {platform.release()}",
            f"software: Python {platform.python_version()}, drake {version('drake')}, "
            f"numpy {version('numpy')}, vfdrake {version('vfdrake')}"]


def load_line(start, end):
    """One line: the load averages (1, 5, 15 min) ``start`` and ``end``."""
    return f"load average (1, 5, 15 min): {format_load(start)} at start, {format_load(end)} at end"
