"""Checks of a pose written as Drake's ``schema.Transform`` (a scenario's ``X_WT``): the values
``yaml_load_typed`` accepts but a run cannot use (NaN, inf, a random rotation) are a
ValueError naming the dotted path, ``X_WT.rotation.deg: expected ...``. Imports pydrake (not
re-exported by ``vfdrake.config``)."""

import numpy as np
from pydrake.common.schema import Rotation, Transform

from vfdrake.config.checked import field_path
from vfdrake.config.limits import MAX_ANGLE_DEG, MAX_POSITION
from vfdrake.core.checks import require, require_number, require_vector
from vfdrake.core.fixtures import MAX_UNIT_COMPONENT

ROTATION_FORMS = "!Rpy {deg: [r, p, y]}, !AngleAxis {angle_deg: a, axis: [x, y, z]} or !Identity {}"
"""The rotations a deterministic pose may be written with (in YAML)."""


def check_transform(path, transform):
    """Raises ValueError ``'<path>.<field>: expected <form>, got <value>'`` unless
    ``transform`` is a deterministic Transform: translation 3 numbers, each in [-10, 10] m;
    rotation !Rpy (degrees, each in [-360, 360]), !AngleAxis (angle_deg in [-360, 360], a
    non-zero axis) or !Identity."""
    require(isinstance(transform, Transform), path, "a pydrake.common.schema.Transform",
            transform)
    translation = transform.translation
    require(isinstance(translation, np.ndarray), field_path(path, "translation"),
            "a list of 3 numbers (a deterministic translation)", translation)
    require_vector(field_path(path, "translation"), translation.tolist(), 3,
                   low=-MAX_POSITION, high=MAX_POSITION, unit="m")
    rotation = transform.rotation.value
    inner = field_path(path, "rotation")
    if isinstance(rotation, Rotation.Rpy):
        require(isinstance(rotation.deg, np.ndarray), field_path(inner, "deg"),
                "a list of 3 numbers (deterministic angles)", rotation.deg)
        require_vector(field_path(inner, "deg"), rotation.deg.tolist(), 3,
                       low=-MAX_ANGLE_DEG, high=MAX_ANGLE_DEG, unit="deg")
    elif isinstance(rotation, Rotation.AngleAxis):
        require_number(field_path(inner, "angle_deg"), rotation.angle_deg, -MAX_ANGLE_DEG,
                       MAX_ANGLE_DEG, "deg")
        axis = rotation.axis
        require(isinstance(axis, np.ndarray), field_path(inner, "axis"),
                "a list of 3 numbers (a deterministic axis)", axis)
        axis = require_vector(field_path(inner, "axis"), axis.tolist(), 3,
                              low=-MAX_UNIT_COMPONENT, high=MAX_UNIT_COMPONENT)
        require(np.linalg.norm(axis) > 1e-12, field_path(inner, "axis"), "a non-zero 3-vector",
                axis.tolist())
    else:
        require(isinstance(rotation, Rotation.Identity), inner, ROTATION_FORMS, rotation)
