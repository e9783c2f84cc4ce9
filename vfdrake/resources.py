"""Where vfdrake's data files are: ``models/`` (pa10/ URDF, scenarios/ and sweeps/ YAML,
test_arms/ and tools/ URDFs), and the built-in scenarios and sweeps by name.

In a clone of the repository (an editable install, or ``PYTHONPATH`` at the clone) that is
the repository's ``models/`` beside the package; in an installed wheel it is the same folder
shipped as package data (``vfdrake.models``, mapped from ``models/`` by setup.py), found by
its import spec (``importlib.util.find_spec``). Either way it is a folder on disk (Drake's
parsers and ``package://vfdrake/...`` need a path).
"""

import importlib.util
import pathlib

_SOURCE_MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


def _models_dir() -> pathlib.Path:
    """The repository's models/ if this package runs from a clone, else the package data."""
    if (_SOURCE_MODELS / "scenarios").is_dir():
        return _SOURCE_MODELS
    spec = importlib.util.find_spec("vfdrake.models")  # data only: a namespace package
    if spec is not None and spec.submodule_search_locations:
        return pathlib.Path(next(iter(spec.submodule_search_locations)))
    return _SOURCE_MODELS  # neither: the paths built on it name the missing folder


MODELS_DIR = _models_dir()
"""vfdrake's models/ folder: pa10/ (URDF), scenarios/ and sweeps/ (YAML), test_arms/, tools/."""
SCENARIO_DIR = MODELS_DIR / "scenarios"
"""The built-in scenarios (``vfdrake run translational``)."""
SWEEP_DIR = MODELS_DIR / "sweeps"
"""The built-in sweeps (``vfdrake sweep smoke``)."""


def builtin_names(folder: pathlib.Path) -> list[str]:
    """Returns the names (file stems) of the YAML files in ``folder``, sorted.

    Args:
        folder: SCENARIO_DIR or SWEEP_DIR.
    """
    return sorted(path.stem for path in folder.glob("*.yaml"))


def resolve_builtin(argument: str, folder: pathlib.Path) -> pathlib.Path:
    """Returns the file a command's SCENARIO or SWEEP argument names.

    An existing file, or anything with a folder or a ``.yaml``/``.yml`` suffix, is a path; a
    bare name (``translational``) is the built-in file of that name in ``folder``.

    Args:
        argument: the argument as the user typed it.
        folder: where the built-in files of its kind are (SCENARIO_DIR or SWEEP_DIR).

    Raises:
        ValueError: a bare name that is no built-in file, listing the built-in names.
    """
    path = pathlib.Path(argument)
    if path.exists() or path.suffix in (".yaml", ".yml") or len(path.parts) != 1:
        return path
    builtin = folder / f"{argument}.yaml"
    if builtin.is_file():
        return builtin
    raise ValueError(f"{argument}: no such file, nor a built-in name; the built-in ones: "
                     f"{', '.join(builtin_names(folder))}")
