"""FixtureVisualizer: the virtual fixture, frames, trail, wrench and deviation in Meshcat.

What a surgeon-engineer wants to see: where the fixture is, where the tool is, which way they
pushed and how the robot corrected.

Scene layout (Meshcat paths, all under ``drawing.ROOT`` = ``/vfdrake``)::

    fixture/linear     a line (1 linear unit) or a plane (2 units) through the target origin
    fixture/angular_i  axis i of an angular unit through the target origin, with an arc
    target, tcp        triads of T and C (x red, y green, z blue)
    trail              the TCP's path (a polyline, redrawn at each publish)
    force, force_preferred, torque, torque_preferred
                       arrows at C of the measured hand wrench and of its preferred part P_U*w
    deviation/{ok,warn,bad}
                       a sphere at C coloured by the size of the deviation error e_V

Conventions: D is 6 x (p+k) in W, Drake order (rows 0-2 angular, rows 3-5 linear); wrenches are
``[tau; f]`` in W; SI units (arrow lengths are set by the scales in ``VisualizationParams``).
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import EventStatus, LeafSystem

from vfdrake.config.checked import validate
from vfdrake.config.visualization import VisualizationParams
from vfdrake.core.fixtures import VirtualFixture, deviation_error, projection_matrices
from vfdrake.visualization.drawing import (
    ARROW_RGBA,
    ROOT,
    TRAIL_RGBA,
    add_arrow,
    add_deviation_marker,
    add_fixture,
    add_triad,
    set_arrow,
    set_deviation,
    set_fixture,
)
from vfdrake.visualization.geometry import deviation_level, split_directions


class FixtureVisualizer(LeafSystem):
    """Draws a virtual-fixture run in Meshcat at ``params.publish_period`` (30 Hz).

    .. pydrake_system::

        name: FixtureVisualizer
        input_ports:
        - X_WT
        - robot_state
        - wrench (optional)

    Input ports:
        X_WT: abstract RigidTransform, the target pose T in W (m).
        robot_state: [q; v] of ``plant`` (num_multibody_states, rad or m, rad/s or m/s).
        wrench: 6, [tau; f] the hand applies at C, in W (N*m, N). Optional: when not
            connected (or not finite) the wrench arrows are hidden.

    No output ports. Each publish (periodic, forced, and at initialization) poses, in
    ``meshcat``, the fixture's line / plane / angular axes at T, the T and C triads, the wrench
    arrows at C (measured, and its preferred part P_U * wrench), the deviation marker at C
    coloured by |e_V| (green within tolerance, amber within 5x, red beyond) and redraws the
    TCP trail.
    Every transform and property carries the context time, so a Meshcat recording
    (``vfdrake.visualization.replay.start_replay_recording``) captures the run; the scene
    objects (see the module docstring) are (re)created at initialization, which also clears
    the trail.

    The trail is kept in this system (like MeshcatVisualizer's own bookkeeping), not in the
    context: it is a drawing, not part of the simulated state.

    Args:
        meshcat: the pydrake.geometry.Meshcat to draw in.
        plant: the finalized MultibodyPlant whose state is ``robot_state``.
        frame_C: the TCP frame C of ``plant``.
        fixture: the ``vfdrake.VirtualFixture`` of the run.
        params: ``vfdrake.config.visualization.VisualizationParams`` (defaults if None);
            validated here, so a config changed after its construction is caught.
    """

    def __init__(self, meshcat: Meshcat, plant: MultibodyPlant, frame_C: Frame,
                 fixture: VirtualFixture, params: VisualizationParams | None = None):
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("FixtureVisualizer: plant must be finalized")
        if not callable(getattr(fixture, "direction_matrix", None)):
            raise TypeError("FixtureVisualizer: fixture must be a vfdrake.VirtualFixture, "
                            f"got {type(fixture).__name__}")
        self._meshcat = meshcat
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._frame_C = frame_C
        self._fixture = fixture
        self._params = validate(params or VisualizationParams())
        self._trail = []
        self._X_WT = self.DeclareAbstractInputPort("X_WT", Value(RigidTransform()))
        self._robot_state = self.DeclareVectorInputPort("robot_state",
                                                        plant.num_multibody_states())
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(self._params.publish_period, 0.0, self._draw)
        self.DeclareForcedPublishEvent(self._draw)

    def _poses(self, context):
        self._plant.SetPositionsAndVelocities(self._plant_context,
                                              self._robot_state.Eval(context))
        X_WC = self._frame_C.CalcPoseInWorld(self._plant_context)
        return self._X_WT.Eval(context), X_WC

    def _initialize(self, context):
        meshcat, root, params = self._meshcat, ROOT, self._params
        X_WT, X_WC = self._poses(context)
        angular, linear = split_directions(self._fixture.direction_matrix(X_WT, X_WC))
        add_fixture(meshcat, f"{root}/fixture", angular, linear, params)
        add_triad(meshcat, f"{root}/target", params.triad_length, opacity=0.5)
        add_triad(meshcat, f"{root}/tcp", params.triad_length)
        for name, rgba in ARROW_RGBA.items():
            add_arrow(meshcat, f"{root}/{name}", rgba)
        add_deviation_marker(meshcat, f"{root}/deviation")
        meshcat.Delete(f"{root}/trail")
        self._trail = []
        return self._draw(context)

    def _draw(self, context):
        meshcat, root, params = self._meshcat, ROOT, self._params
        time = context.get_time()
        X_WT, X_WC = self._poses(context)
        p_WT, p_WC = X_WT.translation(), X_WC.translation()
        D = self._fixture.direction_matrix(X_WT, X_WC)
        angular, linear = split_directions(D)
        set_fixture(meshcat, f"{root}/fixture", angular, linear, p_WT, time)
        meshcat.SetTransform(f"{root}/target", X_WT, time)
        meshcat.SetTransform(f"{root}/tcp", X_WC, time)
        self._draw_wrench(context, D, p_WC, time)
        level = deviation_level(deviation_error(self._fixture, X_WT, X_WC),
                                params.position_tolerance, params.orientation_tolerance)
        set_deviation(meshcat, f"{root}/deviation", p_WC, level, time)
        self._extend_trail(p_WC)
        return EventStatus.Succeeded()

    def _draw_wrench(self, context, D, p_WC, time):
        meshcat, root, params = self._meshcat, ROOT, self._params
        wrench = (np.asarray(self._wrench.Eval(context), dtype=float)
                  if self._wrench.HasValue(context) else np.zeros(6))
        if not np.all(np.isfinite(wrench)):
            wrench = np.zeros(6)  # a zero vector hides the arrows
        preferred = projection_matrices(D)[0] @ wrench
        for name, vector, scale in (
                ("force", wrench[3:], params.force_scale),
                ("force_preferred", preferred[3:], params.force_scale),
                ("torque", wrench[:3], params.torque_scale),
                ("torque_preferred", preferred[:3], params.torque_scale)):
            set_arrow(meshcat, f"{root}/{name}", p_WC, vector, scale, time)

    def _extend_trail(self, p_WC):
        params = self._params
        if self._trail and np.linalg.norm(p_WC - self._trail[-1]) < params.trail_spacing:
            return
        self._trail.append(np.array(p_WC))
        del self._trail[:-params.trail_max_points]
        if len(self._trail) >= 2:
            self._meshcat.SetLine(f"{ROOT}/trail", np.column_stack(self._trail), 2.0,
                                  TRAIL_RGBA)
