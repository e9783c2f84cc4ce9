"""Meshcat drawings of a virtual-fixture run, and replay files anyone can open offline.

What a surgeon-engineer wants to see: where the fixture is, where the tool is, which way they
pushed and how the robot corrected. This module holds the pure geometry (numpy, RigidTransform)
and the Meshcat drawing primitives; the 30 Hz system that animates them from a running diagram
is ``vfdrake.visualization.fixture_visualizer.FixtureVisualizer``.

Scene layout (Meshcat paths, all under ``/vfdrake``)::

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

import dataclasses
import math
import pathlib

import numpy as np
from pydrake.geometry import Box, Cylinder, MeshcatCone, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.core.checks import require_positive

ROOT = "/vfdrake"
_DIRECTION_TOLERANCE = 1e-9

FIXTURE_RGBA = Rgba(0.15, 0.55, 0.95, 0.35)
ARC_RGBA = Rgba(0.15, 0.55, 0.95, 1.0)
TRAIL_RGBA = Rgba(0.9, 0.5, 0.1, 1.0)
ARROW_RGBA = {
    "force": Rgba(0.85, 0.2, 0.2, 1.0),
    "force_preferred": Rgba(0.1, 0.75, 0.25, 1.0),
    "torque": Rgba(0.6, 0.2, 0.8, 1.0),
    "torque_preferred": Rgba(0.1, 0.65, 0.65, 1.0),
}
DEVIATION_RGBA = {
    "ok": Rgba(0.1, 0.8, 0.2, 0.9),
    "warn": Rgba(1.0, 0.75, 0.0, 0.9),
    "bad": Rgba(0.9, 0.1, 0.1, 0.9),
}
DEVIATION_LEVELS = ("ok", "warn", "bad")
CAMERA_POSITION = [1.5, -1.1, 1.1]  # m, in W: front-left of the PA10, above its workspace
CAMERA_TARGET = [0.45, 0.0, 0.55]  # m, in W: near the paper's target T


@dataclasses.dataclass
class VisualizationParams:
    """How a run is drawn in Meshcat (SI units).

    Args:
        publish_period: seconds between scene updates (30 Hz; never every step).
        force_scale: arrow length per newton of force, m/N.
        torque_scale: arrow length per newton-metre of torque, m/(N*m).
        fixture_half_length: half the length of a fixture line, half the side of a plane, m.
        arc_radius: radius of the arc drawn around an angular unit's axis, m.
        triad_length: length of the target and TCP triad axes, m.
        trail_spacing: minimum distance between stored trail points, m.
        trail_max_points: the trail keeps this many most recent points.
        position_tolerance: |e_V position| up to which the deviation shows green, m; up to 5x
            this it shows amber, beyond it red.
        orientation_tolerance: the same for |e_V orientation|, rad.
    """

    publish_period: float = 1.0 / 30.0
    force_scale: float = 0.01
    torque_scale: float = 0.2
    fixture_half_length: float = 0.25
    arc_radius: float = 0.08
    triad_length: float = 0.06
    trail_spacing: float = 0.0005
    trail_max_points: int = 5000
    position_tolerance: float = 0.001
    orientation_tolerance: float = math.radians(1.0)

    def __post_init__(self):
        for name in ("publish_period", "force_scale", "torque_scale", "fixture_half_length",
                     "arc_radius", "triad_length", "position_tolerance",
                     "orientation_tolerance"):
            require_positive(f"VisualizationParams.{name}", getattr(self, name))
        if not (isinstance(self.trail_spacing, (int, float)) and self.trail_spacing >= 0):
            raise ValueError(f"VisualizationParams.trail_spacing must be a float >= 0 (m), "
                             f"got {self.trail_spacing!r}")
        if not (isinstance(self.trail_max_points, int) and self.trail_max_points >= 2):
            raise ValueError(f"VisualizationParams.trail_max_points must be an int >= 2, "
                             f"got {self.trail_max_points!r}")


# ---------------------------------------------------------------- pure geometry


def split_directions(D):
    """Splits a direction matrix into its angular and linear unit directions.

    Args:
        D: 6 x n direction matrix in W, Drake order (rows 0-2 angular, 3-5 linear).

    Returns:
        (angular, linear): lists of unit 3-vectors in W. A column goes to the list of the
        block (angular or linear) with the larger norm; all-zero columns are dropped.
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != 6:
        raise ValueError(f"D must be a 6 x n direction matrix, got shape {D.shape}")
    angular, linear = [], []
    for column in D.T:
        w, v = column[:3], column[3:]
        block, target = (w, angular) if np.linalg.norm(w) >= np.linalg.norm(v) else (v, linear)
        norm = np.linalg.norm(block)
        if norm > _DIRECTION_TOLERANCE:
            target.append(block / norm)
    return angular, linear


