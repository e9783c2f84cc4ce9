"""An exported replay HTML, opened in headless Chromium: the scene renders and holds the robot.

Needs Debian's ``chromium`` at /usr/bin/chromium (``apt-get install -y chromium``) and the
Python ``playwright`` package; skipped with the reason when either is missing.
"""

import io
import pathlib
import tempfile

import numpy as np
import pytest
from matplotlib import image as mpimg
from pydrake.geometry import Meshcat
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from vfdrake.config.visualization import VisualizationParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.robots.pa10 import PA10_NOMINAL_Q, PAPER_X_WT, AddPA10
from vfdrake.visualization.diagrams import AddRunVisualization
from vfdrake.visualization.replay import export_replay, start_replay_recording

CHROMIUM = pathlib.Path("/usr/bin/chromium")
# The machine's network is closed: without these Chromium waits on connections it cannot make.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]
WRENCH = np.array([0.0, 0.0, 0.3, 6.0, 8.0, 0.0])  # [tau; f], N*m and N, at C in W
ROBOT_LINKS = ("base_link", "link1", "link2", "link3", "link4", "link5", "link6", "mini45",
               "tool_handle")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.browser,
    pytest.mark.skipif(not CHROMIUM.exists(),
                       reason="needs Debian's chromium at /usr/bin/chromium "
                              "(apt-get install -y chromium)"),
]
sync_playwright = pytest.importorskip("playwright.sync_api",
                                      reason="needs the playwright package").sync_playwright


def write_replay(path):
    """Simulates 0.5 s of a PA10 coasting about S1 (no gravity) and exports the replay."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1.0 / 1538.0)
    model = AddPA10(plant)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    meshcat = Meshcat()
    fixture = VirtualFixture(linear=[[0, 1, 0]])
    _, scene = AddRunVisualization(builder, scene_graph, plant, model.C, fixture, meshcat)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    plant.SetPositions(plant_context, PA10_NOMINAL_Q)
    plant.SetVelocities(plant_context, [0.3, 0, 0, 0, 0, 0])
    scene_context = scene.GetMyContextFromRoot(context)
    scene.GetInputPort("X_WT").FixValue(scene_context, PAPER_X_WT)
    scene.GetInputPort("wrench").FixValue(scene_context, WRENCH)
    start_replay_recording(meshcat)
    simulator.AdvanceTo(0.5)
    return export_replay(meshcat, path)


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    replay = write_replay(tmp_path_factory.mktemp("replay") / "replay.html")
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="vfdrake-chromium-"), executable_path=str(CHROMIUM),
            headless=True, args=CHROMIUM_ARGS, viewport={"width": 800, "height": 600})
        page = browser.new_page()
        page.goto(replay.as_uri())
        # The page defines `var viewer = new MeshCat.Viewer(...)` and replays the scene.
        page.wait_for_function(
            "() => window.viewer && ["
            "['drake', 'visualizer', 'pa10_6c', 'tool_handle'], ['vfdrake', 'fixture', 'linear']"
            "].every(path => Object.keys(window.viewer.scene_tree.find(path).children).length)",
            timeout=30_000)
        page.wait_for_timeout(1000)  # the animation (0.5 s, autoplay) ends on its last frame
        yield page
        browser.close()


def children(page, path):
    return page.evaluate(
        "path => Object.keys(window.viewer.scene_tree.find(path).children)", path)


def screenshot(page):
    return mpimg.imread(io.BytesIO(page.screenshot()), format="png")[..., :3]


def set_visible(page, path, visible):
    page.evaluate("([path, visible]) => { window.viewer.set_property(path, 'visible', visible);"
                  " window.viewer.render(); }", [path, visible])


def test_robot_and_fixture_objects_are_in_the_scene_tree(page):
    assert set(ROBOT_LINKS) <= set(children(page, ["drake", "visualizer", "pa10_6c"]))
    scene = set(children(page, ["vfdrake"]))
    assert {"fixture", "target", "tcp", "trail", "force", "force_preferred",
            "deviation"} <= scene


def test_canvas_is_not_blank_and_shows_the_robot(page):
    with_robot = screenshot(page)
    assert with_robot.std() > 0.02  # not a blank canvas
    set_visible(page, ["drake"], False)
    set_visible(page, ["vfdrake"], False)
    try:
        without_robot = screenshot(page)
    finally:
        set_visible(page, ["drake"], True)
        set_visible(page, ["vfdrake"], True)
    changed = np.abs(with_robot - without_robot).max(axis=-1) > 0.1
    assert changed.mean() > 0.005  # the robot and the drawings cover visible pixels


def test_the_recorded_animation_drives_the_arrows(page):
    """The arrow lengths come from the recording (not set live), scaled as configured."""
    scale_z = page.evaluate(
        "name => window.viewer.scene_tree.find(['vfdrake', name, 'shaft']).object.scale.z",
        "force")
    preferred_z = page.evaluate(
        "name => window.viewer.scene_tree.find(['vfdrake', name, 'shaft']).object.scale.z",
        "force_preferred")
    force_scale = VisualizationParams().force_scale
    assert scale_z == pytest.approx(10.0 * force_scale)
    assert preferred_z == pytest.approx(8.0 * force_scale)  # f_y only: the fixture's line
