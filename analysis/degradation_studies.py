"""Beyond the paper: rotor degradation, a drifting K*, and the energy ESC wins or loses.

Three studies, kept under ``"beyond"`` in ``summary.json``:

- ``degradation_drift``: K*/K*_clean, lambda* and Cp* over the literature range of every
  registered degradation model (:mod:`turbine_sym.plant.degradation`).
- ``degradation_tracking``: the deployed ESC on a rotor that degrades during the run
  (:data:`SCENARIOS`), against the moving K*, with the averaged prediction on the degraded
  rotor and the shift of P_g's best phase.
- ``energy``: the energy over the horizon of the ESC, of the fixed clean K* and of the oracle
  (the K* of the rotor as it is), the dither's loss separated; and the region-2 annual energy
  in the IEC classes over each model's range, with the level where ESC breaks even.

The deployed ESC (:func:`deployed`) is tuned once, for the clean rotor, and not retuned as it
degrades: amplitude and kappa as resolved for the clean turbine (published, or designed), P_r at
its phase compensation, P_g at its best phase on the clean rotor, P_r_hat at 0 deg (the paper's
middle case). The horizon energy is computed at constant wind at the context's V, and again in
turbulent wind (:data:`ENERGY_TURBULENCE`, seeds :data:`ENERGY_SEEDS`; every run takes its
inputs from its settings, :func:`turbine_sym.simulation.inputs.run_inputs`, which merges the
wind's breakpoints with the schedule's): there the oracle is a simulated fixed-gain run at the
K* of the fully degraded rotor (:meth:`turbine_sym.energy.horizon.HorizonEnergy.from_runs`),
and the dither's loss is the averaged model's at that gain over the turbulent wind's speeds.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache

import matplotlib.pyplot as plt
import numpy as np

from turbine_sym import ESCSettings, Wind, best_phase, predict_convergence, resolve_settings
from turbine_sym.energy.annual import break_even, region2_yield, wind_averaged_equilibrium
from turbine_sym.energy.climate import IEC_CLASSES, WindClimate, region2_band
from turbine_sym.energy.horizon import J_PER_KWH, HorizonEnergy, steady_path
from turbine_sym.linear.dither import dither_loss
from turbine_sym.plant.degradation import DEGRADATION_MODELS, DegradationSchedule
from turbine_sym.plant.drift import optimum_drift, rotor_optimum
from turbine_sym.plant.model import TurbineModel, degraded_model
from turbine_sym.plotting import (
    degradation_label,
    objective_label,
    plot_annual_losses,
    plot_horizon_energy,
    plot_optimum_drift,
    plot_tracking,
)

from .context import Context, finite_or_none
from .esc_studies import not_ended_normally
from .study import Study

#: Objectives of the deployed ESC, in order.
OBJECTIVES = ("Pr", "Pg", "Prhat")

#: When the rotor starts to degrade (s): after the ESC switched on (1000 s) and settled.
ONSET = 2000.0


@dataclass(frozen=True)
class Scenario:
    """A rotor that degrades during a run.

    Attributes
    ----------
    name : str
        Key in the summary and in run labels.
    title : str
        Mathtext title.
    schedule : DegradationSchedule
        How the degradation changes (a step or a ramp).
    """

    name: str
    title: str
    schedule: DegradationSchedule

    @property
    def end(self) -> float:
        """When the degradation stops changing (s)."""
        return self.schedule.t[-1]

    @property
    def is_step(self) -> bool:
        """Whether the change ends in a jump (then a lag at its end means nothing)."""
        return len(self.schedule.t) > 1 and self.schedule.t[-1] == self.schedule.t[-2]


#: The degradation scenarios of the tracking and energy studies (a ramp compressed into the
#: run: real erosion takes years; the ESC's own time scale is hours).
SCENARIOS = (
    Scenario(
        "cp_step",
        r"$C_p \times 0.95$ step at 2000 s",
        DegradationSchedule.step("cp_scale", ONSET, c=0.95),
    ),
    Scenario(
        "erosion_ramp",
        r"erosion ramp $\Delta(C_d/C_l)$: 0 $\to$ 0.02 over 2000-22000 s",
        DegradationSchedule.ramp("leading_edge_erosion", ONSET, 22_000.0, delta_eps=0.02),
    ),
)

#: Levels per model in the drift and annual-energy sweeps (over the literature range).
SWEEP_POINTS = 11

#: Relative half-width of the search for the ESC's climate-averaged equilibrium: P_g tuned at
#: one wind speed can settle far from K* once the climate is averaged (bar10: ~1.3 K*).
EQUILIBRIUM_SPAN = 0.6


def deployed(ctx: Context) -> dict[str, ESCSettings]:
    """The ESC as deployed on the clean rotor, per objective (amplitude and kappa resolved)."""
    pg = best_phase(ctx.model, ctx.settings(objective="Pg", omega_d=0.1), K_star=ctx.K_star)
    psi = {"Pr": ctx.psi_centre, "Pg": pg["psi_best_deg"], "Prhat": 0.0}
    return {
        objective: resolve_settings(
            ctx.model,
            ctx.settings(objective=objective, psi_deg=psi[objective], K_tilde0_over_Kstar=1.0),
            K_star=ctx.K_star,
        )[0]
        for objective in OBJECTIVES
    }


@cache
def _K_star(rotor: TurbineModel, pitch: float) -> float:
    """K* of a (degraded) rotor (N m s^2); the rotors are cached, so is this."""
    return rotor_optimum(rotor.turbine, pitch)[2]


def _final_rotor(ctx: Context, scenario: Scenario) -> TurbineModel:
    """The model of the rotor once the scenario's degradation is complete."""
    final = scenario.schedule.degradation(-1)
    return degraded_model(ctx.model, final.model, dict(final.values))


