"""Energy: IEC climates, the region-2 band, annual yields, the ESC's climate equilibrium and the
horizon energies of ESC, fixed gain and oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from turbine_sym import ESCSettings, ParameterError, UnknownNameError, simulate_esc
from turbine_sym.energy.annual import break_even, region2_yield, wind_averaged_equilibrium
from turbine_sym.energy.climate import HOURS_PER_YEAR, WindClimate, region2_band
from turbine_sym.energy.horizon import HorizonEnergy, steady_path
from turbine_sym.plant.degradation import DegradationSchedule
from turbine_sym.plant.drift import rotor_optimum


@pytest.mark.parametrize(("name", "mean"), [("I", 10.0), ("II", 8.5), ("III", 7.5)])
def test_iec_classes_are_rayleigh_with_their_mean_speed(name, mean):
    climate = WindClimate.iec(name)
    # IEC 61400-1: V_ave = 0.2 V_ref (50, 42.5, 37.5 m/s), P(V < v) = 1 - exp(-pi (v/2V_ave)^2).
    assert climate.mean_speed == pytest.approx(mean, rel=1e-15) and climate.shape == 2.0
    v = np.linspace(0.5, 30, 7)
    assert climate.cdf(v) == pytest.approx(1 - np.exp(-math.pi * (v / (2 * mean)) ** 2), rel=1e-12)
    # The density integrates to 1 and its mean is V_ave (quadrature error ~1e-10).
    assert quad(climate.pdf, 0, 100)[0] == pytest.approx(1.0, rel=1e-9)
    assert quad(lambda x: x * climate.pdf(x), 0, 100)[0] == pytest.approx(mean, rel=1e-9)


def test_unknown_class():
    with pytest.raises(UnknownNameError, match="did you mean 'II'"):
        WindClimate.iec("IIi")


def test_region2_band_of_the_nrel5mw(turbine, optimum):
    low, high = region2_band(turbine, optimum.tsr_star, optimum.cp_star)
    # From the turbine file (J09): 6.9 and 12.1 rpm at lambda*; rated power is not reached.
    rpm = math.pi / 30
    assert low == pytest.approx(6.9 * rpm * 63.0 / optimum.tsr_star, rel=1e-12)
    assert high == pytest.approx(12.1 * rpm * 63.0 / optimum.tsr_star, rel=1e-12)


def test_fixed_gain_yield_is_the_integral_of_its_steady_power(model, turbine, optimum):
    climate = WindClimate.iec("II")
    band = region2_band(turbine, optimum.tsr_star, optimum.cp_star)
    y = region2_yield(model, optimum.K_star, climate, band)
    # At K* the rotor runs at lambda*, P = Cp* rho A V^3 / 2 at every V: an independent
    # adaptive quadrature (error ~1e-10) against the 12-node Gauss-Legendre rule.
    power = 0.5 * turbine.rho * turbine.area * optimum.cp_star
    expected = quad(lambda v: power * v**3 * climate.pdf(v), *band)[0] * HOURS_PER_YEAR / 1e6
    assert y.energy == pytest.approx(expected, rel=1e-9) and y.dither_loss == 0.0
    assert y.hours == pytest.approx(HOURS_PER_YEAR * np.diff(climate.cdf(band))[0], rel=1e-9)


def test_esc_on_aerodynamic_power_settles_at_K_star_in_any_climate(model, turbine, optimum):
    # dP_r/dK and with it H(j wd; K*) vanish at every wind speed: the climate-averaged gradient
    # crosses zero at K* exactly; the spline through 41 gains places it to ~1e-7.
    band = region2_band(turbine, optimum.tsr_star, optimum.cp_star)
    settings = ESCSettings(objective="Pr", psi_deg=-23.0)
    climates = [WindClimate.iec(n) for n in ("I", "III")]
    K = wind_averaged_equilibrium(model, settings, climates, band, optimum.K_star)
    assert K / optimum.K_star == pytest.approx([1.0, 1.0], abs=1e-6)
    # P_g, with the psi that is exact at 8 m/s, is not at K* once the climate is averaged.
    pg = ESCSettings(objective="Pg", psi_deg=-22.425)
    assert (
        abs(
            wind_averaged_equilibrium(model, pg, climates, band, optimum.K_star)[0] - optimum.K_star
        )
        > 0.01 * optimum.K_star
    )


def test_break_even_interpolates_sign_changes():
    assert break_even([0.0, 1.0, 2.0], [-1.0, 1.0, 3.0]) == [0.5]
    assert break_even([0.0, 1.0], [1.0, 2.0]) == []
    assert break_even([0.0, 1.0, 2.0], [-1.0, np.nan, 3.0]) == []  # no equilibrium: no verdict
    with pytest.raises(ParameterError):
        break_even([0.0, 1.0], [1.0])


def test_break_even_is_exact_on_a_quadratic_advantage():
    # Sampled on a 0.025 grid: the chord put the roots at 0.8110 and 0.9691.
    levels = np.linspace(0.8, 1.0, 9)
    advantage = -5.0 * (levels - 0.81) * (levels - 0.9698)
    assert break_even(levels, advantage) == pytest.approx([0.81, 0.9698], abs=1e-6)
    assert break_even(levels[::-1], advantage[::-1]) == pytest.approx([0.9698, 0.81], abs=1e-6)
    # A neighbour without a value (no equilibrium) leaves the one on the other side.
    advantage[-1] = np.nan
    assert break_even(levels, advantage) == pytest.approx([0.81, 0.9698], abs=1e-6)


def test_steady_path_matches_a_simulated_fixed_gain(model, K_star):
    # The fixed gain through a step of Cp at 300 s: simulated (t_on = horizon) and from steady
    # states plus the kinetic energy the rotor releases. They differ by the second-order P_r
    # of the ~7 s transient: a few kJ against 2.6 GJ.
    schedule = DegradationSchedule.step("cp_scale", 300.0, c=0.95)
    settings = ESCSettings(
        K_tilde0_over_Kstar=1.0, t_on=1500.0, horizon=1500.0, degradation=schedule
    )
    run = simulate_esc(model, settings, K_star=K_star)
    path = steady_path(model, settings, lambda rotor: K_star, 300.0, 1500.0)
    assert path.energy == pytest.approx(run.energy(300.0, 1500.0), rel=1e-5, abs=0)
    # The rotor enters the window at its clean speed and leaves at the degraded one.
    assert path.omega[0] > path.omega[-1]


def test_oracle_follows_the_rotor_and_prices_the_dither(model, K_star):
    schedule = DegradationSchedule.step("cp_scale", 300.0, c=0.95)
    settings = ESCSettings(K_tilde0_over_Kstar=1.0, horizon=1500.0, degradation=schedule)

    def oracle_gain(rotor):
        return rotor_optimum(rotor.turbine)[2]

    path = steady_path(model, settings, oracle_gain, 0.0, 1500.0, dither=(1e5, 0.1))
    # Before the step the oracle runs the clean K*, after it 0.95 K* (uniform scaling).
    assert path.K[0] == pytest.approx(K_star, rel=1e-8)
    assert path.K[-1] == pytest.approx(0.95 * K_star, rel=1e-8)
    assert np.all(path.dither_loss > 0) and path.dither_energy > 0
    energy = HorizonEnergy(0.0, 1500.0, esc=9.0, fixed=8.0, oracle=10.0, dither=0.5)
    assert (energy.esc_minus_fixed, energy.tracking_gain, energy.shortfall) == (1.0, 1.5, 0.5)
