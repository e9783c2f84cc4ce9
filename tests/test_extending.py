"""Extending vfdrake from outside the package: a user's own compensation law in one file.

The law below is what the guide docs/guides/extending.md shows: a CompensatorBase
subclass with its own parameters, registered by name or passed as an instance.
"""

import dataclasses

import numpy as np
import pytest

import vfdrake
from vfdrake.config import AdmittanceParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.systems.controller.compensator_base import CompensatorBase
from vfdrake.testing import ControllerLoop


@dataclasses.dataclass
class SlowCorrectionParams:
    """The toy law's own parameter: its correction rate, 1/s."""

    rate: float = 1.0


class SlowCorrectionCompensator(CompensatorBase):
    """Guidance (eq. 6) plus a correction ``rate * e_V``: eq. 18 with the law's own gain."""

    def __init__(self, params=None, law_params=None):
        super().__init__(params)
        self.law_params = law_params or SlowCorrectionParams()

    def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
        correction = self.law_params.rate * e_V
        return self._law.guidance(gamma, P_U, P_V, R_WC) + correction, correction


@pytest.fixture(scope="module")
def slow_correction():
    vfdrake.register_compensation(
        "slow_correction", lambda params, period: SlowCorrectionCompensator(params),
        replace=True)
    return "slow_correction"


OFFSET = vfdrake.VirtualFixture()  # empty fixture: the whole pose error is deviation


def deviation_after(compensation, seconds=1.0):
    from pydrake.math import RigidTransform
    rig = ControllerLoop(6, OFFSET, compensation, target_offset=RigidTransform([0, 0, 0.004]))
    return np.linalg.norm(rig.run_for(seconds).output("e_V"))


def test_a_registered_law_runs_by_name_at_its_own_rate(slow_correction):
    assert slow_correction in vfdrake.compensation_names()
    # rate 1/s for 1 s leaves about e^-1 of 4 mm (a little more: the safety governor ramps
    # the correction's speed up at its acceleration cap); the built-in autonomous law
    # (k_V 5 /s) far less
    assert deviation_after(slow_correction) == pytest.approx(0.004 * np.exp(-1.0), rel=0.1)
    assert deviation_after("autonomous") < 0.004 * np.exp(-4.0)


def test_a_law_instance_keeps_its_own_parameters():
    law = SlowCorrectionCompensator(AdmittanceParams(), SlowCorrectionParams(rate=2.0))
    assert deviation_after(law) == pytest.approx(0.004 * np.exp(-2.0), rel=0.1)


def test_scenarios_accept_a_registered_law(slow_correction):
    scenario = vfdrake.ParseScenario(f"compensation: {slow_correction}\n")
    assert scenario.compensation == slow_correction
    with pytest.raises(ValueError, match=r"compensation: expected one of \(.*'slow_correction'"):
        vfdrake.ParseScenario("compensation: fast_correction\n")


def test_registering_twice_or_a_non_law_is_a_clear_error(slow_correction):
    with pytest.raises(ValueError, match="already registered"):
        vfdrake.register_compensation(slow_correction, lambda params, period: None)
    with pytest.raises(TypeError, match="factory: expected a callable"):
        vfdrake.register_compensation("broken", "not a factory")
    vfdrake.register_compensation("not_a_law", lambda params, period: object(), replace=True)
    with pytest.raises(TypeError, match="expected a CompensatorBase"):
        ControllerLoop(6, VirtualFixture(), "not_a_law")
