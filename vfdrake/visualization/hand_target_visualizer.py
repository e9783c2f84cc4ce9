"""HandTargetVisualizer: where the user's hand target is, in Meshcat (an interactive session)."""

from pydrake.common.value import Value
from pydrake.geometry import Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform
from pydrake.systems.framework import EventStatus, LeafSystem

from vfdrake.config.checked import validate
from vfdrake.config.visualization import VisualizationParams
from vfdrake.visualization.drawing import ROOT, add_triad

HAND_PATH = f"{ROOT}/hand_target"
HAND_RGBA = Rgba(1.0, 0.3, 0.8, 0.45)
HAND_RADIUS = 0.025
"""m: the sphere drawn at the hand target (about a grasping hand's size, around the handle)."""


class HandTargetVisualizer(LeafSystem):
    """Draws the hand target H (a translucent sphere and a small triad) at
    ``params.publish_period`` (30 Hz), every pose stamped with the context time so that a
    Meshcat recording captures it. The hand's spring pulls the handle toward it: the
    distance between this marker and the handle is the push.

    .. pydrake_system::

        name: HandTargetVisualizer
        input_ports:
        - X_WH

    Input ports:
        X_WH: abstract RigidTransform, the hand target's pose in W (m).

    Args:
        meshcat: the Meshcat to draw in.
        params: VisualizationParams (its publish_period and triad_length; defaults if None).
    """

    def __init__(self, meshcat: Meshcat, params: VisualizationParams | None = None):
        super().__init__()
        self._meshcat = meshcat
        self._params = validate(params or VisualizationParams())
        self._X_WH = self.DeclareAbstractInputPort("X_WH", Value(RigidTransform()))
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(self._params.publish_period, 0.0, self._draw)

    def _initialize(self, context):
        self._meshcat.Delete(HAND_PATH)
        self._meshcat.SetObject(f"{HAND_PATH}/sphere", Sphere(HAND_RADIUS), HAND_RGBA)
        add_triad(self._meshcat, f"{HAND_PATH}/triad", 0.5 * self._params.triad_length,
                  opacity=0.7)
        return self._draw(context)

    def _draw(self, context):
        self._meshcat.SetTransform(HAND_PATH, self._X_WH.Eval(context), context.get_time())
        return EventStatus.Succeeded()
