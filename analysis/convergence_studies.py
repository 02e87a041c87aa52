"""Issue 4's studies: averaged convergence prediction, best phase, maps, time-domain check."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from turbine_sym import ESCSettings
from turbine_sym.averaging import best_phase, convergence_map, predict_convergence
from turbine_sym.plotting import plot_convergence_map

from .context import Context
from .esc_studies import ESC_STUDIES, run_settings

OBJECTIVES = ("Pr", "Pg", "Prhat")
TABLE_OMEGA_D = (0.1, 0.03, 0.01)
TABLE_PSI_DEG = (-45.0, -30.0, -23.0, -18.0, 0.0, 30.0)
MAP_PSI_DEG = np.linspace(-90.0, 90.0, 61)
MAP_OMEGA_D = np.logspace(math.log10(0.003), math.log10(0.3), 30)


def k_inf(ctx: Context) -> dict:
    """Equilibria and time constants for objective x wd x psi; the best psi per objective."""
    rows = []
    for objective in OBJECTIVES:
        for wd in TABLE_OMEGA_D:
            for psi in TABLE_PSI_DEG:
                settings = ESCSettings(objective=objective, omega_d=wd, psi_deg=psi)
                rows.append(predict_convergence(ctx.model, settings, K_star=ctx.K_star).summary())
    best = {
        objective: {
            str(wd): best_phase(
                ctx.model, ESCSettings(objective=objective, omega_d=wd), K_star=ctx.K_star
            )
            for wd in (0.1, 0.01)
        }
        for objective in OBJECTIVES
    }
    bias = {
        f"Td={td:g}": {
            str(wd): predict_convergence(
                ctx.model, ESCSettings(objective="Prhat", omega_d=wd, Td=td), K_star=ctx.K_star
            ).reached
            - 1.0
            for wd in TABLE_OMEGA_D
        }
        for td in (0.001, 0.01, 0.1, 1.0)
    }
    return {
        "k_inf": rows,
        "psi_best_deg": {o: {w: v["psi_best_deg"] for w, v in d.items()} for o, d in best.items()},
        "psi_within_1pct_deg": {
            o: {w: v["psi_range_deg"] for w, v in d.items()} for o, d in best.items()
        },
        "prhat_bias_K_inf_over_Kstar_minus_1": bias,
    }


def convergence_maps(ctx: Context) -> dict:
    """K_inf/K* over psi in [-90, 90] deg and wd in [0.003, 0.3] rad/s, one map per objective."""
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.8), sharey=True)
    operating = {
        o: [(psi, wd) for _, runs in ESC_STUDIES.values() for ob, psi, wd in runs if ob == o]
        for o in OBJECTIVES
    }
    runaway = {}
    for ax, objective in zip(axes, OBJECTIVES, strict=True):
        cmap = convergence_map(
            ctx.model,
            ESCSettings(objective=objective),
            K_star=ctx.K_star,
            psi_deg=MAP_PSI_DEG,
            omega_d=MAP_OMEGA_D,
        )
        plot_convergence_map(cmap, ax=ax, points=operating[objective])
        runaway[objective] = float(np.mean(np.isnan(cmap.K_inf_over_Kstar)))
    figure.tight_layout()
    return {
        "convergence_maps": {
            "runaway_fraction": runaway,
            "psi_deg": MAP_PSI_DEG.tolist(),
            "omega_d": MAP_OMEGA_D.tolist(),
        },
        "figures": {"convergence_maps": str(ctx.save_figure(figure, "convergence_maps"))},
    }


def validation(ctx: Context) -> dict:
    """Predicted stable equilibrium vs simulated K_final for every ESC run in the summary."""
    rows = []
    for run in ctx.summary.get("esc", []):
        settings = run_settings(run["objective"], run["psi_deg"], run["omega_d"])
        prediction = predict_convergence(ctx.model, settings, K_star=ctx.K_star)
        tau = (
            prediction.time_constants[np.argmin(np.abs(prediction.stable - prediction.reached))]
            if prediction.stable.size
            else math.nan
        )
        settle_time = settings.horizon - settings.t_on
        rows.append(
            {
                "study": run["study"],
                "objective": run["objective"],
                "omega_d": run["omega_d"],
                "psi_deg": run["psi_deg"],
                "predicted_K_inf_over_Kstar": prediction.summary()["reached_from_K0_over_Kstar"],
                "simulated_K_final_over_Kstar": run["K_final_over_Kstar"],
                "status": run["status"],
                "time_constant_s": float(tau),
                "settled": bool(run["status"] == "ok" and settle_time > 5 * tau),
            }
        )
    return {"validation": rows}
