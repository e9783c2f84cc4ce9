"""``vfdrake rehearse SCENARIO.yaml``: the robot's side of a hardware session, simulated, on
127.0.0.1, so that ``vfdrake run SCENARIO --hardware`` can be tried without a robot.

It plays what the lab would have: the scenario's arm (the simulated plant) behind its LCM
driver (the iiwa: Drake's own SimIiwaDriver, position mode, wired as Drake's kuka
simulation's ``BuildIiwaControl``, its status's external torque with the hand's push J^T F
added, as joint torque sensors would report it; the Panda: Drake's PandaCommandReceiver /
PandaStatusSender around the project's JointVelocityServo, in velocity mode or, in
position mode, with a position loop around it), the simulated
mini45 on its handle served as a Net F/T (``RdtServer``), and the simulated surgeon. The
driver talks on an internal ``memq://`` bus; a relay forwards commands in and status out on
the scenario's bus, which is where late or missing status is injected (``StatusFault``); the
RDT server injects the F/T faults (RdtFaultParams).

The rehearsal idles (holding the arm, the hand not yet there) until the controller's first
command arrives, then starts its clock again from zero: the hand grasps at ``hand.grasp_time``
of the session, after the controller's start-up bias, as in simulation.
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import time

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import LeafSystem

from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.core.checks import require, require_choice, require_number
from vfdrake.robots import mini45

STATUS_FAULT_KINDS = ("late", "missing")
"""StatusFault.kind: robot status delayed by ``value`` s, or not sent."""
IIWA_KP = (2 * np.pi * 40.0) ** 2
"""1/s^2: the simulated iiwa's position gains (SimIiwaDriver's inverse dynamics: a 20 Hz
joint loop (40 Hz), critically damped, whatever the arm's inertia; Drake's iiwa defaults, 100-2000,
let the light test arm give way to the hand by degrees; est)."""
PANDA_POSITION_GAIN = 2 * np.pi * 5.0
"""1/s: the rehearsed Panda in position mode follows q_c with a 5 Hz position loop around
the project's velocity servo, v = K (q_c - q) (est: Franka's own joint impedance loop is not
modelled; the command's bounded steps keep q_c within max_position_step of q)."""
CONNECT_TIMEOUT = 60.0
"""s the rehearsal waits for the controller's first command before it gives up."""


@dataclasses.dataclass
class StatusFault:
    """A robot status fault of the rehearsal, from ``start`` s for ``duration`` s of its
    clock: "late" (each status delayed by ``value`` s) or "missing" (none sent)."""

    kind: str
    start: float
    duration: float = 1e9
    value: float = 0.0

    def __post_init__(self):
        require_choice("StatusFault.kind", self.kind, STATUS_FAULT_KINDS)
        require_number("StatusFault.start", self.start, 0.0, 3600.0, "s")
        require_number("StatusFault.duration", self.duration, 0.0, 1e9, "s")
        require(self.kind != "late" or 0.0 < self.value <= 10.0, "StatusFault.value",
                "a delay in (0, 10] s for 'late'", self.value)

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration


def parse_fault(text: str):
    """A fault from the command line, ``KIND:START[:DURATION[:VALUE]]`` (s, s, value): a
    StatusFault ("late", "missing") or an RdtFaultParams ("drop", "delay", "freeze",
    "status", "saturate"); ValueError (one line) naming the form otherwise."""
    from vfdrake.config.netft import RdtFaultParams

    parts = text.split(":")
    try:
        numbers = [float(part) for part in parts[1:]]
    except ValueError:
        numbers = None
    if numbers is None or not 1 <= len(numbers) <= 3:
        raise ValueError(f"--fault: expected KIND:START[:DURATION[:VALUE]] with numbers, "
                         f"got {text!r}")
    kind, fields = parts[0], dict(zip(("start", "duration", "value"), numbers))
    if kind in STATUS_FAULT_KINDS:
        return StatusFault(kind, **fields)
    if kind == "status" and "value" in fields:
        fields["value"] = int(fields["value"])
    return RdtFaultParams(kind=kind, **fields)


