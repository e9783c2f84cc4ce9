"""Path and region fixtures in scenarios: every bad input a one-line error naming its field,
and short station runs on the PA10 and the 7-DOF test arm."""

import dataclasses
import pathlib

import pytest

from vfdrake.sim.scenario import LoadScenario, ParseScenario

SCENARIOS = pathlib.Path(__file__).resolve().parents[1] / "models" / "scenarios"
ARC = "path: {waypoints: [[0.6, 0.0, 0.5], [0.65, 0.05, 0.5], [0.6, 0.1, 0.5]]}\n"


@pytest.mark.parametrize("text, message", [
    ("path: {waypoints: [[0.6, 0.0, 0.5]]}", "path.waypoints: expected at least two"),
    ("path: {waypoints: [[0.6, 0.0, 0.5], [0.6, 0.0, 0.5]]}",
     "path.waypoints[1]: expected a waypoint at least 0.0001 m from the one before"),
    ("path: {waypoints: [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.001, 0.0]]}",
     "path.waypoints: expected a curve without cusps"),
    ("path: {waypoints: [[0.0, 0.0, 0.0], [0.1, 0.0]]}", "path.waypoints[1]: expected a list"),
    ("path: {waypoints: [[0, 0, 0], [0.1, 0, 0]], ends: loop}", "path.ends: expected one of"),
    ("path: {waypoints: [[0, 0, 0], [0.1, 0, 0]], ends: wrap}",
     "path.waypoints: expected at least three waypoints for a closed path"),
    ("path: {waypoints: [[0, 0, 0], [0.1, 0, 0]], window: 0}", "path.window: expected"),
    ("region: {shape: box, size: [0.1, 0.0, 0.1]}", "region.size: expected three sizes > 0"),
    ("region: {shape: box, size: [0.1, -0.1, 0.1]}", "region.size: expected three sizes > 0"),
    ("region: {shape: sphere, radius: 0.0}", "region.radius: expected a radius > 0"),
    ("region: {shape: sphere, radius: -0.1}", "region.radius: expected a radius > 0"),
    ("region: {shape: cone, half_angle: 0.0}", "region.half_angle: expected an angle in (0"),
    ("region: {shape: cone, half_angle: 1.6}", "region.half_angle: expected an angle in (0"),
    ("region: {shape: cone, axis: [0, 0, 0]}", "region.axis: expected a non-zero"),
    ("region: {shape: torus}", "region.shape: expected one of"),
    ("region: {shape: sphere, center: [1.0, 1.0, 1.0], radius: 0.1}",
     "start_offset: expected a start inside the region (region.start: inside), 1632.1 mm"),
    ("motion: {kind: path}", "motion.kind: expected a path's waypoints"),
    (ARC + "fixture: {linear: [[1, 0, 0]]}", "fixture.linear: expected [] with a path"),
    (ARC + "region: {shape: sphere, radius: 2.0}", "region: expected shape: none with a path"),
    (ARC + "model_error: {tool_length_error: 0.001}", "model_error: expected none"),
])
def test_bad_guided_fixture_fields(text, message):
    with pytest.raises(ValueError) as error:
        ParseScenario(text)
    line = str(error.value)
    assert message in line, line
    assert "\n" not in line


def test_region_start_outside_is_fine_when_the_scenario_says_any():
    scenario = ParseScenario("region: {shape: sphere, center: [1, 1, 1], radius: 0.1, "
                             "start: any}")
    assert scenario.region.enabled and scenario.guided


def _short(name, **changes):
    return dataclasses.replace(LoadScenario(SCENARIOS / name), duration=2.5, **changes)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["path_arc.yaml", "test_arm7_path_arc.yaml"])
def test_path_scenario_runs_and_progresses_along_the_curve(name):
    from vfdrake.experiments.runner import simulate

    result = simulate(_short(name))
    assert result.fault_name == "OK"
    assert result.guidance.shape[0] == 2
    assert result.metrics["path_travel_mm"] > 20.0  # the hand pushed it along the arc
    assert result.metrics["mean_position_error_mm"] < 1.0
    assert result.p_WC[1, -1] > result.p_WC[1, 0] + 0.02  # moved along +y, the arc's way


@pytest.mark.slow
@pytest.mark.parametrize("name", ["region_cone.yaml", "test_arm7_region_cone.yaml"])
def test_region_scenario_runs_and_logs_the_distance(name):
    from vfdrake.experiments.runner import simulate

    result = simulate(_short(name))
    assert result.fault_name == "OK"
    assert result.guidance.shape[0] == 1 and result.guidance[0, 0] < 0.0  # starts inside
    assert {"region_time_outside_s", "region_worst_excursion_mm"} <= set(result.metrics)


class _Meshcat:
    """Records what draw_guidance sets."""

    def __init__(self):
        self.objects, self.transforms, self.lines = {}, {}, {}

    def SetObject(self, path, shape, rgba=None):
        self.objects[path] = shape

    def SetTransform(self, path, X, time_in_recording=None):
        self.transforms[path] = X

    def SetLine(self, path, vertices, line_width=1.0, rgba=None):
        self.lines[path] = vertices

    def Delete(self, path=""):
        for store in (self.objects, self.transforms, self.lines):
            for key in [k for k in store if k.startswith(path)]:
                del store[key]


def test_draw_guidance_draws_the_curve_and_each_region():
    import math

    from pydrake.geometry import Box, MeshcatCone, Sphere
    from pydrake.math import RigidTransform, RotationMatrix

    from vfdrake.core import regions
    from vfdrake.core.fixtures import VirtualFixture
    from vfdrake.core.paths import Path
    from vfdrake.systems.controller.path_fixture import PathFixture
    from vfdrake.systems.controller.region_fixture import RegionFixture
    from vfdrake.visualization.guidance_drawing import GUIDANCE, draw_guidance

    meshcat = _Meshcat()
    path = Path([RigidTransform([0.0, 0.0, 0.0]), RigidTransform([0.1, 0.0, 0.0])])
    draw_guidance(meshcat, PathFixture(path, VirtualFixture()))
    assert meshcat.lines[f"{GUIDANCE}/path"].shape == (3, len(path.points))
    for region, shape in ((regions.Box(RigidTransform(), [0.1, 0.1, 0.1]), Box),
                          (regions.Sphere([0, 0, 0], 0.1), Sphere),
                          (regions.Cone([0, 0, 1], [0, 0, -1], math.radians(20)), MeshcatCone)):
        draw_guidance(meshcat, RegionFixture(region, VirtualFixture(), RotationMatrix()))
        assert isinstance(meshcat.objects[f"{GUIDANCE}/region"], shape)
        assert f"{GUIDANCE}/path" not in meshcat.lines  # the last drawing replaced
    X = meshcat.transforms[f"{GUIDANCE}/region"]
    assert X.rotation().col(2) == pytest.approx([0, 0, -1]) and X.translation()[2] == 1.0


@pytest.mark.slow
def test_a_region_run_draws_its_cone_in_the_replay(tmp_path):
    from pydrake.geometry import Meshcat

    from vfdrake.experiments.runner import simulate

    meshcat = Meshcat()
    simulate(_short("region_cone.yaml"), meshcat, duration=0.6,
             replay_path=tmp_path / "run.html")
    assert meshcat.HasPath("/vfdrake/guidance/region")
    assert (tmp_path / "run.html").stat().st_size > 100_000
