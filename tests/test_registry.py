"""Every registry behaves the same: duplicates refused, types checked, names suggested."""

from __future__ import annotations

import pytest

from turbine_sym import (
    CONTROLLERS,
    DEGRADATION_MODELS,
    INTEGRATORS,
    OBJECTIVES,
    SENSOR_MODELS,
    WIND_MODELS,
    ESCSettings,
    Objective,
)
from turbine_sym.errors import ParameterError, ParameterTypeError, UnknownNameError
from turbine_sym.registry import Registry
from turbine_sym.simulation.schemes import SCHEMES

REGISTRIES = {
    "objectives": OBJECTIVES,
    "controllers": CONTROLLERS,
    "wind models": WIND_MODELS,
    "degradation models": DEGRADATION_MODELS,
    "sensor models": SENSOR_MODELS,
    "schemes": SCHEMES,
    "integrators": INTEGRATORS,
}


@pytest.mark.parametrize("registry", REGISTRIES.values(), ids=list(REGISTRIES))
def test_every_registry_refuses_a_name_taken_and_a_record_of_another_kind(registry):
    assert isinstance(registry, Registry) and len(registry) >= 1
    name, record = next(iter(registry.items()))
    with pytest.raises(ParameterError, match="not yet registered"):
        registry.register(record)
    assert registry.register(record, replace=True) is record  # replacing is said explicitly
    with pytest.raises(ParameterTypeError, match=registry.kind.__name__):
        registry.register(object())
    with pytest.raises(ParameterTypeError, match="a string"):
        registry.lookup(3)
    with pytest.raises(UnknownNameError, match=f"did you mean '{name}'"):
        registry.lookup(name.swapcase())
    assert registry.lookup(name) is record


def test_a_name_differing_only_in_case_is_suggested_before_a_closer_spelling():
    """``PG`` is as close to ``Pr`` as to ``Pg`` by spelling; the case-folded match wins."""
    with pytest.raises(UnknownNameError, match="did you mean 'Pg'"):
        ESCSettings(objective="PG")
    with pytest.raises(UnknownNameError, match="did you mean 'cvodes'"):
        INTEGRATORS.lookup("CVODES")


def test_a_record_removed_is_gone_and_an_unknown_one_cannot_be_removed():
    record = Objective("Pr_copy", "P_r again, registered by this test", lambda s: s["P_r"], ())
    OBJECTIVES.register(record)
    assert OBJECTIVES.unregister("Pr_copy") is record and "Pr_copy" not in OBJECTIVES
    with pytest.raises(UnknownNameError):
        OBJECTIVES.unregister("Pr_copy")