class StatusRelay:
    """Forwards the driver's status from the internal bus to the scenario's, applying the
    StatusFaults (by the rehearsal's clock ``t``); commands the other way, as they are."""

    def __init__(self, internal, external, channels: tuple[str, str],
                 internal_channels: tuple[str, str], faults=()):
        (self._status, self._command) = channels
        (self._internal_status, self._internal_command) = internal_channels
        self._internal, self._external = internal, external
        self._faults = list(faults)
        self._queue = []  # (release wall time, order, data)
        self._order = 0
        self.t = 0.0
        self.commands = 0
        self.last_command: bytes | None = None
        self.sent = self.dropped = 0
        internal.Subscribe(self._internal_status, self._on_status)
        external.Subscribe(self._command, self._on_command)

    def _on_status(self, data: bytes) -> None:
        delay = 0.0
        for fault in self._faults:
            if fault.active(self.t):
                if fault.kind == "missing":
                    self.dropped += 1
                    return
                delay = max(delay, fault.value)
        heapq.heappush(self._queue, (time.monotonic() + delay, self._order, data))
        self._order += 1

    def _on_command(self, data: bytes) -> None:
        self.commands += 1
        self.last_command = data
        self._internal.Publish(self._internal_command, data)

    def pump(self, t: float) -> None:
        """Handles both buses' messages and sends the status that is due."""
        self.t = t
        self._external.HandleSubscriptions(0)
        self._internal.HandleSubscriptions(0)
        now = time.monotonic()
        while self._queue and self._queue[0][0] <= now:
            self._external.Publish(self._status, heapq.heappop(self._queue)[2])
            self.sent += 1


class _RdtFeed(LeafSystem):
    """Each ``period``, the simulated mini45's mean reading since the last one, as the wrench
    [tau; f] in S (N*m, N: its calibration times the mean gauge voltages), given to the RDT
    server (``set_wrench``). Input ``ft_samples`` (9): FTSensor's cumulative counters."""

    def __init__(self, server, period: float):
        super().__init__()
        self._server = server
        self._samples = self.DeclareVectorInputPort("ft_samples", 9)
        self._last = np.zeros(9)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    def _publish(self, context):
        samples = self._samples.Eval(context)
        delta = samples - self._last
        if delta[6] > 0:
            self._server.set_wrench(mini45.CALIBRATION @ (delta[:6] / delta[6]))
            self._last = samples.copy()


@dataclasses.dataclass
class RehearsalResult:
    """What the robot side saw: commands received, status sent and dropped, the F/T records
    sent, and the simulated seconds after the controller connected."""

    commands: int
    status_sent: int
    status_dropped: int
    ft_records_sent: int
    seconds: float


def rehearse(scenario, duration: float | None = None, faults=(), ft_faults=(),
             connect_timeout: float = CONNECT_TIMEOUT, log=print) -> RehearsalResult:
    """Plays the robot side of ``scenario`` on its ``hardware:`` bus and Net F/T address
    (loopback only) until ``duration`` s (None: scenario.duration + 1) after the
    controller's first command; RuntimeError if none came within ``connect_timeout`` s.

    Args:
        faults: StatusFaults; ft_faults: RdtFaultParams for the RDT server.
    """
    from pydrake.systems.analysis import Simulator

    from vfdrake.hardware.rdt_server import RdtServer

    hardware = scenario.hardware
    hardware.require_arm_driver()
    netft = hardware.ft.netft
    duration = scenario.duration + 1.0 if duration is None else duration
    external = DrakeLcm(hardware.lcm_buses[hardware.arm_driver.lcm_bus].lcm_url)
    internal = DrakeLcm("memq://")
    with contextlib.ExitStack() as stack:
        server = None
        if scenario.robot.wrench_source == "ft_sensor":  # the mini45 as a Net F/T
            server = stack.enter_context(RdtServer(
                host=netft.address, port=netft.port, counts_per_force=netft.counts_per_force,
                counts_per_torque=netft.counts_per_torque, faults=ft_faults,
                max_duration=min(3600.0, duration + connect_timeout + 10.0)))
        diagram, internal_channels, hold = _build_robot_side(scenario, internal, server)
        relay = StatusRelay(internal, external, hardware.arm_driver.channels(),
                            internal_channels, faults)
        simulator = Simulator(diagram)
        hold(simulator.get_mutable_context())
        initial = diagram.CreateDefaultContext()
        initial.SetTimeStateAndParametersFrom(simulator.get_context())
        simulator.set_target_realtime_rate(1.0)
        simulator.Initialize()
        _idle_until_connected(simulator, initial, relay, connect_timeout)
        log(f"vfdrake rehearse: controller connected; running {duration:g} s", flush=True)
        _restart(simulator, initial)
        t = 0.0
        while t < duration - 1e-9:
            t = min(duration, t + CONTROLLER_PERIOD)
            simulator.AdvanceTo(t)
            relay.pump(t)
            if server is not None and server.error is not None:
                raise RuntimeError(f"the simulated Net F/T stopped: {server.error}")
        return RehearsalResult(relay.commands, relay.sent, relay.dropped,
                               0 if server is None else server.sent, t)


