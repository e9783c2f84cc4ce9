"""The Scenario: one simulated trial, loadable from YAML (models/scenarios/*.yaml).

``LoadScenario(path)`` / ``ParseScenario(text)`` check every key and value against the config
dataclasses (``vfdrake.config.loading``), so that an unknown, ill-typed or out-of-range key is a
ValueError naming its dotted path (``hand.stiffness: expected a number, got 'x'``).
SI units everywhere (m, rad, N, N*m, s); poses are Drake ``schema.Transform``s, whose
``!Rpy {deg: [...]}`` rotation is the one place degrees appear, tagged.
"""

import dataclasses

import numpy as np
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed
from pydrake.math import RigidTransform

from vfdrake.config import (
    AdmittanceParams,
    Checked,
    FixtureParams,
    FTPreprocessorParams,
    FTSensorParams,
    HandParams,
    JointVelocityServoParams,
    MotionParams,
)
from vfdrake.config.checked import field_path
from vfdrake.config.faults import SensorFaultParams
from vfdrake.config.guidance import PathParams, RegionParams
from vfdrake.config.hardware import HardwareParams
from vfdrake.config.limits import MAX_DURATION, MAX_POSITION, MAX_SEED
from vfdrake.config.loading import load_config, load_config_file
from vfdrake.config.model_error import KinematicModelErrorParams
from vfdrake.config.robot import RobotParams, is_identity
from vfdrake.config.transform import check_transform
from vfdrake.core.checks import (
    require,
    require_choice,
    require_int,
    require_number,
    require_vector,
)
from vfdrake.robots.pa10 import TOOL_TIP_X_EC
from vfdrake.systems.controller.compensations import compensation_names

TCP_CHOICES = ("flange", "tool_tip")
MIN_DURATION = 0.01
"""s: the shortest scenario, two ticks of the 200 Hz controller."""
LOG_PERIOD_RANGE = (1e-4, 1.0)
"""s: Scenario.log_period's range."""


