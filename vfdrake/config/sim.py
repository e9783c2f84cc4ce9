"""Configs of the simulated trial's actors: the surgeon's hand, its voluntary motion, the
fixture. SI units (m, rad, N, N*m, s); vectors in W."""

import dataclasses

from vfdrake.config.checked import Checked
from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import (
    require,
    require_choice,
    require_period,
    require_positive,
)
from vfdrake.core.fixtures import FIXTURE_FRAMES, VirtualFixture, validated_units

MOTION_KINDS = ("hold", "linear", "pivot")


def _require_band(field, band):
    ok = isinstance(band, list) and len(band) == 2 and all(
        isinstance(f, (int, float)) for f in band) and 0.0 <= band[0] <= band[1] < float("inf")
    require(ok, field, "[low, high] in Hz with 0 <= low <= high", band)


@dataclasses.dataclass
class HandParams(Checked):
    """The simulated surgeon's hand (``vfdrake.sim.surgeon.SimulatedSurgeon``).

    Args:
        stiffness: translational spring to the hand target, N/m (sheet: 100-1000).
        damping: translational damper, N*s/m (sheet: 5-30).
        mass: hand mass, kg (sheet: 0.5-2); gives the force's lag, mass / damping.
        rotational_stiffness: wrist spring, N*m/rad (est).
        rotational_damping: wrist damper, N*m*s/rad (est).
        tremor_force_rms: physiological tremor force per axis, N rms (sheet: 0.05-0.2).
        tremor_torque_rms: tremor torque per axis, N*m rms (est).
        tremor_band_hz: tremor band [low, high], Hz (sheet: 8-12).
        off_axis_force_rms: slowly varying force of an imprecise hand per axis, N rms (est).
        wrist_torque_rms: slowly varying wrist torque per axis, N*m rms (est).
        imprecision_band_hz: band of the slowly varying force and torque, Hz (est).
        grasp_offset: grasp point along the handle's z beyond the sensor face, m (sheet:
            handle COM 70 mm beyond the sensor face).
        period: update period of the hand's wrench, s. The default is the controller's
            200 Hz clock: the hand's updates then share the controller's instants and add no
            simulator steps of their own (a 250 Hz hand cost ~10 % of the closed loop).
        grasp_time: when the hand takes the handle, s; it applies no wrench before (so the
            F/T chain can take its start-up bias untouched) and its voluntary motion and
            imprecision start then.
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
        for name in ("stiffness", "rotational_stiffness", "rotational_damping",
                     "tremor_force_rms", "tremor_torque_rms", "off_axis_force_rms",
                     "wrist_torque_rms", "grasp_time"):
            require_positive(f"{path}.{name}", getattr(self, name), allow_zero=True)
        for name in ("mass", "damping"):
            require_positive(f"{path}.{name}", getattr(self, name))
        require_period(f"{path}.period", self.period)
        _require_band(f"{path}.tremor_band_hz", self.tremor_band_hz)
        _require_band(f"{path}.imprecision_band_hz", self.imprecision_band_hz)


@dataclasses.dataclass
class MotionParams(Checked):
    """The task's voluntary motion of the hand target (``vfdrake.sim.hand_motion``).

    Args:
        kind: "hold", "linear" (back and forth along ``axis``) or "pivot" (back and forth
            about the line along ``axis`` through the TCP's start point).
        axis: direction in W (3,), any non-zero length (normalised where used).
        amplitude: stroke of the back-and-forth, m (linear) or rad (pivot).
        period: duration of one out-and-back, s.
    """

    kind: str = "hold"
    axis: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0, 0.0])
    amplitude: float = 0.0
    period: float = 10.0

    def check(self, path):
        require_choice(f"{path}.kind", self.kind, MOTION_KINDS)
        validated_units(f"{path}.axis", [self.axis])
        require(isinstance(self.amplitude, (int, float)) and abs(self.amplitude) < float("inf"),
                f"{path}.amplitude", "a finite number (m, or rad for a pivot)", self.amplitude)
        require_positive(f"{path}.period", self.period)


@dataclasses.dataclass
class FixtureParams(Checked):
    """The virtual fixture (``vfdrake.VirtualFixture``), as a scenario writes it.

    Args:
        linear: up to 3 linear virtual units, each a 3-vector in ``frame``.
        angular: up to 3 angular virtual units (axes), each a 3-vector in ``frame``.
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