def rotation_z_along(direction):
    """A rotation R_WF whose z axis is ``direction`` (a nonzero 3-vector in W)."""
    return RotationMatrix.MakeFromOneVector(np.asarray(direction, dtype=float), 2)


def linear_fixture_pose(linear, p_WT):
    """Pose X_WF of the drawing of the linear units, or None when there is nothing to draw.

    One unit: F's z axis along the line. Two units: F's x axis along the first, z the plane's
    normal. Zero or three units (no translation allowed, or all allowed) draw nothing.
    """
    if len(linear) == 1:
        return RigidTransform(rotation_z_along(linear[0]), p_WT)
    if len(linear) == 2:
        x = linear[0]
        z = _cross(linear[0], linear[1])
        if np.linalg.norm(z) < _DIRECTION_TOLERANCE:
            return RigidTransform(rotation_z_along(x), p_WT)
        z = z / np.linalg.norm(z)
        R = np.column_stack([x, _cross(z, x), z])
        return RigidTransform(RotationMatrix(R), p_WT)
    return None


def linear_fixture_kind(linear):
    """``"line"``, ``"plane"`` or None for a list of linear unit directions (in W)."""
    if len(linear) == 1:
        return "line"
    if len(linear) == 2:
        if np.linalg.norm(_cross(linear[0], linear[1])) < _DIRECTION_TOLERANCE:
            return "line"
        return "plane"
    return None


def arc_points(radius, sweep=1.5 * math.pi, count=48):
    """3 x count points of an arc of ``radius`` in the xy plane from angle 0 to ``sweep``."""
    angles = np.linspace(0.0, sweep, count)
    return np.vstack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(count)])


def deviation_level(e_V, position_tolerance, orientation_tolerance):
    """Index into DEVIATION_LEVELS (0 ok, 1 warn, 2 bad) for a deviation error [e_r; e_p].

    The worse of the two parts, each relative to its tolerance: <= 1 ok, <= 5 warn, else bad.
    """
    e_V = np.asarray(e_V, dtype=float)
    if not np.all(np.isfinite(e_V)):
        return 2
    ratio = max(np.linalg.norm(e_V[3:]) / position_tolerance,
                np.linalg.norm(e_V[:3]) / orientation_tolerance)
    if ratio > 5.0:
        return 2
    return 0 if ratio <= 1.0 else 1


def arrow_pose(p_WC, vector):
    """Pose of an arrow at p_WC along ``vector`` (z axis), or None for a (near) zero vector."""
    if not np.linalg.norm(vector) > _DIRECTION_TOLERANCE:
        return None
    return RigidTransform(rotation_z_along(vector), p_WC)


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


# ---------------------------------------------------------------- meshcat primitives


def add_triad(meshcat, path, length, radius=None, opacity=1.0):
    """Adds x (red), y (green), z (blue) axes of ``length`` m under ``path``."""
    radius = radius or length / 25.0
    axes = (("x", RotationMatrix.MakeYRotation(math.pi / 2), [length / 2, 0, 0], (1, 0, 0)),
            ("y", RotationMatrix.MakeXRotation(-math.pi / 2), [0, length / 2, 0], (0, 1, 0)),
            ("z", RotationMatrix(), [0, 0, length / 2], (0, 0, 1)))
    for name, rotation, offset, rgb in axes:
        meshcat.SetObject(f"{path}/{name}", Cylinder(radius, length), Rgba(*rgb, opacity))
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(rotation, offset))


def add_arrow(meshcat, path, rgba, radius=0.004):
    """Adds an arrow under ``path`` that ``set_arrow`` points and stretches."""
    meshcat.SetObject(f"{path}/shaft", Cylinder(radius, 1.0), rgba)
    meshcat.SetObject(f"{path}/head", MeshcatCone(4 * radius, 2 * radius, 2 * radius), rgba)


