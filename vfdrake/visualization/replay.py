"""Replay files of a run: record a Meshcat animation and export it as one offline HTML.

A batch run (``vfdrake reproduce``, a sweep) records its replays in one Meshcat per process,
``replay_meshcat()``, started quietly: Drake's "Meshcat listening for connections" line is
for someone who will open the URL, and nobody watches a batch run's Meshcat.
"""

import contextlib
import logging
import os
import pathlib

from pydrake.geometry import Meshcat

from vfdrake.files import write_atomically
from vfdrake.visualization.drawing import ROOT

_REPLAY_MESHCATS: dict[int, Meshcat] = {}
"""Process id -> that process's replay Meshcat. Keyed by pid so that a forked worker starts
its own (the parent's, inherited without its server thread, is kept, never destroyed)."""


def start_replay_recording(meshcat: Meshcat, live: bool = False) -> None:
    """Starts recording a replay: later publishes go to the animation only, not live
    (``live``: drawn live too, as in an interactive session)."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(set_visualizations_while_recording=live)


def replay_meshcat() -> Meshcat:
    """This process's Meshcat for recording replays, its drawings deleted (the robot's,
    ``/drake``, and the fixture scene's, ``drawing.ROOT``): started on the first call with
    Drake's INFO line muted (``quiet_meshcat``), then reused by every later trial of the
    process, so a batch run starts one Meshcat per worker process, not one per trial."""
    meshcat = _REPLAY_MESHCATS.get(os.getpid())
    if meshcat is None:
        meshcat = _REPLAY_MESHCATS[os.getpid()] = quiet_meshcat()
    meshcat.Delete()  # /drake, where MeshcatVisualizer draws
    meshcat.Delete(ROOT)
    return meshcat


def quiet_meshcat() -> Meshcat:
    """A new Meshcat, started without Drake's "Meshcat listening for connections at ..."
    INFO line (the ``drake`` logger is raised to WARNING while it starts, so warnings still
    show)."""
    logger = logging.getLogger("drake")
    with contextlib.ExitStack() as restore:
        restore.callback(logger.setLevel, logger.level)
        logger.setLevel(max(logger.getEffectiveLevel(), logging.WARNING))
        return Meshcat()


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

