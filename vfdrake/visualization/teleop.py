"""The Meshcat controls of an interactive session: you move the hand target with keys,
sliders or a gamepad, switch the compensation and its gains, re-arm, reset and stop, and
read |e_V|, the fault and the real-time rate.

``TeleopControls`` adds the controls to a Meshcat and reads them (``poll``); it moves
nothing itself: ``vfdrake.experiments.interactive`` applies what it reads to the simulation.
Every key below is a Meshcat key binding (a JavaScript ``KeyboardEvent.code``), active while
the Meshcat page has the focus; holding a key repeats it.

The hand target's sliders hold its motion from the start (mm and degrees, in W; roll,
pitch, yaw are Drake's RollPitchYaw about W's axes through the TCP's start point, carried
along by the translation: ``vfdrake.sim.live_hand_target``); a key moves its slider one step
(1 mm or 1 deg), and a connected gamepad (standard mapping) moves them at ``GAMEPAD_SPEED``
full stick.
"""

import dataclasses
import math

import numpy as np
from pydrake.geometry import Meshcat

from vfdrake.systems.controller.live_compensator import LIVE_COMPENSATIONS


@dataclasses.dataclass(frozen=True)
class HandAxis:
    """One hand-target slider: ``name`` and ``unit_name`` (its label is "name (unit)"), its
    unit in SI (``si``: m or rad per slider unit), its range +-``limit`` (slider units) and
    its keys (one step up, one step down)."""

    name: str
    unit_name: str
    si: float
    limit: float
    increment_key: str
    decrement_key: str

    @property
    def label(self) -> str:
        return f"{self.name} ({self.unit_name})"


HAND_AXES = (  # Drake's order, rotation first: [roll, pitch, yaw; x, y, z]
    HandAxis("hand roll", "deg", math.pi / 180.0, 90.0, "KeyO", "KeyU"),
    HandAxis("hand pitch", "deg", math.pi / 180.0, 90.0, "KeyI", "KeyK"),
    HandAxis("hand yaw", "deg", math.pi / 180.0, 180.0, "KeyJ", "KeyL"),
    HandAxis("hand x", "mm", 1e-3, 200.0, "KeyW", "KeyS"),
    HandAxis("hand y", "mm", 1e-3, 200.0, "KeyA", "KeyD"),
    HandAxis("hand z", "mm", 1e-3, 200.0, "KeyE", "KeyQ"),
)
HAND_STEP = 1.0
"""Slider units (1 mm, 1 deg) per key press."""

STOP = ("Stop and save (Esc)", "Escape")
REARM = ("Re-arm after a fault (R)", "KeyR")
RESET = ("Reset to the start (Backspace)", "Backspace")
COMPENSATION_BUTTONS = {name: (f"Compensation: {name} ({i})", f"Digit{i}")
                        for i, name in enumerate(LIVE_COMPENSATIONS, start=1)}
GAIN_SLIDERS = {  # gain -> (label, min, max, step); labels short enough for the panel
    "k_d": ("k_d", 0.0, 1.0, 0.05),  # the manual law's weight (eq. 15)
    "k_V": ("k_V (1/s)", 0.0, 20.0, 0.5),  # the autonomous gain (eq. 18)
    "c_V": ("c_V", 0.0, 1.0, 0.05),  # the compliance along V (eq. 6)
}
READOUTS = {  # shown -> (label, max); read-only sliders, rewritten at each poll of a session
    "position_mm": ("|e_V| (mm)", 1000.0),
    "orientation_deg": ("|e_V| (deg)", 180.0),
    "compensation": ("compensation", float(len(LIVE_COMPENSATIONS))),  # 1-4, as its key
    "fault": ("fault code", 100.0),  # 0: armed (a ControllerFault code)
    "realtime_rate": ("real-time rate", 100.0),
}
READOUT_STEP = 0.01

GAMEPAD_DEADZONE = 0.15
"""A stick's deflection below which it counts as centred (sticks rarely rest at 0)."""
GAMEPAD_SPEED = (30.0, 50.0)
"""Full-stick speed: deg/s for a rotation, mm/s for a translation."""
GAMEPAD_STICKS = ((1, 3, -1.0), (0, 4, -1.0), (3, 5, -1.0), (2, 2, -1.0))
"""(gamepad axis, HAND_AXES index, sign): left stick up/down = +x/-x, left/right = +y/-y;
right stick up/down = +z/-z, left/right = +yaw/-yaw (standard mapping: axes[0, 2] are
positive right, axes[1, 3] positive down)."""


@dataclasses.dataclass(frozen=True)
class TeleopInput:
    """What the controls said at one poll.

    Attributes:
        hand_offset: (6,) the hand target relative to its start, [roll, pitch, yaw (rad);
            x, y, z (m)] in W (LiveHandTarget's ``offset``).
        compensation: the compensation whose button was pressed since the last poll (of
            several, the last in LIVE_COMPENSATIONS), or None.
        gains: {gain: value} of the gain sliders moved since the last poll (LIVE_GAINS).
        rearm, reset, stop: whether that button was pressed since the last poll.
    """

    hand_offset: np.ndarray
    compensation: str | None
    gains: dict
    rearm: bool
    reset: bool
    stop: bool