def set_arrow(meshcat, path, p_WC, vector, scale, time=None):
    """Points the arrow at ``path`` from p_WC along ``vector`` with length |vector| * scale.

    A (near) zero vector hides the arrow. ``time`` is the recording time (None: live only).
    """
    X_WA = arrow_pose(p_WC, vector)
    meshcat.SetProperty(path, "visible", X_WA is not None, time)
    if X_WA is None:
        return
    length = max(float(np.linalg.norm(vector)) * scale, 1e-6)
    meshcat.SetTransform(path, X_WA, time)
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, length / 2.0]), time)
    meshcat.SetProperty(f"{path}/shaft", "scale", [1.0, 1.0, length], time)
    head = RigidTransform(RotationMatrix.MakeXRotation(math.pi), [0.0, 0.0, length + 0.016])
    meshcat.SetTransform(f"{path}/head", head, time)


def add_fixture(meshcat, path, angular, linear, params):
    """Adds the drawing of a fixture's units (see the module docstring) under ``path``.

    Args:
        angular, linear: the unit directions from ``split_directions`` (their number fixes
            what is drawn; their directions are set by ``set_fixture``).
    """
    meshcat.Delete(path)
    size = 2.0 * params.fixture_half_length
    kind = linear_fixture_kind(linear)
    if kind == "line":
        meshcat.SetObject(f"{path}/linear", Cylinder(0.002, size), FIXTURE_RGBA)
    elif kind == "plane":
        meshcat.SetObject(f"{path}/linear", Box(size, size, 0.001), FIXTURE_RGBA)
    for i in range(len(angular)):
        axis = f"{path}/angular_{i}"
        meshcat.SetObject(f"{axis}/axis", Cylinder(0.002, size), FIXTURE_RGBA)
        arc = arc_points(params.arc_radius)
        meshcat.SetLine(f"{axis}/arc", arc, 3.0, ARC_RGBA)
        end, before = arc[:, -1], arc[:, -2]
        meshcat.SetObject(f"{axis}/arrow", MeshcatCone(0.015, 0.006, 0.006), ARC_RGBA)
        meshcat.SetTransform(f"{axis}/arrow",
                             RigidTransform(rotation_z_along(before - end), end))


def set_fixture(meshcat, path, angular, linear, p_WT, time=None):
    """Poses the fixture drawing made by ``add_fixture`` at the target origin p_WT."""
    X_WF = linear_fixture_pose(linear, p_WT)
    if X_WF is not None:
        meshcat.SetTransform(f"{path}/linear", X_WF, time)
    for i, axis in enumerate(angular):
        meshcat.SetTransform(f"{path}/angular_{i}",
                             RigidTransform(rotation_z_along(axis), p_WT), time)


def add_deviation_marker(meshcat, path, radius=0.012):
    """Adds one sphere per deviation level under ``path``; ``set_deviation`` shows one."""
    for level in DEVIATION_LEVELS:
        meshcat.SetObject(f"{path}/{level}", Sphere(radius), DEVIATION_RGBA[level])


def set_deviation(meshcat, path, p_WC, level, time=None):
    """Moves the deviation marker to p_WC and shows the sphere of ``level`` (0, 1 or 2)."""
    meshcat.SetTransform(path, RigidTransform(p_WC), time)
    for i, name in enumerate(DEVIATION_LEVELS):
        meshcat.SetProperty(f"{path}/{name}", "visible", i == level, time)


# ---------------------------------------------------------------- diagrams and replays


