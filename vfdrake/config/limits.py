"""Bounds shared by several configs. Every numeric config field is a finite number in a stated
range (its ``Args:`` docstring gives it, and so does the error); these are the generous ones
that have no physical value of their own: wide enough for any run, narrow enough that no run
is built that cannot work (an hour-long period, a wall 10 km away)."""

MAX_DURATION = 3600.0
"""s: the longest time any field may state (a scenario's duration, a motion period, a time
constant, a hold time): an hour; the paper's longest trial lasts 30 s."""

MAX_POSITION = 10.0
"""m: the largest magnitude of a position or offset component (W, S): ten times the PA10's
reach of about 1 m."""

MAX_JOINT_POSITION = 10.0
"""rad (or m): the largest magnitude of a joint position: beyond a turn and a half either way
(the PA10's widest joint range is +-255 deg)."""

MAX_SEED = 2**32 - 1
"""The largest seed: seeds are 32-bit unsigned integers (what Drake's RandomGenerator takes;
numpy's generators take them too)."""

MAX_ANGLE_DEG = 360.0
"""deg: the largest magnitude of an angle written in degrees (a pose's ``!Rpy`` or
``!AngleAxis``): one turn."""
