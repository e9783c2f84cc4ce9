"""AddCooperativeController: the 200 Hz virtual-fixture admittance controller as one Diagram."""

from collections.abc import Sequence

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder

from vfdrake.config import CONTROLLER_PERIOD, AdmittanceParams, validated
from vfdrake.core.checks import require_period
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.robots.arm import require_frame_of
from vfdrake.systems.controller.compensations import make_compensator
from vfdrake.systems.controller.diff_ik import DifferentialIK
from vfdrake.systems.controller.joint_selection import MIN_CONTROLLED_JOINTS, JointSelection
from vfdrake.systems.controller.tcp_pose import TcpPose
from vfdrake.systems.controller.vf_projector import VFProjector
from vfdrake.systems.port_names import RenamedPorts


class CooperativeController(RenamedPorts, Diagram):
    """The Diagram ``AddCooperativeController`` returns: its ports are documented there. The
    state input's old name ``robot_state`` still resolves (deprecated, see
    vfdrake.systems.port_names)."""

    RENAMED_INPUTS = {"robot_state": "estimated_state"}

    def __init__(self, builder: DiagramBuilder, name: str):
        super().__init__()
        builder.BuildInto(self)
        self.set_name(name)
        self._diff_ik = self.GetSubsystemByName("diff_ik")

    def Prime(self, context) -> None:
        """Computes the controller's next tick ahead of time on its ``context``
        (DifferentialIK.Prime, which evaluates every stage upstream of it): into Drake's
        cache only; no state changes, no latch is logged."""
        self._diff_ik.Prime(self.GetSubsystemContext(self._diff_ik, context))


