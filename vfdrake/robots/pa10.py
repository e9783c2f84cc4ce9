"""The Mitsubishi PA10-6C with its ATI mini45 sensor and tool handle: loading, TCP, start poses.

The model is ``models/pa10/pa10_6c.urdf`` (``vfdrake.resources.MODELS_DIR``: the
repository's models/, or the same files installed with the package). Its joints S1 S2 E1 E2
W1 W2 are all about positive axes (z, y, y, z, y, z); at q = 0 the arm points straight up and
the flange face is 1.317 m above the base. See the URDF's header for the source of every parameter.

Plant recipe (``MakePA10PlantConfig``, used by ``MakePA10Plant`` and the station; the servo is
``vfdrake.systems.JointVelocityServo``): a discrete MultibodyPlant with time step
``PA10_SERVO_PERIOD`` = 1/1538 s and Drake's SAP solver (``"lagged"``). The model has no
collision geometry, so the choice only decides how joint damping and limits are handled and
what a step costs. SAP treats damping implicitly and joint limits as constraints (a free fall
onto the S2 limit stops exactly); TAMSI was ~20 % cheaper here (88 vs 107-111 ms of wall time
per simulated second for plant + servo holding still, on this shared 2-core machine) but is
deprecated in Drake 1.51 ("removed on or after 2026-09-01"), and ``drake>=1.51,<2`` admits
the releases without it.
Note: a discrete plant's output ports are sampled (Drake's default): the reaction forces
read zero until the first step.
"""

import dataclasses
from xml.etree import ElementTree

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    ApplyMultibodyPlantConfig,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    JacobianWrtVariable,
    ModelInstanceIndex,
    WeldJoint,
)
from pydrake.solvers import Solve

from vfdrake.config import SERVO_PERIOD
from vfdrake.core.spatial import rotation_vector
from vfdrake.resources import MODELS_DIR

PA10_SERVO_PERIOD = SERVO_PERIOD
"""Period of the PA10 servo driver's velocity loop, and the plant's time step (s) (paper, §5)."""

PA10_URDF_PATH = MODELS_DIR / "pa10" / "pa10_6c.urdf"
"""The PA10-6C + mini45 + tool handle URDF (repository root ``models/pa10/``)."""

PA10_JOINT_NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")
"""Joint names, base to flange; also the order of q, v and the actuation of a PA10-only plant."""

PAPER_X_WT = RigidTransform(RollPitchYaw(np.deg2rad([-90.0, 0.0, -90.0])), [0.621, 0.0, 0.548])
"""The paper's target pose T_TAR in W (§5.1): p = [621, 0, 548] mm, rpy = [-90, 0, -90] deg."""

TOOL_TIP_X_EC = RigidTransform([0.0, 0.0, 0.0157 + 0.140])
"""X_EC of the tool tip (§5.2.2's TCP): 15.7 mm of mini45 plus the 140 mm handle (est)."""

PA10_NOMINAL_Q = np.array([0.0, 0.26, 1.75, 0.0, -0.44, -1.57])
"""A nominal working pose (rad): the paper's start pose rounded (S2 15 deg, E1 100 deg, W1 -25
deg, W2 -90 deg), flange horizontal and forward. Used to derive the servo gains and as the
default IK guess, for a plant of the PA10 alone (``NominalPositions``)."""

PA10_MODEL_NAME = "pa10_6c"
"""The model instance name of the PA10 (the URDF's robot name)."""


@dataclasses.dataclass(frozen=True)
class PA10Model:
    """What ``AddPA10`` added to a plant.

    Frames (monogram notation):

    - W: the plant's world frame; the robot's base (``base_link``) is welded to it at identity,
      so W is the robot base frame of the paper.
    - E (``link6`` body frame): the flange face, on the W2 axis, z out of the flange. The
      paper's end-effector frame EE.
    - S (``tool_handle`` body frame): the mini45's measuring frame, at its tool-side face,
      15.7 mm beyond E along z, axes parallel to E's.
    - C (``tcp``, a FixedOffsetFrame on ``tool_handle``): the tool centre point, at the given
      X_EC (the paper's EE_T_TCP) from E; identity (C = E) unless set.

    Attributes:
        instance: the model instance of the arm, sensor and tool.
        E: the flange frame.
        S: the sensor frame.
        C: the TCP frame.
        sensor_weld: the WeldJoint ``mini45_to_tool`` (parent mini45, child tool_handle); its
            reaction force (``get_reaction_forces_output_port``, F_CJc_Jc) is the wrench the
            sensor exerts on the tool, at S, in S. A discrete plant's output ports are
            sampled by default: this port reads zero until the plant's first step.
    """

    instance: ModelInstanceIndex
    E: Frame
    S: Frame
    C: Frame
    sensor_weld: WeldJoint


