"""The notebooks of ``notebooks/`` as pages, executed when the site builds, with a short run.

At ``builder-inited`` each ``notebooks/*.ipynb`` is copied to ``notebooks/generated/`` under
the docs, with a cell after its ``parameters`` cell that sets the site's short run (so that
the site builds in about a minute on 2 cores; the notebook itself runs the scenario's whole
trial) and a note saying so. myst-nb executes them (``nb_execution_raise_on_error``: a cell
that raises fails the build). Replays the notebooks embed are copied into the site at
``build-finished``, beside the page that embeds them.
"""

import pathlib
import shutil

import nbformat

SITE_DURATION = 2.0
"""s: simulated seconds per trial on the site (the hand grasps at 0.5 s)."""
SHORT_RUN = f"DURATION = {SITE_DURATION}  # the site's short run\n"
NOTE = ("*On this site the notebook runs a short trial ({duration} simulated seconds, set in "
        "the cell after the parameters); run `notebooks/{name}` for the scenario's whole "
        "trial.*")


def generate(source: pathlib.Path, out: pathlib.Path) -> list[pathlib.Path]:
    """Writes each notebook of ``source`` into ``out`` with the site's short run.

    Args:
        source: the repository's notebooks/ folder.
        out: the folder of the generated notebooks (created; old ones replaced).

    Returns:
        The written notebooks.
    """
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for path in sorted(source.glob("*.ipynb")):
        notebook = nbformat.read(path, as_version=4)
        index = next(i for i, cell in enumerate(notebook.cells)
                     if "parameters" in cell.metadata.get("tags", []))
        notebook.cells.insert(index + 1, nbformat.v4.new_code_cell(SHORT_RUN))
        notebook.cells.insert(1, nbformat.v4.new_markdown_cell(
            NOTE.format(duration=SITE_DURATION, name=path.name)))
        target = out / path.name
        nbformat.write(notebook, target)
        written.append(target)
    return written


def _generate(app):
    root = pathlib.Path(app.srcdir)
    generate(root.parent / "notebooks", root / "notebooks" / "generated")


def _copy_replays(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    replays = pathlib.Path(app.srcdir) / "notebooks" / "generated" / "replays"
    if replays.is_dir():
        shutil.copytree(replays, pathlib.Path(app.outdir) / "notebooks" / "generated" / "replays",
                        dirs_exist_ok=True)


def setup(app):
    """Generates the notebooks before reading and copies their replays after writing."""
    app.connect("builder-inited", _generate)
    app.connect("build-finished", _copy_replays, priority=400)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
