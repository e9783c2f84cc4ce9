"""Where a benchmark's processes run: on which CPUs and at which SCHED_FIFO priority (as
``taskset`` and ``chrt -f`` would), and the ``--fifo`` option that sets the priority."""

import argparse
import os


def fifo_priority(text: str) -> int:
    """The ``--fifo`` option's type: a SCHED_FIFO priority in [1, 99], or 0 for the normal
    scheduler."""
    value = int(text)
    if not 0 <= value <= 99:
        raise argparse.ArgumentTypeError(
            f"expected a SCHED_FIFO priority in [1, 99] (0: none), got {value}")
    return value


def add_fifo_option(parser: argparse.ArgumentParser, default: int, who: str) -> None:
    """Adds ``--fifo PRIORITY`` to ``parser``: ``who`` (e.g. "the controller") at that
    SCHED_FIFO priority, 0 for the normal scheduler."""
    parser.add_argument("--fifo", type=fifo_priority, default=default,
                        help=f"{who} at this SCHED_FIFO priority, 1-99 (as chrt -f; needs "
                             "CAP_SYS_NICE; 0: the normal scheduler)")


def place(cpus: set[int] | None, fifo: int = 0) -> None:
    """Runs this process on ``cpus`` only (None: wherever it may) and, with ``fifo`` > 0, at
    that SCHED_FIFO priority. Raises OSError (PermissionError without CAP_SYS_NICE)."""
    if cpus is not None:
        os.sched_setaffinity(0, cpus)
    if fifo:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(fifo))
