"""A controller registered from outside the package runs through every path of the house.

The controller here is a fixed gain with a slow dither: ``K = K_tilde + on A sin(ws tau)``,
``dK_tilde/dt = 0``. Its trajectory is known in closed form, so every route (CVODES, the
compiled fast path, the sampled controller, a sweep) is checked against the formula, not
against another run; it has no averaged map, so the predictor must refuse it by name.
"""

from __future__ import annotations

import casadi as ca
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from turbine_sym import (
    CONTROLLERS,
    Controller,
    ControllerParameter,
    ControllerState,
    ESCSettings,
    NoAveragedMapError,
    ParameterError,
    SettingsError,
    SettingsFileError,
    UnknownNameError,
    open_sweep,
    predict_convergence,
    register_controller,
    simulate_esc,
    sweep,
)
from turbine_sym.cli import main
from turbine_sym.control.settings import setting_owner

SLOW_DITHER = Controller(
    name="slow_dither",
    description="a fixed gain with a slow dither (test controller)",
    source="tests/test_controllers.py",
    states=(ControllerState("K_tilde", "N m s^2", "the fixed gain", lambda s: s["K_tilde0"]),),
    parameters=(
        ControllerParameter("dither", "N m s^2", "dither amplitude", 0.0, 1e9, 5e4),
        ControllerParameter("omega_s", "rad/s", "dither frequency", 0.0, 10.0, 0.01),
    ),
    command=lambda law: {
        "K": law.states["K_tilde"]
        + law.on * law.parameters["dither"] * ca.sin(law.parameters["omega_s"] * law.tau)
    },
    rates=lambda law, J: {"K_tilde": 0 * J},
)

register_controller(SLOW_DITHER)  # as a user's module would, at import

RUN = ESCSettings(controller="slow_dither", horizon=3000.0, t_on=500.0, output_step=5.0)


@pytest.fixture(scope="module", autouse=True)
def slow_dither():
    """Unregister the test's controller after this module's tests."""
    yield SLOW_DITHER
    CONTROLLERS.unregister("slow_dither")


def _expected_gain(settings: ESCSettings, K_star: float, t: np.ndarray) -> np.ndarray:
    """The closed form: K_tilde(0) before switch-on, plus the dither after."""
    values = dict(settings.controller_parameters or ())
    dither = values.get("dither", 5e4)
    omega = values.get("omega_s", 0.01)
    on = t >= settings.t_on
    return settings.K_tilde0_over_Kstar * K_star + on * dither * np.sin(omega * (t - settings.t_on))


@pytest.mark.parametrize("method", ["cvodes", "fast"])
def test_a_registered_controller_runs_on_cvodes_and_the_fast_path(model, K_star, method):
    """The gain is the formula to rounding (it is evaluated, not integrated: 1e-9 relative);
    K_tilde never moves; the rotor follows the dithered gain (the speed moves)."""
    settings = RUN.replace(method=method, controller_parameters={"dither": 8e4})
    run = simulate_esc(model, settings, K_star=K_star)
    assert run.status == "ok"
    assert run.state_names[-1] == "K_tilde" and "z_high_pass" not in run.state_names
    np.testing.assert_allclose(run.K, _expected_gain(settings, K_star, run.t), rtol=1e-9)
    np.testing.assert_array_equal(run.K_tilde, 0.7 * K_star)
    assert np.ptp(run.omega[run.t > 1000]) > 1e-3  # the dither reaches the rotor
    assert run.settings_origin == {"dither": "given", "omega_s": "default"}


def test_cvodes_and_the_fast_path_agree_on_the_rotor(model, K_star):
    """Both integrate the same loop: RK4 at 1-s steps against CVODES at 1e-8 (the fast
    path's documented accuracy on the paper's runs is 3e-6 relative; 1e-6 here)."""
    runs = [simulate_esc(model, RUN.replace(method=m), K_star=K_star) for m in ("cvodes", "fast")]
    np.testing.assert_allclose(runs[1].omega, runs[0].omega, rtol=1e-6)