class TeleopControls:
    """The session's buttons and sliders in ``meshcat`` (see the module docstring).

    Args:
        meshcat: the Meshcat the session draws in.
        gains: the gain sliders' start values {"k_d", "k_V", "c_V": number}; a
            per-component gain is shown by its first component, and applies only once its
            slider is moved.
    """

    def __init__(self, meshcat: Meshcat, gains: dict):
        self._meshcat = meshcat
        self._buttons = [STOP, REARM, RESET, *COMPENSATION_BUTTONS.values()]
        for label, key in self._buttons:
            meshcat.AddButton(label, key)
        self._clicks = {label: 0 for label, _ in self._buttons}
        for axis in HAND_AXES:
            meshcat.AddSlider(axis.label, -axis.limit, axis.limit, HAND_STEP, 0.0,
                              axis.decrement_key, axis.increment_key)
        self._hand = np.zeros(len(HAND_AXES))  # slider units, unrounded (a gamepad's)
        self._hand_shown = np.zeros(len(HAND_AXES))
        self._gains = {gain: meshcat.AddSlider(label, low, high, step, _first(gains[gain]))
                       for gain, (label, low, high, step) in GAIN_SLIDERS.items()}
        for label, high in READOUTS.values():
            meshcat.AddSlider(label, 0.0, high, READOUT_STEP, 0.0)

    def poll(self, dt: float) -> TeleopInput:
        """Reads every control once; ``dt`` (s) is the time since the last poll, over which
        a gamepad's sticks move the hand target."""
        pressed = [name for name, (label, _) in COMPENSATION_BUTTONS.items()
                   if self._clicked(label)]
        return TeleopInput(
            hand_offset=self._read_hand(dt), compensation=pressed[-1] if pressed else None,
            gains=self._read_gains(), rearm=self._clicked(REARM[0]),
            reset=self._clicked(RESET[0]), stop=self._clicked(STOP[0]))

    def reset_hand(self) -> None:
        """Puts the hand target's sliders back at the start pose (zero)."""
        self._hand[:] = 0.0
        self._show_hand()

    def show(self, e_V: np.ndarray, compensation: str, fault: int,
             realtime_rate: float | None = None) -> None:
        """Writes the read-outs: |e_V| ([e_r (rad); e_p (m)], in W) in mm and degrees, the
        compensation (1-4, as its key), the fault code and, if given, the real-time rate."""
        values = {"position_mm": 1e3 * np.linalg.norm(e_V[3:]),
                  "orientation_deg": math.degrees(np.linalg.norm(e_V[:3])),
                  "compensation": LIVE_COMPENSATIONS.index(compensation) + 1.0,
                  "fault": float(fault), "realtime_rate": realtime_rate}
        for name, value in values.items():
            if value is not None and math.isfinite(value):
                self._meshcat.SetSliderValue(READOUTS[name][0], value)

    def close(self) -> None:
        """Removes these controls from the Meshcat."""
        for label, _ in self._buttons:
            self._meshcat.DeleteButton(label, strict=False)
        for label in [axis.label for axis in HAND_AXES] + [
                label for label, *_ in GAIN_SLIDERS.values()] + [
                label for label, _ in READOUTS.values()]:
            self._meshcat.DeleteSlider(label, strict=False)

    def _clicked(self, label):
        clicks = self._meshcat.GetButtonClicks(label)
        clicked, self._clicks[label] = clicks > self._clicks[label], clicks
        return clicked

    def _read_hand(self, dt):
        values = np.array([self._meshcat.GetSliderValue(axis.label) for axis in HAND_AXES])
        moved = values != self._hand_shown  # by a key or the mouse, since the last poll
        self._hand[moved] = values[moved]
        self._hand_shown = values
        rates = gamepad_rates(self._meshcat.GetGamepad())
        if np.any(rates):
            limits = np.array([axis.limit for axis in HAND_AXES])
            self._hand = np.clip(self._hand + rates * dt, -limits, limits)
            self._show_hand()
        return self._hand * np.array([axis.si for axis in HAND_AXES])

    def _show_hand(self):
        for i, axis in enumerate(HAND_AXES):
            self._meshcat.SetSliderValue(axis.label, self._hand[i])
            self._hand_shown[i] = self._meshcat.GetSliderValue(axis.label)  # rounded

    def _read_gains(self):
        moved = {}
        for gain, (label, *_) in GAIN_SLIDERS.items():
            value = self._meshcat.GetSliderValue(label)
            if value != self._gains[gain]:
                moved[gain] = self._gains[gain] = value
        return moved


def gamepad_rates(gamepad: Meshcat.Gamepad) -> np.ndarray:
    """(6,) the hand sliders' rates (deg/s, mm/s, HAND_AXES order) a gamepad's sticks ask
    for (GAMEPAD_STICKS); zeros when no gamepad is connected or the sticks are centred."""
    rates = np.zeros(len(HAND_AXES))
    if gamepad.index is None:
        return rates
    for axis, index, sign in GAMEPAD_STICKS:
        if axis < len(gamepad.axes):
            deflection = float(gamepad.axes[axis])
            beyond = max(abs(deflection) - GAMEPAD_DEADZONE, 0.0) / (1.0 - GAMEPAD_DEADZONE)
            rates[index] = sign * math.copysign(beyond, deflection) * GAMEPAD_SPEED[index >= 3]
    return rates


def _first(gain):
    """A gain's slider value: the number, or a per-component gain's first component."""
    return float(np.ravel(gain)[0])


def key_map() -> list[tuple[str, str]]:
    """(keys, what they do) of every key binding, for the guide and the terminal."""
    keys = [(f"{axis.increment_key[3:]} / {axis.decrement_key[3:]}",
             f"{axis.name} + / - {HAND_STEP:g} {axis.unit_name}")
            for axis in HAND_AXES[3:] + HAND_AXES[:3]]  # translations first
    return keys + [(key.removeprefix("Digit").removeprefix("Key"), label.rsplit(" (", 1)[0])
                   for label, key in (*COMPENSATION_BUTTONS.values(), REARM, RESET, STOP)]
