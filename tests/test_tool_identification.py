"""Tool identification by least squares, and the tool/sensor configs.

Tolerances: with the mini45's averaged noise (0.02 N, 0.5 mN*m per reading) and six
orientations, mass within 5 g, COM within 2 mm, force bias within 0.03 N.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RollPitchYaw, RotationMatrix

from vfdrake.config import FTSensorParams
from vfdrake.robots import mini45
from vfdrake.robots.tool_identification import (
    STANDARD_GRAVITY_W,
    ToolParams,
    gravity_wrench_S,
    identify_tool,
)

SIX_ORIENTATIONS = [RotationMatrix(RollPitchYaw(rpy)) for rpy in (
    [0, 0, 0], [np.pi / 2, 0, 0], [0, np.pi / 2, 0], [np.pi, 0, 0.3],
    [-np.pi / 2, 0.4, 1.0], [0.3, -np.pi / 2, -0.5])]


def readings(tool, bias, rotations, noise_std=0.0, seed=0):
    rng = np.random.default_rng(seed)
    noise = np.array([5e-4, 5e-4, 5e-4, 0.02, 0.02, 0.02]) * noise_std
    return np.array([gravity_wrench_S(tool, R.inverse().matrix()) + bias
                     + noise * rng.standard_normal(6) for R in rotations])


def test_gravity_wrench_of_a_hanging_tool():
    tool = ToolParams(mass=0.45, p_SScm=[0.0, 0.0, 0.07])
    # S pitched by 90 degrees: its z axis horizontal, along +x of W.
    R_SW = RotationMatrix(RollPitchYaw(0, np.pi / 2, 0)).inverse().matrix()
    wrench = gravity_wrench_S(tool, R_SW)
    f_S = R_SW @ (0.45 * STANDARD_GRAVITY_W)
    np.testing.assert_allclose(wrench[3:], f_S, atol=1e-12)
    np.testing.assert_allclose(wrench[:3], np.cross([0, 0, 0.07], f_S), atol=1e-12)
    assert np.linalg.norm(wrench[:3]) == pytest.approx(0.45 * 9.81 * 0.07)


def test_identify_tool_recovers_mass_com_and_bias_with_noise():
    tool = ToolParams(mass=0.45, p_SScm=[0.004, -0.003, 0.07])
    bias = np.array([0.02, -0.015, 0.01, 1.5, -2.0, 0.7])
    found, found_bias = identify_tool(SIX_ORIENTATIONS, readings(tool, bias, SIX_ORIENTATIONS,
                                                                 noise_std=1.0))
    assert abs(found.mass - 0.45) < 0.005
    np.testing.assert_allclose(found.p_SScm, tool.p_SScm, atol=0.002)
    np.testing.assert_allclose(found_bias[3:], bias[3:], atol=0.03)
    np.testing.assert_allclose(found_bias[:3], bias[:3], atol=0.002)


@given(mass=st.floats(0.1, 2.0), com=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3))
def test_identify_tool_is_exact_without_noise(mass, com):
    tool = ToolParams(mass=mass, p_SScm=com)
    bias = np.array([0.1, 0.2, -0.3, 3.0, -1.0, 2.0])
    rotations = SIX_ORIENTATIONS[:3]
    found, found_bias = identify_tool(rotations, readings(tool, bias, rotations))
    assert found.mass == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(found.p_SScm, com, atol=1e-9)
    np.testing.assert_allclose(found_bias, bias, atol=1e-9)


def test_identify_tool_rejects_too_few_or_degenerate_orientations():
    tool = ToolParams()
    with pytest.raises(ValueError, match="N >= 3"):
        identify_tool(SIX_ORIENTATIONS[:2], readings(tool, np.zeros(6), SIX_ORIENTATIONS[:2]))
    about_gravity = [RotationMatrix.MakeZRotation(a) for a in (0.0, 1.0, 2.0)]
    with pytest.raises(ValueError, match="span 3-D"):
        identify_tool(about_gravity, readings(tool, np.zeros(6), about_gravity))
    with pytest.raises(ValueError, match="N x 6"):
        identify_tool(SIX_ORIENTATIONS, np.zeros((6, 5)))


def test_configs_load_from_yaml_and_name_bad_fields():
    tool = yaml_load_typed(schema=ToolParams, data="mass: 0.3\np_SScm: [0, 0.01, 0.05]\n")
    assert tool.mass == 0.3 and tool.p_SScm == [0.0, 0.01, 0.05]
    sensor = yaml_load_typed(schema=FTSensorParams, data="seed: 7\n")
    assert sensor.seed == 7
    with pytest.raises(ValueError, match="mass"):
        ToolParams(mass=-1.0)
    with pytest.raises(ValueError, match="p_SScm"):
        ToolParams(p_SScm=[0.0, 0.1])
    with pytest.raises(ValueError, match="noise_std"):
        FTSensorParams(noise_std=[0.1] * 5)
    with pytest.raises(ValueError, match=r"FTSensorParams\.sample_period: expected a period"):
        yaml_load_typed(schema=FTSensorParams, data="sample_period: -1.0\n")


def test_calibration_is_mini45_shaped_and_well_conditioned():
    C = mini45.CALIBRATION
    off_diagonal = C - np.diag(np.diag(C))
    assert np.abs(off_diagonal).max() > 10.0  # not a diagonal matrix
    np.testing.assert_allclose(C[5], [34.4, 1.7, 33.7, 1.5, 33.6, 1.2])  # the sheet's Fz row
    assert np.linalg.cond(C / mini45.CALIBRATION_RANGE[:, None]) < 2.0
    # Every single-axis full-scale load stays inside the +-10 V gauge range.
    gauge_from_wrench = np.linalg.inv(C)
    assert np.abs(gauge_from_wrench * mini45.CALIBRATION_RANGE).max() < 6.0
    # The sheet's gauge noise (0.62-0.92 mV) maps to the sheet's per-axis noise.
    axis_noise = np.linalg.norm(C, axis=1) * 0.75e-3
    np.testing.assert_allclose(axis_noise, mini45.NOISE_STD, rtol=0.15)