def AddPA10(plant, X_EC=None, link_length_errors=None):
    """Adds the PA10-6C + mini45 + tool handle to ``plant``, welded to its world frame.

    Args:
        plant: a MultibodyPlant that is not finalized yet.
        X_EC: pose of the TCP C in the flange frame E (RigidTransform); None means identity.
        link_length_errors: None, or 6 lengths (m) added to the offset of each joint
            (S1..W2) from its parent, along that offset: a model of the arm as a kinematic
            calibration leaves it (``vfdrake.config.model_error``).

    Returns:
        PA10Model with the model instance and the frames E, S, C and the sensor weld.
    """
    if not isinstance(plant, MultibodyPlant):
        raise TypeError(f"plant must be a MultibodyPlant, got {type(plant).__name__}")
    if plant.is_finalized():
        raise ValueError("plant must not be finalized yet: call AddPA10 before plant.Finalize()")
    X_EC = _check_pose("X_EC", RigidTransform() if X_EC is None else X_EC)
    if not PA10_URDF_PATH.is_file():
        raise FileNotFoundError(
            f"PA10 model not found at {PA10_URDF_PATH}; install vfdrake from its repository "
            "checkout (pip install -e .) so that models/ sits next to the package")
    (instance,) = Parser(plant).AddModelsFromString(
        _pa10_urdf(link_length_errors), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", instance))
    E = plant.GetFrameByName("link6", instance)
    S = plant.GetFrameByName("tool_handle", instance)
    sensor_weld = plant.GetJointByName("mini45_to_tool", instance)
    X_ES = _weld_pose(plant.GetJointByName("flange_to_mini45", instance)) @ _weld_pose(sensor_weld)
    C = plant.AddFrame(FixedOffsetFrame("tcp", S, X_ES.inverse() @ X_EC))
    return PA10Model(instance=instance, E=E, S=S, C=C, sensor_weld=sensor_weld)


def IsPA10Plant(plant: MultibodyPlant) -> bool:
    """True when ``plant`` holds the PA10 alone: its model instance and its 6 positions."""
    return (plant.num_positions() == len(PA10_NOMINAL_Q)
            and plant.HasModelInstanceNamed(PA10_MODEL_NAME))


def NominalPositions(plant: MultibodyPlant) -> np.ndarray:
    """A plant's nominal pose q (rad): ``PA10_NOMINAL_Q`` for a plant of the PA10 alone, else
    the plant's default positions (for an arm built by ``vfdrake.robots.arm.AddRobot``, its
    ``home_positions``). What the servo's gains and the start-pose IK start from."""
    return PA10_NOMINAL_Q.copy() if IsPA10Plant(plant) else plant.GetDefaultPositions()


def MakePA10PlantConfig(time_step=PA10_SERVO_PERIOD):
    """The PA10 plant's MultibodyPlantConfig (see the module docstring): discrete at
    ``time_step`` s with SAP; pass it to ``AddMultibodyPlant``.

    Args:
        time_step: the plant's discrete step, s (default: the servo period, 1/1538 s).
    """
    return MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="lagged")


def MakePA10Plant(X_EC=None, time_step=PA10_SERVO_PERIOD):
    """Returns ``(plant, model)``: a finalized discrete plant holding only the PA10 (see module
    docstring for the solver), for tests, benchmarks and controller models.

    Args:
        X_EC: pose of C in E, as in ``AddPA10``.
        time_step: the plant's discrete period (s), 1/1538 by default.
    """
    config = MakePA10PlantConfig(time_step)
    plant = MultibodyPlant(config.time_step)
    ApplyMultibodyPlantConfig(config, plant)
    model = AddPA10(plant, X_EC)
    plant.Finalize()
    return plant, model


def _pa10_urdf(link_length_errors=None):
    """The PA10 URDF's text, each joint's origin lengthened by its link length error."""
    text = PA10_URDF_PATH.read_text()
    if link_length_errors is None:
        return text
    errors = np.asarray(link_length_errors, dtype=float)
    if errors.shape != (len(PA10_JOINT_NAMES),) or not np.all(np.isfinite(errors)):
        raise ValueError(f"link_length_errors: expected {len(PA10_JOINT_NAMES)} finite "
                         f"lengths in m (S1..W2), got {link_length_errors!r}")
    root = ElementTree.fromstring(text)
    for name, error in zip(PA10_JOINT_NAMES, errors):
        origin = root.find(f"./joint[@name='{name}']/origin")
        offset = np.array([float(value) for value in origin.get("xyz").split()])
        offset += error * offset / np.linalg.norm(offset)
        origin.set("xyz", " ".join(repr(float(value)) for value in offset))
    return ElementTree.tostring(root, encoding="unicode")


