"""The one thing pyproject.toml cannot say: models/ stays at the repository's top level and is
installed as the package ``vfdrake.models`` (scenarios, sweeps, URDFs), so that
``vfdrake.resources`` finds it with importlib.resources in a non-editable install."""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["vfdrake", "vfdrake.*"]) + ["vfdrake.models"],
    package_dir={"vfdrake.models": "models"},
    package_data={"vfdrake.models": ["*/*.yaml", "*/*.urdf"]},
)
