"""A random seed as Context state: MakeSeedSource, for the seeded blocks' ``seed`` inputs.

Drake draws randomness through the Context (``SetRandomContext(context, generator)``,
``MonteCarloSimulation``), and a LeafSystem written in Python cannot override
SetRandomState. So the seeded blocks (FTSensor, SimulatedSurgeon) read their seed from an
optional ``seed`` input port, and this source, one of Drake's own C++ systems, holds the seed
as its state: its default state is the given seed (a default Context reproduces that seed's
run exactly), and SetRandomContext draws a new one from the generator.
"""

import math

import numpy as np
from pydrake.systems.primitives import LinearSystem

SEED_MODULUS = 2**32
"""Seeds are integers in [0, SEED_MODULUS)."""

# The seed source's state is drawn as a Gaussian of this standard deviation about the
# default seed, then folded into [0, SEED_MODULUS) by seed_of.
_DRAW_STD = float(SEED_MODULUS)
# A period no run reaches: the source's update (x = 1 * x) happens once, at the start.
_NEVER = 1e9


def MakeSeedSource(seed: int) -> LinearSystem:
    """A system with one output, ``y`` (1): a seed held in its state, ``seed`` in a default
    Context, drawn from the generator by SetRandomContext (read it with ``seed_of``).

    Args:
        seed: the default seed, an integer in [0, 2**32).
    """
    require_seed(seed, "seed")
    source = LinearSystem(A=np.eye(1), B=np.zeros((1, 0)), C=np.eye(1), D=np.zeros((1, 0)),
                          time_period=_NEVER)
    source.configure_default_state([float(seed)])
    source.configure_random_state(np.array([[_DRAW_STD**2]]))
    return source


def require_seed(seed: int, name: str) -> None:
    """Raises ValueError unless ``seed`` is an integer in [0, 2**32) (``name``: the field)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not (
            0 <= seed < SEED_MODULUS):
        raise ValueError(f"{name}: expected an integer in [0, 2**32), got {seed!r}")


def seed_of(value: float) -> int:
    """The seed a ``seed`` input's value stands for: its integer part, modulo 2**32 (the
    default seed itself for a default Context of MakeSeedSource)."""
    if not math.isfinite(value):
        raise ValueError(f"seed: expected a finite value, got {value!r}")
    return int(value) % SEED_MODULUS
