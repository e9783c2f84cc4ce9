"""The warm twin (vfdrake.hardware.warm_twin): the session's station again, on a private
memq:// bus, armed, ticked on the arm's newest status; it never reads the real sensor and its
faults are neither logged nor kept."""

import logging
import pathlib
import socket

import numpy as np
import pytest

from vfdrake.core.safety import ControllerFault
from vfdrake.hardware.lcm_force_torque import LcmForceTorqueReceiver
from vfdrake.hardware.warm_twin import TWIN_NAME, WarmTwin
from vfdrake.sim.scenario import ParseScenario
from vfdrake.testing import iiwa_status_message

ROOT = pathlib.Path(__file__).resolve().parents[1]
ARM7 = (ROOT / "models/scenarios/test_arm7_translational.yaml").read_text()
Q0 = [0.0, 0.8, 0.0, 1.5, 0.0, 0.84, 0.0]


def _status(q):
    return iiwa_status_message(q).encode()


@pytest.fixture
def sensor():
    """A UDP socket on 127.0.0.1 where the scenario's Net F/T is: it must hear nothing."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
        yield sock


@pytest.fixture
def twin(sensor):
    scenario = ParseScenario(ARM7 + f"""
hardware:
  arm_driver: {{kind: iiwa}}
  ft: {{netft: {{address: 127.0.0.1, port: {sensor.getsockname()[1]}}}}}
  realtime: {{spin: 0.005, warm_period: 0.0005}}
""")
    twin = WarmTwin(scenario)
    yield twin
    twin.close()


def _fault(twin):
    return ControllerFault(int(twin.station.GetOutputPort("fault").Eval(
        twin.context)[0]))


def test_the_twin_ticks_armed_on_the_status_it_is_given(twin):
    q = np.array(Q0) + 0.01
    for _ in range(40):
        twin.tick(_status(q))
    context = twin.context
    assert twin.ticks == 40
    assert context.get_time() == pytest.approx(40 * 0.005, abs=1e-3)
    assert _fault(twin) == ControllerFault.OK  # re-armed after its F/T's start-up STALE
    np.testing.assert_allclose(twin.station.GetOutputPort("robot_state").Eval(context)[:7], q)


def test_the_twin_never_reads_or_asks_the_real_sensor(twin, sensor):
    for _ in range(20):
        twin.tick(_status(Q0))
    assert isinstance(twin.station.ft_receiver, LcmForceTorqueReceiver)
    with pytest.raises(BlockingIOError):
        sensor.recv(64)  # no start request, nothing at all


def test_the_twins_latches_are_not_logged_and_it_rearms(twin, caplog):
    caplog.set_level(logging.WARNING, logger="drake")
    for _ in range(20):
        twin.tick(_status(Q0))
    assert _fault(twin) == ControllerFault.OK
    for _ in range(3):
        twin.tick(_status([np.nan] * 7))
    assert _fault(twin) == ControllerFault.NON_FINITE_STATE
    for _ in range(4):
        twin.tick(_status(Q0))
    assert _fault(twin) == ControllerFault.OK
    assert not [r for r in caplog.records if str(r.msg).startswith(TWIN_NAME)]
    twin.close()
    twin.tick(_status([np.nan] * 7))  # closed: its latch is logged again, as any system's
    assert [r for r in caplog.records if str(r.msg).startswith(TWIN_NAME)]
