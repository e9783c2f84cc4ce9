"""Every notebook under notebooks/ runs top to bottom, headless, with a short run injected."""

import pathlib

import nbformat
import pytest

nbclient = pytest.importorskip("nbclient", reason="needs nbclient and ipykernel")

NOTEBOOKS = sorted((pathlib.Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
# 0.7 s: past the hand's 0.5 s grasp, so every trial has samples for its eq. 19 metrics.
SHORT_RUN = "DURATION = 0.7\nK_D_VALUES = [0.0, 1.0]\nREPLAY_DIR = {replay_dir!r}\n"


def test_notebooks_exist_and_are_stored_without_outputs():
    assert {p.stem for p in NOTEBOOKS} >= {"translational_fixture", "rotational_pivot",
                                           "kd_sweep", "compose_controller"}
    for path in NOTEBOOKS:
        notebook = nbformat.read(path, as_version=4)
        code = [cell for cell in notebook.cells if cell.cell_type == "code"]
        assert all(not cell.outputs and cell.execution_count is None for cell in code), path
        assert any("parameters" in cell.metadata.get("tags", []) for cell in code), path


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs_headless(path, tmp_path):
    notebook = nbformat.read(path, as_version=4)
    index = next(i for i, cell in enumerate(notebook.cells)
                 if "parameters" in cell.metadata.get("tags", []))
    notebook.cells.insert(index + 1, nbformat.v4.new_code_cell(
        SHORT_RUN.format(replay_dir=str(tmp_path / "replays"))))
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "".join(output.get("text", "") for cell in notebook.cells
                   for output in cell.get("outputs", []))
    assert "Traceback" not in text
    images = [output for cell in notebook.cells for output in cell.get("outputs", [])
              if "image/png" in output.get("data", {})]
    assert images, "each notebook shows at least one matplotlib figure"
