"""The Scenario: one simulated trial, loadable from YAML (models/scenarios/*.yaml).

``LoadScenario(path)`` / ``ParseScenario(text)`` check every key and value against the config
dataclasses (``vfdrake.config.loading``), so that an unknown, ill-typed or out-of-range key is a
ValueError naming its dotted path (``hand.stiffness: expected a number, got 'x'``).
SI units everywhere (m, rad, N, N*m, s); poses are Drake ``schema.Transform``s, whose
``!Rpy {deg: [...]}`` rotation is the one place degrees appear, tagged.
"""

import dataclasses

from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed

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
from vfdrake.config.loading import load_config, load_config_file
from vfdrake.core.checks import (
    require,
    require_choice,
    require_int,
    require_period,
    require_positive,
    require_vector,
)
from vfdrake.systems.controller.compensations import compensation_names

TCP_CHOICES = ("flange", "tool_tip")


@dataclasses.dataclass
class Scenario(Checked):
    """One trial: robot start, target, fixture, controller, hand and sensor chain.

    Args:
        name: label used in logs and file names.
        duration: simulated time, s.
        seed: seeds the hand's tremor and imprecision and the sensor's noise.
        X_WT: target pose T in W (the fixture's centre).
        start_offset: the TCP's start position minus the target's, in W, m.
        tcp: "flange" (C = E, as in 5.1 and 5.2.1) or "tool_tip" (C at the tool's tip,
            ``vfdrake.robots.pa10.TOOL_TIP_X_EC``, as in 5.2.2).
        compensation: a registered compensation law: "none", "manual", "autonomous",
            "hybrid" or one added with ``vfdrake.register_compensation``.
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
    fixture: FixtureParams = dataclasses.field(default_factory=FixtureParams)
    motion: MotionParams = dataclasses.field(default_factory=MotionParams)
    hand: HandParams = dataclasses.field(default_factory=HandParams)
    sensor: FTSensorParams = dataclasses.field(default_factory=FTSensorParams)
    preprocessing: FTPreprocessorParams = dataclasses.field(default_factory=FTPreprocessorParams)
    servo: JointVelocityServoParams = dataclasses.field(default_factory=JointVelocityServoParams)
    log_period: float = 0.01

    def check(self, path):
        require(isinstance(self.name, str) and self.name != "", field_path(path, "name"),
                "a non-empty string", self.name)
        require_positive(field_path(path, "duration"), self.duration)
        require_int(field_path(path, "seed"), self.seed)
        require_vector(field_path(path, "start_offset"), self.start_offset, 3)
        require_choice(field_path(path, "tcp"), self.tcp, TCP_CHOICES)
        require_choice(field_path(path, "compensation"), self.compensation,
                       compensation_names())
        require_period(field_path(path, "log_period"), self.log_period)

    def __reduce__(self):
        # Drake's schema.Transform does not pickle; the YAML round trip does (and validates).
        return ParseScenario, (yaml_dump_typed(self),)




def ParseScenario(text: str, name: str = "<string>") -> Scenario:
    """The Scenario in YAML ``text``; ValueError naming any unknown, ill-typed or
    out-of-range key by its dotted path (``vfdrake.config.loading.load_config``)."""
    return load_config(Scenario, text, name)


def LoadScenario(path) -> Scenario:
    """The Scenario in the YAML file ``path``; a one-line ValueError naming the file and the
    key (``vfdrake.config.loading.load_config_file``)."""
    return load_config_file(Scenario, path)
