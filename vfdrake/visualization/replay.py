"""Replay files of a run: record a Meshcat animation and export it as one offline HTML."""

import os
import pathlib

from pydrake.geometry import Meshcat

from vfdrake.files import write_atomically


def start_replay_recording(meshcat: Meshcat) -> None:
    """Starts recording a replay: later publishes go to the animation only, not live."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(set_visualizations_while_recording=False)


def export_replay(meshcat: Meshcat, path: str | os.PathLike) -> pathlib.Path:
    """Stops the recording, publishes it and writes a self-contained replay HTML to ``path``.

    The file opens offline in any browser (the scene, the animation and the viewer are
    embedded). Call ``start_replay_recording(meshcat)`` before the simulation.

    Args:
        meshcat: the Meshcat that recorded the run.
        path: the file to write; must end in ``.html`` (or ``.htm``). Missing parent
            directories are created. It is written atomically (a temporary file beside it,
            flushed, then renamed): a full disk or an interrupt leaves the previous file or
            none, never a truncated one.

    Returns:
        the written path (pathlib.Path).
    """
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"export_replay: path must end in .html, got {str(path)!r}")
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, meshcat.StaticHtml())
    return path

