"""Every route that builds a config validates it: construction, assignment, the project's YAML
loader and Drake's own ``yaml_load_typed`` (which builds the default, then assigns fields)."""

import pytest
from pydrake.common.yaml import yaml_load_typed

from vfdrake.config import AdmittanceParams, ExternalWrenchObserverParams, JointVelocityServoParams
from vfdrake.config.loading import load_config

K_D = r"k_d: expected a number in \[0, 1\], got 2.0"


def test_each_route_refuses_k_d_2():
    with pytest.raises(ValueError, match=f"^AdmittanceParams.{K_D}$"):
        AdmittanceParams(k_d=2.0)
    params = AdmittanceParams()
    with pytest.raises(ValueError, match=f"^AdmittanceParams.{K_D}$"):
        params.k_d = 2.0
    assert params.k_d == AdmittanceParams().k_d  # the old value kept
    with pytest.raises(ValueError, match=f"^<string>: .*{K_D}$"):
        load_config(AdmittanceParams, "k_d: 2.0")
    with pytest.raises(ValueError, match=f"^AdmittanceParams.{K_D}$"):
        yaml_load_typed(schema=AdmittanceParams, data="k_d: 2.0")


@pytest.mark.parametrize("schema, data, message", [
    (AdmittanceParams, "safety: {max_force: -1.0}", r"SafetyParams.max_force: expected"),
    (AdmittanceParams, "c_V: [0.0, 0.0, 0.0, 0.0, 0.0, 3.0]", r"AdmittanceParams.c_V: exp"),
    (AdmittanceParams, "safety: {planes: [{normal: [0.0, 0.0, 0.0]}]}", r"PlaneWall.normal"),
    (AdmittanceParams, "{hybrid_autonomous_below: 4.0, hybrid_manual_above: 3.0}",
     r"AdmittanceParams.hybrid_autonomous_below: expected a number < hybrid_manual_above"),
    (JointVelocityServoParams, "{bandwidth_hz: 500.0, period: 0.001}",
     r"JointVelocityServoParams.bandwidth_hz: expected a number in \[0.1, 125\) Hz"),
    (ExternalWrenchObserverParams, "{period: 0.01, output_period: 0.001}",
     r"ExternalWrenchObserverParams.output_period: expected a period in \[period = 0.01"),
])
def test_yaml_load_typed_refuses_bad_values_nested_and_across_fields(schema, data, message):
    with pytest.raises(ValueError, match=message):
        yaml_load_typed(schema=schema, data=data)


@pytest.mark.parametrize("schema, data", [
    # each valid only with the later field's value: the earlier assignment must wait for it
    (AdmittanceParams, "{hybrid_autonomous_below: 2.0, hybrid_manual_above: 3.0}"),
    (JointVelocityServoParams, "{bandwidth_hz: 5000.0, period: 0.00001}"),
    (ExternalWrenchObserverParams, "{gain: 5000.0, period: 0.0001}"),
    (AdmittanceParams, "{c_V: [0.0, 0.0, 0.0, 0.0, 0.0, 0.5], k_d: 0.9}"),
])
def test_yaml_load_typed_accepts_fields_valid_together_in_any_order(schema, data):
    loaded = yaml_load_typed(schema=schema, data=data)
    assert loaded == load_config(schema, data)
