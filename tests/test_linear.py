"""Exact linearization: Jacobians vs the paper's closed forms vs central finite differences."""

from __future__ import annotations

import control
import numpy as np
import pytest

from turbine_sym import (
    ESCSettings,
    OperatingPoint,
    closed_form,
    linearize,
    max_relative_difference,
    pg_zero,
    pg_zero_crossing_gain,
    phase_compensation,
)
from turbine_sym.plant.steady_state import steady_rotor_speed

RATIOS = np.array([0.96, 0.98, 1.0, 1.02, 1.04])  # the paper's operating points


def test_jacobians_match_closed_forms(model, K_star):
    gains = K_star * RATIOS
    for plant, aug in zip(
        linearize(model, gains), linearize(model, gains, objective="Prhat"), strict=True
    ):
        form = closed_form(model.turbine, plant.K, plant.omega_bar)
        # Same spline derivative, different algebra: agreement to a few machine epsilons.
        assert max_relative_difference(plant, aug, form) < 1e-13
        assert pg_zero(plant) == pytest.approx(form.pg_zero, rel=1e-9, abs=1e-15)


def test_jacobians_match_central_finite_differences(model, K_star):
    V, pitch = 8.0, 0.0
    for K in K_star * RATIOS:
        w = steady_rotor_speed(model, K, V)
        lin = linearize(model, K, OperatingPoint(V=V))[0]
        hw, hk = 1e-6 * w, 1e-6 * K

        def f(w_, k_):
            return float(model.rotor_dynamics(w_, k_, V, pitch))

        def y(w_, k_):
            return np.asarray(model.power_outputs(w_, k_, V, pitch), dtype=float).ravel()

        A = (f(w + hw, K) - f(w - hw, K)) / (2 * hw)
        B = (f(w, K + hk) - f(w, K - hk)) / (2 * hk)
        C = (y(w + hw, K) - y(w - hw, K)) / (2 * hw)
        D = (y(w, K + hk) - y(w, K - hk)) / (2 * hk)
        # Central differences: truncation ~h^2 ~ 1e-12 relative, rounding ~eps/h ~ 1e-10.
        assert lin.A[0, 0] == pytest.approx(A, rel=1e-7)
        assert lin.B[0, 0] == pytest.approx(B, rel=1e-7)
        assert lin.C[1, 0] == pytest.approx(C[1], rel=1e-7)
        assert lin.D[:, 0] == pytest.approx(D, rel=1e-7, abs=1e-9)
        # C_Pr vanishes at K*: compare against its natural scale P_r / w.
        assert lin.C[0, 0] == pytest.approx(C[0], abs=1e-7 * y(w, K)[0] / w)


def test_steady_state_gains_equal_and_vanish_at_k_star(model, K_star):
    lins = linearize(model, K_star * RATIOS)
    dc = np.array([[lin.statespace().dcgain()[i].item() for i in range(2)] for lin in lins])
    scale = np.abs(dc[0, 0])
    # P_r and P_g are equal in steady state, so their DC gains agree (to rounding).
    assert dc[:, 0] == pytest.approx(dc[:, 1], abs=1e-9 * scale)
    # At K* both vanish: dP/dK = 0 at the optimum (relative to the gain 4% away).
    assert abs(dc[2, 0]) < 1e-8 * scale and abs(dc[2, 1]) < 1e-8 * scale
    # Sign flip across K*: positive below, negative above.
    assert np.all(dc[:2, 0] > 0) and np.all(dc[3:, 0] < 0)


def test_pg_zero_crosses_at_k_star(model, K_star):
    zeros = [pg_zero(lin) for lin in linearize(model, K_star * RATIOS)]
    assert zeros[0] < 0 and zeros[1] < 0 and zeros[3] > 0 and zeros[4] > 0
    crossing = pg_zero_crossing_gain(model, (0.96 * K_star, 1.04 * K_star))
    # The zero is -N_g1/N_g2 and N_g1 is proportional to dCp/dlambda: it vanishes at lambda*.
    # Ipopt's lambda* and the Brent root agree to ~1e-12 relative.
    assert crossing / K_star == pytest.approx(1.0, abs=1e-10)


