"""ExternalWrenchObserver: the TCP wrench from joint torques (momentum observer).

Bounds asserted (deadband off unless stated; K_O = 62.8 1/s, the default):
- at rest, a wrench held on the arm (inputs fixed): the estimate is a first-order lag of time
  constant 1 / K_O, within one output period (5 ms) of publication delay; within 1e-9 of
  the wrench after 0.5 s.
- the 6- and 7-DOF test arms and the PA10 (which has joint damping) on a discrete plant
  (1538 Hz), the JointVelocityServo tracking a 0.3 rad/s, 0.7 Hz sine on every joint, a
  constant wrench at the TCP: within 0.1 N and 0.03 N*m of it from 0.1 s (6.3 / K_O) on
  (measured 0.055 / 0.057 / 0.053 N and 0.017 / 0.014 / 0.008 N*m on the 7-DOF, 6-DOF arms
  and the PA10; the residual lags J^T F as J changes); the quasi-static estimate
  J^+T (-tau_g - tau) on the same runs is off by 3.1-9.3 N.
- NaN and saturated torques set the status and zero the wrench; finite samples recover;
  inputs frozen for two output updates while the arm moves set STALE, a live feed clears
  it; an arm at rest may repeat its state.
- iiwa14 (DRAKE_MODELS), the controller in the loop, a 5 N push along the fixture: with the
  quasi-static estimate the wrench oscillates and the controller latches within 0.1 s; with
  the observer no fault and the TCP follows the push.
"""

import dataclasses
import os

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ExternallyAppliedSpatialForce,
    MultibodyPlant,
)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput, Sine

from vfdrake.config import SERVO_PERIOD, AdmittanceParams, validate
from vfdrake.config.checked import deferred_validation
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.config.robot import RobotParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.status import WrenchStatus
from vfdrake.robots.arm import DRAKE_MODELS_ENV, AddRobot
from vfdrake.robots.pa10 import MakePA10PlantConfig, NominalPositions
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo
from vfdrake.systems.sensing.external_wrench_observer import ExternalWrenchObserver
from vfdrake.testing import MODELS, MakeTestArm, TestArmParams

F_TRUE = np.array([0.3, -0.2, 0.1, 5.0, -3.0, 8.0])  # [tau; f] at C in W, N*m and N
# the test arm's model is continuous: the observer's period is given (the simulated plant's)
AT_SERVO_RATE = ExternalWrenchObserverParams(period=SERVO_PERIOD)
NO_DEADBAND = ExternalWrenchObserverParams(period=SERVO_PERIOD, deadband_force=0.0,
                                           deadband_torque=0.0)


def _push(C, wrench):
    """A source of the constant wrench [tau; f] at C (in W) on C's body."""
    force = ExternallyAppliedSpatialForce()
    force.body_index = C.body().index()
    force.p_BoBq_B = C.GetFixedPoseInBodyFrame().translation()
    force.F_Bq_W = SpatialForce(wrench[:3], wrench[3:])
    return ConstantValueSource(AbstractValue.Make([force]))