# --- degradation_drift ---------------------------------------------------------------------


def degradation_drift(ctx: Context) -> dict:
    """K*/K*_clean, lambda* and Cp* over each degradation model's literature range."""
    pitch = ctx.op.pitch(ctx.turbine)
    drifts = [
        optimum_drift(ctx.turbine, name, pitch=pitch, points=SWEEP_POINTS)
        for name in DEGRADATION_MODELS
    ]
    scale = next(d for d in drifts if d.model == "cp_scale")
    axes, _ = plot_optimum_drift(drifts)
    axes[0, 0].figure.suptitle(
        f"Optimum of the degraded rotor, {ctx.turbine.name}; $K^*$ does not depend on $V$"
    )
    axes[0, 0].figure.tight_layout()
    return {
        "models": {
            d.model: {
                **d.as_dict(),
                "unit": DEGRADATION_MODELS[d.model].parameter(d.parameter).unit,
                "source": DEGRADATION_MODELS[d.model].source,
            }
            for d in drifts
        },
        "cp_scale_check": {
            "max_abs_K_ratio_minus_c": float(np.max(np.abs(scale.K_ratio - scale.levels))),
            "max_abs_lambda_shift": float(np.max(np.abs(scale.tsr_star - scale.tsr_clean))),
        },
        "figure": ctx.save_figure(axes[0, 0].figure, "degradation_drift"),
    }


def _drift_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["degradation_drift"]
    lines = [
        "Each model degrades the turbine's Cp surface (a CasADi expression, so the optimum, "
        "the linearization and the ESC run on it as on the clean one). K* = pi rho R^5 Cp* / "
        "(2 lambda*^3) at the fine pitch; it does not depend on the wind speed.",
        "",
    ]
    for name, d in s["models"].items():
        unit = "" if d["unit"] == "-" else f" ({d['unit']})"
        lines += [
            f"**{name}** (source: {d['source']}):",
            "",
            f"| {d['parameter']}{unit} | K*/K*_clean | lambda* | Cp*/Cp*_clean |",
            "|---|---|---|---|",
        ]
        for level, k, tsr, cp in zip(
            d["levels"], d["K_star_over_clean"], d["lambda_star"], d["cp_star"], strict=True
        ):
            lines.append(f"| {level:.4g} | {k:.4f} | {tsr:.3f} | {cp / d['cp_star_clean']:.4f} |")
        k, tsr = np.array(d["K_star_over_clean"]), np.array(d["lambda_star"])
        moved = f"{tsr.min():.3f}" != f"{tsr.max():.3f}"
        lines += [
            "",
            f"Over this range K* moves between {k.min():.4f} and {k.max():.4f} K*_clean; "
            + (
                f"lambda* between {tsr.min():.3f} and {tsr.max():.3f} "
                f"(clean {d['lambda_star_clean']:.3f})."
                if moved
                else f"lambda* stays at {d['lambda_star_clean']:.3f}, the clean rotor's."
            ),
            "",
        ]
    check = s["cp_scale_check"]
    lines += [
        f"Uniform scaling by c gives K* = c K*_clean to {check['max_abs_K_ratio_minus_c']:.1e} "
        f"and leaves lambda* unchanged to {check['max_abs_lambda_shift']:.1e}. The erosion "
        "model lowers Cp* and moves lambda* down, and the two effects on K* compete: whether "
        "K* rises or falls depends on how flat the turbine's Cp curve is.",
        "",
        "![](degradation_drift.png)",
    ]
    return lines


