"""A model plant's Context kept as a cache entry of the system that uses it.

The pattern of Drake's DifferentialInverseKinematicsIntegrator: the system that computes
kinematics or dynamics of its model plant keeps that plant's context in a cache entry of
its own, allocated once per Context of the system (a clone of the plant's default context),
so that two Contexts of one diagram (two simulators, threads, a Monte Carlo loop) never
share it. The entry's calc writes the model's positions (and velocities) from the system's
inputs; everything else in the plant context is the model plant's defaults.
"""

import types
from collections.abc import Callable, Iterable

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import CacheEntry, Context, LeafSystem, ValueProducer


def DeclarePlantContextCache(system: LeafSystem, plant: MultibodyPlant, description: str,
                             prerequisites: Iterable, update: Callable[[Context, Context], None]
                             ) -> CacheEntry:
    """Declares on ``system`` a cache entry whose value is a Context of ``plant``.

    Args:
        system: the LeafSystem (during its construction).
        plant: the finalized model MultibodyPlant.
        description: the cache entry's description.
        prerequisites: the tickets the plant context depends on (e.g. an input's).
        update: ``update(context, plant_context)`` writes what ``plant_context`` takes from
            ``context`` (the system's), e.g. ``plant.SetPositions(plant_context, q)``.

    Returns:
        The CacheEntry; ``entry.Eval(context)`` returns the plant Context, up to date.
    """
    model = AbstractValue.Make(plant.CreateDefaultContext())

    def calc(_system, context, abstract_value):
        update(context, abstract_value.get_mutable_value())

    # A method of ``system``, so that profilers (benchmarks/bench_station.py) count it there.
    return system.DeclareCacheEntry(description, ValueProducer(
        allocate=model.Clone, calc=types.MethodType(calc, system)), set(prerequisites))