class ArmRig:
    """A robot (AddRobot) on the station's discrete plant, driven by the JointVelocityServo,
    a constant wrench at C, the observer on the plant's net actuation; ``v_command`` from
    ``source`` (a system) or from the controller when ``fixture`` is given, fed by the
    observer or by the quasi-static estimate (``quasi_static``)."""

    def __init__(self, robot, wrench, source=None, fixture=None, quasi_static=False,
                 params=NO_DEADBAND):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MakePA10PlantConfig(), builder)
        self.model = AddRobot(plant, robot)
        plant.Finalize()
        plant.SetDefaultPositions(NominalPositions(plant))  # the PA10's (others: home)
        self.plant = plant
        self.servo = builder.AddSystem(JointVelocityServo(plant, joints=self.model.joints))
        builder.Connect(plant.get_state_output_port(), self.servo.GetInputPort("estimated_state"))
        builder.Connect(self.servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
        builder.Connect(builder.AddSystem(_push(self.model.C, wrench)).get_output_port(),
                        plant.get_applied_spatial_force_input_port())
        self.observer = builder.AddSystem(ExternalWrenchObserver(plant, self.model.C, params))
        estimate = self.observer
        if quasi_static:
            estimate = builder.AddSystem(QuasiStaticWrench(self.observer, plant))
        for block in {self.observer, estimate}:
            builder.Connect(plant.get_state_output_port(), block.GetInputPort("robot_state"))
            builder.Connect(plant.get_net_actuation_output_port(),
                            block.GetInputPort("torque_measured"))
        self.wrench_log = LogVectorOutput(estimate.GetOutputPort("wrench"), builder, 0.005)
        self.state_log = LogVectorOutput(plant.get_state_output_port(), builder, 0.005)
        self.torque_log = LogVectorOutput(plant.get_net_actuation_output_port(), builder, 0.005)
        if fixture is not None:
            self.controller = AddCooperativeController(
                builder, plant, self.model.C, fixture, "none", AdmittanceParams(c_V=0.0))
            builder.Connect(estimate.GetOutputPort("wrench"),
                            self.controller.GetInputPort("wrench"))
            builder.Connect(self.observer.GetOutputPort("status"),
                            self.controller.GetInputPort("status"))
            builder.Connect(plant.get_state_output_port(),
                            self.controller.GetInputPort("estimated_state"))
            builder.ExportInput(self.controller.GetInputPort("X_WT"), "X_WT")
            self.fault_log = LogVectorOutput(self.controller.GetOutputPort("fault"), builder,
                                             0.005)
            source = self.controller
        else:
            source = builder.AddSystem(source)
        builder.Connect(source.get_output_port(0), self.servo.GetInputPort("v_command"))
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        plant_context = plant.GetMyContextFromRoot(self.context)
        self.X_WC0 = self.model.C.CalcPoseInWorld(plant_context)
        if fixture is not None:
            self.diagram.GetInputPort("X_WT").FixValue(self.context,
                                                       AbstractValue.Make(self.X_WC0))
        self.servo.SetInitialTorque(self.context, -plant.MakeActuationMatrix().T
                                    @ plant.CalcGravityGeneralizedForces(plant_context))

    def run(self, seconds):
        self.simulator.AdvanceTo(seconds)
        return self

    def log(self, logger):
        log = logger.FindLog(self.context)
        return log.sample_times(), log.data().T

    def tcp_positions(self):
        """The TCP's position (m) at each logged state."""
        context = self.plant.CreateDefaultContext()
        positions = []
        for x in self.log(self.state_log)[1]:
            self.plant.SetPositions(context, x[:self.plant.num_positions()])
            positions.append(self.model.C.CalcPoseInWorld(context).translation())
        return np.array(positions)


class QuasiStaticWrench(LeafSystem):
    """The estimate the observer replaces, for comparison: J^+T (-tau_g - B tau) at 200 Hz,
    through the observer's own mapping (deadbands and damping alike)."""

    def __init__(self, observer, plant):
        super().__init__()
        self._observer, self._plant = observer, plant
        self._context = plant.CreateDefaultContext()
        self._state = self.DeclareVectorInputPort("robot_state", plant.num_multibody_states())
        self._torque = self.DeclareVectorInputPort("torque_measured", plant.num_actuators())
        self._wrench = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclarePeriodicDiscreteUpdateEvent(0.005, 0.0, self._tick)

    def _tick(self, context, discrete_state):
        x = self._state.Eval(context)
        self._plant.SetPositionsAndVelocities(self._context, x)
        tau_ext = -(self._plant.MakeActuationMatrix() @ self._torque.Eval(context)
                    + self._plant.CalcGravityGeneralizedForces(self._context))
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(
            self._observer.CalcWrench(x[:self._plant.num_positions()], tau_ext))


def _sine(n):
    """0.3 rad/s at 0.7 Hz on every joint, phases 0.5 rad apart."""
    return Sine(0.3 * np.ones(n), 2 * np.pi * 0.7 * np.ones(n), 0.5 * np.arange(n), n)


class HeldArm:
    """The observer alone on the 7-DOF test arm, inputs fixed: at rest at q with the torques
    that hold it against gravity and ``wrench`` at C (tau = -tau_g - J^T F). Fixed inputs
    with a velocity are what a frozen feed looks like, so the stale check is off unless
    ``stale_cycles``."""

    def __init__(self, wrench=F_TRUE, params=NO_DEADBAND, stale_cycles=0):
        self.plant, self.C = MakeTestArm(7)
        self.observer = ExternalWrenchObserver(
            self.plant, self.C, dataclasses.replace(params, stale_cycles=stale_cycles))
        self.simulator = Simulator(self.observer)
        self.context = self.simulator.get_mutable_context()
        plant_context = self.plant.CreateDefaultContext()
        self.q = self.plant.GetDefaultPositions() + 0.4
        self.plant.SetPositions(plant_context, self.q)
        world = self.plant.world_frame()
        J = self.plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self.C, np.zeros(3), world, world)
        self.holding = -self.plant.CalcGravityGeneralizedForces(plant_context) - J.T @ wrench
        self.set(np.concatenate([self.q, np.zeros(7)]), self.holding)

    def set(self, state, torque):
        self.observer.GetInputPort("robot_state").FixValue(self.context, state)
        self.observer.GetInputPort("torque_measured").FixValue(self.context, torque)

    def run_to(self, t):
        self.simulator.AdvanceTo(t)
        return self

    def output(self, name):
        return self.observer.GetOutputPort(name).Eval(self.context)