def test_the_sampled_controller_is_derived_from_the_same_law(model, K_star):
    """The trapezoidal update of dK_tilde/dt = 0 keeps K_tilde; the held gain at each sample
    is the command there, so at the output times the gain is the formula."""
    settings = RUN.replace(method="fast", sensors={"model": "white", "sample_period": 0.05})
    run = simulate_esc(model, settings, K_star=K_star)
    assert run.status == "ok" and run.integrator["scheme"] == "sampled"
    assert "K_tilde_rate" in run.state_names and "K" in run.state_names
    np.testing.assert_allclose(run.K, _expected_gain(settings, K_star, run.t), rtol=1e-9)
    np.testing.assert_array_equal(run.K_tilde, 0.7 * K_star)


def test_the_predictor_refuses_a_controller_without_an_averaged_map(model, K_star):
    with pytest.raises(NoAveragedMapError, match="'slow_dither' has none"):
        predict_convergence(model, RUN, K_star=K_star)


def test_parameters_are_checked_against_the_controller(model):
    with pytest.raises(UnknownNameError, match="did you mean 'dither'"):
        RUN.replace(controller_parameters={"dithr": 1.0})
    with pytest.raises(ParameterError, match=r"controller_parameters\.omega_s"):
        RUN.replace(controller_parameters={"omega_s": -1.0})
    with pytest.raises(ParameterError, match="run setting 'omega_d'"):
        ESCSettings(controller_parameters={"omega_d": 0.2})  # the classic ESC's is a setting
    with pytest.raises(UnknownNameError, match="controller"):
        ESCSettings(controller="no_such_controller")


def test_a_controller_must_declare_k_tilde_and_drive_k():
    bad = Controller(
        name="no_gain",
        description="",
        source="",
        states=(ControllerState("x", "-", "", lambda s: 0.0),),
        parameters=(),
        command=lambda law: {"K": law.states["x"]},
        rates=lambda law, J: {"x": 0 * J},
    )
    with pytest.raises(ParameterError, match="K_tilde"):
        register_controller(bad)
    assert "no_gain" not in CONTROLLERS


def test_a_two_cell_sweep_and_a_figure(tmp_path, model, K_star):
    config = {
        "turbine": "nrel5mw",
        "trajectory_step": 500.0,
        "grid": {"K_tilde0_over_Kstar": [0.8, 0.9]},
        "settings": {"controller": "slow_dither", "horizon": 2000.0, "t_on": 500.0},
    }
    summary = sweep(config, tmp_path / "sweep", workers=1, progress=False)
    assert summary.as_dict()["ran"] == 2
    data = open_sweep(tmp_path / "sweep")
    np.testing.assert_allclose(
        data["K_final_over_Kstar"].values.ravel(), [0.8, 0.9], rtol=1e-12
    )  # the gain it was given, at every cell
    artists = simulate_esc(model, RUN, K_star=K_star).plot()
    assert artists  # the result draws itself with the controller's own state layout


def test_the_cli_lists_the_registered_controllers(capsys):
    assert main(["controllers"]) == 0
    text = capsys.readouterr().out
    assert "esc: dither-demodulation ESC" in text and "slow_dither" in text
    assert "amplitude (N m s^2)" in text and "designed for the turbine" in text


HELD_PITCH = Controller(
    name="held_pitch",
    description="a fixed gain and a pitch it drives (test controller)",
    source="tests/test_controllers.py",
    states=(ControllerState("K_tilde", "N m s^2", "the fixed gain", lambda s: s["K_tilde0"]),),
    parameters=(ControllerParameter("pitch_set", "rad", "the pitch it commands", -0.5, 0.5, 0.0),),
    command=lambda law: {"K": law.states["K_tilde"], "pitch": law.parameters["pitch_set"]},
    rates=lambda law, J: {"K_tilde": 0 * J},
    drives=("K", "pitch"),
)


