"""The documentation: the site builds with warnings as errors, its pages show what they must in
headless Chromium, and every code block of the README and of the site's pages runs.

The build (``python -m sphinx -W -b html docs OUT``, the notebooks executed) takes about a
minute on 2 cores; it needs the ``docs`` extra (skipped, saying so, without Sphinx).
"""

import os
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile

import pytest

from vfdrake.cli import _parser

ROOT = pathlib.Path(__file__).resolve().parent.parent
GENERATED = ("api/generated", "reference/generated", "notebooks/generated", "_build")
PAGES = [ROOT / "README.md"] + sorted(
    p for p in (ROOT / "docs").rglob("*.md") if not any(g in p.as_posix() for g in GENERATED))
FENCE = re.compile(r"^( *)```(\w*)\n(.*?)^\1```", re.M | re.S)
# Shell commands a test does not run, each with the reason; every other line of a bash block
# must be a `vfdrake ...` command line, which is parsed by vfdrake's own parser.
NOT_RUN = {
    ". .venv/bin/activate": "activates the virtual environment it follows",
    "cd ": "changes folder",
    "python3 -m venv": "makes a virtual environment (.ci/run does, in a fresh one)",
    "pip install": "installs packages (.ci/run does; tests/test_install.py installs the tree)",
    "python -m pip install": "installs packages (.ci/run does)",
    "python -m ruff check": "the lint step of .ci/run",
    "python -m pytest": "the test suite itself",
    "VFDRAKE_DOCS_SITE=site python -m pytest": "the test suite itself, on the site just built",
    "python -m sphinx": "the site build: test_the_site_builds_with_warnings_as_errors runs it",
    "git clone": "downloads (the tests never use the network)",
    "export DRAKE_MODELS": "names a local checkout of Drake's models (absent here)",
    "python benchmarks/": "a benchmark (minutes of CPU; prints figures, asserts none)",
    "bash .ci/run": "CI itself",
}


def code_blocks(language):
    """(page, text) of every fenced block of ``language`` in the README and the site's pages."""
    return [(page.relative_to(ROOT), match.group(3)) for page in PAGES
            for match in FENCE.finditer(page.read_text()) if match.group(2) == language]


def _commands(text):
    """The command lines of a shell block: continuations joined, comments dropped, && split."""
    joined = re.sub(r"\\\n\s*", " ", text)
    for line in joined.splitlines():
        line = line.split(" #")[0].strip()
        if line and not line.startswith("#"):
            yield from (part.strip() for part in line.split("&&"))


def test_the_pages_have_code_blocks():
    assert len(code_blocks("python")) >= 3 and len(code_blocks("bash")) >= 5


@pytest.mark.slow
@pytest.mark.parametrize("page, code", code_blocks("python"),
                         ids=lambda value: str(value)[:40] if isinstance(value, pathlib.Path)
                         else "")
def test_every_python_block_runs(page, code, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"{page}:\n{code}\n{result.stderr}"


@pytest.mark.parametrize("page, code", code_blocks("bash"),
                         ids=lambda value: str(value)[:40] if isinstance(value, pathlib.Path)
                         else "")
def test_every_shell_command_is_a_valid_vfdrake_command_or_not_run_for_a_reason(page, code):
    parser = _parser()
    for command in _commands(code):
        if any(command.startswith(prefix) for prefix in NOT_RUN):
            continue
        words = shlex.split(command)
        assert words[0] == "vfdrake", f"{page}: {command!r} is neither vfdrake nor in NOT_RUN"
        args, extra = parser.parse_known_args(words[1:])
        assert not extra and args.command, f"{page}: {command!r}: {extra}"


@pytest.mark.parametrize("page, code", code_blocks("yaml"),
                         ids=lambda value: str(value)[:40] if isinstance(value, pathlib.Path)
                         else "")
def test_every_yaml_block_is_a_valid_scenario_or_sweep(page, code, tmp_path):
    from vfdrake.experiments import sweep
    from vfdrake.resources import SCENARIO_DIR
    from vfdrake.sim.scenario import ParseScenario

    if not code.startswith("scenario:"):
        ParseScenario(code, name=str(page))  # raises naming the key
        return
    (tmp_path / "scenarios").symlink_to(SCENARIO_DIR)  # as a sweep of models/sweeps/ sees it
    (tmp_path / "sweeps").mkdir()
    (tmp_path / "sweeps" / "block.yaml").write_text(code)
    assert sweep.prepare_variants(sweep.load_sweep(tmp_path / "sweeps" / "block.yaml"))


@pytest.fixture(scope="module")
def site():
    built = os.environ.get("VFDRAKE_DOCS_SITE")  # .ci/run's build, the same command
    if built and (pathlib.Path(built) / "index.html").is_file():
        return pathlib.Path(built)
    pytest.importorskip("sphinx", reason="needs the docs extra: pip install '.[docs]'")
    pytest.importorskip("myst_nb", reason="needs the docs extra: pip install '.[docs]'")
    out = pathlib.Path(tempfile.mkdtemp(prefix="vfdrake-site-"))
    result = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html",
                             str(ROOT / "docs"), str(out)], capture_output=True, text=True,
                            timeout=1200)
    assert result.returncode == 0, result.stderr[-4000:]
    return out