def _restart(simulator, initial):
    simulator.get_mutable_context().SetTimeStateAndParametersFrom(initial)
    simulator.Initialize()


def _idle_until_connected(simulator, initial, relay, timeout):
    """Steps the robot side (status flowing, arm held) until the first command; every
    quarter of the hand's grasp time it starts again from the initial state, so the hand
    never grasps before the session starts."""
    end = time.monotonic() + timeout
    t = 0.0
    while relay.commands == 0:
        if time.monotonic() > end:
            raise RuntimeError(f"no command from the controller within {timeout:g} s "
                               f"(start vfdrake run SCENARIO --hardware)")
        t += CONTROLLER_PERIOD
        if t > 0.1:
            _restart(simulator, initial)
            t = CONTROLLER_PERIOD
        simulator.AdvanceTo(t)
        relay.pump(t)


def _build_robot_side(scenario, internal, server):
    """(the robot side's Diagram, its internal (status, command) channels, a function
    that sets a root context's driver to hold the arm at its start)."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.lcm import LcmInterfaceSystem

    from vfdrake.config.hardware import DEFAULT_CHANNELS
    from vfdrake.robots.arm import AddRobot
    from vfdrake.robots.pa10 import MakePA10PlantConfig
    from vfdrake.sim.station import MakeSimulationStation
    from vfdrake.systems.sensing.ft_sensor import FTSensor

    builder = DiagramBuilder()
    builder.AddNamedSystem("lcm", LcmInterfaceSystem(internal))
    # The simulated station of the scenario gives the start pose and the surgeon (its plant
    # is built as this one, so the surgeon's handle body index is the same).
    twin = MakeSimulationStation(scenario)
    plant, _ = AddMultibodyPlant(MakePA10PlantConfig(), builder)
    X_EC = scenario.X_EC()
    model = AddRobot(plant, scenario.robot, X_EC)
    plant.Finalize()
    plant.SetDefaultPositions(twin.q0)
    kind = scenario.hardware.arm_driver.kind
    surgeon = builder.AddNamedSystem("surgeon", twin.MakeSurgeon())
    frame = model.S if model.S is not None else model.E  # the grasp, as the surgeon's
    hand = builder.AddNamedSystem("hand_joint_torque", _HandJointTorque(
        plant, frame.body(), frame.GetFixedPoseInBodyFrame() @ np.array(
            [0.0, 0.0, scenario.hand.grasp_offset])))
    builder.Connect(plant.get_state_output_port(), hand.GetInputPort("robot_state"))
    builder.Connect(surgeon.GetOutputPort("F_H_W"), hand.GetInputPort("F_H_W"))
    if kind == "iiwa":
        controller_plant = MultibodyPlant(plant.time_step())
        AddRobot(controller_plant, scenario.robot, X_EC)
        controller_plant.Finalize()
        _add_iiwa(builder, internal, plant, model, controller_plant,
                  hand.GetOutputPort("torque"))
        servo = None
    else:
        servo = _add_panda(builder, internal, plant, model, scenario,
                           hand.GetOutputPort("torque"))
    builder.Connect(plant.get_body_poses_output_port(), surgeon.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    surgeon.GetInputPort("body_spatial_velocities"))
    builder.Connect(surgeon.GetOutputPort("applied_spatial_force"),
                    plant.get_applied_spatial_force_input_port())
    if model.sensor_weld is not None:  # the F/T tool: its mini45, served as a Net F/T
        sensor = builder.AddNamedSystem("ft_sensor", FTSensor(
            model.sensor_weld, dataclasses.replace(scenario.sensor, seed=scenario.seed)))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        sensor.GetInputPort("reaction_forces"))
        feed = builder.AddNamedSystem("rdt_feed", _RdtFeed(server, CONTROLLER_PERIOD))
        builder.Connect(sensor.GetOutputPort("ft_samples"), feed.GetInputPort("ft_samples"))
    builder.ExportOutput(plant.get_state_output_port(), "robot_state")

    def hold(root_context):
        if servo is not None:  # the servo's integral at the gravity torque (no sag)
            servo.Hold(root_context, plant.GetMyContextFromRoot(root_context))

    return builder.Build(), DEFAULT_CHANNELS[kind], hold


def _add_iiwa(builder, internal, plant, model, controller_plant, hand_torque):
    """Drake's LCM-simulated iiwa, wired as BuildIiwaControl does (SimIiwaDriver in position
    mode, IiwaCommandReceiver, IiwaStatusSender) with one difference: the status's
    ``torque_external`` is SimIiwaDriver's (from contact only) plus the hand's push J^T F,
    as the arm's joint torque sensors would report it."""
    from drake import lcmt_iiwa_command, lcmt_iiwa_status
    from pydrake.manipulation import (
        IiwaCommandReceiver,
        IiwaControlMode,
        IiwaDriver,
        IiwaStatusSender,
        SimIiwaDriver,
    )
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
    from pydrake.systems.primitives import Adder

    n = controller_plant.num_positions()
    config = IiwaDriver(control_mode="position_only", desired_kp_gains=[IIWA_KP] * n)
    driver = SimIiwaDriver.AddToBuilder(builder, plant, model.instance, config,
                                        controller_plant)
    subscriber = builder.AddNamedSystem("command_subscriber", LcmSubscriberSystem.Make(
        "IIWA_COMMAND", lcmt_iiwa_command, internal, use_cpp_serializer=True))
    receiver = builder.AddNamedSystem("command_receiver", IiwaCommandReceiver(
        n, IiwaControlMode.kPositionOnly))
    builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_iiwa_command"))
    builder.Connect(driver.GetOutputPort("position_measured"),
                    receiver.GetInputPort("position_measured"))
    builder.Connect(receiver.GetOutputPort("position"), driver.GetInputPort("position"))
    sender = builder.AddNamedSystem("status_sender", IiwaStatusSender(n))
    for name in ("position_commanded", "position_measured", "velocity_estimated",
                 "torque_commanded", "torque_measured"):
        builder.Connect(driver.GetOutputPort(name), sender.GetInputPort(name))
    external = builder.AddNamedSystem("torque_external", Adder(2, n))
    builder.Connect(driver.GetOutputPort("torque_external"), external.get_input_port(0))
    builder.Connect(hand_torque, external.get_input_port(1))
    builder.Connect(external.get_output_port(), sender.GetInputPort("torque_external"))
    publisher = builder.AddNamedSystem("status_publisher", LcmPublisherSystem.Make(
        "IIWA_STATUS", lcmt_iiwa_status, internal, publish_period=CONTROLLER_PERIOD,
        use_cpp_serializer=True))
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    builder._controller_plant = controller_plant  # outlives the diagram's reference


