"""Configs of the simulated trial's actors: the surgeon's hand, its voluntary motion, the
fixture. SI units (m, rad, N, N*m, s); vectors in W."""

import dataclasses
import math

from vfdrake.config.checked import Checked, check_ranges
from vfdrake.config.limits import MAX_DURATION
from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import (
    in_range,
    require,
    require_choice,
    require_number,
    require_period,
)
from vfdrake.core.fixtures import FIXTURE_FRAMES, VirtualFixture, validated_units

MOTION_KINDS = ("hold", "linear", "pivot", "path")

HAND_RANGES = {
    "stiffness": (0.0, 1e4, "N/m"),
    "damping": (0.5, 300.0, "N*s/m"),
    "mass": (0.05, 20.0, "kg"),
    "rotational_stiffness": (0.0, 100.0, "N*m/rad"),
    "rotational_damping": (0.0, 10.0, "N*m*s/rad"),
    "tremor_force_rms": (0.0, 10.0, "N"),
    "tremor_torque_rms": (0.0, 1.0, "N*m"),
    "off_axis_force_rms": (0.0, 50.0, "N"),
    "wrist_torque_rms": (0.0, 5.0, "N*m"),
    "grasp_offset": (-1.0, 1.0, "m"),
    "grasp_time": (0.0, MAX_DURATION, "s"),
}
"""HandParams' number fields (but period) -> (low, high, unit), closed ranges: the sheet's
human figures widened about tenfold either way."""

MAX_LINEAR_AMPLITUDE = 5.0
"""m: the longest stroke of a linear (or hold) motion, several times the PA10's reach."""
MAX_PIVOT_AMPLITUDE = 6 * math.pi
"""rad: the widest pivot, three turns (the paper's rotational trial turns once)."""
MOTION_PERIOD_RANGE = (0.1, MAX_DURATION)
"""s: a motion's out-and-back period; a hand cannot go back and forth faster than 10 Hz."""


def _require_band(field, band, period):
    nyquist = 0.5 / period
    ok = isinstance(band, list) and len(band) == 2 and all(
        in_range(f, 0.0, nyquist) for f in band) and band[0] <= band[1]
    require(ok, field, f"[low, high] in Hz with 0 <= low <= high <= {nyquist:g} (the hand's "
            "Nyquist frequency)", band)


@dataclasses.dataclass
class HandParams(Checked):
    """The simulated surgeon's hand (``vfdrake.sim.surgeon.SimulatedSurgeon``).

    Every number is finite and in the range given in brackets (``HAND_RANGES``): the
    sheet's figures widened about tenfold either way.

    Args:
        stiffness: translational spring to the hand target, N/m (sheet: 100-1000). [0, 1e4]
        damping: translational damper, N*s/m (sheet: 5-30). [0.5, 300]
        mass: hand mass, kg (sheet: 0.5-2); gives the force's lag, mass / damping.
            [0.05, 20]
        rotational_stiffness: wrist spring, N*m/rad (est). [0, 100]
        rotational_damping: wrist damper, N*m*s/rad (est). [0, 10]
        tremor_force_rms: physiological tremor force per axis, N rms (sheet: 0.05-0.2).
            [0, 10]
        tremor_torque_rms: tremor torque per axis, N*m rms (est). [0, 1]
        tremor_band_hz: tremor band [low, high], Hz (sheet: 8-12), 0 <= low <= high <=
            0.5 / period (the hand's Nyquist frequency, 100 Hz at 200 Hz).
        off_axis_force_rms: slowly varying force of an imprecise hand per axis, N rms (est).
            [0, 50]
        wrist_torque_rms: slowly varying wrist torque per axis, N*m rms (est). [0, 5]
        imprecision_band_hz: band of the slowly varying force and torque, Hz (est), as
            tremor_band_hz.
        grasp_offset: grasp point along the handle's z beyond the sensor face, m (sheet:
            handle COM 70 mm beyond the sensor face). [-1, 1]
        period: update period of the hand's wrench, s, in [1e-5, 1]. The default is the
            controller's 200 Hz clock: the hand's updates then share the controller's
            instants and add no simulator steps of their own (a 250 Hz hand cost ~10 % of
            the closed loop).
        grasp_time: when the hand takes the handle, s; it applies no wrench before (so the
            F/T chain can take its start-up bias untouched) and its voluntary motion and
            imprecision start then. [0, 3600]
    """

    stiffness: float = 300.0
    damping: float = 20.0
    mass: float = 1.0
    rotational_stiffness: float = 3.0
    rotational_damping: float = 0.1
    tremor_force_rms: float = 0.1
    tremor_torque_rms: float = 0.005
    tremor_band_hz: list[float] = dataclasses.field(default_factory=lambda: [8.0, 12.0])
    off_axis_force_rms: float = 0.5
    wrist_torque_rms: float = 0.05
    imprecision_band_hz: list[float] = dataclasses.field(default_factory=lambda: [0.05, 0.5])
    grasp_offset: float = 0.07
    period: float = CONTROLLER_PERIOD
    grasp_time: float = 0.5

    def check(self, path):
        check_ranges(self, path, HAND_RANGES)
        require_period(f"{path}.period", self.period)
        _require_band(f"{path}.tremor_band_hz", self.tremor_band_hz, self.period)
        _require_band(f"{path}.imprecision_band_hz", self.imprecision_band_hz, self.period)


