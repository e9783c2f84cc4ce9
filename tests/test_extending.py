"""Extending vfdrake from outside the package: a user's own compensation law in one file.

The law below is what the guide docs/guides/extending.md shows: a
``vfdrake.CompensationLaw`` (a pure function object, public names only), registered by name
in a scoped registry, passed as an instance, or installed as a package's entry point.
"""

import dataclasses
import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from pydrake.math import RigidTransform

import vfdrake
from vfdrake.testing import ControllerLoop


@dataclasses.dataclass
class SlowCorrectionParams:
    """The toy law's own parameter: its correction rate, 1/s."""

    rate: float = 1.0


class SlowCorrection(vfdrake.CompensationLaw):
    """Guidance (eq. 6) plus a correction ``rate * e_V``: eq. 18 with the law's own gain."""

    def __init__(self, params: vfdrake.AdmittanceParams, law_params=None):
        self.admittance = vfdrake.AdmittanceLaw(params)
        self.rate = (law_params or SlowCorrectionParams()).rate

    def twists(self, wrench, P_U, P_V, e_V, R_WC):
        correction = self.rate * e_V
        return self.admittance.guidance(wrench, P_U, P_V, R_WC) + correction, correction


@pytest.fixture
def slow_correction(compensation_registry):
    compensation_registry.register(
        "slow_correction", lambda params, period: SlowCorrection(params))
    return "slow_correction"


OFFSET = vfdrake.VirtualFixture()  # empty fixture: the whole pose error is deviation


def deviation_after(compensation, seconds=1.0):
    rig = ControllerLoop(6, OFFSET, compensation, target_offset=RigidTransform([0, 0, 0.004]))
    return np.linalg.norm(rig.run_for(seconds).output("e_V"))


def test_a_registered_law_runs_by_name_at_its_own_rate(slow_correction):
    assert slow_correction in vfdrake.compensation_names()
    # rate 1/s for 1 s leaves about e^-1 of 4 mm (a little more: the safety governor ramps
    # the correction's speed up at its acceleration cap); the built-in autonomous law
    # (k_V 5 /s) far less
    assert deviation_after(slow_correction) == pytest.approx(0.004 * np.exp(-1.0), rel=0.1)
    assert deviation_after("autonomous") < 0.004 * np.exp(-4.0)


def test_a_scoped_registration_does_not_leak():
    with vfdrake.compensations().scoped() as registry:
        registry.register("leaky", lambda params, period: SlowCorrection(params))
        assert "leaky" in vfdrake.compensation_names()
    assert "leaky" not in vfdrake.compensation_names()


def test_a_law_instance_keeps_its_own_parameters():
    law = SlowCorrection(vfdrake.AdmittanceParams(), SlowCorrectionParams(rate=2.0))
    assert deviation_after(law) == pytest.approx(0.004 * np.exp(-2.0), rel=0.1)


def test_scenarios_accept_a_registered_law(slow_correction):
    scenario = vfdrake.ParseScenario(f"compensation: {slow_correction}\n")
    assert scenario.compensation == slow_correction
    with pytest.raises(ValueError, match=r"compensation: expected one of \(.*'slow_correction'"):
        vfdrake.ParseScenario("compensation: fast_correction\n")


def test_registering_twice_or_a_non_law_is_a_clear_error(slow_correction):
    registry = vfdrake.compensations()
    with pytest.raises(ValueError, match="already registered"):
        registry.register(slow_correction, lambda params, period: None)
    with pytest.raises(ValueError, match="already registered"):
        registry.register("manual", lambda params, period: None)  # a built-in name
    with pytest.raises(TypeError, match="factory: expected a callable"):
        registry.register("broken", "not a factory")
    registry.register("not_a_law", lambda params, period: object())
    with pytest.raises(TypeError, match="returned object, expected a CompensationLaw"):
        ControllerLoop(6, vfdrake.VirtualFixture(), "not_a_law")


