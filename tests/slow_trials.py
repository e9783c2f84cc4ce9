"""Toy sweep trials for tests/test_interrupts.py: a sweep's ``trial`` and ``scenario_loader``
that worker processes import (the tests put this folder on PYTHONPATH).

``trial`` touches ``started_<seed>`` in the folder named by ``$VFDRAKE_TEST_MARKERS`` when it
starts, returns at once for the seeds below ``fast_seeds`` and sleeps ``sleep_s`` for the
others (ignoring SIGTERM first when ``$VFDRAKE_TEST_IGNORE_SIGTERM`` is set: a worker that
only SIGKILL ends).
"""

import dataclasses
import os
import pathlib
import signal
import time


@dataclasses.dataclass
class SlowScenario:
    seed: int = 0
    fast_seeds: int = 2
    sleep_s: float = 60.0


def load(path):
    """The scenario loader: the file's content is not read (the sweep's ``fixed`` sets the
    fields)."""
    return SlowScenario()


def trial(scenario):
    markers = os.environ.get("VFDRAKE_TEST_MARKERS")
    if markers:
        pathlib.Path(markers, f"started_{scenario.seed}").touch()
    if scenario.seed >= scenario.fast_seeds:
        if os.environ.get("VFDRAKE_TEST_IGNORE_SIGTERM"):
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        time.sleep(scenario.sleep_s)
    return {"value": float(scenario.seed)}
