"""Status codes that cross block boundaries (F/T chain -> controller).

A status travels on a 1-element vector port as a float holding the integer code; anything
but ``WrenchStatus.OK`` makes the controller command zero velocity.
"""

import enum


class WrenchStatus(enum.IntEnum):
    """Health of the measured wrench, as reported by ``FTPreprocessor``'s ``status`` port."""

    OK = 0
    SATURATED = 1  # a gauge or the ADC is at the end of its range
    NON_FINITE = 2  # NaN or inf in the measurement
    STALE = 3  # no new sample for the configured number of controller cycles
    IMPLAUSIBLE_JUMP = 4  # the wrench changed faster than a hand can push
