"""How the controller's kinematic model differs from the simulated arm (issue 15's hypothesis
(b)): the errors a kinematic calibration leaves. All zero by default: the controller's model
is the simulated plant itself."""

import dataclasses

from vfdrake.config.checked import Checked, field_path
from vfdrake.core.checks import require_number, require_vector

MAX_JOINT_OFFSET = 0.02
"""rad (1.15 deg): a bound on an encoder zero error, far above a calibrated arm's."""
MAX_LENGTH_ERROR = 0.01
"""m: a bound on a link's or the tool's length error, far above a calibrated arm's."""


@dataclasses.dataclass
class KinematicModelErrorParams(Checked):
    """The controller's (and the F/T chain's) model of the arm against the simulated one.

    The simulated plant, the hand and the sensor keep the true arm; the controller,
    TcpPose and FTPreprocessor see a second MultibodyPlant built with these errors, and the
    joint positions they read have the offsets added. A trial's metrics are then those of the
    true TCP (what an external tracker measures); the controller's own e and e_V are the
    believed ones.

    Args:
        joint_offsets: rad, added to every measured joint position (an encoder zero error),
            one per controlled joint, each in [-0.02, 0.02]; [] (default): none.
        link_length_errors: m, added to the length of the link before each joint of the
            built-in PA10 (S1, S2, E1, E2, W1, W2: along the joint's offset from its parent),
            each in [-0.01, 0.01]; [] (default): none. PA10 only.
        tool_length_error: m, the model's TCP moved along the flange's z, in [-0.01, 0.01];
            default 0.
    """

    joint_offsets: list[float] = dataclasses.field(default_factory=list)
    link_length_errors: list[float] = dataclasses.field(default_factory=list)
    tool_length_error: float = 0.0

    def check(self, path):
        for name, bound, unit in (("joint_offsets", MAX_JOINT_OFFSET, "rad"),
                                  ("link_length_errors", MAX_LENGTH_ERROR, "m")):
            values = getattr(self, name)
            if not (isinstance(values, list) and not values):
                require_vector(field_path(path, name), values, None, low=-bound, high=bound,
                               unit=unit)
        require_number(field_path(path, "tool_length_error"), self.tool_length_error,
                       -MAX_LENGTH_ERROR, MAX_LENGTH_ERROR, "m")

    @property
    def is_zero(self) -> bool:
        """No error at all: the controller's model is the plant."""
        return (not any(self.joint_offsets) and not any(self.link_length_errors)
                and self.tool_length_error == 0.0)
