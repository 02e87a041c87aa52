"""The bounded ESC (``esc_bounded``): the paper's law with its integrator held to the turbine
file's region-2 rotor speeds, so a run at a wrong phase stops at the bound instead of running
the rotor out of the Cp table."""

from __future__ import annotations

import numpy as np
import pytest

from turbine_sym import ESCSettings, NoAveragedMapError, predict_convergence, simulate_esc

#: ESC on P_g at psi = 30 deg and wd = 0.1 rad/s on the NREL 5-MW at 8 m/s: the paper's
#: controller runs away and leaves the Cp table at t = 40,555 s (issue 3's finding).
RUNAWAY = ESCSettings(objective="Pg", psi_deg=30.0, method="fast", horizon=80_000.0)


def test_a_runaway_stops_at_the_minimum_rotor_speed(model, K_star, turbine):
    """The classic run leaves the table; the bounded one holds its gain once the rotor
    reaches the file's 6.9 rpm and settles there (measured 2.1664 K*, the rotor's lowest
    6.824 rpm: the dither's ripple and the filter lag carry it 1.1 % below the bound;
    tolerance 3 %)."""
    classic = simulate_esc(model, RUNAWAY, K_star=K_star)
    bounded = simulate_esc(model, RUNAWAY.replace(controller="esc_bounded"), K_star=K_star)
    assert classic.status == "left_cp_table"
    assert bounded.status == "ok" and bounded.settled
    low = turbine.limits.min_rotor_speed
    assert bounded.omega.min() > 0.97 * low
    assert bounded.settings_origin["omega_low"].startswith("from the turbine")
    assert dict(bounded.settings.controller_parameters)["omega_low"] == low
    # Held, not converged: the gain sits where the rotor meets the bound, far above K*.
    assert bounded.K_final_over_Kstar > 2.0


def test_inside_the_bounds_it_is_the_papers_controller(model, K_star):
    """A run that never reaches a bound is the classic run to the integrators' rounding
    (the same rates; the bound is a condition that stays false): P_r at psi = 0."""
    settings = ESCSettings(method="fast", horizon=20_000.0)
    classic = simulate_esc(model, settings, K_star=K_star)
    bounded = simulate_esc(model, settings.replace(controller="esc_bounded"), K_star=K_star)
    np.testing.assert_allclose(bounded.K_tilde, classic.K_tilde, rtol=1e-12)


def test_the_sampled_bounded_controller_reads_the_measured_speed(model, K_star):
    """A phase that drives the gain down (psi = -90 deg on P_g) with omega_high just below
    the start: the classic loop takes the gain to 0.009 K* and the rotor to 1.63 times its
    start; the bounded one releases the gain only while the dithered speed dips below
    omega_high, so it ends near 0.663 K* with the rotor within 3.6 % of the bound. The
    sampled controller (Ts = 0.05 s, the law's trapezoidal update on the measured speed)
    follows the continuous one (measured 3.7e-5 relative in the lowest gain; 1e-3)."""
    start = simulate_esc(model, ESCSettings(horizon=10.0, t_on=10.0), K_star=K_star).omega[0]
    settings = ESCSettings(
        controller="esc_bounded",
        controller_parameters={"omega_low": 0.5 * start, "omega_high": 0.999 * start},
        objective="Pg",
        psi_deg=-90.0,
        method="fast",
        horizon=3000.0,
    )
    continuous = simulate_esc(model, settings, K_star=K_star)
    sampled = simulate_esc(
        model, settings.replace(sensors={"model": "white", "sample_period": 0.05}), K_star=K_star
    )
    classic = simulate_esc(
        model, settings.replace(controller="esc", controller_parameters=None), K_star=K_star
    )
    assert sampled.status == "ok" and sampled.integrator["scheme"] == "sampled"
    assert classic.K_tilde.min() < 0.05 * K_star and classic.omega.max() > 1.5 * start
    assert continuous.K_tilde.min() > 0.6 * K_star and continuous.omega.max() < 1.05 * start
    assert sampled.K_tilde.min() == pytest.approx(continuous.K_tilde.min(), rel=1e-3)


def test_averaging_does_not_cover_the_bounds(model, K_star):
    with pytest.raises(NoAveragedMapError, match="'esc_bounded' has none"):
        predict_convergence(model, RUNAWAY.replace(controller="esc_bounded"), K_star=K_star)
