"""vfdrake.visualization: geometry, FixtureVisualizer's scene contents, diagrams, replay export."""

import base64
import logging
import math
import os
import pathlib
import re

import msgpack
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_load_typed
from pydrake.geometry import Meshcat, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config.visualization import VisualizationParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.experiments.executors import WorkerPool
from vfdrake.robots.pa10 import PA10_NOMINAL_Q, PAPER_X_WT, AddPA10, MakePA10Plant
from vfdrake.testing import ALONG_Y_SCENARIO
from vfdrake.visualization import geometry, replay
from vfdrake.visualization.diagrams import AddRunVisualization
from vfdrake.visualization.drawing import ARROW_RGBA, DEVIATION_LEVELS
from vfdrake.visualization.fixture_visualizer import FixtureVisualizer
from vfdrake.visualization.replay import export_replay, start_replay_recording


class FakeMeshcat:
    """Records the last value of every transform and property a visualizer sets."""

    def __init__(self):
        self.objects, self.transforms, self.properties, self.lines = {}, {}, {}, {}

    def SetObject(self, path, shape, rgba=None):
        self.objects[path] = shape

    def SetLine(self, path, vertices, line_width=1.0, rgba=None):
        self.lines[path] = np.array(vertices)

    def SetTransform(self, path, X, time_in_recording=None):
        self.transforms[path] = X

    def SetProperty(self, path, name, value, time_in_recording=None):
        self.properties[(path, name)] = value

    def Delete(self, path=""):
        for store in (self.objects, self.transforms, self.lines):
            for key in [k for k in store if k.startswith(path)]:
                del store[key]


unit_vectors = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(
    lambda v: np.linalg.norm(v) > 0.1)


# ---------------------------------------------------------------- pure geometry


def test_split_directions_sorts_and_normalises_columns():
    D = np.zeros((6, 3))
    D[2, 0] = 2.0  # angular about z
    D[3, 1] = -3.0  # linear along -x
    angular, linear = geometry.split_directions(D)
    np.testing.assert_allclose(angular, [[0, 0, 1]])
    np.testing.assert_allclose(linear, [[-1, 0, 0]])


def test_split_directions_rejects_wrong_shape():
    with pytest.raises(ValueError, match="6 x n"):
        geometry.split_directions(np.zeros((3, 2)))