def test_pg_zero_matches_python_control(model, K_star):
    lin = linearize(model, 0.96 * K_star)[0].output("P_g")
    assert control.zeros(lin.statespace())[0].real == pytest.approx(pg_zero(lin), rel=1e-9)


def test_phase_compensation_of_pr_is_the_papers(model, K_star):
    # Paper section V: psi = -23 deg compensates P_r with the high-pass at wd = 0.1 rad/s.
    # The paper quotes whole degrees; our value is -22.4 deg.
    assert phase_compensation(model, ESCSettings(objective="Pr"), K_star) == pytest.approx(
        -23.0, abs=1.0
    )


def test_phase_compensation_closed_form(model, K_star):
    """Independent route: near K*, P_r(s) = N/(I s + 3 K w), HPF = s/(s + wd/5)."""
    w = steady_rotor_speed(model, K_star, 8.0)
    pole = 3 * K_star * w / model.turbine.inertia  # d0 / I at the optimum (Cp' = 0)
    for wd in (0.1, 0.01):
        expected = 90 - np.degrees(np.arctan(5.0)) - np.degrees(np.arctan(wd / pole))
        pr, pg = (ESCSettings(objective=name, omega_d=wd) for name in ("Pr", "Pg"))
        assert phase_compensation(model, pr, K_star) == pytest.approx(expected, abs=1e-3)
        # P_g just below K*: its zero sits at the origin, adding +90 deg.
        assert phase_compensation(model, pg, K_star) == pytest.approx(expected + 90, abs=1e-3)


def test_prhat_has_complex_zeros_below_k_star(model, K_star):
    """The paper's anti-resonance: a complex-conjugate zero pair of P_r_hat(s) for K < K*."""
    below, above = linearize(model, K_star * np.array([0.96, 1.04]), objective="Prhat")
    z_below = control.zeros(below.statespace())
    z_above = control.zeros(above.statespace())
    assert np.all(np.abs(z_below.imag) > 0.1)
    assert np.all(np.abs(z_above.imag) < 1e-9)


def test_transfer_functions_in_the_papers_form_are_its_closed_forms(model, K_star):
    """form="paper" against the hand-written transcription of Section IV (an independent
    route: closed forms vs CasADi Jacobians through ss2tf): P_r = N_r1 / (I s + d0),
    P_g = (N_g2 s + N_g1) / (I s + d0), 1e-9 relative (ss2tf's rounding is ~1e-15; the
    Jacobians agree with the closed forms to 3e-16); P_r_hat's denominator is
    (I s + d0)(Td s + 1)."""
    from turbine_sym import OperatingPoint, closed_form

    lin = linearize(model, 0.96 * K_star)[0]
    paper = closed_form(model.turbine, lin.K, lin.omega_bar)
    pr = lin.transfer_function("P_r", form="paper")
    pg = lin.transfer_function("P_g", form="paper")
    np.testing.assert_allclose(pr.den[0][0], paper.D_s, rtol=1e-9)
    np.testing.assert_allclose(pr.num[0][0], [paper.N_r1], rtol=1e-9)
    np.testing.assert_allclose(pg.num[0][0], [paper.N_g2, paper.N_g1], rtol=1e-9)
    monic = lin.transfer_function("P_r")
    assert monic.den[0][0][0] == 1.0  # python-control's normalised form by default
    op = OperatingPoint()
    hat = linearize(model, 0.96 * K_star, op, objective="Prhat")[0].transfer_function(form="paper")
    np.testing.assert_allclose(hat.den[0][0], np.polymul(paper.D_s, [op.Td, 1.0]), rtol=1e-9)