def test_ports_and_sizes():
    plant, C = MakeTestArm(7)
    observer = ExternalWrenchObserver(plant, C, AT_SERVO_RATE)
    assert observer.GetInputPort("robot_state").size() == 14
    assert observer.GetInputPort("torque_measured").size() == 7
    assert observer.GetOutputPort("wrench").size() == 6
    assert observer.GetOutputPort("status").size() == 1


@pytest.mark.parametrize("field, value, message", [
    ("gain", 0.0, r"gain: expected a number in \[0.1, 1 / period = 1538\] 1/s"),
    ("gain", 2000.0, r"gain: expected a number in \[0.1, 1 / period"),
    ("output_period", 1e-4, r"output_period: expected a period in \[period = 0.00065"),
    ("deadband_force", -1.0, r"deadband_force: expected a number in \[0, 100\] N"),
    ("saturation_fraction", float("nan"), r"saturation_fraction: expected a number in"),
])
def test_bad_params_name_the_field(field, value, message):
    with pytest.raises(ValueError, match=f"ExternalWrenchObserverParams.{message}"):
        ExternalWrenchObserverParams(period=SERVO_PERIOD, **{field: value})
    params = ExternalWrenchObserverParams(period=SERVO_PERIOD)
    with pytest.raises(ValueError, match=f"ExternalWrenchObserverParams.{message}"):
        setattr(params, field, value)  # an assignment validates
    with deferred_validation():
        setattr(params, field, value)  # changed unchecked: the block checks again
    plant, C = MakeTestArm(6)
    with pytest.raises(ValueError, match=f"ExternalWrenchObserver.params.{message}"):
        ExternalWrenchObserver(plant, C, params)