# An installed package's law, found through the ``vfdrake.compensations`` entry points: a
# throwaway distribution written by hand (a module and its .dist-info) into a temp dir on
# the path, as ``pip install --target`` would leave it; offline, no build.
LAW_MODULE = '''
import vfdrake


class HalfRate(vfdrake.CompensationLaw):
    """Eq. 18 with half the controller's k_V."""

    def __init__(self, params):
        self.admittance = vfdrake.AdmittanceLaw(params)
        self.k_V = 0.5 * params.k_V

    def twists(self, wrench, P_U, P_V, e_V, R_WC):
        correction = self.k_V * e_V
        return self.admittance.guidance(wrench, P_U, P_V, R_WC) + correction, correction


def half_rate(params, period):
    return HalfRate(params)
'''


def install_law_package(target):
    """Writes the distribution ``vfdrake-half-rate`` into ``target``; returns ``target``."""
    (target / "vfdrake_half_rate.py").write_text(LAW_MODULE)
    info = target / "vfdrake_half_rate-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: vfdrake-half-rate\n"
                                   "Version: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[vfdrake.compensations]\nhalf_rate = vfdrake_half_rate:half_rate\n")
    return target


@pytest.fixture
def installed_law(tmp_path, monkeypatch):
    target = install_law_package(tmp_path)
    monkeypatch.syspath_prepend(str(target))
    return target


def test_an_installed_packages_law_is_a_compensation(installed_law):
    assert "half_rate" in vfdrake.compensation_names()
    assert vfdrake.ParseScenario("compensation: half_rate\n").compensation == "half_rate"
    params = vfdrake.AdmittanceParams(k_V=2.0)  # half: 1/s, as the slow law above
    rig = ControllerLoop(6, OFFSET, "half_rate", params,
                         target_offset=RigidTransform([0, 0, 0.004]))
    assert np.linalg.norm(rig.run_for(1.0).output("e_V")) == pytest.approx(
        0.004 * np.exp(-1.0), rel=0.1)


SCENARIO = textwrap.dedent("""\
    name: half_rate
    duration: 0.6
    X_WT: { translation: [0.621, 0.0, 0.548], rotation: !Rpy { deg: [-90.0, 0.0, -90.0] } }
    tcp: flange
    compensation: half_rate
    fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
    """)


def test_vfdrake_run_uses_an_installed_law(installed_law, tmp_path):
    scenario = tmp_path / "half_rate.yaml"
    scenario.write_text(SCENARIO)
    root = pathlib.Path(__file__).resolve().parents[1]  # this tree's vfdrake
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(installed_law), str(root)]))
    done = subprocess.run([sys.executable, "-m", "vfdrake.cli", "run", str(scenario), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, env=env,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "out" / "metrics.json").exists()


def test_a_sweep_runs_an_installed_law_in_its_worker(installed_law, tmp_path):
    """A sweep's worker processes (``workers=2``, forked) build the installed law by name
    (a Dask worker would find it the same way, where the package is installed)."""
    from vfdrake.experiments.executors import make_executor
    base = tmp_path / "base.yaml"
    base.write_text(SCENARIO)
    (tmp_path / "sweep.yaml").write_text(
        "scenario: base.yaml\nseeds: [0]\noptions: { compensation: [half_rate, none] }\n"
        "metrics: [mean_position_error_mm]\n")
    config = vfdrake.load_sweep(tmp_path / "sweep.yaml")
    with make_executor(workers=2) as executor:
        rows = vfdrake.run_sweep(config, executor)
    assert [(row["compensation"], row["status"]) for row in rows] == [
        ("half_rate", "ok"), ("none", "ok")], rows


def test_the_old_subclass_form_still_runs_with_a_deprecation_warning():
    from vfdrake.systems.controller.compensator_base import CompensatorBase

    class OldStyle(CompensatorBase):
        def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
            return np.zeros(6), np.zeros(6)

    with pytest.warns(DeprecationWarning, match="write a vfdrake.CompensationLaw"):
        law = OldStyle()
    assert deviation_after(law, 0.1) == pytest.approx(0.004)  # no correction at all
