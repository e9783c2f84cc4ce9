"""Sensor faults on a schedule: what ``FTSensor(faults=...)`` and a scenario's ``faults:`` inject,
so that a fault can be rehearsed in a test, a run or a replay.

Example (a scenario's YAML)::

    faults:
    - {kind: saturation, start: 1.2, duration: 0.01}
    - {kind: spike, start: 2.0, duration: 0.005, wrench: [0, 0, 0, 0, 80.0, 0]}
"""

import dataclasses

from vfdrake.config.checked import Checked, field_path
from vfdrake.config.limits import MAX_DURATION
from vfdrake.core.checks import require_choice, require_number, require_vector

SENSOR_FAULT_KINDS = ("nan", "saturation", "freeze", "spike")

MAX_SPIKE = 1e4
"""N*m or N: the largest spike component (far past the mini45's range: it saturates)."""


@dataclasses.dataclass
class SensorFaultParams(Checked):
    """One fault of the simulated F/T sensor (``vfdrake.systems.FTSensor``), acting on every
    sample whose time (sample number x sample_period, s) lies in ``[start, start + duration)``.

    Kinds:
        nan: the sample is non-finite: counted as such, its voltages NaN and left out of the
            sum (as when the plant's reaction force is NaN).
        saturation: the sample is at the ADC's rail (each gauge at the end of its range on
            its own side) and counted saturated.
        freeze: no sample is taken: the sample counter and the outputs stop, so the
            preprocessor reports STALE after its ``stale_cycles`` ticks without samples.
            The noise sequence resumes where it stopped.
        spike: ``wrench`` is added to the measured wrench before the ADC (so a large one
            also saturates).

    Where faults overlap, freeze wins over nan, nan over saturation; spikes add up.

    Args:
        kind: one of "nan", "saturation", "freeze", "spike".
        start: when the fault begins, s, in [0, 3600].
        duration: how long it lasts, s, in (0, 3600] (shorter than a sample period may hit
            none).
        wrench: [tau; f] (N*m, N) at S, expressed in S, added to the measured (tool on
            sensor) wrench during a spike, each component within +-1e4; used by "spike"
            only.
    """

    kind: str = "nan"
    start: float = 0.0
    duration: float = 0.01
    wrench: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 6)

    def check(self, path):
        require_choice(field_path(path, "kind"), self.kind, SENSOR_FAULT_KINDS)
        require_number(field_path(path, "start"), self.start, 0.0, MAX_DURATION, "s")
        require_number(field_path(path, "duration"), self.duration, 0.0, MAX_DURATION, "s",
                       open_low=True)
        require_vector(field_path(path, "wrench"), self.wrench, 6, low=-MAX_SPIKE,
                       high=MAX_SPIKE, unit="N*m, N")