def SolveStartConfiguration(plant, frame_C, X_WC_desired, q_guess=None, tolerance=1e-9):
    """Joint positions q that put ``frame_C`` at ``X_WC_desired``, within the joint limits.

    Drake's InverseKinematics finds a solution within the joint limits to about 1e-4 (its
    orientation constraint cannot be tighter), closest to ``q_guess``; a few Gauss-Newton
    steps on the pose error then polish it to ``tolerance``; forward kinematics checks it.

    Args:
        plant: a finalized MultibodyPlant containing ``frame_C``.
        frame_C: the frame to place (e.g. ``PA10Model.C``).
        X_WC_desired: the desired pose of frame_C in the world (RigidTransform).
        q_guess: initial guess, shape (plant.num_positions(),); default
            ``NominalPositions(plant)`` (PA10_NOMINAL_Q when the plant holds only the PA10,
            else the plant's default positions).
        tolerance: accepted position error (m) and orientation error (rad).

    Returns:
        q, shape (plant.num_positions(),).

    Raises:
        ValueError: the pose is unreachable or would violate the joint limits.
    """
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant must be a finalized MultibodyPlant")
    X_WC_desired = _check_pose("X_WC_desired", X_WC_desired)
    q_guess = _initial_guess(plant, q_guess)
    ik = InverseKinematics(plant, with_joint_limits=True)
    p_WC = X_WC_desired.translation()
    ik.AddPositionConstraint(frame_C, np.zeros(3), plant.world_frame(),
                             p_WC - _IK_TOLERANCE, p_WC + _IK_TOLERANCE)
    ik.AddOrientationConstraint(frame_C, RotationMatrix(), plant.world_frame(),
                                X_WC_desired.rotation(), _IK_TOLERANCE)
    ik.prog().AddQuadraticErrorCost(np.eye(len(q_guess)), q_guess, ik.q())
    ik.prog().SetInitialGuess(ik.q(), q_guess)
    result = Solve(ik.prog())
    context = plant.CreateDefaultContext()
    q = result.GetSolution(ik.q())
    if result.is_success():
        q = _polish(plant, context, frame_C, X_WC_desired, q)
    _check_reached(plant, context, frame_C, X_WC_desired, q, tolerance, result.is_success())
    return q


_IK_TOLERANCE = 1e-4  # position (m) and angle (rad) bound handed to InverseKinematics


def _pose_error(plant, context, frame_C, X_WC_desired):
    """[e_r; e_p] in W with R_WC_desired = exp([e_r]x) R_WC (Drake order)."""
    X_WC = frame_C.CalcPoseInWorld(context)
    e_r = rotation_vector((X_WC_desired.rotation() @ X_WC.rotation().inverse()).matrix())
    return np.concatenate([e_r, X_WC_desired.translation() - X_WC.translation()])


def _polish(plant, context, frame_C, X_WC_desired, q, steps=8):
    """Gauss-Newton steps q += J^+ e on the pose error, from an IK solution close to it."""
    for _ in range(steps):
        plant.SetPositions(context, q)
        J_WC = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kQDot, frame_C, np.zeros(3),
            plant.world_frame(), plant.world_frame())
        error = _pose_error(plant, context, frame_C, X_WC_desired)
        q = q + np.linalg.lstsq(J_WC, error, rcond=None)[0]
    return q


def _check_pose(name, X):
    if not isinstance(X, RigidTransform):
        raise TypeError(f"{name} must be a pydrake.math.RigidTransform, got {type(X).__name__}")
    return X


def _weld_pose(weld):
    """X_PC of a weld: the child body's frame in the parent body's frame."""
    X_PF = weld.frame_on_parent().GetFixedPoseInBodyFrame()
    X_CM = weld.frame_on_child().GetFixedPoseInBodyFrame()
    return X_PF @ weld.X_FM() @ X_CM.inverse()


def _initial_guess(plant, q_guess):
    n = plant.num_positions()
    if q_guess is None:
        return NominalPositions(plant)
    q_guess = np.asarray(q_guess, dtype=float)
    if q_guess.shape != (n,) or not np.all(np.isfinite(q_guess)):
        raise ValueError(f"q_guess must be a finite vector of shape ({n},), got {q_guess!r}")
    return q_guess


def _check_reached(plant, context, frame_C, X_WC_desired, q, tolerance, solver_success):
    """Raises ValueError unless q is within the joint limits and reaches X_WC_desired."""
    plant.SetPositions(context, q)
    error = _pose_error(plant, context, frame_C, X_WC_desired)
    angle_error, position_error = np.linalg.norm(error[:3]), np.linalg.norm(error[3:])
    outside = ((q < plant.GetPositionLowerLimits() - tolerance)
               | (q > plant.GetPositionUpperLimits() + tolerance))
    if solver_success and max(position_error, angle_error) <= tolerance and not outside.any():
        return
    p = X_WC_desired.translation()
    rpy = np.rad2deg(RollPitchYaw(X_WC_desired.rotation()).vector())
    raise ValueError(
        f"X_WC_desired (p = {np.round(p, 4).tolist()} m, rpy = {np.round(rpy, 2).tolist()} deg) "
        f"for frame {frame_C.name()!r} is unreachable within the joint limits: the best "
        f"solution found misses it by {position_error:.3g} m and {np.rad2deg(angle_error):.3g} deg"
        + (f" and violates the limits of position(s) {np.flatnonzero(outside).tolist()}"
           if outside.any() else ""))