@given(unit_vectors)
def test_line_pose_points_z_along_the_line(d):
    X = geometry.linear_fixture_pose([np.array(d) / np.linalg.norm(d)], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(X.rotation().matrix()[:, 2], np.array(d) / np.linalg.norm(d),
                               atol=1e-12)
    np.testing.assert_allclose(X.translation(), [0.1, 0.2, 0.3])


@given(unit_vectors, unit_vectors)
def test_plane_pose_contains_both_units(a, b):
    a, b = np.array(a) / np.linalg.norm(a), np.array(b) / np.linalg.norm(b)
    if np.linalg.norm(np.cross(a, b)) < 1e-3:
        return
    assert geometry.linear_fixture_kind([a, b]) == "plane"
    R = geometry.linear_fixture_pose([a, b], np.zeros(3)).rotation().matrix()
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert abs(R[:, 2] @ a) < 1e-9 and abs(R[:, 2] @ b) < 1e-9


def test_no_linear_drawing_for_zero_or_three_units():
    assert geometry.linear_fixture_pose([], np.zeros(3)) is None
    assert geometry.linear_fixture_kind(list(np.eye(3))) is None


def test_deviation_level_thresholds():
    def level(e_r, e_p):
        return geometry.deviation_level(np.r_[e_r, 0, 0, e_p, 0, 0], 0.001, math.radians(1))
    assert level(0.0, 0.0009) == 0
    assert level(0.0, 0.004) == 1
    assert level(math.radians(6), 0.0) == 2
    assert level(float("nan"), 0.0) == 2


def test_arc_points_lie_on_the_circle():
    points = geometry.arc_points(0.05)
    np.testing.assert_allclose(np.linalg.norm(points[:2], axis=0), 0.05)
    np.testing.assert_allclose(points[2], 0.0)


def test_params_load_from_yaml_and_validate():
    params = yaml_load_typed(schema=VisualizationParams,
                             data="force_scale: 0.02\ntrail_max_points: 100\n")
    assert params.force_scale == 0.02 and params.trail_max_points == 100
    with pytest.raises(ValueError, match="publish_period"):
        VisualizationParams(publish_period=0.0)
    with pytest.raises(ValueError, match="trail_max_points"):
        VisualizationParams(trail_max_points=1)


@pytest.mark.parametrize("field, value, form", [
    ("publish_period", 0.0, "a number in [0.001, 10] s"),
    ("force_scale", float("inf"), "a number in [1e-06, 1] m/N"),
    ("trail_spacing", -0.001, "a number in [0, 1] m"),
    ("trail_max_points", 1, "an integer in [2, 1000000]"),
    ("trail_max_points", 10.0, "an integer in [2, 1000000]"),
])
def test_params_messages_name_the_field_and_the_expected_form(field, value, form):
    with pytest.raises(ValueError) as error:
        VisualizationParams(**{field: value})
    assert str(error.value) == f"VisualizationParams.{field}: expected {form}, got {value!r}"
    VisualizationParams(trail_spacing=0.0)  # zero spacing keeps every point


# ---------------------------------------------------------------- the system


@pytest.fixture(scope="module")
def pa10():
    return MakePA10Plant()


def _evaluated_scene(pa10, fixture, wrench=None, X_WT=PAPER_X_WT, q=PA10_NOMINAL_Q):
    plant, model = pa10
    meshcat = FakeMeshcat()
    system = FixtureVisualizer(meshcat, plant, model.C, fixture)
    context = system.CreateDefaultContext()
    system.GetInputPort("X_WT").FixValue(context, X_WT)
    system.GetInputPort("robot_state").FixValue(context, np.r_[q, np.zeros(6)])
    if wrench is not None:
        system.GetInputPort("wrench").FixValue(context, wrench)
    system.ExecuteInitializationEvents(context)
    return meshcat, system, context


def test_line_fixture_is_drawn_through_the_target(pa10):
    meshcat, _, _ = _evaluated_scene(pa10, VirtualFixture(linear=[[0, 1, 0]]))
    X = meshcat.transforms["/vfdrake/fixture/linear"]
    np.testing.assert_allclose(X.translation(), PAPER_X_WT.translation())
    np.testing.assert_allclose(np.abs(X.rotation().matrix()[:, 2]), [0, 1, 0], atol=1e-12)
    assert not any(p.startswith("/vfdrake/fixture/angular") for p in meshcat.objects)


def test_target_fixture_axis_turns_with_the_target(pa10):
    fixture = VirtualFixture(angular=[[0, 0, 1]], frame="target")
    meshcat, _, _ = _evaluated_scene(pa10, fixture)
    X = meshcat.transforms["/vfdrake/fixture/angular_0"]
    np.testing.assert_allclose(X.rotation().matrix()[:, 2],
                               PAPER_X_WT.rotation().matrix()[:, 2], atol=1e-12)
    assert "/vfdrake/fixture/angular_0/arc" in meshcat.lines


def test_wrench_arrows_show_the_measured_and_preferred_parts(pa10):
    plant, model = pa10
    fixture = VirtualFixture(linear=[[1, 0, 0]])
    wrench = np.array([0.2, 0.0, 0.0, 3.0, 4.0, 0.0])
    meshcat, _, _ = _evaluated_scene(pa10, fixture, wrench)
    scale = VisualizationParams().force_scale
    length = meshcat.properties[("/vfdrake/force/shaft", "scale")][2]
    preferred = meshcat.properties[("/vfdrake/force_preferred/shaft", "scale")][2]
    assert length == pytest.approx(5.0 * scale)
    assert preferred == pytest.approx(3.0 * scale)  # P_U keeps only f_x
    X = meshcat.transforms["/vfdrake/force_preferred"]
    np.testing.assert_allclose(X.rotation().matrix()[:, 2], [1, 0, 0], atol=1e-12)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, PA10_NOMINAL_Q)
    np.testing.assert_allclose(X.translation(),
                               model.C.CalcPoseInWorld(context).translation())
    # The torque about x is along V for a purely linear fixture: its preferred part is zero.
    assert meshcat.properties[("/vfdrake/torque", "visible")] is True
    assert meshcat.properties[("/vfdrake/torque_preferred", "visible")] is False


def test_unconnected_or_non_finite_wrench_hides_the_arrows(pa10):
    fixture = VirtualFixture(linear=[[1, 0, 0]])
    for wrench in (None, np.full(6, np.nan)):
        meshcat, _, _ = _evaluated_scene(pa10, fixture, wrench)
        for name in ARROW_RGBA:
            assert meshcat.properties[(f"/vfdrake/{name}", "visible")] is False


