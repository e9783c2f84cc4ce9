"""Status codes that cross block boundaries (F/T chain -> controller).

A status travels on a 1-element vector port as a float holding the integer code; anything
but ``WrenchStatus.OK`` makes the controller command zero velocity. Every wrench source the
project ships (``FTPreprocessor``, ``ExternalWrenchObserver``) emits each of these codes.
"""

import enum


class WrenchStatus(enum.IntEnum):
    """Health of the measured wrench, as a wrench source's ``status`` port reports it.

    A wrench changing faster than a hand can push is judged by the controller on the wrench
    it receives, whatever the source (ControllerFault.IMPLAUSIBLE_JUMP); no source reports it.
    """

    OK = 0
    SATURATED = 1  # a gauge, the ADC or a joint torque at the end of its range
    NON_FINITE = 2  # NaN or inf in the measurement
    STALE = 3  # no new sample for the source's stale_cycles ticks
    SENSOR_FAULT = 5  # the sensor itself reported a fault (a Net F/T's non-zero status word)
    RECORDS_LOST = 6  # more than the configured share of a window's records never arrived


SEVERITY = (WrenchStatus.SENSOR_FAULT, WrenchStatus.NON_FINITE, WrenchStatus.SATURATED,
            WrenchStatus.RECORDS_LOST, WrenchStatus.STALE, WrenchStatus.OK)
"""Every WrenchStatus, the most severe first: which one ``worst_status`` reports when several
hold (the sensor's own fault first: it explains the others)."""

_RANK = {float(status): rank for rank, status in enumerate(SEVERITY)}


def worst_status(codes) -> float:
    """The most severe of ``codes`` (floats or ints holding WrenchStatus codes) by
    ``SEVERITY``, as a float; a code that is no WrenchStatus is more severe than any (it
    passes through, so the controller latches UNKNOWN_STATUS); OK for no codes."""
    worst, worst_rank = float(WrenchStatus.OK), _RANK[float(WrenchStatus.OK)]
    for code in codes:
        rank = _RANK.get(float(code), -1)
        if rank < worst_rank:
            worst, worst_rank = float(code), rank
    return worst