def AddRunVisualization(builder, scene_graph, plant, frame_C, fixture, meshcat,
                        params=None, name="fixture_visualizer"):
    """Adds the robot (MeshcatVisualizer) and the fixture scene (FixtureVisualizer) to builder.

    Both publish every ``params.publish_period`` (30 Hz), never every step. The plant's state
    output is connected to the FixtureVisualizer's ``robot_state``; the caller connects its
    ``X_WT`` (target pose) and, optionally, ``wrench`` (hand wrench [tau; f] at C in W).

    Args:
        builder: the DiagramBuilder holding ``scene_graph`` and ``plant``.
        scene_graph: the SceneGraph the plant is registered with.
        plant: the finalized MultibodyPlant whose state drives the scene.
        frame_C: the TCP frame of ``plant``.
        fixture: the run's ``vfdrake.VirtualFixture``.
        meshcat: a ``pydrake.geometry.Meshcat``.
        params: ``VisualizationParams`` (defaults if None).
        name: the FixtureVisualizer's name in the diagram.

    Returns:
        (MeshcatVisualizer, FixtureVisualizer)
    """
    robot, scene = _add_visualizers(builder, scene_graph, plant, frame_C, fixture, meshcat,
                                    params, name)
    builder.Connect(plant.get_state_output_port(), scene.GetInputPort("robot_state"))
    return robot, scene


def _add_visualizers(builder, scene_graph, plant, frame_C, fixture, meshcat, params, name):
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

    from vfdrake.visualization.fixture_visualizer import FixtureVisualizer

    params = params or VisualizationParams()
    robot = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=params.publish_period))
    scene = builder.AddNamedSystem(name, FixtureVisualizer(meshcat, plant, frame_C, fixture,
                                                           params))
    meshcat.SetCameraPose(CAMERA_POSITION, CAMERA_TARGET)
    return robot, scene


def AddStationVisualization(builder, station, meshcat, params=None):
    """Draws a PA10Station (``vfdrake.sim.station``) already added to ``builder`` in Meshcat.

    The station keeps its SceneGraph inside, so the robot is drawn from a geometry-only mirror
    of the PA10 (a MultibodyPlant that is never simulated) posed from the station's
    ``robot_state`` at each publish. The FixtureVisualizer reads ``X_WT``, ``robot_state``
    and ``wrench`` (the F/T chain's estimate of the hand's wrench at C, in W).

    Returns:
        (MeshcatVisualizer, FixtureVisualizer)
    """
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.rendering import MultibodyPositionToGeometryPose

    from vfdrake.core.fixtures import VirtualFixture
    from vfdrake.robots.pa10 import AddPA10

    scene_graph = builder.AddNamedSystem("visual_scene_graph", SceneGraph())
    mirror = MultibodyPlant(0.0)  # kept alive by MultibodyPositionToGeometryPose
    mirror.RegisterAsSourceForSceneGraph(scene_graph)
    AddPA10(mirror)
    mirror.Finalize()
    to_pose = builder.AddNamedSystem(
        "visual_pa10_pose", MultibodyPositionToGeometryPose(mirror, input_multibody_state=True))
    builder.Connect(station.GetOutputPort("robot_state"), to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(),
                    scene_graph.get_source_pose_port(mirror.get_source_id()))
    config = station.scenario.fixture
    fixture = VirtualFixture(linear=config.linear, angular=config.angular, frame=config.frame)
    robot, scene = _add_visualizers(builder, scene_graph, station.plant, station.model.C,
                                    fixture, meshcat, params, "fixture_visualizer")
    for name in ("robot_state", "X_WT", "wrench"):
        builder.Connect(station.GetOutputPort(name), scene.GetInputPort(name))
    return robot, scene


def run_live(scenario, meshcat=None, duration=None):
    """Runs ``scenario`` live in Meshcat at real-time rate, printing the Meshcat URL first.

    This is what ``vfdrake run SCENARIO.yaml --meshcat`` calls. ``meshcat`` None starts
    one; returns the ``vfdrake.experiments.runner.TrialResult`` of ``experiments.simulate``.
    """
    from pydrake.geometry import Meshcat

    from vfdrake.experiments import runner as experiments

    meshcat = meshcat or Meshcat()
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    return experiments.simulate(scenario, meshcat, realtime_rate=1.0, duration=duration)


def start_replay_recording(meshcat):
    """Starts recording a replay: later publishes go to the animation only, not live."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(set_visualizations_while_recording=False)


def export_replay(meshcat, path):
    """Stops the recording, publishes it and writes a self-contained replay HTML to ``path``.

    The file opens offline in any browser (the scene, the animation and the viewer are
    embedded). Call ``start_replay_recording(meshcat)`` before the simulation.

    Returns:
        the written path (pathlib.Path).
    """
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"export_replay: path must end in .html, got {str(path)!r}")
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml(), encoding="utf-8")
    return path
