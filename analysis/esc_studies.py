"""Issue 3's studies: the paper's time-domain ESC runs (problem illustration and solution).

Every run is saved to ``<out>/runs/`` as soon as it finishes and reused on a later pipeline
run with the same settings, so an interrupted pipeline loses no finished run.
"""

from __future__ import annotations

import logging

import matplotlib.pyplot as plt

from turbine_sym import ESCResult, ESCSettings, ResultFileError, simulate_esc
from turbine_sym.plotting import plot_esc_run

from .context import Context

logger = logging.getLogger(__name__)

#: study name -> (title, list of (objective, psi_deg, omega_d, Td)); paper settings otherwise.
ESC_STUDIES: dict[str, tuple[str, list[tuple[str, float, float]]]] = {
    "esc_problem": (
        "ESC on P_r and P_g, wd = 0.1 rad/s, no phase compensation (paper Fig. 3)",
        [("Pr", 0.0, 0.1), ("Pg", 0.0, 0.1)],
    ),
    "esc_phase_fast": (
        "Phase compensation at wd = 0.1 rad/s (paper Fig. 4a)",
        [
            ("Pr", -23.0, 0.1),
            ("Pr", 30.0, 0.1),
            ("Pg", -28.0, 0.1),
            ("Pg", -23.0, 0.1),
            ("Pg", -18.0, 0.1),
        ],
    ),
    "esc_phase_slow": (
        "Phase compensation at wd = 0.01 rad/s (paper Fig. 4b)",
        [
            ("Pr", -23.0, 0.01),
            ("Pr", 30.0, 0.01),
            ("Pg", -28.0, 0.01),
            ("Pg", -23.0, 0.01),
            ("Pg", -18.0, 0.01),
        ],
    ),
    "esc_solution": (
        "ESC on the estimated aerodynamic power, Td = 0.01 s, wd = 0.1 rad/s (paper Fig. 8)",
        [("Prhat", -30.0, 0.1), ("Prhat", 0.0, 0.1), ("Prhat", 30.0, 0.1), ("Pr", 0.0, 0.1)],
    ),
}


def run_settings(objective: str, psi_deg: float, omega_d: float, **overrides) -> ESCSettings:
    """The paper's settings (DESIGN.md section 2) for one run of a study."""
    return ESCSettings(objective=objective, psi_deg=psi_deg, omega_d=omega_d, **overrides)


def run_or_load(ctx: Context, study: str, settings: ESCSettings) -> ESCResult:
    """Load the saved run with exactly these settings, or simulate and save it."""
    name = f"{study}_{settings.objective}_psi{settings.psi_deg:+g}_wd{settings.omega_d:g}"
    path = ctx.out / "runs" / f"{name}.npz"
    if path.exists():
        try:
            saved = ESCResult.load(path)
            if saved.settings == settings and saved.K_star == ctx.K_star:
                return saved
        except ResultFileError as err:
            logger.warning("ignoring %s: %s", path, err)
    result = simulate_esc(ctx.model, settings, K_star=ctx.K_star)
    result.save(path)
    return result


def run_study(ctx: Context, study: str, **overrides) -> dict:
    """Run (or load) every run of ``study``, draw its figure, return its summary entries."""
    title, runs = ESC_STUDIES[study]
    results = [
        run_or_load(ctx, study, run_settings(obj, psi, wd, **overrides)) for obj, psi, wd in runs
    ]
    axes, _ = plot_esc_run(results)
    axes[0].set_title(title)
    axes[0].figure.tight_layout()
    figure = ctx.save_figure(axes[0].figure, study)
    entries = [{"study": study, **r.summary()} for r in results]
    plt.close("all")
    return {"esc": entries, "figures": {study: str(figure)}}


def esc_problem(ctx: Context) -> dict:
    """ESC on P_r and P_g at wd = 0.1 rad/s, psi = 0 (the problem)."""
    return run_study(ctx, "esc_problem")


def esc_phase_fast(ctx: Context) -> dict:
    """Phase compensation at wd = 0.1 rad/s: P_r at -23/30 deg, P_g at -28/-23/-18 deg."""
    return run_study(ctx, "esc_phase_fast")


def esc_phase_slow(ctx: Context) -> dict:
    """The same five runs at wd = 0.01 rad/s."""
    return run_study(ctx, "esc_phase_slow")


def esc_solution(ctx: Context) -> dict:
    """ESC on P_r_hat (Td = 0.01 s) at psi = -30, 0, 30 deg, and P_r at 0 deg (the solution)."""
    return run_study(ctx, "esc_solution")
