"""The robot of a scenario (its ``robot:`` field): the built-in PA10 or any arm by model URL.

``vfdrake.robots.arm.AddRobot(plant, params)`` builds it. Names (frames, joints, model
instances) are checked against the model when it is loaded; this module checks the forms.
"""

import dataclasses

from pydrake.common.schema import Transform

from vfdrake.config.checked import Checked, field_path
from vfdrake.config.limits import MAX_JOINT_POSITION
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.config.transform import check_transform
from vfdrake.core.checks import require, require_choice, require_vector

PA10 = "pa10"
"""RobotParams.model of the built-in PA10-6C with its mini45 and tool handle."""

MODEL_SCHEMES = ("package://", "file://")
MODEL_SUFFIXES = (".urdf", ".sdf", ".dmd.yaml")
"""A model URL's schemes and file kinds: URDF, SDF, or Drake model directives."""

DRIVERS = ("joint_velocity_servo", "inverse_dynamics")
"""How the arm follows the controller's joint velocity command (RobotParams.driver)."""

WRENCH_SOURCES = ("ft_sensor", "observer")
"""Where the controller's wrench comes from (RobotParams.wrench_source)."""


@dataclasses.dataclass
class RobotParams(Checked):
    """The arm the scenario runs on. Every field but ``model``, ``driver``,
    ``wrench_source`` and ``observer`` is for a model given by URL; the built-in PA10 keeps
    today's set-up (its TCP is the scenario's ``tcp``), and ``X_EC`` only.

    Args:
        model: ``"pa10"`` (the default: the built-in PA10-6C, mini45 and tool handle) or
            the URL of a URDF, SDF or Drake model directives file (``.urdf``, ``.sdf``,
            ``.dmd.yaml``): ``package://drake_models/...`` (Drake's models: online, or a
            local checkout named by the environment variable ``DRAKE_MODELS``),
            ``package://vfdrake/...`` (this repository's ``models/``, e.g.
            ``package://vfdrake/test_arms/test_arm7.urdf``) or ``file:///abs/path``.
        model_instance: the model instance that holds the arm (for a directives file with
            several models); "" (default): the first model the file adds.
        base_frame: a URDF or SDF model's frame welded to the world at ``X_WB``; "" (default):
            the model's first body (its root link). Must stay "" for a directives file,
            whose ``add_weld`` places the arm.
        X_WB: pose of ``base_frame`` in W (translation m, rotation ``!Rpy {deg}``; default
            identity: W is the robot base, as the paper's). Identity for a directives file.
        flange_frame: E, the arm's frame the TCP is fixed to (and the F/T tool is mounted
            on): a frame of ``model_instance`` (e.g. ``iiwa_link_7``, ``panda_link8``,
            ``ur_ee_link``); "" (default): the body frame of the last controlled joint's
            child link.
        X_EC: pose of the TCP C in E (default identity, C = E); for the PA10, the scenario's
            ``tcp: tool_tip`` sets it instead.
        joints: the controlled joints, base to tip (their velocities are ``v_command``); []
            (default): every actuated 1-DOF joint of ``model_instance``. Other joints of the
            plant (a gripper's fingers) are held where they are by the driver.
        home_positions: the controlled joints' nominal pose (rad, or m): the plant's default
            positions, the start-pose IK's first guess and the servo's gain pose; [] (default):
            the model's default positions. One per controlled joint, each in [-10, 10].
        start_positions: the controlled joints' exact start (rad, or m; the TCP's start pose
            follows from it); [] (default): the TCP starts at the scenario's target plus
            ``start_offset`` (inverse kinematics from ``home_positions``, as today). One per
            controlled joint, each in [-10, 10].
        driver: how the arm follows ``v_command``: ``joint_velocity_servo`` (default; the
            PA10's PI velocity loop, ``vfdrake.systems.JointVelocityServo``, configured by the
            scenario's ``servo``) or ``inverse_dynamics`` (``InverseDynamicsDriver``: Drake's
            InverseDynamicsController tracking the integrated command, for torque-controlled
            arms; ``servo.bandwidth_hz`` and ``period`` set it; the arm must be fully
            actuated).
        wrench_source: ``ft_sensor`` (default: the simulated mini45 and F/T chain on a tool
            handle at E, as today) or ``observer`` (``ExternalWrenchObserver`` on the joint
            torques: arms with joint torque sensing, iiwa and Panda; no tool is mounted).
        observer: ExternalWrenchObserverParams, used when ``wrench_source`` is ``observer``.
    """

    model: str = PA10
    model_instance: str = ""
    base_frame: str = ""
    X_WB: Transform = dataclasses.field(default_factory=Transform)
    flange_frame: str = ""
    X_EC: Transform = dataclasses.field(default_factory=Transform)
    joints: list[str] = dataclasses.field(default_factory=list)
    home_positions: list[float] = dataclasses.field(default_factory=list)
    start_positions: list[float] = dataclasses.field(default_factory=list)
    driver: str = DRIVERS[0]
    wrench_source: str = WRENCH_SOURCES[0]
    observer: ExternalWrenchObserverParams = dataclasses.field(
        default_factory=ExternalWrenchObserverParams)

    def check(self, path):
        require(isinstance(self.model, str) and (self.model == PA10 or is_model_url(self.model)),
                field_path(path, "model"),
                f"'{PA10}' or a {' or '.join(MODEL_SCHEMES)} URL of a "
                f"{', '.join(MODEL_SUFFIXES)} file", self.model)
        require(not self.model.startswith("file://") or self.model.startswith("file:///"),
                field_path(path, "model"), "a file URL with an absolute path, file:///abs/path "
                "(three slashes: file://models/... names a host 'models'); for this "
                "repository's models/ write package://vfdrake/..., e.g. "
                "package://vfdrake/test_arms/test_arm7.urdf", self.model)
        for name in ("model_instance", "base_frame", "flange_frame"):
            require(isinstance(getattr(self, name), str), field_path(path, name), "a string",
                    getattr(self, name))
        check_transform(field_path(path, "X_WB"), self.X_WB)
        check_transform(field_path(path, "X_EC"), self.X_EC)
        self._check_joints(path)
        require_choice(field_path(path, "driver"), self.driver, DRIVERS)
        require_choice(field_path(path, "wrench_source"), self.wrench_source, WRENCH_SOURCES)
        if self.model == PA10:
            self._check_pa10(path)
        elif self.model.endswith(".dmd.yaml"):
            require(self.base_frame == "", field_path(path, "base_frame"),
                    "'' for a model directives file (its add_weld places the arm)",
                    self.base_frame)
            require(is_identity(self.X_WB), field_path(path, "X_WB"),
                    "identity for a model directives file (its add_weld places the arm)",
                    "a non-identity pose")

    def _check_joints(self, path):
        joints = self.joints
        require(isinstance(joints, list) and all(isinstance(j, str) and j for j in joints)
                and len(set(joints)) == len(joints), field_path(path, "joints"),
                "a list of distinct joint names", joints)
        for name in ("home_positions", "start_positions"):
            values = getattr(self, name)
            if isinstance(values, list) and not values:
                continue
            size = len(joints) if joints else None
            require_vector(field_path(path, name), values, size, low=-MAX_JOINT_POSITION,
                           high=MAX_JOINT_POSITION,
                           unit="rad (or m), one per controlled joint" if size else "rad (or m)")

    def _check_pa10(self, path):
        for name in ("model_instance", "base_frame", "flange_frame", "joints",
                     "home_positions", "start_positions"):
            value = getattr(self, name)
            require(len(value) == 0, field_path(path, name),
                    f"{value.__class__()!r} for the built-in PA10 (it is set up as in the paper)",
                    value)
        require(is_identity(self.X_WB), field_path(path, "X_WB"),
                "identity for the built-in PA10 (W is its base)", "a non-identity pose")

    @property
    def is_pa10(self) -> bool:
        """The built-in PA10 (``model: pa10``)."""
        return self.model == PA10


def is_model_url(text: str) -> bool:
    """``text`` is a package:// or file:// URL of a URDF, SDF or model directives file."""
    return (text.startswith(MODEL_SCHEMES) and text.endswith(MODEL_SUFFIXES)
            and len(text) > max(map(len, MODEL_SCHEMES)) + len(".sdf"))


def is_identity(transform: Transform) -> bool:
    """A deterministic Transform that is exactly the identity."""
    return transform.GetDeterministicValue().IsExactlyIdentity()
