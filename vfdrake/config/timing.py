"""The paper's two clocks (sec. 5), defined once: every default period refers to these."""

CONTROLLER_PERIOD = 0.005
"""s: the admittance controller's tick, 200 Hz (also the F/T preprocessing and the hand)."""

SERVO_PERIOD = 1.0 / 1538.0
"""s: the PA10 servo driver's joint velocity loop, 1538 Hz (also the plant step and the
mini45's sampling)."""