@dataclasses.dataclass
class MotionParams(Checked):
    """The task's voluntary motion of the hand target (``vfdrake.sim.hand_motion``).

    Args:
        kind: "hold", "linear" (back and forth along ``axis``), "pivot" (back and forth
            about the line along ``axis`` through the TCP's start point) or "path" (back and
            forth along the scenario's ``path``, by ``amplitude`` of arc length from the
            start's closest point; ``axis`` unused).
        axis: direction in W (3,), any non-zero length (normalised where used), each
            component in [-1e6, 1e6].
        amplitude: stroke of the back-and-forth, m (linear, or hold: unused) in [-5, 5], or
            rad (pivot) in [-6 pi, 6 pi] (three turns).
        period: duration of one out-and-back, s, in [0.1, 3600].
    """

    kind: str = "hold"
    axis: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0, 0.0])
    amplitude: float = 0.0
    period: float = 10.0

    def check(self, path):
        require_choice(f"{path}.kind", self.kind, MOTION_KINDS)
        validated_units(f"{path}.axis", [self.axis])
        if self.kind == "pivot":
            require_number(f"{path}.amplitude", self.amplitude, -MAX_PIVOT_AMPLITUDE,
                           MAX_PIVOT_AMPLITUDE, "rad (three turns, for a pivot)")
        else:
            require_number(f"{path}.amplitude", self.amplitude, -MAX_LINEAR_AMPLITUDE,
                           MAX_LINEAR_AMPLITUDE, f"m (for a {self.kind} motion)")
        require_number(f"{path}.period", self.period, *MOTION_PERIOD_RANGE, "s")


@dataclasses.dataclass
class FixtureParams(Checked):
    """The virtual fixture (``vfdrake.VirtualFixture``), as a scenario writes it.

    Args:
        linear: up to 3 linear virtual units, each a 3-vector in ``frame`` (any non-zero
            length, each component in [-1e6, 1e6]; normalised).
        angular: up to 3 angular virtual units (axes), each a 3-vector in ``frame``, as
            ``linear``.
        frame: "world", "target" or "tcp".
    """

    linear: list[list[float]] = dataclasses.field(default_factory=list)
    angular: list[list[float]] = dataclasses.field(default_factory=list)
    frame: str = "world"

    def check(self, path):
        require_choice(f"{path}.frame", self.frame, FIXTURE_FRAMES)
        validated_units(f"{path}.linear", self.linear)
        validated_units(f"{path}.angular", self.angular)

    def to_fixture(self) -> VirtualFixture:
        """The VirtualFixture these units describe."""
        return VirtualFixture(linear=self.linear, angular=self.angular, frame=self.frame)