@dataclasses.dataclass
class Scenario(Checked):
    """One trial: robot start, target, fixture, controller, hand and sensor chain.

    Args:
        name: label used in logs and file names.
        duration: simulated time, s, in [0.01, 3600] (two controller ticks to an hour).
        seed: seeds the hand's tremor and imprecision and the sensor's noise, an integer in
            [0, 2**32 - 1].
        X_WT: target pose T in W (the fixture's centre), deterministic: translation each in
            [-10, 10] m, rotation ``!Rpy {deg: [...]}`` (each in [-360, 360]),
            ``!AngleAxis {angle_deg, axis}`` or ``!Identity {}``.
        start_offset: the TCP's start position minus the target's, in W, m, each in
            [-10, 10].
        robot: RobotParams, the arm: the built-in PA10 (default) or any arm by model URL,
            its TCP, joints, start pose, driver and wrench source; the station
            (``vfdrake.sim.station``) builds it with ``vfdrake.robots.arm.AddRobot``.
        tcp: "flange" (C = E, as in 5.1 and 5.2.1; with ``robot.X_EC``, C = E X_EC) or
            "tool_tip" (C at the F/T tool's tip, ``vfdrake.robots.pa10.TOOL_TIP_X_EC``, as in
            5.2.2: for the PA10 or an arm with ``wrench_source: ft_sensor``, whose tool it
            is; ``robot.X_EC`` must then stay identity).
        compensation: a registered compensation law: "none", "manual", "autonomous",
            "hybrid" or one added with ``vfdrake.register_compensation``.
        controller: AdmittanceParams of the cooperative controller.
        fixture: the virtual fixture.
        motion: the hand target's voluntary motion.
        hand: the hand.
        sensor: FTSensorParams of the simulated mini45 (its ``seed`` is replaced by
            ``seed``); used with the F/T sensor (``robot.wrench_source: ft_sensor``).
        preprocessing: FTPreprocessorParams of the 200 Hz F/T chain; with the F/T sensor.
            Its ``period`` (and ``sensor.update_period``, or the observer's
            ``output_period``) must be the controller's 0.005 s (vfdrake.sim.clocks).
        faults: SensorFaultParams, sensor faults injected into the simulated mini45 at given
            times (NaN, saturation, freeze, spike) to rehearse them; none by default. Needs
            the F/T sensor: empty with ``robot.wrench_source: observer``.
        servo: JointVelocityServoParams of the robot's joint velocity driver
            (``robot.driver``; the inverse-dynamics driver uses its ``bandwidth_hz`` and
            ``period`` only). Its ``period`` is also the simulated plant's step (one clock;
            ``sensor.sample_period`` may not be shorter).
        log_period: period of the logged signals, s, in [1e-4, 1] (faster than the plant's
            1538 Hz step it logs nothing new).
        model_error: KinematicModelErrorParams, how the controller's model of the arm differs
            from the simulated one (none by default; link lengths for the PA10 only).
        path: PathParams, a path fixture (none by default): the target slides along the
            curve and its tangent is the preferred translation; ``fixture`` then gives the
            rotations kept free only (no ``linear`` units), ``X_WT`` the orientation target.
        region: RegionParams, a region fixture (none by default): free inside, guided back
            in from outside; ``fixture`` as with a path. Not both a path and a region.
        hardware: HardwareParams, the real arm's LCM driver and F/T sensor for ``vfdrake run
            --hardware`` (and the robot side ``vfdrake rehearse`` plays); unused in
            simulation (``vfdrake.hardware.station``).
    """

    name: str = "scenario"
    duration: float = 10.0
    seed: int = 0
    X_WT: Transform = dataclasses.field(default_factory=Transform)
    robot: RobotParams = dataclasses.field(default_factory=RobotParams)
    start_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    tcp: str = "flange"
    compensation: str = "none"
    controller: AdmittanceParams = dataclasses.field(default_factory=AdmittanceParams)
    fixture: FixtureParams = dataclasses.field(default_factory=FixtureParams)
    motion: MotionParams = dataclasses.field(default_factory=MotionParams)
    hand: HandParams = dataclasses.field(default_factory=HandParams)
    sensor: FTSensorParams = dataclasses.field(default_factory=FTSensorParams)
    preprocessing: FTPreprocessorParams = dataclasses.field(default_factory=FTPreprocessorParams)
    faults: list[SensorFaultParams] = dataclasses.field(default_factory=list)
    servo: JointVelocityServoParams = dataclasses.field(default_factory=JointVelocityServoParams)
    log_period: float = 0.01
    model_error: KinematicModelErrorParams = dataclasses.field(
        default_factory=KinematicModelErrorParams)
    hardware: HardwareParams = dataclasses.field(default_factory=HardwareParams)
    path: PathParams = dataclasses.field(default_factory=PathParams)
    region: RegionParams = dataclasses.field(default_factory=RegionParams)

    def X_EC(self) -> RigidTransform:
        """The TCP C's pose in the flange frame E (m): the mounted tool's tip with
        ``tcp: tool_tip``, else ``robot.X_EC``."""
        if self.tcp == "tool_tip":
            return TOOL_TIP_X_EC
        return self.robot.X_EC.GetDeterministicValue()

    @property
    def guided(self) -> bool:
        """Whether a path or a region fixture sets the target and the translations."""
        return self.path.enabled or self.region.enabled

    def check(self, path):
        require(isinstance(self.name, str) and self.name != "", field_path(path, "name"),
                "a non-empty string", self.name)
        require_number(field_path(path, "duration"), self.duration, MIN_DURATION, MAX_DURATION,
                       "s")
        require_int(field_path(path, "seed"), self.seed, 0, MAX_SEED)
        check_transform(field_path(path, "X_WT"), self.X_WT)
        require_vector(field_path(path, "start_offset"), self.start_offset, 3,
                       low=-MAX_POSITION, high=MAX_POSITION, unit="m")
        require_choice(field_path(path, "tcp"), self.tcp, TCP_CHOICES)
        if self.tcp == "tool_tip":
            self._check_tool_tip(path)
        require_choice(field_path(path, "compensation"), self.compensation,
                       compensation_names())
        require(self.robot.wrench_source == "ft_sensor" or not self.faults,
                field_path(path, "faults"), "[] with robot.wrench_source: observer (the "
                "faults are injected into the simulated F/T sensor)", "a list of faults")
        require_number(field_path(path, "log_period"), self.log_period, *LOG_PERIOD_RANGE, "s")
        require(self.robot.is_pa10 or not self.model_error.link_length_errors,
                field_path(path, "model_error.link_length_errors"),
                "[] unless robot.model is pa10 (the PA10's links are the ones modelled)",
                self.model_error.link_length_errors)
        self._check_guidance(path)

    def _check_guidance(self, path):
        """A path or a region (not both) replaces the fixture's translations and the fixed
        target; a region's start is inside it when it says so."""
        require(not (self.path.enabled and self.region.enabled), field_path(path, "region"),
                "shape: none with a path (one guided fixture at a time)", self.region.shape)
        require(self.path.enabled or self.motion.kind != "path",
                field_path(path, "motion.kind"), "a path's waypoints for motion kind 'path'",
                self.motion.kind)
        if not self.guided:
            return
        require(not self.fixture.linear, field_path(path, "fixture.linear"),
                "[] with a path or a region (they set the translations)", self.fixture.linear)
        require(self.model_error.is_zero, field_path(path, "model_error"),
                "none with a path or a region", "a model error")
        region = self.region
        if region.enabled and region.start == "inside" and not self.robot.start_positions:
            start = (self.X_WT.GetDeterministicValue().translation()
                     + np.asarray(self.start_offset, dtype=float))
            distance = region.to_region(field_path(path, "region")).signed_distance(start)[0]
            require(distance <= 0.0, field_path(path, "start_offset"),
                    f"a start inside the region (region.start: inside), {1e3 * distance:.1f} "
                    "mm outside it", [round(x, 4) for x in start.tolist()])

    def _check_tool_tip(self, path):
        """``tcp: tool_tip`` needs the F/T tool (the PA10's, or one mounted for ft_sensor) and
        leaves robot.X_EC to it."""
        robot = self.robot
        require(robot.is_pa10 or robot.wrench_source == "ft_sensor", field_path(path, "tcp"),
                "'flange' for a robot without the F/T tool (wrench_source: observer; set "
                "robot.X_EC for the TCP)", self.tcp)
        require(is_identity(robot.X_EC), field_path(path, "robot.X_EC"),
                "identity with tcp: tool_tip (the tool's tip sets the TCP)",
                "a non-identity pose")

    def __reduce__(self):
        # Drake's schema.Transform does not pickle; the YAML round trip does (and validates).
        return ParseScenario, (yaml_dump_typed(self),)




def ParseScenario(text: str, name: str = "<string>") -> Scenario:
    """The Scenario in YAML ``text``; ValueError naming any unknown, ill-typed or
    out-of-range key by its dotted path (``vfdrake.config.loading.load_config``).

    Args:
        text: the scenario's YAML.
        name: what the text is called in error messages.
    """
    return load_config(Scenario, text, name)


def LoadScenario(path) -> Scenario:
    """The Scenario in the YAML file ``path``; a one-line ValueError naming the file and the
    key (``vfdrake.config.loading.load_config_file``).

    Args:
        path: the scenario file (str or os.PathLike).
    """
    return load_config_file(Scenario, path)