# --- degradation_tracking ------------------------------------------------------------------


def _run(ctx: Context, scenario: Scenario, objective: str, settings: ESCSettings):
    return ctx.run(
        f"degradation_{scenario.name}_{objective}",
        settings.replace(degradation=scenario.schedule),
    )


def _moving_optimum(ctx: Context, scenario: Scenario, settings: ESCSettings):
    """The K* of the rotor as it is along the run (times, gains)."""
    pitch = ctx.op.pitch(ctx.turbine)
    path = steady_path(
        ctx.model,
        settings.replace(degradation=scenario.schedule),
        lambda rotor: _K_star(rotor, pitch),
        0.0,
        settings.horizon,
    )
    return path


#: How close K_final must be to the degraded K* for an objective to "follow" it.
FOLLOW_TOLERANCE = 0.01


def _time_within(result, after: float, K_target: float) -> float | None:
    """Time after ``after`` (s) from which K_tilde stays within FOLLOW_TOLERANCE of
    ``K_target`` to the horizon; None if it is outside at the horizon."""
    late = result.t >= after
    outside = np.abs(result.K_tilde[late] / K_target - 1) > FOLLOW_TOLERANCE
    if outside[-1]:
        return None
    return float(result.t[late][np.flatnonzero(outside)[-1] + 1] - after) if outside.any() else 0.0


def degradation_tracking(ctx: Context) -> dict:
    """ESC on P_r, P_g and P_r_hat tuned for the clean rotor, on a rotor degrading in the run."""
    settings = deployed(ctx)
    pitch = ctx.op.pitch(ctx.turbine)
    pg_clean = settings["Pg"].psi_deg
    figure, axes = plt.subplots(
        len(SCENARIOS),
        1,
        figsize=(9, 3.6 * len(SCENARIOS) + 0.4),
        sharex=True,
        layout="constrained",
    )
    entries = {}
    for ax, scenario in zip(np.atleast_1d(axes), SCENARIOS, strict=True):
        final = _final_rotor(ctx, scenario)
        K_final = _K_star(final, pitch)
        results = [_run(ctx, scenario, o, settings[o]) for o in OBJECTIVES]
        path = _moving_optimum(ctx, scenario, settings["Pr"])
        runs = []
        for objective, result in zip(OBJECTIVES, results, strict=True):
            prediction = predict_convergence(
                final,
                settings[objective].replace(K_tilde0_over_Kstar=ctx.K_star / K_final),
                K_star=K_final,
            )
            ctx.rests_on_prediction(prediction, final)
            end = np.interp(scenario.end, result.t, result.K_tilde)
            runs.append(
                {
                    **result.summary(),
                    "K_final_over_Kstar_degraded": float(result.K_tilde[-1] / K_final),
                    "predicted_K_inf_over_Kstar_degraded": finite_or_none(prediction.reached),
                    "time_constant_s": finite_or_none(prediction.time_constant),
                    "lag_at_end_of_change_over_Kstar_clean": None
                    if scenario.is_step
                    else float((end - np.interp(scenario.end, path.t, path.K)) / ctx.K_star),
                    "time_to_within_1pct_s": _time_within(result, scenario.end, K_final),
                }
            )
        best = best_phase(final, settings["Pg"], K_star=K_final)["psi_best_deg"]
        entries[scenario.name] = {
            "title": scenario.title,
            "schedule": scenario.schedule.as_dict(),
            "K_star_clean": ctx.K_star,
            "K_star_degraded": K_final,
            "K_star_degraded_over_clean": K_final / ctx.K_star,
            "runs": runs,
            "pg_best_psi_clean_deg": pg_clean,
            "pg_best_psi_degraded_deg": best,
            "pg_best_psi_shift_deg": best - pg_clean,
        }
        labels = [
            f"{objective_label(o)}, $\\psi = {settings[o].psi_deg:.1f}^\\circ$: ends at "
            f"{r['K_final_over_Kstar_degraded']:.4f} $K^*_\\mathrm{{deg}}$"
            for o, r in zip(OBJECTIVES, runs, strict=True)
        ]
        plot_tracking(
            results,
            path.t,
            path.K,
            ctx.K_star,
            ax=ax,
            labels=labels,
            reference=r"moving optimum $K^*_\mathrm{deg}(t)$",
        )
        ax.set_title(scenario.title, fontsize="medium")
        ax.set_xlabel("")
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    figure.suptitle(
        f"ESC tuned for the clean rotor, on a rotor degrading in the run; {ctx.label()}"
    )
    return {"scenarios": entries, "figure": ctx.save_figure(figure, "degradation_tracking")}


