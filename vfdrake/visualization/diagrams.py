"""Adds the Meshcat drawing of a run to a DiagramBuilder: the robot (MeshcatVisualizer) and
the fixture scene (FixtureVisualizer), both publishing at ``params.publish_period`` (30 Hz)."""

import typing

from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    SceneGraph,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from vfdrake.config.visualization import VisualizationParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.robots.pa10 import AddPA10
from vfdrake.visualization.drawing import CAMERA_POSITION, CAMERA_TARGET
from vfdrake.visualization.fixture_visualizer import FixtureVisualizer

if typing.TYPE_CHECKING:
    from vfdrake.sim.station import PA10Station


def AddRunVisualization(builder: DiagramBuilder, scene_graph: SceneGraph, plant: MultibodyPlant,
                        frame_C: Frame, fixture: VirtualFixture, meshcat: Meshcat,
                        params: VisualizationParams | None = None,
                        name: str = "fixture_visualizer",
                        ) -> tuple[MeshcatVisualizer, FixtureVisualizer]:
    """Adds the robot (MeshcatVisualizer) and the fixture scene (FixtureVisualizer) to builder.

    Both publish every ``params.publish_period`` (30 Hz), never every step. The plant's state
    output is connected to the FixtureVisualizer's ``robot_state``; the caller connects its
    ``X_WT`` (target pose in W) and, optionally, ``wrench`` (hand wrench [tau; f] at C in W,
    N*m and N).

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


def AddStationVisualization(builder: DiagramBuilder, station: "PA10Station", meshcat: Meshcat,
                            params: VisualizationParams | None = None,
                            ) -> tuple[MeshcatVisualizer, FixtureVisualizer]:
    """Draws a PA10Station (``vfdrake.sim.station``) already added to ``builder`` in Meshcat.

    The station keeps its SceneGraph inside, so the robot is drawn from a geometry-only mirror
    of the PA10 (a MultibodyPlant that is never simulated) posed from the station's
    ``robot_state`` at each publish. The FixtureVisualizer reads ``X_WT``, ``robot_state``
    and ``wrench`` (the F/T chain's estimate of the hand's wrench [tau; f] at C, in W).

    Returns:
        (MeshcatVisualizer, FixtureVisualizer)
    """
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


def _add_visualizers(builder, scene_graph, plant, frame_C, fixture, meshcat, params, name):
    """Adds both visualizers (the FixtureVisualizer validates ``params`` first) and sets the
    camera."""
    params = params or VisualizationParams()
    scene = FixtureVisualizer(meshcat, plant, frame_C, fixture, params)
    robot = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=params.publish_period))
    builder.AddNamedSystem(name, scene)
    meshcat.SetCameraPose(CAMERA_POSITION, CAMERA_TARGET)
    return robot, scene