@pytest.mark.slow
def test_the_site_builds_with_warnings_as_errors(site):
    api = site / "api" / "generated"
    for name in ("AddCooperativeController", "VFProjector", "Scenario", "register_compensation"):
        assert (api / f"{name}.html").is_file(), name
    page = (api / "AddCooperativeController.html").read_text()
    assert "pydrake-box" in page and "v_command" in page
    assert "https://drake.mit.edu/pydrake/pydrake.multibody.plant.html" in page
    keys = (site / "reference" / "generated" / "scenario_keys.html").read_text()
    assert "controller.safety.max_linear_speed" in keys and "robot.flange_frame" in keys
    for guide in ("scenarios", "safety", "conventions", "layout", "outputs"):
        assert (site / "guides" / f"{guide}.html").is_file(), guide


CHROMIUM = pathlib.Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]


@pytest.fixture(scope="module")
def browser(site):
    if not CHROMIUM.exists():
        pytest.skip("needs Debian's chromium at /usr/bin/chromium (apt-get install -y chromium)")
    sync_playwright = pytest.importorskip("playwright.sync_api",
                                          reason="needs the playwright package").sync_playwright
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="vfdrake-chromium-"), executable_path=str(CHROMIUM),
            headless=True, args=CHROMIUM_ARGS, viewport={"width": 1200, "height": 900})
        yield context.new_page()
        context.close()


@pytest.mark.slow
@pytest.mark.browser
def test_index_api_and_notebook_pages_show_text_diagram_and_figure(site, browser):
    browser.goto((site / "index.html").as_uri())
    assert "Virtual fixtures with manual and autonomous error compensation" in (
        browser.inner_text("article"))
    browser.goto((site / "api" / "generated" / "AddCooperativeController.html").as_uri())
    box = browser.locator("td.pydrake-box").first
    assert box.is_visible() and "AddCooperativeController" in box.inner_text()
    inputs = browser.locator("td.pydrake-inputs .pydrake-port").all_inner_texts()
    outputs = browser.locator("td.pydrake-outputs .pydrake-port").all_inner_texts()
    assert inputs[:3] == ["wrench", "X_WT", "robot_state"] and "v_command" in outputs
    box_x = box.bounding_box()["x"]
    assert (browser.locator("td.pydrake-inputs").bounding_box()["x"] < box_x
            < browser.locator("td.pydrake-outputs").bounding_box()["x"])
    assert "Adds the cooperative virtual-fixture controller" in browser.inner_text("article")
    browser.goto((site / "notebooks" / "generated" / "kd_sweep.html").as_uri())
    figures = browser.locator("article img[src*='.png'], article .cell_output img")
    assert figures.count() >= 1
    assert browser.evaluate("() => Array.from(document.querySelectorAll('article img'))"
                            ".some(img => img.complete && img.naturalWidth > 100)")


@pytest.fixture(scope="module")
def ext():
    """The site's extensions (docs/_ext), importable without building."""
    pytest.importorskip("sphinx", reason="needs the docs extra: pip install '.[docs]'")
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import pydrake_system
        import scenario_reference
        import vfdrake_api
        yield vfdrake_api, pydrake_system, scenario_reference
    finally:
        sys.path.remove(str(ROOT / "docs" / "_ext"))


def test_every_public_name_has_its_summary_and_arguments(ext):
    vfdrake_api = ext[0]
    names = vfdrake_api.public_names()
    assert {"AddCooperativeController", "VFProjector", "register_compensation"} <= {
        name for _, name, _ in names}
    assert [gap for _, name, obj in names for gap in vfdrake_api.docstring_gaps(name, obj)] == []

    def undocumented(a, b):
        return a + b

    def half(a, b):
        """Adds.

        Args:
            a: one.
        """

    assert vfdrake_api.docstring_gaps("f", undocumented) == ["f: no docstring"]
    assert vfdrake_api.docstring_gaps("g", half) == ["g: Args: does not describe b"]


def test_pydrake_names_link_to_their_page_of_pydrakes_reference(ext):
    assert ext[0].pydrake_url("pydrake.systems.framework.DiagramBuilder") == (
        "https://drake.mit.edu/pydrake/pydrake.systems.framework.html"
        "#pydrake.systems.framework.DiagramBuilder")
    assert ext[0].pydrake_url("vfdrake.Scenario") is None


def test_a_pydrake_system_block_is_drawn_inputs_left_outputs_right(ext):
    pydrake_system = ext[1]
    data = pydrake_system.parse_block("name: S\ninput_ports:\n- u\noutput_ports:\n- y\n- z\n")
    html = pydrake_system.render_html(data)
    assert html.index("pydrake-inputs") < html.index("pydrake-box") < html.index(
        "pydrake-outputs")
    assert ">u<" in html and ">S<" in html and ">z<" in html
    with pytest.raises(ValueError, match="unknown keys"):
        pydrake_system.parse_block("name: S\ninputs: [u]\n")


def test_the_scenario_reference_has_every_key_with_its_sentence(ext):
    from vfdrake import Scenario

    rows = ext[2].rows(Scenario)
    keys = {key for key, *_ in rows}
    assert {"duration", "X_WT", "controller.k_V", "controller.safety.max_linear_speed",
            "robot.flange_frame", "faults[i].kind", "hand.stiffness"} <= keys
    assert all(text for *_, text in rows)


def test_port_bullets_become_field_items_only_in_port_sections(ext):
    lines = ["Input ports:", "  - ``wrench`` (6): [tau; f]", "    at C", "Output ports:",
             "  - ``v_command`` (m): x", "", "Notes:", "  - ``x``: y"]
    ext[0].unbullet_ports(lines)
    assert lines == ["Input ports:", "  wrench (6): [tau; f]", "    at C", "Output ports:",
                     "  v_command (m): x", "", "Notes:", "  - ``x``: y"]
