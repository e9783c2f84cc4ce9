"""Any arm as a scenario's robot (``vfdrake.config.robot.RobotParams``): ``AddRobot`` loads
the built-in PA10 or a URDF, SDF or model-directives file by URL into a plant, with the frames
the station and controller need (E, C, and S with the sensor weld when the F/T tool is
mounted), the controlled joints and the home pose.

Package URLs: ``package://vfdrake/...`` is this repository's ``models/``;
``package://drake_models/...`` is Drake's model repository, which Drake downloads on first
use (online only), or a local checkout named by the environment variable ``DRAKE_MODELS``
(``git clone https://github.com/RobotLocomotion/models``). Every bad name (model, frame,
joint, instance) or unresolvable URL is a one-line ValueError naming the ``robot.<field>``.
"""

import dataclasses
import os
import pathlib

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import LoadModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Body,
    FixedOffsetFrame,
    Frame,
    Joint,
    ModelInstanceIndex,
    WeldJoint,
)

from vfdrake.config import ToolParams, validated
from vfdrake.config.robot import RobotParams
from vfdrake.core.checks import quote
from vfdrake.resources import MODELS_DIR
from vfdrake.robots.pa10 import PA10_JOINT_NAMES, AddPA10, SolveStartConfiguration

DRAKE_MODELS_ENV = "DRAKE_MODELS"
"""The environment variable naming a local checkout of Drake's models
(https://github.com/RobotLocomotion/models), registered as the package ``drake_models``."""

TOOL_URDF_PATH = MODELS_DIR / "tools" / "mini45_handle.urdf"
"""The mini45 + tool handle mounted at E of an arm whose wrench source is the F/T sensor."""

TCP_FRAME_NAME = "tcp"
"""The name of the TCP frame C that AddRobot adds to the arm's model instance."""


@dataclasses.dataclass(frozen=True)
class RobotModel:
    """What ``AddRobot`` added to a plant (frames in monogram notation; see PA10Model).

    Attributes:
        params: the RobotParams it was built from.
        instance: the arm's model instance.
        joints: the controlled joints, base to tip (the order of ``v_command``).
        E: the flange frame (``flange_frame``; the PA10's ``link6``).
        C: the TCP frame, X_EC from E.
        S: the F/T sensor's measuring frame (the tool handle's body frame), or None when
            the wrench source is the observer (no tool mounted).
        sensor_weld: the WeldJoint whose reaction force the sensor measures (parent mini45,
            child tool_handle), or None without the tool.
    """

    params: RobotParams
    instance: ModelInstanceIndex
    joints: tuple[Joint, ...]
    E: Frame
    C: Frame
    S: Frame | None
    sensor_weld: WeldJoint | None

    @property
    def handle(self) -> Body:
        """The body the hand grasps: the tool handle, or without a tool the TCP's body."""
        return (self.S if self.S is not None else self.C).body()

    def velocity_indices(self) -> np.ndarray:
        """The controlled joints' indices in the plant's v (after ``plant.Finalize()``)."""
        return np.array([joint.velocity_start() for joint in self.joints])

    def position_indices(self) -> np.ndarray:
        """The controlled joints' indices in the plant's q (after ``plant.Finalize()``)."""
        return np.array([joint.position_start() for joint in self.joints])

    def tool_params(self, plant: MultibodyPlant) -> ToolParams:
        """The mounted tool's mass (kg) and centre of mass in S (m), from ``plant``'s tool
        handle body (what a perfect tool identification would give); ValueError without
        the F/T tool (``S`` None)."""
        if self.S is None:
            raise ValueError("RobotModel.tool_params: the arm has no F/T tool (the wrench "
                             "source is the observer)")
        handle = self.S.body()
        context = plant.CreateDefaultContext()
        p_BScm = handle.CalcCenterOfMassInBodyFrame(context)
        return ToolParams(mass=handle.get_mass(context),
                          p_SScm=list(self.S.GetFixedPoseInBodyFrame().inverse() @ p_BScm))

    def arm_velocities_in_plant(self, plant: MultibodyPlant) -> np.ndarray:
        """(nv, n): the finalized ``plant``'s v from the arm's v_arm (the controlled joints in
        order), 1 where velocity i is controlled joint j's; its transpose takes a per-velocity
        quantity of the plant (a joint torque) to the arm's joints."""
        selection = np.zeros((plant.num_velocities(), len(self.joints)))
        selection[self.velocity_indices(), np.arange(len(self.joints))] = 1.0
        return selection

    def arm_state_in_plant(self, plant: MultibodyPlant) -> tuple[np.ndarray, np.ndarray]:
        """(D, x0): the finalized ``plant``'s state [q; v] (nq + nv) from the arm's alone
        [q_arm; v_arm] (2n, the controlled joints in order, as an arm's driver reports them)
        as ``D @ x_arm + x0``: every other joint (a gripper's fingers, driven apart) at its
        default position and at rest. D is (nq + nv, 2n) of zeros and ones."""
        nq, nv, n = plant.num_positions(), plant.num_velocities(), len(self.joints)
        D = np.zeros((nq + nv, 2 * n))
        D[self.position_indices(), np.arange(n)] = 1.0
        D[nq:, n:] = self.arm_velocities_in_plant(plant)
        x0 = np.concatenate([plant.GetDefaultPositions(), np.zeros(nv)])
        x0[self.position_indices()] = 0.0
        return D, x0


