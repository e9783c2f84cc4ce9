"""A non-editable ``pip install .`` in a fresh venv runs the documented commands from an empty
folder: the scenarios, sweeps and URDFs come with the package (``vfdrake.models``).

Offline: the venv sees this interpreter's packages (drake, numpy, matplotlib, pip, setuptools)
through a path file, and vfdrake is built with ``--no-deps --no-build-isolation`` from a copy of the
repository's sources. About 1-2 minutes on 2 cores.
"""

import importlib.metadata
import os
import pathlib
import shutil
import subprocess
import sys
import venv

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = ("setup.py", "pyproject.toml", "README.md", "LICENSE", "vfdrake", "models")
SETUPTOOLS = tuple(int(x) for x in importlib.metadata.version("setuptools").split(".")[:2])

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(SETUPTOOLS < (77, 0),
                       reason="building vfdrake offline needs setuptools >= 77 in this "
                              "environment (pip install 'setuptools>=77'; .ci/run does)"),
]


def _venv(path):
    """A venv without packages of its own that sees this interpreter's site-packages, pip
    and setuptools included, after its own (where vfdrake goes)."""
    venv.EnvBuilder(with_pip=False).create(path)
    python = path / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()"
                                         "['purelib'])"], check=True, capture_output=True,
                          text=True).stdout.strip()
    host = [p for p in sys.path if p.endswith(("site-packages", "dist-packages"))]
    (pathlib.Path(site) / "host_packages.pth").write_text("\n".join(host) + "\n")
    return python


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the venv's python, its environment) with vfdrake installed from a copy of the tree."""
    root = tmp_path_factory.mktemp("install")
    source = root / "source"
    source.mkdir()
    for name in SOURCES:
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy2
        copy(ROOT / name, source / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                            if (ROOT / name).is_dir() else {}))
    python = _venv(root / "venv")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-build-isolation", "--no-index", str(source)],
                   check=True, env=env, cwd=root)
    shutil.rmtree(source)  # nothing of the tree is left to find
    return python, env


def _vfdrake(installed, folder, *args):
    python, env = installed
    return subprocess.run([python.parent / "vfdrake", *args], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_package_finds_its_models_in_site_packages(installed, tmp_path):
    python, env = installed
    out = subprocess.run([python, "-c", "from vfdrake.resources import MODELS_DIR; "
                                        "print(MODELS_DIR)"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True).stdout.strip()
    assert "site-packages" in out and out.endswith("models")
    assert (pathlib.Path(out) / "scenarios" / "translational.yaml").is_file()
    assert (pathlib.Path(out) / "pa10" / "pa10_6c.urdf").is_file()


def test_run_a_built_in_scenario_from_an_empty_folder(installed, tmp_path):
    result = _vfdrake(installed, tmp_path, "run", "translational", "--out", "x")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "x" / "metrics.json").is_file()
    assert (tmp_path / "x" / "translational.html").is_file()


def test_reproduce_quick_from_an_empty_folder(installed, tmp_path):
    result = _vfdrake(installed, tmp_path, "reproduce", "--quick", "--seeds", "1")
    assert result.returncode == 0, result.stderr
    assert {"results.json", "tables.md", "claims.md"} <= {
        p.name for p in (tmp_path / "vfdrake-results").iterdir()}


def test_sweep_a_built_in_sweep_from_an_empty_folder(installed, tmp_path):
    result = _vfdrake(installed, tmp_path, "sweep", "smoke", "--out", "s")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "s" / "results.json").is_file() and (tmp_path / "s" / "results.md").is_file()
