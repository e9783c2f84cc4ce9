"""vfdrake.resources: models/ from a clone, the built-in scenarios and sweeps by name."""

import pathlib

import pytest

from vfdrake.resources import (
    MODELS_DIR,
    SCENARIO_DIR,
    SWEEP_DIR,
    builtin_names,
    resolve_builtin,
)


def test_models_are_the_clones_models_folder():
    assert MODELS_DIR == pathlib.Path(__file__).resolve().parent.parent / "models"
    assert (MODELS_DIR / "pa10" / "pa10_6c.urdf").is_file()


def test_a_bare_name_is_the_built_in_file_and_a_path_stays_a_path(tmp_path):
    assert resolve_builtin("translational", SCENARIO_DIR) == SCENARIO_DIR / "translational.yaml"
    assert resolve_builtin("smoke", SWEEP_DIR) == SWEEP_DIR / "smoke.yaml"
    for path in ("x.yaml", "dir/translational", str(tmp_path)):
        assert resolve_builtin(path, SCENARIO_DIR) == pathlib.Path(path)


def test_an_unknown_name_lists_the_built_in_ones():
    with pytest.raises(ValueError, match=r"^nosuch: no such file, nor a built-in name; the "
                                         r"built-in ones: .*rotational, .*translational"):
        resolve_builtin("nosuch", SCENARIO_DIR)
    assert "translational" in builtin_names(SCENARIO_DIR)
