"""MakeHardwareStation(scenario): the hardware twin of the simulation station, from the same
scenario.

The controller and the F/T preprocessing are the same blocks as in simulation
(``vfdrake.sim.station``), on the controller's model of the scenario's ``robot:``; in place of
the plant, the simulated sensor and the surgeon, they are connected to the arm's LCM driver
(an ArmInterface: ``hardware.arm_driver``) and to the real sensor (the Net F/T over UDP or an
``lcmt_force_torque`` channel: ``hardware.ft``), or, with ``robot.wrench_source: observer``,
to the arm's own external-torque estimate through the Jacobian.
"""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.lcm import LcmInterfaceSystem
from pydrake.systems.primitives import (
    AffineSystem,
    ConstantValueSource,
    ConstantVectorSource,
    MatrixGain,
)

from vfdrake.config import CONTROLLER_PERIOD, validate
from vfdrake.config.hardware import HardwareParams
from vfdrake.hardware.netft_receiver import NetFTReceiver
from vfdrake.hardware.wrench_receiver import IDENTITY_CALIBRATION
from vfdrake.robots.arm import AddRobot
from vfdrake.robots.pa10 import MakePA10PlantConfig
from vfdrake.sim.scenario import Scenario
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.drivers.arm_interface import COMMAND_OFFSET, ArmInterface
from vfdrake.systems.drivers.iiwa_lcm import IiwaLcmInterface
from vfdrake.systems.drivers.panda_lcm import PandaLcmInterface
from vfdrake.systems.sensing.external_torque_wrench import ExternalTorqueWrench
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessor
from vfdrake.systems.sensing.worst_status import WorstStatus

ARM_INTERFACES: dict[str, type[ArmInterface]] = {
    IiwaLcmInterface.name: IiwaLcmInterface, PandaLcmInterface.name: PandaLcmInterface}
"""``hardware.arm_driver.kind`` -> its ArmInterface; a third arm registers its own here."""

FT_CHAIN_OFFSET = 3 * COMMAND_OFFSET
"""s into each controller tick: the wrench source's update (the F/T receiver's, then the
preprocessing's COMMAND_OFFSET later; or the torque wrench's), after the command is on the
wire (2 COMMAND_OFFSET): off the tick's path to the command, and the wrench the controller
takes at the next tick is then this tick's newest record, not the tick before's."""
TICK_SETTLED_OFFSET = FT_CHAIN_OFFSET + 2 * COMMAND_OFFSET
"""s into each controller tick by which every event of the tick has run (RealtimeLoop's
``settle_lag``)."""

HARDWARE_OUTPUTS = ("robot_state", "e", "e_V", "V_WC_command", "V_WC_limited", "v_command",
                    "wrench", "status", "fault")
"""The hardware station's vector outputs, all worth logging (as the simulated station's)."""


def MakeLcmBuses(hardware: HardwareParams) -> dict[str, DrakeLcm]:
    """One DrakeLcm per bus of ``hardware.lcm_buses``, on its explicit URL."""
    validate(hardware, "hardware")
    return {name: DrakeLcm(bus.lcm_url) for name, bus in hardware.lcm_buses.items()}


def MakeArmInterface(scenario: Scenario, num_joints: int) -> ArmInterface:
    """The ArmInterface of ``scenario.hardware.arm_driver`` for an arm of ``num_joints``;
    ValueError naming ``hardware.arm_driver.kind`` when the arm has no driver."""
    hardware = scenario.hardware
    hardware.require_arm_driver()
    driver = hardware.arm_driver
    status, command = driver.channels()
    return ARM_INTERFACES[driver.kind](num_joints, status, command, driver.control_mode,
                                       driver.max_position_step)


@dataclasses.dataclass
class _WrenchSource:
    """The wrench source's two output ports: ``wrench`` (6) and ``status`` (1)."""

    wrench: OutputPort
    status: OutputPort


