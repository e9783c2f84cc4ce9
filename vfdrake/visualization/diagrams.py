"""Adds the Meshcat drawing of a run to a DiagramBuilder: the robot (MeshcatVisualizer) and
the fixture scene (FixtureVisualizer), both publishing at ``params.publish_period`` (30 Hz)."""

import typing

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    SceneGraph,
)
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config.visualization import CAMERA_OFFSET, VisualizationParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.visualization.fixture_visualizer import FixtureVisualizer
from vfdrake.visualization.guidance_drawing import draw_guidance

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
    """Draws a station (``vfdrake.sim.station.PA10Station``, of any scenario's robot) already
    added to ``builder`` in Meshcat.

    The robot is drawn from the station's own scene graph (its ``query_object`` output), so
    any robot the station simulates is drawn as it is. The FixtureVisualizer reads ``X_WT``,
    ``robot_state`` and ``wrench`` (the wrench source's estimate of the hand's wrench
    [tau; f] at C, in W: the F/T chain's or the observer's). The camera frames the tool
    (``PA10Station.SetDefaultCamera``). A station built with a ``meshcat`` draws the robot
    itself: then only the fixture scene is added. A station with a path or region fixture
    (``station.guided_fixture``) also gets its curve or region drawn
    (``guidance_drawing.draw_guidance``); its target triad is then the moving closest point.

    Args:
        builder: the DiagramBuilder that holds ``station``.
        station: the station, already added to ``builder``.
        meshcat: the Meshcat to draw in.
        params: VisualizationParams of the fixture scene (None: the defaults).

    Returns:
        (MeshcatVisualizer or None if the station draws the robot itself, FixtureVisualizer)
    """
    params = params or VisualizationParams()
    scene = FixtureVisualizer(meshcat, station.plant, station.model.C,
                              station.scenario.fixture.to_fixture(), params)
    robot = None
    if station.meshcat is not meshcat:
        robot = MeshcatVisualizer.AddToBuilder(
            builder, station.GetOutputPort("query_object"), meshcat,
            MeshcatVisualizerParams(publish_period=params.publish_period))
    builder.AddNamedSystem("fixture_visualizer", scene)
    for name in ("robot_state", "X_WT", "wrench"):
        builder.Connect(station.GetOutputPort(name), scene.GetInputPort(name))
    if station.guided_fixture is not None:
        draw_guidance(meshcat, station.guided_fixture)
    station.SetDefaultCamera(meshcat)
    return robot, scene


def _add_visualizers(builder, scene_graph, plant, frame_C, fixture, meshcat, params, name):
    """Adds both visualizers (the FixtureVisualizer validates ``params`` first) and points the
    camera at the TCP at the plant's default positions."""
    params = params or VisualizationParams()
    scene = FixtureVisualizer(meshcat, plant, frame_C, fixture, params)
    robot = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat,
        MeshcatVisualizerParams(publish_period=params.publish_period))
    builder.AddNamedSystem(name, scene)
    p_WC = frame_C.CalcPoseInWorld(plant.CreateDefaultContext()).translation()
    meshcat.SetCameraPose(p_WC + np.asarray(CAMERA_OFFSET), p_WC)
    return robot, scene
