"""Scenario dataclasses: one simulated trial, loadable from YAML (models/scenarios/*.yaml).

``LoadScenario(path)`` / ``ParseScenario(text)`` use ``pydrake.common.yaml.yaml_load_typed``
after checking every key and value against the dataclasses, so that an unknown or ill-typed
key is a ValueError naming its dotted path (``hand.stiffness: expected a number, got 'x'``).
SI units everywhere (m, rad, N, N*m, s); poses are Drake ``schema.Transform``s, whose
``!Rpy {deg: [...]}`` rotation is the one place degrees appear, tagged.
"""

import dataclasses
import pathlib
import typing

import yaml
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load, yaml_load_typed

from vfdrake.config import AdmittanceParams
from vfdrake.core.checks import require_positive
from vfdrake.robots.mini45 import FTSensorParams
from vfdrake.sim.hand_motion import MOTION_KINDS
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServoParams
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessorParams

COMPENSATIONS = ("none", "manual", "autonomous", "hybrid")
TCP_CHOICES = ("flange", "tool_tip")
FIXTURE_FRAMES = ("world", "target", "tcp")


def _check_band(owner, name, band):
    if len(band) != 2 or not 0.0 <= band[0] <= band[1]:
        raise ValueError(f"{owner}.{name}: expected [low, high] in Hz with 0 <= low <= high, "
                         f"got {band!r}")


def _check_choice(owner, name, value, choices):
    if value not in choices:
        raise ValueError(f"{owner}.{name}: expected one of {choices}, got {value!r}")


