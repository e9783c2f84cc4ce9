"""TargetSource."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from vfdrake.sim.targets import TargetSource

X_WT0 = RigidTransform(RollPitchYaw(np.deg2rad([-90.0, 0.0, -90.0])), [0.621, 0.0, 0.548])


def X_WT_at(source, t):
    context = source.CreateDefaultContext()
    context.SetTime(t)
    return source.GetOutputPort("X_WT").Eval(context)


def test_fixed_target_is_constant():
    source = TargetSource(X_WT0)
    assert X_WT_at(source, 7.0).IsExactlyEqualTo(X_WT0)


def test_moving_target_translates_and_turns_about_its_origin():
    source = TargetSource(X_WT0, V_WT=[0.0, 0.0, 0.1, 0.0, 0.02, 0.0])
    X = X_WT_at(source, 2.0)
    np.testing.assert_allclose(X.translation(), [0.621, 0.04, 0.548], atol=1e-12)
    R_expected = RotationMatrix.MakeZRotation(0.2) @ X_WT0.rotation()
    np.testing.assert_allclose(X.rotation().matrix(), R_expected.matrix(), atol=1e-12)


def test_bad_arguments_are_clear_errors():
    with pytest.raises(TypeError, match="X_WT0"):
        TargetSource(np.eye(4))
    with pytest.raises(ValueError, match="V_WT"):
        TargetSource(X_WT0, V_WT=[0.0, 1.0])