def test_deviation_colour_follows_the_error(pa10):
    plant, model = pa10
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, PA10_NOMINAL_Q)
    X_WC = model.C.CalcPoseInWorld(context)
    fixture = VirtualFixture(linear=[[1, 0, 0]])

    def shown(X_WT):
        meshcat, _, _ = _evaluated_scene(pa10, fixture, X_WT=X_WT)
        return [meshcat.properties[(f"/vfdrake/deviation/{level}", "visible")]
                for level in DEVIATION_LEVELS]

    along_U = RigidTransform(X_WC.rotation(), X_WC.translation() + [0.05, 0, 0])
    across_U = RigidTransform(X_WC.rotation(), X_WC.translation() + [0, 0.003, 0])
    assert shown(along_U) == [True, False, False]
    assert shown(across_U) == [False, True, False]


def test_trail_grows_with_tcp_motion_only(pa10):
    fixture = VirtualFixture(linear=[[1, 0, 0]])
    meshcat, system, context = _evaluated_scene(pa10, fixture)
    assert "/vfdrake/trail" not in meshcat.lines  # one point is not a line
    system.ForcedPublish(context)  # same pose: no new point
    assert "/vfdrake/trail" not in meshcat.lines
    q = PA10_NOMINAL_Q + [0.05, 0, 0, 0, 0, 0]
    system.GetInputPort("robot_state").FixValue(context, np.r_[q, np.zeros(6)])
    system.ForcedPublish(context)
    assert meshcat.lines["/vfdrake/trail"].shape == (3, 2)


def test_publishes_at_30_hz_not_every_step(pa10):
    meshcat, system, context = _evaluated_scene(pa10, VirtualFixture(linear=[[1, 0, 0]]))
    draws = []
    set_transform = meshcat.SetTransform

    def counting_set_transform(path, X, time_in_recording=None):
        if path == "/vfdrake/tcp":
            draws.append(time_in_recording)
        set_transform(path, X, time_in_recording)

    meshcat.SetTransform = counting_set_transform
    simulator = Simulator(system, context)
    simulator.AdvanceTo(1.0)
    # The simulator's initialization draws at t = 0 too, then one draw per 1/30 s tick.
    assert draws[:2] == [0.0, 0.0]
    np.testing.assert_allclose(np.diff(draws[1:]), 1.0 / 30.0)
    assert len(draws) == 32


def test_rejects_a_non_fixture(pa10):
    plant, model = pa10
    with pytest.raises(TypeError, match="VirtualFixture"):
        FixtureVisualizer(FakeMeshcat(), plant, model.C, np.eye(6))


def test_rejects_params_changed_after_construction(pa10):
    plant, model = pa10
    from vfdrake.config.checked import deferred_validation
    params = VisualizationParams()
    with deferred_validation():
        params.publish_period = -1.0
    with pytest.raises(ValueError, match=r"^VisualizationParams\.publish_period: expected"):
        FixtureVisualizer(FakeMeshcat(), plant, model.C, VirtualFixture(linear=[[1, 0, 0]]),
                          params)


# ---------------------------------------------------------------- diagram and replay


def test_export_replay_writes_a_self_contained_html(tmp_path):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1.0 / 1538.0)
    model = AddPA10(plant)
    plant.Finalize()
    meshcat = Meshcat()
    fixture = VirtualFixture(linear=[[1, 0, 0]])
    _, scene = AddRunVisualization(builder, scene_graph, plant, model.C, fixture, meshcat)
    assert meshcat.HasPath("/vfdrake") is False  # nothing drawn before initialization
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    scene.GetInputPort("X_WT").FixValue(scene.GetMyContextFromRoot(context), PAPER_X_WT)
    start_replay_recording(meshcat)
    diagram.ExecuteInitializationEvents(context)
    diagram.ForcedPublish(context)
    assert meshcat.HasPath("/vfdrake/fixture/linear")
    assert meshcat.HasPath("/drake/visualizer/pa10_6c")
    path = export_replay(meshcat, tmp_path / "replays" / "trial.html")
    text = path.read_text(encoding="utf-8")
    assert text.lstrip().lower().startswith("<!doctype html")
    assert "new MeshCat.Viewer" in text and len(text) > 100_000
    with pytest.raises(ValueError, match=r"\.html"):
        export_replay(meshcat, tmp_path / "trial.txt")


STATION_YAML = ALONG_Y_SCENARIO + """
name: live
duration: 0.2
compensation: autonomous
hand: {grasp_time: 0.02}
"""