@dataclasses.dataclass
class HandConfig:
    """The simulated surgeon's hand (``vfdrake.systems.SimulatedSurgeon``).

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
    period: float = 0.005
    grasp_time: float = 0.5

    def __post_init__(self):
        for name in ("stiffness", "rotational_stiffness", "rotational_damping",
                     "tremor_force_rms", "tremor_torque_rms", "off_axis_force_rms",
                     "wrist_torque_rms", "grasp_time"):
            require_positive(f"hand.{name}", getattr(self, name), allow_zero=True)
        for name in ("mass", "period"):
            require_positive(f"hand.{name}", getattr(self, name))
        _check_band("hand", "tremor_band_hz", self.tremor_band_hz)
        _check_band("hand", "imprecision_band_hz", self.imprecision_band_hz)
        if not self.damping > 0.0:
            raise ValueError(f"hand.damping: expected a value > 0 N*s/m, got {self.damping!r}")


@dataclasses.dataclass
class MotionConfig:
    """The task's voluntary motion of the hand target (``vfdrake.sim.hand_motion``).

    Args:
        kind: "hold", "linear" (back and forth along ``axis``) or "pivot" (back and forth
            about the line along ``axis`` through the TCP's start point).
        axis: direction in W (3,), normalised.
        amplitude: stroke of the back-and-forth, m (linear) or rad (pivot).
        period: duration of one out-and-back, s.
    """

    kind: str = "hold"
    axis: list[float] = dataclasses.field(default_factory=lambda: [0.0, 1.0, 0.0])
    amplitude: float = 0.0
    period: float = 10.0

    def __post_init__(self):
        _check_choice("motion", "kind", self.kind, MOTION_KINDS)
        if len(self.axis) != 3 or not any(self.axis):
            raise ValueError(f"motion.axis: expected a non-zero 3-vector, got {self.axis!r}")
        if not self.period > 0.0:
            raise ValueError(f"motion.period: expected a value > 0 s, got {self.period!r}")


@dataclasses.dataclass
class FixtureConfig:
    """The virtual fixture (``vfdrake.VirtualFixture``).

    Args:
        linear: up to 3 linear virtual units, each a 3-vector in ``frame``.
        angular: up to 3 angular virtual units (axes), each a 3-vector in ``frame``.
        frame: "world", "target" or "tcp".
    """

    linear: list[list[float]] = dataclasses.field(default_factory=list)
    angular: list[list[float]] = dataclasses.field(default_factory=list)
    frame: str = "world"

    def __post_init__(self):
        _check_choice("fixture", "frame", self.frame, FIXTURE_FRAMES)
        for name in ("linear", "angular"):
            units = getattr(self, name)
            if len(units) > 3 or any(len(u) != 3 for u in units):
                raise ValueError(f"fixture.{name}: expected at most 3 units, each a 3-vector, "
                                 f"got {units!r}")


@dataclasses.dataclass
class Scenario:
    """One trial: robot start, target, fixture, controller, hand and sensor chain.

    Args:
        name: label used in logs and file names.
        duration: simulated time, s.
        seed: seeds the hand's tremor and imprecision and the sensor's noise.
        X_WT: target pose T in W (the fixture's centre).
        start_offset: the TCP's start position minus the target's, in W, m.
        tcp: "flange" (C = E, as in 5.1 and 5.2.1) or "tool_tip" (C at the tool's tip,
            ``vfdrake.robots.pa10.TOOL_TIP_X_EC``, as in 5.2.2).
        compensation: "none", "manual", "autonomous" or "hybrid".
        controller: AdmittanceParams of the cooperative controller.
        fixture: the virtual fixture.
        motion: the hand target's voluntary motion.
        hand: the hand.
        sensor: FTSensorParams of the simulated mini45 (its ``seed`` is replaced by
            ``seed``).
        preprocessing: FTPreprocessorParams of the 200 Hz F/T chain.
        servo: JointVelocityServoParams of the PA10's joint velocity loop.
        log_period: period of the logged signals, s.
    """

    name: str = "scenario"
    duration: float = 10.0
    seed: int = 0
    X_WT: Transform = dataclasses.field(default_factory=Transform)
    start_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    tcp: str = "flange"
    compensation: str = "none"
    controller: AdmittanceParams = dataclasses.field(default_factory=AdmittanceParams)
    fixture: FixtureConfig = dataclasses.field(default_factory=FixtureConfig)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    hand: HandConfig = dataclasses.field(default_factory=HandConfig)
    sensor: FTSensorParams = dataclasses.field(default_factory=FTSensorParams)
    preprocessing: FTPreprocessorParams = dataclasses.field(default_factory=FTPreprocessorParams)
    servo: JointVelocityServoParams = dataclasses.field(default_factory=JointVelocityServoParams)
    log_period: float = 0.01

    def __post_init__(self):
        for name in ("duration", "log_period"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"scenario.{name}: expected a value > 0 s, "
                                 f"got {getattr(self, name)!r}")
        if len(self.start_offset) != 3:
            raise ValueError(f"scenario.start_offset: expected a 3-vector in m, "
                             f"got {self.start_offset!r}")
        _check_choice("scenario", "tcp", self.tcp, TCP_CHOICES)
        _check_choice("scenario", "compensation", self.compensation, COMPENSATIONS)

    def __reduce__(self):
        # Drake's schema.Transform does not pickle; the YAML round trip does (and validates).
        return ParseScenario, (yaml_dump_typed(self),)


def ParseScenario(text, name="<string>"):
    """Returns the Scenario in YAML ``text``; ValueError naming any unknown/ill-typed key
    or out-of-range value (by its dotted path)."""
    try:
        data = yaml_load(data=text)
    except yaml.YAMLError as error:  # its message spans lines: keep the CLI's one line
        raise ValueError(f"{name}: not valid YAML: {' '.join(str(error).split())}") from None
    _check_keys(data, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except (RuntimeError, TypeError) as error:
        raise ValueError(f"{name}: {error}") from None
    _validate(scenario, "")  # yaml_load_typed assigns fields after __post_init__ has run
    return scenario


def LoadScenario(path):
    """Returns the Scenario in the YAML file ``path`` (see ParseScenario)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"scenario file {str(path)!r} does not exist")
    try:
        return ParseScenario(path.read_text(), name=str(path))
    except ValueError as error:
        message = str(error)
        raise ValueError(message if message.startswith(str(path)) else f"{path}: {message}") \
            from None


def _validate(obj, prefix):
    """Re-runs ``__post_init__`` of ``obj`` and its nested dataclasses, inner first; a
    ValueError is prefixed with the dataclass's dotted path unless it names it already."""
    for field in dataclasses.fields(obj):
        value = getattr(obj, field.name)
        if dataclasses.is_dataclass(value):
            _validate(value, f"{prefix}{field.name}.")
    post_init = getattr(obj, "__post_init__", None)
    if post_init is None:
        return
    try:
        post_init()
    except ValueError as error:
        owner = prefix.rstrip(".")
        message = str(error)
        raise ValueError(message if not owner or message.startswith(owner.split(".")[-1])
                         else f"{owner}: {message}") from None


def _describe(expected):
    if typing.get_origin(expected) is typing.Union:
        return " or ".join(_describe(option) for option in typing.get_args(expected))
    if typing.get_origin(expected) is list:
        return f"a list of ({_describe(typing.get_args(expected)[0])})"
    return {float: "a number", int: "an integer", str: "a string"}.get(
        expected, getattr(expected, "__name__", str(expected)))


def _check_keys(data, schema, prefix):
    """Raises ValueError naming the first key of ``data`` that ``schema`` lacks or mistypes."""
    if data is None:
        return
    if not isinstance(data, dict):
        raise ValueError(f"{prefix or 'scenario'}: expected a mapping, got {data!r}")
    types = typing.get_type_hints(schema)
    for key, value in data.items():
        path = f"{prefix}{key}"
        if key not in types:
            raise ValueError(f"{path}: unknown key (expected one of {sorted(types)})")
        _check_value(value, types[key], path)


def _check_value(value, expected, path):
    origin = typing.get_origin(expected)
    if origin is typing.Union:
        for option in typing.get_args(expected):
            try:
                return _check_value(value, option, path)
            except ValueError:
                pass
        raise ValueError(f"{path}: expected {_describe(expected)}, got {value!r}")
    if dataclasses.is_dataclass(expected):
        _check_keys(value, expected, path + ".")
    elif expected is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{path}: expected a number, got {value!r}")
    elif expected is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{path}: expected an integer, got {value!r}")
    elif expected is str:
        if not isinstance(value, str):
            raise ValueError(f"{path}: expected a string, got {value!r}")
    elif origin is list:
        if not isinstance(value, list):
            raise ValueError(f"{path}: expected a list, got {value!r}")
        (item_type,) = typing.get_args(expected)
        for i, item in enumerate(value):
            _check_value(item, item_type, f"{path}[{i}]")