def ConfigureParser(parser: Parser) -> Parser:
    """Registers the packages ``vfdrake`` (this repository's models/) and, when the
    environment variable ``DRAKE_MODELS`` is set, ``drake_models`` at that checkout (in place
    of Drake's download); returns ``parser``."""
    package_map = parser.package_map()
    if not package_map.Contains("vfdrake"):
        package_map.Add("vfdrake", str(MODELS_DIR))
    checkout = os.environ.get(DRAKE_MODELS_ENV)
    if checkout:
        if not pathlib.Path(checkout).is_dir():
            raise ValueError(f"{DRAKE_MODELS_ENV}={quote(checkout)}: not a directory; expected "
                             "a local checkout of https://github.com/RobotLocomotion/models")
        if package_map.Contains("drake_models"):
            package_map.Remove("drake_models")
        package_map.Add("drake_models", checkout)
    return parser


def AddRobot(plant: MultibodyPlant, params: RobotParams,
             X_EC: RigidTransform | None = None,
             link_length_errors: list[float] | None = None) -> RobotModel:
    """Adds the robot of ``params`` to ``plant`` (not finalized yet) and returns its
    RobotModel. The controlled joints' default positions become ``home_positions``.

    Args:
        plant: a MultibodyPlant that is not finalized yet.
        params: RobotParams (checked again here).
        X_EC: pose of C in E overriding ``params.X_EC`` (the scenario's ``tcp: tool_tip``
            passes ``vfdrake.robots.pa10.TOOL_TIP_X_EC``); None: ``params.X_EC``.
        link_length_errors: the built-in PA10's link length errors (``AddPA10``), for a
            controller's model of it; None: the arm as its model file gives it.

    Raises:
        ValueError: ``'robot.<field>: ...'`` for a model that cannot be loaded, a frame,
            joint or model instance it does not have, or positions outside the joint limits.
    """
    params = validated(params, RobotParams, "robot")
    if not isinstance(plant, MultibodyPlant) or plant.is_finalized():
        raise ValueError("plant: expected a MultibodyPlant that is not finalized yet")
    X_EC = params.X_EC.GetDeterministicValue() if X_EC is None else X_EC
    if link_length_errors is not None and not params.is_pa10:
        raise ValueError("link_length_errors: only for the built-in PA10 (robot.model: pa10)")
    if params.is_pa10:
        pa10 = AddPA10(plant, X_EC, link_length_errors)
        joints = tuple(plant.GetJointByName(name, pa10.instance) for name in PA10_JOINT_NAMES)
        return RobotModel(params, pa10.instance, joints, pa10.E, pa10.C, pa10.S,
                          pa10.sensor_weld)
    parser = ConfigureParser(Parser(plant))
    instance = _arm_instance(plant, params, _load(parser, plant, params))
    joints = _controlled_joints(plant, instance, params)
    _set_home(joints, params)
    E = (_frame(plant, instance, params.flange_frame, "flange_frame") if params.flange_frame
         else joints[-1].child_body().body_frame())
    S = sensor_weld = None
    if params.wrench_source == "ft_sensor":
        S, sensor_weld = _mount_tool(plant, parser, E)
    C = plant.AddFrame(FixedOffsetFrame(TCP_FRAME_NAME, E, X_EC))
    return RobotModel(params, instance, joints, E, C, S, sensor_weld)


def SolveRobotStart(plant: MultibodyPlant, model: RobotModel,
                    X_WC_desired: RigidTransform) -> np.ndarray:
    """The start configuration q (plant.num_positions()): ``start_positions`` for the
    controlled joints (the others at their defaults) when given, else the pose that puts C
    at ``X_WC_desired`` (``SolveStartConfiguration`` from the home pose)."""
    if model.params.start_positions:
        q = plant.GetDefaultPositions()
        q[model.position_indices()] = model.params.start_positions
        return q
    return SolveStartConfiguration(plant, model.C, X_WC_desired)


def require_frame_of(plant: MultibodyPlant, frame, field: str) -> None:
    """Raises ValueError ``'<field>: expected a Frame of `plant` ...'`` unless ``frame`` is a
    Frame of the finalized ``plant`` (the same index under its name and model instance)."""
    if not isinstance(frame, Frame) or not plant.HasFrameNamed(
            frame.name(), frame.model_instance()) or plant.GetFrameByName(
            frame.name(), frame.model_instance()).index() != frame.index():
        raise ValueError(f"{field}: expected a Frame of `plant` (the TCP C)")


def _one_line(error):
    text = " ".join(str(error).split())
    return text if len(text) <= 240 else text[:237] + "..."


