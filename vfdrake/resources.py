"""Where vfdrake's data files are: ``models/`` at the repository root, beside the package (as in
the README's editable install)."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
"""The repository's models/ directory: pa10/ (URDF), scenarios/ and sweeps/ (YAML)."""