@pytest.mark.slow
def test_run_live_draws_the_station_and_prints_the_url(capsys):
    from vfdrake.experiments.runner import run_live
    from vfdrake.sim.scenario import ParseScenario

    meshcat = Meshcat()
    run = run_live(ParseScenario(STATION_YAML), meshcat, duration=0.05)
    assert f"Meshcat: {meshcat.web_url()}" in capsys.readouterr().out
    assert run.times[-1] == pytest.approx(0.05)
    assert meshcat.HasPath("/drake/visualizer/pa10_6c/tool_handle")
    assert meshcat.HasPath("/vfdrake/fixture/linear")


@pytest.mark.slow
def test_simulate_draws_in_meshcat_logs_and_writes_a_replay(tmp_path):
    from vfdrake.experiments.runner import simulate
    from vfdrake.sim.scenario import ParseScenario

    run = simulate(ParseScenario(STATION_YAML), Meshcat(), duration=0.2,
                   replay_path=tmp_path / "run.html")
    assert run.e.shape == (6, len(run.times)) and len(run.times) == 21
    assert run.robot_state.shape[0] == 12
    assert np.all(np.isfinite(run.e_V))
    assert (tmp_path / "run.html").stat().st_size > 100_000
    with pytest.raises(ValueError, match="realtime_rate"):
        simulate(ParseScenario(STATION_YAML), Meshcat(), realtime_rate=-1.0)


def test_simulate_rejects_a_run_that_ends_before_the_grasp():
    from vfdrake.experiments.runner import simulate
    from vfdrake.sim.scenario import ParseScenario

    with pytest.raises(ValueError, match=r"duration: .*> hand.grasp_time \(0.02 s"):
        simulate(ParseScenario(STATION_YAML), duration=0.01)


# ---------------------------------------------------------------- batch replays stay quiet

UUID = re.compile(r"^[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}$")


def replay_contents(path):
    """A replay HTML's page and its scene messages (msgpack), each object UUID replaced by
    its rank of appearance (a Meshcat numbers its objects from one sequence)."""
    text = pathlib.Path(path).read_text(encoding="utf-8")
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", text)
    ranks = {}

    def canonical(value):
        if isinstance(value, dict):
            return {key: canonical(item) for key, item in value.items()}
        if isinstance(value, list):
            return [canonical(item) for item in value]
        if isinstance(value, str) and UUID.match(value):
            return ranks.setdefault(value, len(ranks))
        return value

    messages = [canonical(msgpack.unpackb(base64.b64decode(blob), strict_map_key=False))
                for blob in blobs]
    return re.sub(r"base64,[A-Za-z0-9+/=]+", "", text), messages


class _Records(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def _replay_trial(path):
    """A short trial with a replay (in a worker process): (that process's pid, what the
    ``drake`` logger said at INFO and above meanwhile)."""
    from vfdrake.experiments.runner import simulate
    from vfdrake.sim.scenario import ParseScenario

    logger, records = logging.getLogger("drake"), _Records()
    level = logger.level
    logger.addHandler(records)
    logger.setLevel(logging.INFO)
    try:
        simulate(ParseScenario(STATION_YAML), replay_path=path)
    finally:
        logger.removeHandler(records)
        logger.setLevel(level)
    return os.getpid(), records.messages


def test_replay_meshcat_starts_once_per_process_without_drakes_info_line(monkeypatch,
                                                                         caplog):
    monkeypatch.setattr(replay, "_REPLAY_MESHCATS", {})
    with caplog.at_level(logging.INFO, logger="drake"):
        first = replay.replay_meshcat()
        first.SetObject("/vfdrake/fixture/linear", Sphere(0.1))
        again = replay.replay_meshcat()
        assert logging.getLogger("drake").level == logging.INFO  # restored
        Meshcat()  # a Meshcat for someone to open still says where it listens
    assert again is first and not again.HasPath("/vfdrake/fixture/linear")
    listening = [r.getMessage() for r in caplog.records if "Meshcat listening" in r.getMessage()]
    assert len(listening) == 1


@pytest.mark.slow
def test_batch_workers_record_replays_quietly_each_in_its_own_meshcat(tmp_path):
    replay.replay_meshcat()  # this process has one: each forked worker must start its own
    paths = [tmp_path / f"trial{i}.html" for i in range(4)]
    with WorkerPool(2) as pool:
        results = [future.result() for future in [pool.submit(_replay_trial, str(p))
                                                  for p in paths]]
    pids = [pid for pid, _ in results]
    assert len(set(pids)) <= 2 < len(pids)  # some worker ran two trials in its Meshcat
    assert not [line for _, said in results for line in said if "Meshcat listening" in line]
    first = replay_contents(paths[0])
    assert len(first[1]) > 10
    for path in paths[1:]:  # fresh or reused, the same replay (up to object UUIDs)
        assert replay_contents(path) == first