def _validate(plant, tcp_frame, fixture, params, period, joints, model_instance):
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant: expected a finalized MultibodyPlant (the controller's model)")
    # raises naming the joints, or the instance (nq != nv without one)
    selection = JointSelection(plant, joints, "AddCooperativeController", model_instance)
    if selection.size < MIN_CONTROLLED_JOINTS:
        raise ValueError(
            f"plant: expected an arm with nq == nv >= {MIN_CONTROLLED_JOINTS} (the controller "
            f"commands a 6-D twist), got nq={selection.nq}, nv={selection.nv}")
    require_frame_of(plant, tcp_frame, "tcp_frame")
    if not isinstance(fixture, VirtualFixture):
        raise TypeError(f"fixture: expected a VirtualFixture, got {type(fixture).__name__}")
    validated(params, AdmittanceParams, "params")  # also a config changed after construction
    require_period("period", period)


def AddCooperativeController(builder: DiagramBuilder, plant: MultibodyPlant, tcp_frame: Frame,
                             fixture: VirtualFixture, compensation,
                             params: AdmittanceParams | None = None,
                             period: float = CONTROLLER_PERIOD, name: str = "controller",
                             joints: Sequence[Joint] | None = None,
                             model_instance: ModelInstanceIndex | None = None,
                             unchecked_status: bool = False):
    """Adds the cooperative virtual-fixture controller (paper Fig. 3) to ``builder``.

    TcpPose -> VFProjector -> compensator -> DifferentialIK. DifferentialIK's periodic update
    is the controller's one event per tick (HybridCompensator adds a second, storing its
    mode); the other stages are direct-feedthrough outputs evaluated once during it.

    .. pydrake_system::

        name: controller (AddCooperativeController)
        input_ports:
        - wrench
        - X_WT
        - robot_state
        - status (optional)
        - rearm (optional)
        output_ports:
        - v_command
        - V_WC_command
        - V_WC_limited
        - e
        - e_V
        - fault
        - X_WC

    DifferentialIK applies every safety rule (vfdrake.core.safety, configured by
    ``params.safety``): faults latched with their reason, the autonomous correction capped,
    Cartesian and joint speed/acceleration limits, virtual walls, joint-limit slow-down.

    Input ports:
      - ``wrench`` (6): [tau (N*m); f (N)] the hand applies at C, in W.
      - ``X_WT`` (abstract RigidTransform): target pose in W (the fixture moves with it).
      - ``estimated_state`` (nq + nv): the model plant's [q; v] (every joint, the controlled
        ones and any other), or with ``model_instance`` that instance's [q; v] alone (wire
        ``plant.get_state_output_port(model_instance)``); Drake's name, as
        InverseDynamicsController's (``robot_state`` before, deprecated alias).
      - ``status`` (1): the wrench source's WrenchStatus code; anything but OK stops (zero
        v_command) and latches ``fault`` until re-armed. Required: left unconnected, the
        first tick raises a ValueError naming the port (unless ``unchecked_status``). The
        wrench itself is also checked (NaN/inf, saturation, jumps; bit-identical repeats
        if ``params.safety.stale_cycles``).
      - ``rearm`` (1): a rising edge (> 0.5 at a tick, not at the one before) with status
        OK clears the latch, once (edge-triggered: holding it high re-arms nothing more and
        every check keeps running); may stay unconnected. A latch is logged once, as a
        WARNING of Drake's logger ``logging.getLogger("drake")``.
      - ``fixture_in_world`` (abstract FixtureInWorld): optional, VFProjector's: the
        subspace U in W of this tick from a PathFixture or RegionFixture (with its X_WT),
        replacing ``fixture``'s; unconnected, ``fixture`` gives U.
    Output ports:
      - ``v_command`` (m): the controlled ``joints``' velocities (rad/s, m/s for prismatic
        joints), in their order, changing only at controller ticks; m = nv by default.
      - ``V_WC_command`` (6): compensator's twist of C in W [rad/s; m/s] (before limits).
      - ``V_WC_limited`` (6): the twist the joint command makes, after every limit
        (J_WC v_command) [rad/s; m/s].
      - ``e`` (6), ``e_V`` (6): pose and deviation errors in W [rad; m].
      - ``fault`` (1): latched reason, a vfdrake.core.safety.ControllerFault code (0 = armed;
        1-4 are the WrenchStatus codes; 5 target, 6 robot state, 7 unknown status code,
        8 non-finite command).
      - ``X_WC`` (abstract RigidTransform): the model's TCP pose.

    Args:
        builder: the DiagramBuilder to add to.
        plant: a finalized MultibodyPlant used as the controller's model: any arm with
            nq == nv >= 6, or a plant holding more (free bodies, a gripper, a second arm)
            with ``model_instance`` (the simulated plant itself is fine; the controller
            uses its own context, the other instances at their default state).
        tcp_frame: the plant's Frame of the TCP C.
        fixture: a VirtualFixture.
        compensation: a registered law's name: "none" (eq. 6), "manual" (eqs. 15-17),
            "autonomous" (eq. 18), "hybrid" (sec. 6) or one added with
            ``vfdrake.register_compensation``; or a CompensatorBase instance (a user's law,
            which keeps its own parameters; ``params`` then configures the rest).
        params: AdmittanceParams (None: the defaults); "none" ignores k_V.
        period: s, the controller tick (0.005: the paper's 200 Hz).
        name: the name of the added Diagram.
        joints: the joints the controller acts on (at least six distinct 1-DOF joints of
            ``plant``, in the order of ``v_command``): an arm's joints on a plant that also
            holds a gripper; the others are not moved by the controller (its driver holds
            them) and only their q enters the kinematics. None (default): every joint
            (of ``model_instance`` if given).
        model_instance: the arm's ModelInstanceIndex in ``plant``: ``estimated_state`` is
            then that instance's state alone, as Drake's MakeHardwareStation drivers read it.
            None (default): the whole plant's state, which needs nq == nv (a plant with a
            floating body is refused, naming this argument).
        unchecked_status: True runs without a ``status`` input, counted as OK (for a
            wrench source that reports no status, e.g. a fixed test input); the station
            never uses it. False (default): an unconnected status is an error.

    Returns:
        The controller Diagram (a CooperativeController), already added to ``builder``.
    """
    params = AdmittanceParams() if params is None else params
    _validate(plant, tcp_frame, fixture, params, period, joints, model_instance)
    compensator = make_compensator(compensation, params, period)
    inner = DiagramBuilder()
    tcp = inner.AddNamedSystem("tcp_pose", TcpPose(plant, tcp_frame, joints, model_instance))
    projector = inner.AddNamedSystem("vf_projector", VFProjector(fixture))
    compensator = inner.AddNamedSystem(
        f"{compensation}_compensator" if isinstance(compensation, str) else "compensator",
        compensator)
    diff_ik = inner.AddNamedSystem(
        "diff_ik", DifferentialIK(plant, params.diff_ik, period, params.safety, joints,
                                  model_instance, unchecked_status))

    X_WC = tcp.GetOutputPort("X_WC")
    inner.Connect(X_WC, projector.GetInputPort("X_WC"))
    inner.Connect(X_WC, compensator.GetInputPort("X_WC"))
    for port in ("P_U", "P_V", "e_V"):
        inner.Connect(projector.GetOutputPort(port), compensator.GetInputPort(port))
    inner.Connect(compensator.GetOutputPort("V_WC_command"),
                  diff_ik.GetInputPort("V_WC_command"))
    inner.Connect(compensator.GetOutputPort("V_WC_correction"),
                  diff_ik.GetInputPort("V_WC_correction"))
    inner.Connect(tcp.GetOutputPort("J_WC"), diff_ik.GetInputPort("J_WC"))
    inner.Connect(X_WC, diff_ik.GetInputPort("X_WC"))
    inner.Connect(projector.GetOutputPort("e"), diff_ik.GetInputPort("e"))

    inner.ExportInput(compensator.GetInputPort("wrench"), "wrench")
    inner.ConnectInput("wrench", diff_ik.GetInputPort("wrench"))
    inner.ExportInput(projector.GetInputPort("X_WT"), "X_WT")
    inner.ExportInput(tcp.GetInputPort("robot_state"), "estimated_state")
    inner.ConnectInput("estimated_state", diff_ik.GetInputPort("robot_state"))
    inner.ExportInput(diff_ik.GetInputPort("status"), "status")
    inner.ExportInput(diff_ik.GetInputPort("rearm"), "rearm")
    inner.ExportInput(projector.GetInputPort("fixture_in_world"), "fixture_in_world")
    inner.ExportOutput(diff_ik.GetOutputPort("v_command"), "v_command")
    inner.ExportOutput(compensator.GetOutputPort("V_WC_command"), "V_WC_command")
    inner.ExportOutput(projector.GetOutputPort("e"), "e")
    inner.ExportOutput(projector.GetOutputPort("e_V"), "e_V")
    inner.ExportOutput(diff_ik.GetOutputPort("fault"), "fault")
    inner.ExportOutput(X_WC, "X_WC")
    inner.ExportOutput(diff_ik.GetOutputPort("V_WC_limited"), "V_WC_limited")
    return builder.AddSystem(CooperativeController(inner, name))
