"""The figure of docs/guides/composing.md for manual compensation off the fixture (issue 14,
item 6): while the tool is off the line, eq. 15 turns part of the push along the line into the
correction, so the tool moves less along the line than the push alone would take it.

Ideal kinematic robot (the 7-DOF test arm), a fixture along world y, the TCP 5 mm off it
(along z), a 4.7 N push along y (a 5 N push after the F/T chain's 0.3 N deadband) for 1.5 s,
A = 5 mm/s per N: none and autonomous move 35.2 mm along the line, manual with k_d = 0.9
moves 23.9 mm (either manual_coupling) and removes the 5 mm (the issue's own trial: 22 mm
instead of 35 mm).
"""

import pytest
from pydrake.math import RigidTransform

from vfdrake.config import AdmittanceParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.testing import ControllerLoop

PUSH = [0.0, 0.0, 0.0, 0.0, 4.7, 0.0]  # [tau; f] at C in W: 4.7 N along y
OFFSET = [0.0, 0.0, 0.005]  # m: the target line 5 mm above the TCP


def _moved(compensation, **params):
    """(along the line, toward it) in mm after the 1.5 s push."""
    loop = ControllerLoop(7, VirtualFixture(linear=[[0.0, 1.0, 0.0]]), compensation,
                          AdmittanceParams(c_V=0.0, **params),
                          target_offset=RigidTransform(OFFSET))
    loop.push(PUSH)
    start = loop.X_WC().translation().copy()
    moved = loop.run_for(1.5).X_WC().translation() - start
    return 1000 * moved[1], 1000 * moved[2]


@pytest.mark.parametrize("compensation, params", [("none", {}), ("autonomous", {"k_V": 5.0})])
def test_without_manual_compensation_the_push_moves_the_tool_its_full_way(compensation, params):
    along, _ = _moved(compensation, **params)
    assert along == pytest.approx(1.5 * 0.005 * 4.7 * 1000, abs=0.2)  # 35.25 mm


@pytest.mark.parametrize("coupling", ["joint", "per_type"])
def test_manual_compensation_diverts_part_of_the_push_into_the_correction(coupling):
    along, toward = _moved("manual", k_d=0.9, manual_coupling=coupling)
    assert along == pytest.approx(23.9, abs=0.1)
    assert toward == pytest.approx(5.0, abs=0.01)  # and the 5 mm are gone