class _HandJointTorque(LeafSystem):
    """The joint torques the hand's push makes, J_WG^T F_H_W (what joint torque sensors
    would see of it): input ``robot_state`` (the plant's [q; v]) and ``F_H_W`` (6, the
    hand's [tau; f] at G in W, N*m, N); output ``torque`` (nv, N*m)."""

    def __init__(self, plant, body, p_BG):
        super().__init__()
        self._plant, self._frame, self._p_BG = plant, body.body_frame(), np.asarray(p_BG)
        self._context = plant.CreateDefaultContext()
        nx = plant.num_multibody_states()
        self._state = self.DeclareVectorInputPort("robot_state", nx)
        self._wrench = self.DeclareVectorInputPort("F_H_W", 6)
        self.DeclareVectorOutputPort("torque", plant.num_velocities(), self._torque)

    def _torque(self, context, output):
        from pydrake.multibody.tree import JacobianWrtVariable

        plant = self._plant
        plant.SetPositionsAndVelocities(self._context, self._state.Eval(context))
        world = plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(self._context, JacobianWrtVariable.kV,
                                              self._frame, self._p_BG, world, world)
        output.SetFromVector(J.T @ self._wrench.Eval(context))


def _add_panda(builder, internal, plant, model, scenario, hand_torque):
    from drake import lcmt_panda_command, lcmt_panda_status
    from pydrake.manipulation import (
        PandaCommandReceiver,
        PandaControlMode,
        PandaStatusSender,
    )
    from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
    from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, MatrixGain

    from vfdrake.systems.drivers.joint_velocity_servo import (
        JointVelocityServo,
        actuated_velocities,
        command_selection,
    )

    n = len(model.joints)  # the arm's; a gripper's fingers are driven apart (held here)
    D, _ = model.arm_state_in_plant(plant)
    status_channel, command_channel = ("PANDA_STATUS", "PANDA_COMMAND")
    subscriber = builder.AddNamedSystem("command_subscriber", LcmSubscriberSystem.Make(
        command_channel, lcmt_panda_command, internal, use_cpp_serializer=True))
    mode = scenario.hardware.arm_driver.control_mode
    receiver = builder.AddNamedSystem("command_receiver", PandaCommandReceiver(
        n, PandaControlMode.kPosition if mode == "position" else PandaControlMode.kVelocity))
    builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_panda_command"))
    servo = builder.AddNamedSystem("servo", JointVelocityServo(plant, scenario.servo,
                                                               joints=model.joints))
    builder.Connect(plant.get_state_output_port(), servo.GetInputPort("estimated_state"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    arm_state = builder.AddNamedSystem("arm_state", MatrixGain(D.T))  # the arm's [q; v]
    builder.Connect(plant.get_state_output_port(), arm_state.get_input_port())
    split = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(arm_state.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), receiver.GetInputPort("position_measured"))
    if mode == "position":  # the servo follows K (q_c - q)
        builder.Connect(_position_loop(builder, receiver.GetOutputPort("position"),
                                       split.get_output_port(0), n),
                        servo.GetInputPort("v_command"))
    else:
        builder.Connect(receiver.GetOutputPort("velocity"), servo.GetInputPort("v_command"))
    sender = builder.AddNamedSystem("status_sender", PandaStatusSender(n))
    for name, port in (("position_measured", 0), ("position_commanded", 0),
                       ("velocity_measured", 1), ("velocity_commanded", 1)):
        builder.Connect(split.get_output_port(port), sender.GetInputPort(name))
    arm_actuation = builder.AddNamedSystem("arm_actuation", MatrixGain(  # each joint's own
        command_selection(actuated_velocities(plant), model.joints).T))
    builder.Connect(servo.GetOutputPort("actuation"), arm_actuation.get_input_port())
    for name in ("torque_commanded", "torque_measured"):
        builder.Connect(arm_actuation.get_output_port(), sender.GetInputPort(name))
    zeros = builder.AddNamedSystem("zeros", ConstantVectorSource(np.zeros(n)))
    builder.Connect(zeros.get_output_port(), sender.GetInputPort("acceleration_commanded"))
    arm_torque = builder.AddNamedSystem("arm_torque_external", MatrixGain(
        model.arm_velocities_in_plant(plant).T))
    builder.Connect(hand_torque, arm_torque.get_input_port())  # J^T F on the arm's joints
    builder.Connect(arm_torque.get_output_port(), sender.GetInputPort("torque_external"))
    publisher = builder.AddNamedSystem("status_publisher", LcmPublisherSystem.Make(
        status_channel, lcmt_panda_status, internal, publish_period=CONTROLLER_PERIOD,
        use_cpp_serializer=True))
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return servo


def _position_loop(builder, position_commanded, position_measured, n):
    """The Panda's position mode played on the velocity servo: the joint velocity command
    PANDA_POSITION_GAIN (q_c - q) (rad/s) from q_c and q (n each, rad)."""
    from pydrake.systems.primitives import MatrixGain, Multiplexer

    both = builder.AddNamedSystem("position_error", Multiplexer([n, n]))
    builder.Connect(position_commanded, both.get_input_port(0))
    builder.Connect(position_measured, both.get_input_port(1))
    gain = builder.AddNamedSystem("position_gain", MatrixGain(
        PANDA_POSITION_GAIN * np.hstack([np.eye(n), -np.eye(n)])))
    builder.Connect(both.get_output_port(), gain.get_input_port())
    return gain.get_output_port()