def _listing(names: list[str], one: str, several: str, none: str) -> str:
    """``"A follows"``, ``"A and B follow"``, ``"A, B and C follow"`` (``none`` if empty)."""
    if not names:
        return none
    joined = names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"
    return f"{joined} {one if len(names) == 1 else several}"


def _lag(value: float | None) -> str:
    return "(a step)" if value is None else f"{value:+.4f}"


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.0f}"


def _tracking_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["degradation_tracking"]
    lines = [
        "The ESC is tuned once for the clean rotor (ESC on at 1000 s, K_tilde(0) = K*_clean) "
        "and not retuned; the rotor degrades from 2000 s on. K_final is K_tilde at the "
        "horizon; the prediction is the averaged ESC's equilibrium on the degraded rotor.",
        "",
        "| scenario | K*_deg/K*_clean | objective | psi (deg) | K_final/K*_deg | predicted "
        "K_inf/K*_deg | settled | time to within 1% of K*_deg after the change (s) | lag at "
        "the end of the change (K*_clean) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    verdicts = []
    for name, e in s["scenarios"].items():
        followers, others, undecided = [], [], []
        for r in e["runs"]:
            predicted = r["predicted_K_inf_over_Kstar_degraded"]
            lines.append(
                f"| {name} | {e['K_star_degraded_over_clean']:.4f} | {r['objective']} | "
                f"{r['psi_deg']:.2f} | {r['K_final_over_Kstar_degraded']:.4f} | "
                f"{'runaway' if predicted is None else f'{predicted:.4f}'} | "
                f"{'yes' if r['settled'] else 'no'} | "
                f"{_seconds(r['time_to_within_1pct_s'])} | "
                f"{_lag(r['lag_at_end_of_change_over_Kstar_clean'])} |"
            )
            miss = r["K_final_over_Kstar_degraded"] - 1
            stopped = not_ended_normally([r])
            if stopped:
                undecided.append(stopped.removeprefix("not decided: "))
            elif abs(miss) <= FOLLOW_TOLERANCE:
                followers.append(r["objective"])
            else:
                others.append(f"{r['objective']} (ends {100 * miss:+.1f}% off)")
        verdicts.append(
            f"*{name}:* K* moves to {e['K_star_degraded_over_clean']:.4f} K*_clean. "
            + _listing(followers, "follows", "follow", "No objective follows")
            + f" it to within {100 * FOLLOW_TOLERANCE:g}%"
            + (f"; {_listing(others, 'does', 'do', '')} not" if others else "")
            + (f"; not decided for {'; '.join(undecided)}" if undecided else "")
            + f". P_g's best phase moves from {e['pg_best_psi_clean_deg']:.2f} to "
            f"{e['pg_best_psi_degraded_deg']:.2f} deg ({e['pg_best_psi_shift_deg']:+.2f} deg): "
            "tuned on the clean rotor, its phase is that far off."
        )
    return [*lines, "", *verdicts, "", "![](degradation_tracking.png)"]


# --- energy --------------------------------------------------------------------------------


def _horizon(ctx: Context, settings: dict[str, ESCSettings]) -> tuple[dict, dict]:
    """Horizon energies per scenario and objective, and the check of the steady oracle."""
    pitch = ctx.op.pitch(ctx.turbine)
    comparisons, entries = {}, {}
    for scenario in SCENARIOS:
        base = settings["Pr"].replace(degradation=scenario.schedule)
        start, stop = ONSET, base.horizon
        fixed = ctx.run(f"degradation_{scenario.name}_fixed", base.replace(t_on=base.horizon))
        check = steady_path(ctx.model, base, lambda rotor: ctx.K_star, start, stop)
        by_objective, rows = {}, {}
        for objective in OBJECTIVES:
            s = settings[objective]
            oracle = steady_path(
                ctx.model,
                s.replace(degradation=scenario.schedule),
                lambda rotor: _K_star(rotor, pitch),
                start,
                stop,
                dither=(s.amplitude, s.omega_d),
            )
            e = HorizonEnergy.from_runs(
                _run(ctx, scenario, objective, s),
                fixed,
                oracle.energy,
                oracle.dither_energy,
                start,
                stop,
            )
            by_objective[objective_label(objective)] = e
            rows[objective] = e.as_dict()
        comparisons[scenario.name] = by_objective
        entries[scenario.name] = {
            "title": scenario.title,
            "by_objective": rows,
            "fixed_steady_minus_simulated_kWh": (check.energy - fixed.energy(start, stop))
            / J_PER_KWH,
        }
    return comparisons, entries


#: Turbulence intensity of the energy study's turbulent wind (the turbulence study's middle).
ENERGY_TURBULENCE = 0.10

#: Seeds of the energy study's turbulent wind.
ENERGY_SEEDS = (0, 1, 2)

#: Spacing of the wind speeds the dither's loss is averaged over (s).
DITHER_SAMPLE = 10.0


def _turbulent_dither(ctx: Context, rotor, K: float, settings: ESCSettings, window) -> float:
    """The averaged model's dither loss (J) at gain ``K`` over the run's wind in ``window``."""
    t, V = settings.wind.series(
        settings.V, settings.horizon, ctx.turbine.radius, ctx.turbine.hub_height
    )
    times = np.arange(window[0], window[1], DITHER_SAMPLE)
    loss = dither_loss(
        rotor,
        K,
        np.interp(times, t, V),
        amplitude=settings.amplitude,
        omega_d=settings.omega_d,
        pitch=ctx.op.pitch(ctx.turbine),
    )
    return float(np.mean(loss.loss) * (window[1] - window[0]))


def _horizon_turbulent(ctx: Context, settings: dict[str, ESCSettings]) -> dict:
    """Horizon energies per scenario and objective in turbulent wind, per seed and averaged."""
    pitch = ctx.op.pitch(ctx.turbine)
    entries = {}
    for scenario in SCENARIOS:
        final = _final_rotor(ctx, scenario)
        K_final = _K_star(final, pitch)
        rows = {o: [] for o in OBJECTIVES}
        for seed in ENERGY_SEEDS:
            wind = Wind.turbulent(ENERGY_TURBULENCE, seed)
            name = f"energy_turbulent_{scenario.name}_seed{seed}"
            base = settings["Pr"].replace(degradation=scenario.schedule, wind=wind, method="fast")
            fixed = ctx.run(f"{name}_fixed", base.replace(t_on=base.horizon))
            oracle = ctx.run(
                f"{name}_oracle",
                base.replace(t_on=base.horizon, K_tilde0_over_Kstar=K_final / ctx.K_star),
            )
            for objective in OBJECTIVES:
                s = settings[objective].replace(
                    degradation=scenario.schedule, wind=wind, method="fast"
                )
                run = ctx.run(f"{name}_{objective}", s)
                stop = min(run.t_stop, fixed.t_stop, oracle.t_stop)
                dither = _turbulent_dither(ctx, final, K_final, s, (ONSET, stop))
                e = HorizonEnergy.from_runs(
                    run, fixed, oracle.energy(ONSET, stop), dither, ONSET, stop
                )
                rows[objective].append({"seed": seed, "status": run.status, **e.as_dict()})
        entries[scenario.name] = {
            "title": scenario.title,
            "K_star_degraded_over_clean": K_final / ctx.K_star,
            "by_objective": {
                o: {
                    "seeds": runs,
                    **{
                        key: float(np.mean([r[key] for r in runs]))
                        for key in runs[0]
                        if key.endswith("_kWh") or key.endswith("_s")
                    },
                    "stopped": sum(r["status"] != "ok" for r in runs),
                }
                for o, runs in rows.items()
            },
        }
    return {
        "intensity": ENERGY_TURBULENCE,
        "seeds": list(ENERGY_SEEDS),
        "scenarios": entries,
    }


def _annual(ctx: Context, settings: dict[str, ESCSettings]) -> dict:
    """Region-2 annual energy per model, level, IEC class and strategy; break-even levels."""
    pitch = ctx.op.pitch(ctx.turbine)
    tsr, cp, _ = rotor_optimum(ctx.turbine, pitch)
    band = region2_band(ctx.turbine, tsr, cp)
    climates = [WindClimate.iec(name) for name in IEC_CLASSES]
    out = {"band_m_s": list(band), "classes": {}, "models": {}}
    for climate in climates:
        out["classes"][climate.name] = {"mean_speed": climate.mean_speed, "shape": climate.shape}
    for name, record in DEGRADATION_MODELS.items():
        spec = record.parameters[0]
        levels = np.linspace(*spec.realistic, SWEEP_POINTS)
        table = {
            c.name: {"oracle": [], "fixed": [], **{o: [] for o in OBJECTIVES}} for c in climates
        }
        dither = {c.name: {o: [] for o in OBJECTIVES} for c in climates}
        K_esc = {c.name: {o: [] for o in OBJECTIVES} for c in climates}
        for level in levels:
            rotor = degraded_model(ctx.model, name, {spec.name: float(level)})
            K_deg = _K_star(rotor, pitch)
            equilibria = {
                o: wind_averaged_equilibrium(
                    rotor, settings[o], climates, band, K_deg, span=EQUILIBRIUM_SPAN
                )
                for o in OBJECTIVES
            }
            for i, climate in enumerate(climates):
                row = table[climate.name]
                row["oracle"].append(region2_yield(rotor, K_deg, climate, band, pitch=pitch).net)
                row["fixed"].append(
                    region2_yield(rotor, ctx.K_star, climate, band, pitch=pitch).net
                )
                for o in OBJECTIVES:
                    K = equilibria[o][i]
                    if not np.isfinite(K):  # no equilibrium in the searched range
                        for column in (row[o], dither[climate.name][o], K_esc[climate.name][o]):
                            column.append(None)
                        continue
                    y = region2_yield(
                        rotor,
                        K,
                        climate,
                        band,
                        dither=(settings[o].amplitude, settings[o].omega_d),
                        pitch=pitch,
                    )
                    row[o].append(y.net)
                    dither[climate.name][o].append(y.dither_loss)
                    K_esc[climate.name][o].append(K / K_deg)
        out["models"][name] = {
            "parameter": spec.name,
            "levels": levels.tolist(),
            "net_MWh_per_year": table,
            "dither_loss_MWh_per_year": dither,
            "K_esc_over_Kstar_degraded": K_esc,
            "break_even": {
                c: {
                    o: break_even(levels, _values(table[c][o]) - _values(table[c]["fixed"]))
                    for o in OBJECTIVES
                }
                for c in table
            },
        }
    return out


def _values(column: list) -> np.ndarray:
    """A summary column as floats (None, no equilibrium: NaN)."""
    return np.array(column, dtype=float)


def energy(ctx: Context) -> dict:
    """Energy of ESC, fixed clean K* and oracle over the horizon and in a year of region 2."""
    settings = deployed(ctx)
    comparisons, horizon = _horizon(ctx, settings)
    ax, _ = plot_horizon_energy(
        {SCENARIOS[i].title: comparisons[s.name] for i, s in enumerate(SCENARIOS)}
    )
    ax.set_title(f"Energy {ONSET:g}-{settings['Pr'].horizon:g} s against the oracle; {ctx.label()}")
    horizon_figure = ctx.save_figure(ax.figure, "energy_horizon")

    turbulent = _horizon_turbulent(ctx, settings)
    annual = _annual(ctx, settings)
    figure, axes = plt.subplots(
        1, len(annual["models"]), figsize=(6 * len(annual["models"]), 4.8), layout="constrained"
    )
    shown, handles = "IEC II", {}
    for ax, (name, m) in zip(np.atleast_1d(axes), annual["models"].items(), strict=True):
        table, oracle = (
            m["net_MWh_per_year"][shown],
            _values(m["net_MWh_per_year"][shown]["oracle"]),
        )
        losses = {"fixed clean $K^*$": 100 * (1 - _values(table["fixed"]) / oracle)}
        marks = {}
        for o in OBJECTIVES:
            label = f"ESC {objective_label(o)}"
            losses[label] = 100 * (1 - _values(table[o]) / oracle)
            marks[label] = m["break_even"][shown][o]
        spec = DEGRADATION_MODELS[name].parameter(m["parameter"])
        _, lines = plot_annual_losses(
            np.array(m["levels"]),
            losses,
            ax=ax,
            xlabel=spec.symbol,
            marks=marks,
            log=True,
            legend=False,
        )
        handles.update({line.get_label(): line for line in lines})
        ax.set_ylabel("loss to the oracle (% of region-2 AEP)")
        ax.set_title(
            f"{degradation_label(name)}\n(dotted: break-even with the fixed clean $K^*$)",
            fontsize="medium",
        )
    figure.suptitle(
        f"Region-2 annual energy, {ctx.turbine.name}, band {annual['band_m_s'][0]:.2f}-"
        f"{annual['band_m_s'][1]:.2f} m/s, {shown} ($V_\\mathrm{{ave}}$ = "
        f"{annual['classes'][shown]['mean_speed']:g} m/s)"
    )
    figure.legend(
        handles=list(handles.values()),
        loc="outside lower center",
        ncol=len(handles),
        fontsize="small",
        frameon=False,
    )
    return {
        "deployed": {
            o: {
                "psi_deg": s.psi_deg,
                "amplitude": s.amplitude,
                "kappa": s.kappa,
                "omega_d": s.omega_d,
            }
            for o, s in settings.items()
        },
        "horizon": horizon,
        "horizon_turbulent": turbulent,
        "annual": annual,
        "figures": [horizon_figure, ctx.save_figure(figure, "energy_annual")],
    }


def _kwh(value: float) -> str:
    return f"{value:+.2f}"


def _energy_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["energy"]
    lines = [
        f"Energy from {ONSET:g} s (the onset of degradation) to the horizon at constant wind, "
        "in kWh. The ESC and the fixed clean K* are simulated; the oracle runs the K* of the "
        "rotor as it is at every instant (steady states along the run, rotor kinetic energy "
        "included). Dither loss: the averaged model's mean loss at the oracle's gain; tracking "
        "gain = (ESC - fixed) + dither loss, what tracking wins before the dither is paid; "
        "shortfall = oracle - ESC - dither loss (tracking lag and bias).",
        "",
        "| scenario | objective | ESC - fixed | dither loss | tracking gain | shortfall | fixed - "
        "oracle | oracle (MWh) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, e in s["horizon"].items():
        for objective, r in e["by_objective"].items():
            lines.append(
                f"| {name} | {objective} | {_kwh(r['esc_minus_fixed_kWh'])} | "
                f"{r['dither_loss_kWh']:.2f} | {_kwh(r['tracking_gain_kWh'])} | "
                f"{_kwh(r['shortfall_kWh'])} | {_kwh(r['fixed_kWh'] - r['oracle_kWh'])} | "
                f"{r['oracle_kWh'] / 1e3:.3f} |"
            )
    checks = [abs(e["fixed_steady_minus_simulated_kWh"]) for e in s["horizon"].values()]
    lines += [
        "",
        f"The steady-state energy of the fixed gain differs from its simulation by at most "
        f"{max(checks):.3f} kWh: the accuracy of the steady oracle.",
        "",
    ]
    wins = [
        f"{name} with {o}"
        for name, e in s["horizon"].items()
        for o, r in e["by_objective"].items()
        if r["esc_minus_fixed_kWh"] > 0
    ]
    loses = [
        f"{name} with {o}"
        for name, e in s["horizon"].items()
        for o, r in e["by_objective"].items()
        if r["esc_minus_fixed_kWh"] <= 0
    ]
    lines += [
        f"*Over the horizon:* ESC wins against the fixed clean K* in {', '.join(wins) or 'no case'}"
        + (f"; it loses in {', '.join(loses)}" if loses else "")
        + ".",
        "",
        *_turbulent_energy_report(s["horizon_turbulent"]),
    ]
    annual = s["annual"]
    band = annual["band_m_s"]
    lines += [
        f"Region-2 annual energy (steady powers over {band[0]:.2f}-{band[1]:.2f} m/s, "
        "Rayleigh climates of IEC 61400-1: V_ave = "
        + ", ".join(f"{v['mean_speed']:g} m/s ({k})" for k, v in annual["classes"].items())
        + "). The ESC settles where the climate-averaged gradient vanishes and pays its dither "
        "at every wind speed. Loss to the oracle in MWh per year (oracle in MWh per year):",
        "",
    ]
    for name, m in annual["models"].items():
        levels = m["levels"]
        shown = [0, len(levels) // 2, len(levels) - 1]
        lines += [
            f"**{name}** ({m['parameter']}):",
            "",
            "| class | "
            + m["parameter"]
            + " | oracle | fixed clean K* | "
            + " | ".join(f"ESC {o}" for o in OBJECTIVES)
            + " | dither loss | K_ESC/K*_deg (P_g) |",
            "|---|---|---|---|" + "---|" * len(OBJECTIVES) + "---|---|",
        ]
        for climate, table in m["net_MWh_per_year"].items():
            for i in shown:
                oracle = table["oracle"][i]
                cells = [_loss(table[o][i], oracle) for o in OBJECTIVES]
                lines.append(
                    f"| {climate} | {levels[i]:.4g} | {oracle:.1f} | "
                    f"{_loss(table['fixed'][i], oracle)} | {' | '.join(cells)} | "
                    f"{m['dither_loss_MWh_per_year'][climate]['Pr'][i]:.2f} | "
                    f"{_ratio(m['K_esc_over_Kstar_degraded'][climate]['Pg'][i])} |"
                )
        lines.append("")
        for o in OBJECTIVES:
            found = {c: v[o] for c, v in m["break_even"].items()}
            text = "; ".join(
                f"{', '.join(f'{x:#.4g}' for x in v) if v else 'nowhere in the range'} ({c})"
                for c, v in found.items()
            )
            lines.append(
                f"- ESC {o} breaks even with the fixed clean K* at {m['parameter']} = {text}."
            )
        lines.append("")
    lines += [
        _annual_verdict(annual),
        "",
        "![](energy_horizon.png) ![](energy_annual.png)",
    ]
    return lines


def _turbulent_energy_report(t: Mapping) -> list[str]:
    """The horizon energies in turbulent wind, averaged over the seeds, and the verdict."""
    lines = [
        f"The same in turbulent wind (IEC Kaimal, TI {100 * t['intensity']:g} %, seeds "
        f"{', '.join(map(str, t['seeds']))}, energies averaged over the seeds, window "
        f"{ONSET:g} s to the end of the shortest of the runs compared): the oracle is a "
        "simulated fixed-gain run at the K* of the fully degraded rotor (on the erosion ramp, "
        "the end state's optimum), the dither loss the averaged model's at that gain over the "
        "wind's speeds.",
        "",
        "| scenario | objective | runs stopped | ESC - fixed | dither loss | tracking gain | "
        "shortfall | fixed - oracle | oracle (MWh) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    wins, loses = [], []
    for name, e in t["scenarios"].items():
        for objective, r in e["by_objective"].items():
            lines.append(
                f"| {name} | {objective} | {r['stopped']}/{len(r['seeds'])} | "
                f"{_kwh(r['esc_minus_fixed_kWh'])} | {r['dither_loss_kWh']:.2f} | "
                f"{_kwh(r['tracking_gain_kWh'])} | {_kwh(r['shortfall_kWh'])} | "
                f"{_kwh(r['fixed_kWh'] - r['oracle_kWh'])} | {r['oracle_kWh'] / 1e3:.3f} |"
            )
            (wins if r["esc_minus_fixed_kWh"] > 0 else loses).append(f"{name} with {objective}")
    lines += [
        "",
        "*In turbulent wind:* ESC wins against the fixed clean K* in "
        + (", ".join(wins) or "no case")
        + (f"; it loses in {', '.join(loses)}" if loses else "")
        + ". The turbulence makes the deployed ESC's gain wander (see the turbulence study): "
        "the shortfall column is that wander's cost, on top of the dither.",
        "",
    ]
    return lines


def _loss(value: float | None, oracle: float) -> str:
    if value is None:
        return "no equilibrium"
    return "0 (the oracle)" if value == oracle else f"{value - oracle:+.2f}"


def _ratio(value: float | None) -> str:
    return "no equilibrium" if value is None else f"{value:.4f}"


def _annual_verdict(annual: Mapping) -> str:
    """Where ESC on P_r wins and loses in a year of region 2 (IEC II), computed."""
    parts = []
    for name, m in annual["models"].items():
        table = m["net_MWh_per_year"]["IEC II"]
        gain = _values(table["Pr"]) - _values(table["fixed"])
        oracle = _values(table["oracle"])
        distance = np.abs(np.array(m["levels"]) - DEGRADATION_MODELS[name].parameters[0].clean)
        clean, worst = int(np.argmin(distance)), int(np.argmax(distance))
        crossing = m["break_even"]["IEC II"]["Pr"]
        parts.append(
            f"{name}: ESC on P_r loses {-gain[clean]:.2f} MWh/yr on the clean rotor (its "
            "dither), "
            + (
                f"breaks even at {m['parameter']} = {crossing[0]:#.4g}, "
                if crossing
                else "never breaks even in the range, "
            )
            + f"and at {m['parameter']} = {m['levels'][worst]:.4g} "
            + ("wins" if gain[worst] > 0 else "loses")
            + f" {abs(gain[worst]):.2f} MWh/yr ({100 * abs(gain[worst]) / oracle[worst]:.3f}% of "
            "region-2 AEP)"
        )
    return "*In a year (IEC II):* " + "; ".join(parts) + "."


STUDIES = [
    Study(
        "degradation_drift",
        "Rotor degradation: how far K* drifts",
        degradation_drift,
        report=_drift_report,
        group="beyond",
    ),
    Study(
        "degradation_tracking",
        "Rotor degradation during a run: which objectives track the moving K*",
        degradation_tracking,
        report=_tracking_report,
        group="beyond",
    ),
    Study(
        "energy",
        "Energy: what ESC wins by tracking and loses to its dither",
        energy,
        report=_energy_report,
        group="beyond",
    ),
]
