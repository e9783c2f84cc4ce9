"""Config of the external-wrench observer (``vfdrake.systems.sensing.ExternalWrenchObserver``):
the TCP wrench from the joint torques of an arm without a wrist sensor (iiwa, Panda)."""

import dataclasses
import math

from vfdrake.config.checked import Checked, check_ranges
from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import MIN_PERIOD, in_range, require, require_int, require_period

OBSERVER_RANGES = {
    "deadband_force": (0.0, 100.0, "N"),
    "deadband_torque": (0.0, 10.0, "N*m"),
    "singular_value_threshold": (1e-4, 1.0, ""),
    "max_damping": (0.0, 1.0, ""),
    "saturation_fraction": (0.01, 10.0, ""),
}
"""ExternalWrenchObserverParams' number fields (but the periods and gain) -> (low, high,
unit), closed ranges."""

DEFAULT_GAIN = 2 * math.pi * 10.0
"""1/s: K_O = 2 pi 10 Hz, the F/T chain's 10 Hz low-pass (FTPreprocessorParams.filter_cutoff),
so the controller sees the push with the same bandwidth from either source (est)."""


@dataclasses.dataclass
class ExternalWrenchObserverParams(Checked):
    """Configuration of ``ExternalWrenchObserver``.

    Args:
        period: the momentum observer's sample period h (s): 0 (the default) for the model
            plant's step, read from ``plant.time_step()`` when the observer is built; or a
            period in [1e-5, 1], which on a discrete model plant must equal its step (the
            observer refuses another, naming both) and on a continuous one is needed. At the
            plant's own step each torque sample is the one the plant applied over that step,
            and the discrete momentum balance closes to rounding on a discrete
            MultibodyPlant; at any other period the torque between samples is missed (on the
            7-DOF test arm under a 0.3 rad/s sine command: 0.3 N of error in the raw
            estimate at 200 Hz, 1.1 N at 1 kHz, against 1e-13 N at the plant's step).
        output_period: period (s) at which ``wrench`` and ``status`` are updated, in
            [period, 1]; default the controller's 200 Hz (``CONTROLLER_PERIOD``), as the F/T
            chain's outputs (the station refuses another than its controller's tick).
        gain: the observer gain K_O (1/s), in [0.1, 1 / period] (checked against the
            plant's step when ``period`` is 0): the estimate follows the
            external torque as a first-order filter with time constant 1 / K_O (63 % after
            1 / K_O, 99 % after 4.6 / K_O); default 2 pi 10 = 62.8 1/s (16 ms; 99 % in
            73 ms), the F/T chain's 10 Hz filter (est).
        deadband_force: continuous deadband on |f| (N), in [0, 100]; default the F/T
            chain's 0.3 N (est), so that a residual of the model never moves the arm.
        deadband_torque: continuous deadband on |tau| (N*m), in [0, 10]; default 0.02 N*m
            (est), as the F/T chain's.
        singular_value_threshold: below this smallest singular value of J_WC (SI, mixed
            rad and m rows) the pseudo-inverse of J_WC^T is damped, in [1e-4, 1]; default
            as the controller's DifferentialIKParams (est).
        max_damping: the damping factor lambda reached at an exact singularity, in [0, 1]
            (est, as DifferentialIKParams).
        saturation_fraction: a measured torque at or beyond this fraction of its actuator's
            effort limit sets SATURATED (the joint torque sensor at the end of its range, or
            the drive at its limit: the arm can no longer follow), in [0.01, 10]; default 1
            (est). Actuators without an effort limit never saturate.
        stale_cycles: STALE after this many consecutive output updates (``output_period``,
            the controller's 5 ms by default: 10 ms) in which no sample brought new inputs
            while the arm moves (robot_state and torque_measured bit-identical to the
            sample before, with a velocity that moves a joint by more than 1e-9 rad per
            sample: the robot's feed froze; an arm at rest, or settled at a discrete fixed
            point, may repeat its state exactly); an integer in [0, 10000], default 2, as the F/T
            chain's. 0 turns the check off (inputs held fixed on purpose).
    """

    period: float = 0.0
    output_period: float = CONTROLLER_PERIOD
    gain: float = DEFAULT_GAIN
    deadband_force: float = 0.3
    deadband_torque: float = 0.02
    singular_value_threshold: float = 0.05
    max_damping: float = 0.05
    saturation_fraction: float = 1.0
    stale_cycles: int = 2

    def check(self, path):
        require(self.period == 0.0 or in_range(self.period, MIN_PERIOD, 1.0), f"{path}.period",
                f"0 (the plant's step) or a period in [{MIN_PERIOD:g}, 1] s", self.period)
        require_period(f"{path}.output_period", self.output_period)
        if self.period != 0.0:
            self.check_period(self.period, path)
        else:
            require(in_range(self.gain, 0.1, 1.0 / MIN_PERIOD), f"{path}.gain",
                    f"a number in [0.1, {1.0 / MIN_PERIOD:g}] 1/s", self.gain)
        check_ranges(self, path, OBSERVER_RANGES)
        require_int(f"{path}.stale_cycles", self.stale_cycles, 0, 10000)

    def check_period(self, period: float, path: str = "ExternalWrenchObserverParams") -> None:
        """Raises ValueError unless output_period and gain suit the sample period ``period``
        (s: ``period``, or the plant's step it stands for)."""
        require(in_range(self.output_period, period, 1.0), f"{path}.output_period",
                f"a period in [period = {period:.4g}, 1] s", self.output_period)
        high = 1.0 / period
        require(in_range(self.gain, 0.1, high), f"{path}.gain",
                f"a number in [0.1, 1 / period = {high:.4g}] 1/s", self.gain)