def test_the_period_is_the_model_plants_step():
    plant = MultibodyPlant(0.001)
    Parser(plant).AddModels(str(MODELS / "test_arm6.urdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    C = plant.GetFrameByName("link6")
    observer = ExternalWrenchObserver(plant, C)  # period 0: the plant's step
    assert observer.sample_period == 0.001
    with pytest.raises(ValueError, match=r"^ExternalWrenchObserver.params.period \(0.002 s\) "
                                         r"disagrees with the model plant's time_step \(0.001 "
                                         r"s\)"):
        ExternalWrenchObserver(plant, C, ExternalWrenchObserverParams(period=0.002))
    with pytest.raises(ValueError, match=r"ExternalWrenchObserver.params.gain: expected a "
                                         r"number in \[0.1, 1 / period = 1000\]"):
        ExternalWrenchObserver(plant, C, ExternalWrenchObserverParams(gain=2000.0))
    continuous, C = MakeTestArm(6)
    with pytest.raises(ValueError, match=r"params.period: expected a period in s for a "
                                         r"continuous model plant"):
        ExternalWrenchObserver(continuous, C)


def test_rejects_a_plant_that_is_not_finalized_and_a_foreign_frame():
    plant, _ = MakeTestArm(6)
    _, other_C = MakeTestArm(7)
    with pytest.raises(ValueError, match="tcp_frame: expected a Frame of `plant`"):
        ExternalWrenchObserver(plant, other_C)
    with pytest.raises(ValueError, match="plant: expected a finalized MultibodyPlant"):
        ExternalWrenchObserver(object(), other_C)


def test_the_estimate_is_a_first_order_lag_of_time_constant_one_over_the_gain():
    arm = HeldArm()
    gain, h, publish = NO_DEADBAND.gain, NO_DEADBAND.period, NO_DEADBAND.output_period
    assert np.all(arm.run_to(0.0).output("wrench") == 0.0)
    for t in (0.02, 0.05, 0.08):  # 1.3, 3.1 and 5.0 time constants
        fraction = arm.run_to(t).output("wrench") / F_TRUE
        low = 1 - np.exp(-gain * (t - publish - 2 * h))  # published up to a period late
        high = 1 - np.exp(-gain * t)
        assert np.all((low <= fraction) & (fraction <= high)), (t, fraction, low, high)
    assert np.abs(arm.run_to(0.5).output("wrench") - F_TRUE).max() < 1e-9
    assert arm.output("status")[0] == WrenchStatus.OK


def test_default_deadband_zeroes_a_held_arm_and_shrinks_a_push():
    assert np.all(HeldArm(np.zeros(6), AT_SERVO_RATE).run_to(0.3)
                  .output("wrench") == 0.0)
    push = np.array([0.0, 0.0, 0.0, 0.0, 5.0, 0.0])
    wrench = HeldArm(push, AT_SERVO_RATE).run_to(0.3).output("wrench")
    np.testing.assert_allclose(wrench, [0, 0, 0, 0, 4.7, 0], atol=1e-9)  # 5 N - 0.3 N


def test_non_finite_and_saturated_torques_set_the_status_and_zero_the_wrench():
    arm = HeldArm().run_to(0.2)
    torque = arm.holding.copy()
    torque[3] = np.nan
    arm.set(np.concatenate([arm.q, np.zeros(7)]), torque)
    arm.run_to(0.21)
    assert arm.output("status")[0] == WrenchStatus.NON_FINITE
    assert np.all(arm.output("wrench") == 0.0)
    arm.set(np.concatenate([arm.q, np.zeros(7)]), arm.holding)
    arm.run_to(0.22)
    assert arm.output("status")[0] == WrenchStatus.OK
    assert np.abs(arm.output("wrench") - F_TRUE).max() < 0.05  # the residual was kept
    torque = arm.holding.copy()
    torque[0] = arm.plant.GetEffortUpperLimits()[0]
    arm.set(np.concatenate([arm.q, np.zeros(7)]), torque)
    arm.run_to(0.23)
    assert arm.output("status")[0] == WrenchStatus.SATURATED
    assert np.all(arm.output("wrench") == 0.0)
    state = np.concatenate([arm.q, np.zeros(7)])
    state[9] = np.inf
    arm.set(state, arm.holding)
    arm.run_to(0.24)
    assert arm.output("status")[0] == WrenchStatus.NON_FINITE


def test_inputs_frozen_for_stale_cycles_output_updates_while_moving_are_stale():
    """Default stale_cycles = 2. An arm at rest (v = 0) may repeat its state: OK. A state
    that reports motion but never changes is a frozen feed: the publication at 0.100 s sees
    the first such samples, those at 0.105 and 0.110 s none new, and the second of them
    reports STALE; new inputs make it OK at the next update."""
    arm = HeldArm(stale_cycles=ExternalWrenchObserverParams().stale_cycles)
    assert arm.run_to(0.0951).output("status")[0] == WrenchStatus.OK  # at rest, repeating
    moving = np.concatenate([arm.q, np.full(7, 0.1)])  # 0.1 rad/s on every joint
    arm.set(moving, arm.holding)
    assert arm.run_to(0.1051).output("status")[0] == WrenchStatus.OK
    assert arm.run_to(0.1101).output("status")[0] == WrenchStatus.STALE
    assert np.all(arm.output("wrench") == 0.0)
    arm.run_to(0.2)
    assert arm.output("status")[0] == WrenchStatus.STALE
    arm.set(moving + 1e-9, arm.holding)  # a live feed again
    assert arm.run_to(0.2051).output("status")[0] == WrenchStatus.OK
    assert arm.run_to(0.2151).output("status")[0] == WrenchStatus.STALE  # frozen again


ARMS = {6: TestArmParams(6, wrench_source="observer"),
        7: TestArmParams(7, wrench_source="observer"),
        "pa10": RobotParams(wrench_source="observer")}  # the PA10 has joint damping


@pytest.mark.parametrize("arm", ARMS)
def test_a_wrench_on_the_moving_arm_is_recovered_and_the_quasi_static_estimate_is_not(arm):
    rig = ArmRig(ARMS[arm], F_TRUE, source=_sine(len(ARMS[arm].home_positions) or 6))
    dof = rig.plant.num_positions()
    rig.run(1.2)
    t, wrench = rig.log(rig.wrench_log)
    settled = t >= 0.1
    error = np.abs(wrench[settled] - F_TRUE).max(axis=0)
    assert error[:3].max() < 0.03 and error[3:].max() < 0.1, error
    assert np.abs(wrench[t < 0.003]).max() == 0.0  # nothing before the first sample
    # The quasi-static estimate on the same samples: the arm's inertial torques read as a push.
    _, states = rig.log(rig.state_log)
    _, torques = rig.log(rig.torque_log)
    context = rig.plant.CreateDefaultContext()
    quasi_static = []
    for x, tau in zip(states[settled], torques[settled]):
        rig.plant.SetPositionsAndVelocities(context, x)
        tau_ext = -(tau + rig.plant.CalcGravityGeneralizedForces(context))
        quasi_static.append(rig.observer.CalcWrench(x[:dof], tau_ext))
    assert np.abs(np.array(quasi_static) - F_TRUE)[:, 3:].max() > 1.0


needs_drake_models = pytest.mark.skipif(
    not os.environ.get(DRAKE_MODELS_ENV),
    reason=f"{DRAKE_MODELS_ENV} is not set: these tests load iiwa14 from a local checkout of "
           "https://github.com/RobotLocomotion/models (the tests never download)")

IIWA14 = dict(model="package://drake_models/iiwa_description/urdf/iiwa14_no_collision.urdf",
              flange_frame="iiwa_link_ee_kuka", home_positions=[0, 0.5, 0, -1.5, 0, 1.1, 0],
              wrench_source="observer")


@needs_drake_models
def test_iiwa_in_the_admittance_loop_the_quasi_static_estimate_latches_the_observer_does_not():
    push = np.array([0.0, 0.0, 0.0, 0.0, 5.0, 0.0])  # 5 N along the fixture (world y)
    fixture = VirtualFixture(linear=[[0.0, 1.0, 0.0]])
    quasi_static = ArmRig(RobotParams(**IIWA14), push, fixture=fixture, quasi_static=True,
                          params=ExternalWrenchObserverParams()).run(0.1)
    t, fault = quasi_static.log(quasi_static.fault_log)
    assert fault[-1, 0] != 0, "the quasi-static estimate should have latched a fault"
    _, wrench = quasi_static.log(quasi_static.wrench_log)
    assert np.abs(wrench[:, 4]).max() > 4 * 5.0  # it oscillates far beyond the 5 N push
    observer = ArmRig(RobotParams(**IIWA14), push, fixture=fixture,
                      params=ExternalWrenchObserverParams()).run(1.0)
    assert np.all(observer.log(observer.fault_log)[1] == 0)
    moved = observer.tcp_positions()[-1] - observer.X_WC0.translation()
    assert 0.012 < moved[1] < 0.024, moved  # A (5 - 0.3) N = 23.5 mm/s, after the filter
    assert np.abs(moved[[0, 2]]).max() < 1e-3  # and along the fixture only


def test_params_are_checked_by_validate_after_a_change():
    params = ExternalWrenchObserverParams()
    params.period = 0.5
    with pytest.raises(ValueError, match=r"observer.output_period: expected a period in "
                                         r"\[period = 0.5"):
        validate(params, "observer")


PANDA = dict(model="package://drake_models/franka_description/urdf/panda_arm_hand.urdf",
             flange_frame="panda_link8", joints=[f"panda_joint{i}" for i in range(1, 8)],
             home_positions=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
             wrench_source="observer")


@needs_drake_models
def test_panda_with_its_fingers_on_the_plant_the_wrench_is_recovered():
    """The observer works on the whole plant (9 joints: the arm's 7 and the two fingers the
    servo holds); the arm tracks the sine; the same bounds as the test arms."""
    rig = ArmRig(RobotParams(**PANDA), F_TRUE, source=_sine(7)).run(1.2)
    assert rig.plant.num_velocities() == 9
    t, wrench = rig.log(rig.wrench_log)
    error = np.abs(wrench[t >= 0.1] - F_TRUE).max(axis=0)
    assert error[:3].max() < 0.03 and error[3:].max() < 0.1, error
