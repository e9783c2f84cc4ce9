"""Output files, for every layer: the output folder checked before any work
(``prepare_output_dir``), every file written atomically (``write_atomically``) and names from
scenarios and trials made safe to use in file names (``safe_file_name``).

An atomic write goes to a temporary file in the target's folder (``.<name>.<random>.partial``),
is flushed to disk, then renamed over the target: a reader, an interrupt or a full disk sees
the previous complete file or the new complete file (or none), never a truncated one.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import re
import tempfile
from collections.abc import Callable
from typing import BinaryIO


class OutputError(Exception):
    """An output file could not be written; the previous complete file (if any) is kept."""


def _umask():
    current = os.umask(0o022)
    os.umask(current)
    return current


_FILE_MODE = 0o666 & ~_umask()
"""Mode of the written files: what ``open(path, "w")`` gives (mkstemp creates them 0600)."""


def write_atomically(path: str | os.PathLike,
                     content: str | bytes | Callable[[BinaryIO], object]) -> pathlib.Path:
    """Writes ``content`` to ``path`` atomically (temporary file, fsync, rename).

    Args:
        path: the file to write; its folder must exist.
        content: text (written as UTF-8), bytes, or a callable that writes the file's bytes
            into the binary file object it is given (e.g. ``lambda f: figure.savefig(f)``).

    Returns:
        ``path`` as a pathlib.Path.

    Raises:
        OutputError: the file could not be written (disk full, no permission, ...); the
            temporary file is removed and the previous ``path`` left as it was. Any other
            exception of ``content`` (and an interrupt) also removes the temporary file.
    """
    path = pathlib.Path(path)
    partial = None
    try:
        fd, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                                       suffix=".partial")
        with os.fdopen(fd, "wb") as file:
            if callable(content):
                content(file)
            else:
                file.write(content.encode("utf-8") if isinstance(content, str) else content)
            file.flush()
            os.fsync(file.fileno())
        os.chmod(partial, _FILE_MODE)
        os.replace(partial, path)
    except BaseException as error:
        if partial is not None:
            with contextlib.suppress(OSError):
                os.unlink(partial)
        if isinstance(error, OSError):
            raise OutputError(f"cannot write {path}: {error.strerror or error}") from error
        raise
    return path


_UNSAFE = re.compile(r"[^A-Za-z0-9._=+-]+")
MAX_NAME_LENGTH = 120


def safe_file_name(name: str, default: str = "trial") -> str:
    """``name`` made safe as one file name (no folder part): every run of characters other
    than letters, digits and ``._=+-`` becomes ``_``, a leading ``.`` becomes ``_`` (no
    hidden file, no ``..``), at most ``MAX_NAME_LENGTH`` characters; ``default`` when empty.
    E.g. ``"../x"`` -> ``"_._x"``, ``"kd_sweep_kd0.5"`` unchanged."""
    safe = _UNSAFE.sub("_", str(name))[:MAX_NAME_LENGTH]
    if safe.startswith("."):
        safe = "_" + safe[1:]
    return safe or default


def prepare_output_dir(path: str | os.PathLike, option: str = "--out") -> pathlib.Path:
    """Creates the output folder ``path`` if needed and checks that files can be written
    into it: to call before any work, so that a bad ``--out`` costs nothing.

    Raises:
        ValueError: ``path`` is not a folder, cannot be created or is not writable; the
            message starts with ``option``.
    """
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: {path} exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"{option}: cannot create the directory {path}: "
                         f"{error.strerror or error}") from None
    try:
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        raise ValueError(f"{option}: cannot write into the directory {path}: "
                         f"{error.strerror or error}") from None
    return path
