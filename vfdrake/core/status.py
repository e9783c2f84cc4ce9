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
