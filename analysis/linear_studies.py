"""Issue 2's studies: optimum and exact linearization, Bode plots, zero map of P_g(s)."""

from __future__ import annotations

import math

import control
import matplotlib.pyplot as plt
import numpy as np

from turbine_sym import closed_form, linearize, max_relative_difference, pg_zero
from turbine_sym.linear import bode_data, pg_zero_crossing_gain, phase_compensation
from turbine_sym.plotting import plot_bode, plot_zero_map

from .context import GAIN_RATIOS, WIND_SPEED, Context

BODE_OMEGA = np.logspace(-6, 2, 600)
TD, KD = 0.01, 1.0


def linearization(ctx: Context) -> dict:
    """K* by two routes, A, B, C, D at the five gains vs closed forms, zero crossing, phases."""
    turbine, model, opt = ctx.turbine, ctx.model, ctx.optimum
    gains = ctx.K_star * np.array(GAIN_RATIOS)
    rows = []
    for plant, aug in zip(
        linearize(model, gains, WIND_SPEED),
        linearize(model, gains, WIND_SPEED, augmented=True, Td=TD, Kd=KD),
        strict=True,
    ):
        form = closed_form(turbine, plant.K, plant.omega_bar, WIND_SPEED, Td=TD, Kd=KD)
        rows.append(
            {
                "K_over_Kstar": plant.K / ctx.K_star,
                "K": plant.K,
                "omega_bar": plant.omega_bar,
                "A": float(plant.A[0, 0]),
                "B": float(plant.B[0, 0]),
                "C_Pr": float(plant.C[0, 0]),
                "C_Pg": float(plant.C[1, 0]),
                "D_Pg": float(plant.D[1, 0]),
                "zero_Pg": pg_zero(plant),
                "zero_Pg_closed_form": form.pg_zero,
                "zeros_Prhat": [
                    [z.real, z.imag] for z in np.sort_complex(control.zeros(aug.statespace()))
                ],
                "closed_form_max_rel_err": max_relative_difference(plant, aug, form),
            }
        )
    crossing = pg_zero_crossing_gain(model, (gains[0], gains[-1]), WIND_SPEED)
    phases = {
        objective: {
            str(wd): phase_compensation(model, objective, wd, ctx.K_star, WIND_SPEED, Td=TD, Kd=KD)
            for wd in (0.1, 0.01)
        }
        for objective in ("Pr", "Pg", "Prhat")
    }
    return {
        "turbine": {
            "name": turbine.name,
            "rho": turbine.rho,
            "R": turbine.radius,
            "I": turbine.inertia,
            "V": WIND_SPEED,
            "beta_deg": math.degrees(turbine.fine_pitch),
            "cp_table": turbine.surface.table.source.rsplit("/", 1)[-1],
        },
        "optimum": {
            "lambda_star": opt.tsr_star,
            "cp_star": opt.cp_star,
            "K_star": opt.K_star,
            "K_star_nlp": opt.K_star_nlp,
            "K_star_relative_difference": opt.relative_difference,
            "omega_star": opt.omega_star_nlp,
            "lambda_2d": opt.tsr_2d,
            "beta_2d_deg": math.degrees(opt.pitch_2d),
            "cp_2d": opt.cp_2d,
        },
        "linearization": rows,
        "zero_crossing_K_over_Kstar": crossing / ctx.K_star,
        "phase_compensation_deg": phases,
    }


def bode_pr_pg(ctx: Context) -> dict:
    """Bode plots of P_r(s) and P_g(s) at the five gains, 1e-6 ... 1e2 rad/s (paper Fig. 5)."""
    lins = linearize(ctx.model, ctx.K_star * np.array(GAIN_RATIOS), WIND_SPEED)
    figure, axes = plt.subplots(2, 2, sharex=True, figsize=(12, 6.5))
    for column, output in enumerate(("P_r", "P_g")):
        plot_bode(bode_data(lins, output, BODE_OMEGA, ctx.K_star), axes[:, column])
    figure.tight_layout()
    return {"figures": {"bode_pr_pg": str(ctx.save_figure(figure, "bode_pr_pg"))}}


def zero_map_pg(ctx: Context) -> dict:
    """Zero of P_g(s) for K from 0.96 to 1.04 K* (paper Fig. 6): it crosses 0 at K*."""
    ratios = np.linspace(GAIN_RATIOS[0], GAIN_RATIOS[-1], 41)
    zeros = np.array([pg_zero(lin) for lin in linearize(ctx.model, ctx.K_star * ratios)])
    ax, _ = plot_zero_map(ratios, zeros)
    ax.set_xlim(1.2 * zeros.min(), 1.2 * zeros.max())
    ax.set_ylim(-1e-3, 1e-3)
    return {
        "zero_map": {"K_over_Kstar": ratios.tolist(), "zero_Pg": zeros.tolist()},
        "figures": {"zero_map_pg": str(ctx.save_figure(ax.figure, "zero_map_pg"))},
    }


def bode_prhat(ctx: Context) -> dict:
    """Bode plot of the P_r_hat system, Td = 0.01 s and Kd = 1 (paper Fig. 7)."""
    lins = linearize(
        ctx.model, ctx.K_star * np.array(GAIN_RATIOS), WIND_SPEED, augmented=True, Td=TD, Kd=KD
    )
    (mag_ax, _), _ = plot_bode(
        bode_data(lins, "P_r_hat", BODE_OMEGA, ctx.K_star),
        title=f"Bode plot of P_r_hat(s), Td = {TD:g} s, Kd = {KD:g}",
    )
    mag_ax.figure.tight_layout()
    return {"figures": {"bode_prhat": str(ctx.save_figure(mag_ax.figure, "bode_prhat"))}}
