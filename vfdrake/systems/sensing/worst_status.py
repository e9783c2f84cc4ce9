"""``WorstStatus``: several WrenchStatus signals as one, the most severe."""

from pydrake.systems.framework import BasicVector, LeafSystem

from vfdrake.core.status import worst_status


class WorstStatus(LeafSystem):
    """The most severe of ``num_inputs`` WrenchStatus codes (``vfdrake.core.status.SEVERITY``;
    a code that is no WrenchStatus passes through as the most severe): e.g. a Net F/T
    receiver's status (the sensor's fault word, lost records) beside FTPreprocessor's.

    A direct feedthrough without state: the output is as fresh as its inputs.

    .. pydrake_system::

        name: WorstStatus
        input_ports:
        - status_0
        - ...
        output_ports:
        - status

    Ports:
        status_i (1): a WrenchStatus code as a float, i in [0, num_inputs).
        status (1): the most severe of them.
    """

    def __init__(self, num_inputs: int = 2):
        super().__init__()
        if not (isinstance(num_inputs, int) and num_inputs >= 1):
            raise ValueError(f"WorstStatus.num_inputs: expected an integer >= 1, "
                             f"got {num_inputs!r}")
        self._inputs = [self.DeclareVectorInputPort(f"status_{i}", 1)
                        for i in range(num_inputs)]
        self.DeclareVectorOutputPort("status", BasicVector(1), self._calc)

    def _calc(self, context, output):
        output.SetAtIndex(0, worst_status(port.Eval(context)[0] for port in self._inputs))