class HardwareStation(Diagram):
    """The hands-on station of a Scenario on a real arm and sensor, over LCM and UDP.

    Output ports (as SimulationStation's; Drake order, SI units, in W):

    - ``robot_state`` (2n): the arm's measured [q (rad); v (rad/s)] from its status.
    - ``e`` (6), ``e_V`` (6), ``V_WC_command`` (6), ``V_WC_limited`` (6), ``v_command``
      (n), ``fault`` (1): the controller's (see AddCooperativeController).
    - ``wrench`` (6), ``status`` (1): the F/T chain's [tau; f] at C in W (N*m, N) and its
      WrenchStatus (the worst of the receiver's and the preprocessing's).
    - ``ft_records`` (5): the F/T receiver's [received, lost, out of order, invalid, age
      (s)] (zeros with the observer).
    - ``X_WT``, ``X_WC`` (abstract RigidTransform): the target and the controller's TCP pose.

    Input ports:

    - ``hold`` (1): > 0.5 holds the arm (position = measured, or zero velocity): the
      session starts held until armed, and holds on any fault or exit.
    - ``rearm`` (1): the controller's re-arm (a rising edge above 0.5).

    Attributes: ``scenario``, ``plant`` (the controller's model, finalized), ``model``
    (RobotModel), ``arm`` (the ArmInterface), ``arm_ports`` (ArmPorts), ``lcm`` (bus name
    -> DrakeLcm), ``ft_receiver`` (the NetFTReceiver / LcmForceTorqueReceiver, or None with
    the observer), ``tool`` (the ToolParams whose weight the F/T chain takes off:
    ``hardware.ft.tool``, else the model's; None with the observer), ``controller`` (the
    CooperativeController).

    Args:
        scenario: the Scenario (its ``hardware:`` names the driver, buses and sensor).
        lcm: bus name -> DrakeLcmInterface (e.g. two ends of one ``memq://`` in a test); None
            makes them from ``hardware.lcm_buses`` (``MakeLcmBuses``).
    """

    def __init__(self, scenario: Scenario, lcm: dict | None = None):
        super().__init__()
        if not isinstance(scenario, Scenario):
            raise TypeError(
                f"scenario: expected a vfdrake.Scenario, got {type(scenario).__name__}")
        validate(scenario, "")
        self.scenario = scenario
        hardware = scenario.hardware
        hardware.require_arm_driver()
        self.lcm = MakeLcmBuses(hardware) if lcm is None else lcm
        self.plant, self.model = self._controller_model()
        self.arm = MakeArmInterface(scenario, len(self.model.joints))
        builder = DiagramBuilder()
        for name, bus in self.lcm.items():
            builder.AddNamedSystem(f"lcm_{name}", LcmInterfaceSystem(bus))
        self.arm_ports = ports = self.arm.AddToBuilder(
            builder, self.lcm[hardware.arm_driver.lcm_bus])
        self._D_arm, self._x0_arm = self.model.arm_state_in_plant(self.plant)
        plant_state = self._add_plant_state(builder, ports.robot_state)
        wrench_source, records = self._add_wrench_source(builder, ports, plant_state)
        target = builder.AddNamedSystem("target", ConstantValueSource(
            AbstractValue.Make(RigidTransform(scenario.X_WT.GetDeterministicValue()))))
        self.controller = controller = AddCooperativeController(
            builder, self.plant, self.model.C, scenario.fixture.to_fixture(),
            scenario.compensation, scenario.controller, period=CONTROLLER_PERIOD,
            joints=self.model.joints)
        builder.Connect(wrench_source.wrench, controller.GetInputPort("wrench"))
        builder.Connect(wrench_source.status, controller.GetInputPort("status"))
        builder.Connect(target.get_output_port(), controller.GetInputPort("X_WT"))
        builder.Connect(plant_state, controller.GetInputPort("estimated_state"))
        builder.Connect(controller.GetOutputPort("v_command"), ports.v_command)

        builder.ExportOutput(ports.robot_state, "robot_state")
        for name in ("e", "e_V", "V_WC_command", "V_WC_limited", "v_command", "fault",
                     "X_WC"):
            builder.ExportOutput(controller.GetOutputPort(name), name)
        builder.ExportOutput(wrench_source.wrench, "wrench")
        builder.ExportOutput(wrench_source.status, "status")
        builder.ExportOutput(records, "ft_records")
        builder.ExportOutput(target.get_output_port(), "X_WT")
        builder.ExportInput(ports.hold, "hold")
        builder.ExportInput(controller.GetInputPort("rearm"), "rearm")
        builder.BuildInto(self)

    def Prime(self, context) -> None:
        """Computes the controller's next tick ahead of time on this station's ``context``
        (CooperativeController.Prime): nothing in the context changes, nothing is sent or
        logged; the tick that follows finds the controller's code and data in the CPU's
        caches (RealtimeLoop, ``hardware.realtime.prime_lead``)."""
        self.controller.Prime(self.GetSubsystemContext(self.controller, context))

    def _controller_model(self):
        """(plant, RobotModel): the controller's model of the scenario's arm (nominal: a
        real arm has no simulated twin to differ from), its tool welded; joints that are
        not controlled (a gripper's fingers) stay at their default positions (see
        ``_add_plant_state``)."""
        scenario = self.scenario
        plant = MultibodyPlant(MakePA10PlantConfig().time_step)
        model = AddRobot(plant, scenario.robot, scenario.X_EC())
        plant.Finalize()
        return plant, model

    def _add_plant_state(self, builder, arm_state: OutputPort) -> OutputPort:
        """The controller's model state [q; v] (nq + nv) from the arm's measured one (2n):
        ``arm_state`` itself when the arm's joints are the whole model, else an
        AffineSystem ("plant_state") that puts the other joints (a gripper's fingers,
        which the arm's driver does not report: a gripper is driven apart) at their
        default positions and at rest."""
        D, x0 = self._D_arm, self._x0_arm
        if D.shape[0] == D.shape[1] and np.array_equal(D, np.eye(D.shape[0])):
            return arm_state
        n = D.shape[1]
        embed = builder.AddNamedSystem("plant_state", AffineSystem(
            np.zeros((0, 0)), np.zeros((0, n)), np.zeros(0), np.zeros((D.shape[0], 0)), D,
            x0, 0.0))
        builder.Connect(arm_state, embed.get_input_port())
        return embed.get_output_port()

    def _add_wrench_source(self, builder, ports, plant_state):
        """(the system with ``wrench`` and ``status`` outputs, the ``ft_records`` port)."""
        scenario = self.scenario
        if scenario.robot.wrench_source == "observer":
            return self._add_torque_wrench(builder, ports, plant_state)
        self.tool = scenario.hardware.ft.tool or self.model.tool_params(self.plant)
        self.ft_receiver = receiver = builder.AddNamedSystem("ft_receiver",
                                                             self._make_ft_receiver())
        preprocessing = scenario.preprocessing
        if scenario.hardware.ft.keep_sensor_bias:
            preprocessing = dataclasses.replace(preprocessing, bias_time=0.0)
        preprocessor = builder.AddNamedSystem("ft_preprocessor", FTPreprocessor(
            self.plant, self.model.S, self.model.C, preprocessing,
            tool=self.tool, calibration=IDENTITY_CALIBRATION,
            offset=FT_CHAIN_OFFSET + COMMAND_OFFSET))  # the receiver's record of this tick
        builder.Connect(receiver.GetOutputPort("ft_samples"),
                        preprocessor.GetInputPort("ft_samples"))
        builder.Connect(plant_state, preprocessor.GetInputPort("robot_state"))
        worst = builder.AddNamedSystem("wrench_status", WorstStatus(num_inputs=2))
        builder.Connect(receiver.GetOutputPort("status"), worst.GetInputPort("status_0"))
        builder.Connect(preprocessor.GetOutputPort("status"), worst.GetInputPort("status_1"))
        return _WrenchSource(preprocessor.GetOutputPort("wrench"),
                             worst.GetOutputPort("status")), receiver.GetOutputPort("records")

    def _make_ft_receiver(self):
        ft = self.scenario.hardware.ft
        if ft.kind == "netft":
            return NetFTReceiver(ft.netft, offset=FT_CHAIN_OFFSET)
        from vfdrake.hardware.lcm_force_torque import LcmForceTorqueReceiver

        return LcmForceTorqueReceiver(self.lcm[ft.lcm_bus], ft.netft, ft.lcm_channel,
                                      offset=FT_CHAIN_OFFSET)

    def _add_torque_wrench(self, builder, ports, plant_state):
        """The observer's hardware twin: the arm's own external-torque estimate through
        J_WC (ExternalTorqueWrench; zero on the joints the driver does not report);
        ``ft_records`` are zeros."""
        if ports.torque_external is None:
            raise ValueError(f"robot.wrench_source: expected 'ft_sensor' for the "
                             f"{self.arm.name}, whose driver reports no external torque, "
                             f"got 'observer'")
        self.ft_receiver = self.tool = None
        source = builder.AddNamedSystem("torque_wrench", ExternalTorqueWrench(
            self.plant, self.model.C, self.scenario.robot.observer, CONTROLLER_PERIOD,
            FT_CHAIN_OFFSET))
        builder.Connect(plant_state, source.GetInputPort("robot_state"))
        torque = ports.torque_external
        nv, n = self.plant.num_velocities(), len(self.model.joints)
        if nv != n:
            gain = builder.AddNamedSystem("plant_torque_external", MatrixGain(
                self.model.arm_velocities_in_plant(self.plant)))
            builder.Connect(torque, gain.get_input_port())
            torque = gain.get_output_port()
        builder.Connect(torque, source.GetInputPort("torque_external"))
        records = builder.AddNamedSystem("no_ft_records", ConstantVectorSource(np.zeros(5)))
        return (_WrenchSource(source.GetOutputPort("wrench"), source.GetOutputPort("status")),
                records.get_output_port())

    def X_WC(self, q: np.ndarray) -> RigidTransform:
        """The TCP pose in W at the arm's joint positions q (n, rad; the controller's
        model, any other joint at its default)."""
        context = self.plant.CreateDefaultContext()
        n = len(self.model.joints)
        state = self._D_arm @ np.concatenate([q, np.zeros(n)]) + self._x0_arm
        self.plant.SetPositions(context, state[:self.plant.num_positions()])
        return self.model.C.CalcPoseInWorld(context)


def MakeHardwareStation(scenario: Scenario, lcm: dict | None = None) -> HardwareStation:
    """Returns the HardwareStation Diagram of ``scenario`` (see HardwareStation).

    Args:
        scenario: the Scenario (its ``hardware:`` names the driver, buses and sensor).
        lcm: bus name -> DrakeLcmInterface; None makes them from ``hardware.lcm_buses``.
    """
    return HardwareStation(scenario, lcm)
