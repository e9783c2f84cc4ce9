"""The station's clocks, one source of truth each, cross-checked when it is built.

- The plant's step is ``servo.period`` (the PA10's servo runs at the plant's 1538 Hz): the
  station builds its plant with it, and every block that runs at the plant's step reads
  ``plant.time_step()`` (the joint-torque observer's samples).
- The controller's tick is ``CONTROLLER_PERIOD`` (the paper's 200 Hz): the wrench source's
  output clock (``preprocessing.period`` and ``sensor.update_period`` with the F/T sensor,
  ``robot.observer.output_period`` with the observer) must equal it, so that each tick reads
  one new wrench.
- The F/T sensor samples no faster than the plant changes: ``sensor.sample_period`` is at
  least the plant's step.

``check_clocks`` raises one ValueError naming both fields and their values.
"""

from vfdrake.config import CONTROLLER_PERIOD

_RELATIVE = 1e-9  # two periods agree within this fraction (one computed, one written)


def _agree(a: float, b: float) -> bool:
    return abs(a - b) <= _RELATIVE * max(abs(a), abs(b))


def check_clocks(scenario, plant_step: float,
                 controller_period: float = CONTROLLER_PERIOD) -> None:
    """Raises ValueError if a clock of ``scenario`` disagrees with the plant's step or the
    controller's tick (s), naming both.

    Args:
        scenario: the vfdrake.Scenario being built.
        plant_step: s, the station plant's ``time_step()``.
        controller_period: s, the controller's tick.
    """
    if not _agree(scenario.servo.period, plant_step):
        raise ValueError(f"servo.period ({scenario.servo.period:.6g} s) disagrees with the "
                         f"plant's time_step ({plant_step:.6g} s): the servo runs at the "
                         "plant's step")
    if scenario.robot.wrench_source == "observer":
        _same_tick("robot.observer.output_period", scenario.robot.observer.output_period,
                   controller_period)
        return
    _same_tick("preprocessing.period", scenario.preprocessing.period, controller_period)
    _same_tick("sensor.update_period", scenario.sensor.update_period, controller_period)
    if scenario.sensor.sample_period < plant_step * (1 - _RELATIVE):
        raise ValueError(
            f"sensor.sample_period ({scenario.sensor.sample_period:.6g} s) is shorter than the "
            f"plant's time_step (servo.period, {plant_step:.6g} s): the sensor would sample "
            "one reaction force several times")


def _same_tick(field: str, period: float, controller_period: float) -> None:
    if not _agree(period, controller_period):
        raise ValueError(f"{field} ({period:.6g} s) disagrees with the controller's period "
                         f"({controller_period:.6g} s, CONTROLLER_PERIOD): the wrench source "
                         "updates once per controller tick")