@pytest.mark.parametrize("method", ["cvodes", "fast"])
def test_a_controller_that_drives_the_pitch_moves_the_rotor_to_that_pitch(model, K_star, method):
    """The run starts in steady state at its pitch setting, 0 deg; the controller commands
    2 deg at a fixed gain. After 2000 s (about 300 rotor time constants) the rotor sits where
    the classic loop at a fixed gain and a 2-deg pitch setting sits (1e-7 relative: both are
    on the same steady state, to the integrators' accuracy), and has left its start."""
    register_controller(HELD_PITCH, replace=True)
    try:
        common = {"horizon": 2000.0, "t_on": 2000.0, "method": method}
        driven = simulate_esc(
            model,
            ESCSettings(
                controller="held_pitch",
                controller_parameters={"pitch_set": np.radians(2.0)},
                pitch_deg=0.0,
                **common,
            ),
            K_star=K_star,
        )
        fixed = simulate_esc(model, ESCSettings(pitch_deg=2.0, **common), K_star=K_star)
        assert driven.status == "ok"
        assert driven.omega[-1] == pytest.approx(fixed.omega[-1], rel=1e-7)
        assert abs(driven.omega[-1] / driven.omega[0] - 1) > 1e-3  # the pitch moved it
    finally:
        CONTROLLERS.unregister("held_pitch")


def test_settings_by_owner_and_flat_controller_parameters():
    """Each flat setting has one owner; the chosen controller's own parameters may be named
    flat in a mapping, and a name that is both is refused as ambiguous."""
    prhat = ESCSettings(objective="Prhat")
    owners = {n: setting_owner(n, prhat) for n in ("V", "Td", "psi_deg", "wind", "method")}
    assert owners == {
        "V": "plant",
        "Td": "objective Prhat",  # derived from the objective's expressions
        "psi_deg": "controller esc",
        "wind": "scenario",
        "method": "solver",
    }
    assert prhat.objective_parameters == {"Td": 0.01, "Kd": 1.0}
    assert ESCSettings(objective="Pg").objective_parameters == {}
    assert prhat.solver.method == "cvodes" and prhat.scenario.wind is None
    flat = ESCSettings.from_mapping({"controller": "slow_dither", "dither": 8e4})
    assert dict(flat.controller_parameters) == {"dither": 8e4}
    assert flat.controller_values == {"dither": 8e4, "omega_s": 0.01}
    with pytest.raises(SettingsError, match="given both flat and in controller_parameters"):
        ESCSettings.from_mapping(
            {"controller": "slow_dither", "dither": 1.0, "controller_parameters": {"dither": 2.0}}
        )
    clash = Controller(
        name="clash",
        description="a parameter named like a setting (test controller)",
        source="tests/test_controllers.py",
        states=SLOW_DITHER.states,
        parameters=(ControllerParameter("horizon", "s", "named like a setting", 0.0, 1e9, 1.0),),
        command=SLOW_DITHER.command,
        rates=SLOW_DITHER.rates,
    )
    register_controller(clash)
    try:
        with pytest.raises(SettingsError, match="ambiguous, the setting 'horizon'"):
            ESCSettings.from_mapping({"controller": "clash", "horizon": 10.0})
    finally:
        CONTROLLERS.unregister("clash")


def test_a_sweep_over_a_controller_parameter(tmp_path):
    """``controller_parameters.NAME`` is a sweep dimension with the parameter's unit; the flat
    name is refused with that hint."""
    config = {
        "turbine": "nrel5mw",
        "trajectory_step": 500.0,
        "grid": {"controller_parameters.dither": [4e4, 8e4]},
        "settings": {"controller": "slow_dither", "horizon": 2000.0, "t_on": 500.0},
    }
    sweep(config, tmp_path / "s", workers=1, progress=False)
    data = open_sweep(tmp_path / "s")
    assert data["controller_parameters.dither"].attrs["units"] == "N m s^2"
    assert list(data["status"].values.ravel()) == ["ok", "ok"]
    flat = {**config, "grid": {"dither": [4e4, 8e4]}}
    with pytest.raises(SettingsFileError, match=r"name it controller_parameters\.dither"):
        sweep(flat, tmp_path / "t", workers=1, progress=False)
