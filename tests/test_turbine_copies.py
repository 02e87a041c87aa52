"""Turbine.replace, scaled and to_toml: copies that say what changed, files that read back."""

from __future__ import annotations

import pytest

from turbine_sym import (
    ParameterError,
    SettingsError,
    build_model,
    find_optimum,
    load_turbine,
    read_turbine_file,
    turbines,
)


@pytest.mark.parametrize("name", list(turbines()))
def test_to_toml_reads_back_as_the_same_turbine(tmp_path, name):
    """Same fingerprint (table values, every parameter), limits, sources and tuning."""
    turbine = load_turbine(name)
    path = turbine.to_toml(tmp_path / f"{name}.toml")
    back = read_turbine_file(path)
    assert back.fingerprint() == turbine.fingerprint()
    assert back.limits == turbine.limits and back.name == turbine.name
    assert dict(back.esc_tuning) == dict(turbine.esc_tuning)
    assert dict(back.reference) == dict(turbine.reference)
    for field, source in turbine.sources.items():
        assert back.sources[field] == source


def test_scaled_moves_k_star_as_the_fifth_power(tmp_path):
    """K* = pi rho R^5 Cp* / (2 lambda*^3) with Cp* and lambda* unchanged: exactly s^5 (to
    the two Ipopt solves' 1e-10); the scaled rotor passes the file's plausibility checks."""
    turbine = load_turbine("nrel5mw")
    scaled = turbine.scaled(1.5)
    ratio = find_optimum(build_model(scaled)).K_star / find_optimum(build_model(turbine)).K_star
    assert ratio == pytest.approx(1.5**5, rel=1e-10)
    assert scaled.limits.rated_rotor_speed == pytest.approx(turbine.limits.rated_rotor_speed / 1.5)
    assert "scaled by 1.5" in scaled.origin and scaled.name.endswith("x 1.5")
    assert read_turbine_file(scaled.to_toml(tmp_path / "big.toml")).radius == 94.5


def test_replace_says_what_changed_and_refuses_unknown_fields():
    turbine = load_turbine("nrel5mw")
    copy = turbine.replace(radius=70.0)
    assert copy.radius == 70.0 and "radius changed" in copy.origin
    assert copy.sources["radius"].startswith("set by Turbine.replace")
    assert copy.fingerprint() != turbine.fingerprint()
    with pytest.raises(SettingsError, match="did you mean 'radius'"):
        turbine.replace(radus=70.0)
    with pytest.raises(ParameterError, match="radius"):
        turbine.replace(radius=-1.0)


def test_a_degraded_turbine_is_not_written_as_a_table(tmp_path):
    with pytest.raises(ParameterError, match="degrade the clean turbine at run time"):
        load_turbine("nrel5mw").degraded("cp_scale", c=0.9).to_toml(tmp_path / "x.toml")
    assert list(tmp_path.iterdir()) == []