def _load(parser, plant, params):
    """The model instances the model file adds (in order), or a ValueError naming
    robot.model."""
    url = params.model
    try:
        if url.endswith(".dmd.yaml"):
            directives = LoadModelDirectives(parser.package_map().ResolveUrl(url))
            return [info.model_instance for info in
                    ProcessModelDirectives(directives, plant, parser)]
        return parser.AddModels(url=url)
    except RuntimeError as error:
        hint = ""
        if "downloading 'drake_models'" in str(error):
            hint = (f" (Drake could not download its models: offline? set {DRAKE_MODELS_ENV} to a "
                    "local checkout of https://github.com/RobotLocomotion/models)")
            error = "cannot be resolved"
        raise ValueError(f"robot.model: {quote(url)}: {_one_line(error)}{hint}") from None


def _arm_instance(plant, params, instances):
    """The arm's instance (robot.model_instance, or the first added), welded to the world
    for a URDF or SDF model."""
    if not instances:
        raise ValueError(f"robot.model: {quote(params.model)} adds no model")
    names = [plant.GetModelInstanceName(instance) for instance in instances]
    if params.model_instance and params.model_instance not in names:
        raise ValueError(f"robot.model_instance: expected one of {names}, got "
                         f"{quote(params.model_instance)}")
    instance = instances[names.index(params.model_instance)] if params.model_instance \
        else instances[0]
    if not params.model.endswith(".dmd.yaml"):
        base = (_frame(plant, instance, params.base_frame, "base_frame") if params.base_frame
                else plant.get_body(plant.GetBodyIndices(instance)[0]).body_frame())
        try:
            plant.WeldFrames(plant.world_frame(), base, params.X_WB.GetDeterministicValue())
        except RuntimeError as error:
            raise ValueError(f"robot.base_frame: cannot weld {base.name()!r} to the world: "
                             f"{_one_line(error)}") from None
    return instance


def _frame(plant, instance, name, field):
    if not plant.HasFrameNamed(name, instance):
        frames = [plant.get_frame(i) for i in plant.GetFrameIndices(instance)]
        bodies = sorted(f.name() for f in frames if f.name() == f.body().name())
        others = sorted(f.name() for f in frames if f.name() != f.body().name())
        raise ValueError(f"robot.{field}: the model has no frame {quote(name)}; expected one "
                         f"of its links {bodies} or its other frames {others}")
    return plant.GetFrameByName(name, instance)


def _actuated_joints(plant, instance):
    """The instance's joints that carry an actuator, by joint index (before Finalize the
    per-instance actuator list is empty, so the plant's whole list is filtered)."""
    indices = {plant.get_joint_actuator(i).joint().index() for i in plant.GetJointActuatorIndices()}
    return [plant.get_joint(i) for i in plant.GetJointIndices(instance) if i in indices]


def _controlled_joints(plant, instance, params):
    actuated = [joint for joint in _actuated_joints(plant, instance)
                if joint.num_velocities() == 1]
    if not params.joints:
        if not actuated:
            raise ValueError(f"robot.joints: the model {quote(params.model)} has no actuated "
                             "1-DOF joint (a URDF <transmission> per joint); expected at least 6")
        return tuple(actuated)
    by_name = {joint.name(): joint for joint in actuated}
    for name in params.joints:
        if name not in by_name:
            has = plant.HasJointNamed(name, instance)
            raise ValueError(
                f"robot.joints: {quote(name)} is "
                + ("not an actuated 1-DOF joint (a URDF <transmission>)" if has
                   else "not a joint of the model")
                + f"; expected some of {quote(sorted(by_name), 300)}")
    return tuple(by_name[name] for name in params.joints)


def _check_positions(joints, values, field):
    """Raises ValueError unless ``values`` has one entry per joint within its limits."""
    if len(values) != len(joints):
        raise ValueError(f"robot.{field}: expected one position per controlled joint "
                         f"({len(joints)}: {[joint.name() for joint in joints]}), got "
                         f"{quote(values)}")
    for joint, value in zip(joints, values):
        low, high = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not low <= value <= high:
            raise ValueError(f"robot.{field}: {joint.name()} = {value!r} is outside its limits "
                             f"[{low:.4g}, {high:.4g}] rad (or m)")


def _set_home(joints, params):
    """Checks home and start positions against the joints; the home pose becomes the
    plant's default positions."""
    for field in ("home_positions", "start_positions"):
        if getattr(params, field):
            _check_positions(joints, getattr(params, field), field)
    for joint, value in zip(joints, params.home_positions):
        joint.set_default_positions([value])


def _mount_tool(plant, parser, E):
    """Welds the mini45 + tool handle (TOOL_URDF_PATH) to E; returns (S, sensor weld)."""
    (tool,) = parser.AddModels(str(TOOL_URDF_PATH))
    plant.WeldFrames(E, plant.GetFrameByName("mini45", tool))
    return (plant.GetFrameByName("tool_handle", tool),
            plant.GetJointByName("mini45_to_tool", tool))
