"""The replay of a hardware session: the scenario's arm drawn at each measured state, recorded
in this process's replay Meshcat and written as one offline HTML (as a simulated run's)."""

import os

import numpy as np


def export_measured_replay(scenario, times: np.ndarray, robot_state: np.ndarray,
                           path: str | os.PathLike) -> None:
    """Writes the replay HTML of ``robot_state`` ((2n, N) the arm's measured [q; v], the
    logged columns at ``times`` (N,) s; any joint the arm's driver does not report, a
    gripper's, at its default) of ``scenario``'s arm to ``path``."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.systems.framework import DiagramBuilder

    from vfdrake.robots.arm import AddRobot
    from vfdrake.robots.pa10 import MakePA10PlantConfig
    from vfdrake.visualization.replay import (
        export_replay,
        replay_meshcat,
        start_replay_recording,
    )

    meshcat = replay_meshcat()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MakePA10PlantConfig(), builder)
    model = AddRobot(plant, scenario.robot, scenario.X_EC())
    plant.Finalize()
    D, x0 = model.arm_state_in_plant(plant)  # a gripper's fingers at their defaults
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat,
                                   MeshcatVisualizerParams(publish_period=1.0))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    states = D @ robot_state + x0[:, np.newaxis]
    n = plant.num_positions()
    start_replay_recording(meshcat)
    for i, t in enumerate(times):
        context.SetTime(float(t))
        plant.SetPositions(plant_context, states[:n, i])
        diagram.ForcedPublish(context)
    export_replay(meshcat, path)
