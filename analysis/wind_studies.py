"""Beyond constant wind and perfect sensors: turbulence, noisy sampled sensors, log-power.

Three studies, kept under ``"beyond"`` in ``summary.json``:

- ``turbulence``: the deployed ESC (tuned once at the operating point: P_r at its phase
  compensation, P_g at its best phase, P_r_hat at 0 deg; the paper's amplitude and gain where
  they apply) in IEC Kaimal turbulence of 5, 10 and 15 % at the mean wind speed, several seeds:
  where the gain goes, how far it scatters, what energy it captures against a fixed K* and
  against the fixed starting gain; beside it the stochastic averaging's prediction of the
  scatter (:mod:`turbine_sym.linear.stochastic`).
- ``td_tradeoff``: P_r_hat with a sampled controller (100 Hz) and white rotor-speed and power
  noise at two levels: the bias and scatter of the gain against the filtered derivative's
  time constant Td, the averaged prediction of the bias beside them, and the Td that
  minimises the total error.
- ``log_power``: time to within 2 % of K* of the plain and the log-power objective at 5, 7
  and 9 m/s with the same gains, simulated and predicted, with the rotor's own time constant.

Every run uses the fast path (``method = "fast"``; a sampled controller is always on it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from turbine_sym import (
    OBJECTIVES,
    ESCSettings,
    OperatingPoint,
    Wind,
    linearize,
    predict_convergence,
)
from turbine_sym.linear.stochastic import gain_spread, psd_at
from turbine_sym.plant.steady_state import steady_rotor_speed
from turbine_sym.plotting import (
    objective_label,
    plot_convergence_times,
    plot_gain_statistics,
    plot_td_tradeoff,
    plot_tracking,
    run_status_note,
)

from .context import Context, finite_or_none
from .degradation_studies import deployed
from .study import Study

#: Turbulence intensities of the study (sigma / V at a point, IEC 61400-1's definition).
INTENSITIES = (0.05, 0.10, 0.15)

#: Seeds of the turbulent series.
SEEDS = (0, 1, 2)

#: The objectives of the turbulence study, in order.
TURBULENCE_OBJECTIVES = ("Pr", "Pg", "Prhat")

#: The ESC starts at the paper's K_tilde(0) = 0.7 K*.
START = 0.7


def _label(objective: str, log_power: bool = False) -> str:
    return objective_label(objective, log_power)


def _turbulent(base: ESCSettings, intensity: float, seed: int) -> ESCSettings:
    return base.replace(method="fast", wind=Wind.turbulent(intensity, seed))


def _second_half(result) -> np.ndarray | None:
    """K_tilde over the second half of the horizon, None if the run stopped before it."""
    if result.status != "ok":
        return None
    return result.K_tilde[result.t >= result.settings.horizon / 2]


# --- turbulence ----------------------------------------------------------------------------

#: Fixed gains (over K*) whose energy in turbulence locates the best fixed gain (seed 0).
FIXED_SCAN = (0.9, 1.0, 1.1)


def _seed_row(ctx: Context, run, fixed_star, fixed_start, t_on: float, omega_d: float) -> dict:
    """One ESC run in turbulence against the fixed gains in the same wind."""
    late = _second_half(run)
    stop = min(run.t_stop, fixed_star.t_stop, fixed_start.t_stop)
    esc = run.energy(t_on, stop) if stop > t_on else math.nan
    return {
        "seed": run.settings.wind.value("seed"),
        "status": run.status,
        "t_stop": stop,
        "mean_over_Kstar": None if late is None else float(late.mean() / ctx.K_star),
        "std_over_Kstar": None if late is None else float(late.std() / ctx.K_star),
        "energy_window_s": [t_on, stop],
        "energy_vs_fixed_Kstar_percent": _relative(esc, fixed_star, t_on, stop),
        "energy_vs_fixed_start_percent": _relative(esc, fixed_start, t_on, stop),
        "objective_psd_at_wd": psd_at(fixed_star.t, fixed_star.J, omega_d),
    }


def _mean(values) -> float | None:
    """The mean of the values that are not None (None if there are none)."""
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def _relative(energy: float, reference, start: float, stop: float) -> float | None:
    """``energy`` against ``reference``'s over ``[start, stop]``, in percent (None: empty)."""
    if not stop > start:
        return None
    return 100 * (energy / reference.energy(start, stop) - 1)


def _objective_entry(ctx: Context, o: str, settings, prediction, rows, late) -> dict:
    """The statistics of one objective at one intensity, pooled over the seeds."""
    pooled = np.concatenate(late) / ctx.K_star if late else np.array([])
    psd = float(np.mean([r["objective_psd_at_wd"] for r in rows]))
    return {
        "label": _label(o),
        "description": OBJECTIVES[o].description,
        "psi_deg": settings.psi_deg,
        "runs": rows,
        "finished": len(late),
        "mean_over_Kstar": float(pooled.mean()) if pooled.size else None,
        "spread_over_Kstar": float(pooled.std()) if pooled.size else None,
        "seed_means_over_Kstar": [r["mean_over_Kstar"] for r in rows],
        "energy_vs_fixed_Kstar_percent": _mean(r["energy_vs_fixed_Kstar_percent"] for r in rows),
        "energy_vs_fixed_start_percent": _mean(r["energy_vs_fixed_start_percent"] for r in rows),
        "predicted_K_inf_over_Kstar": finite_or_none(prediction.reached),
        "predicted_time_constant_s": finite_or_none(prediction.time_constant),
        "objective_psd_at_wd": psd,
        "predicted_spread_over_Kstar": finite_or_none(gain_spread(prediction, psd) / ctx.K_star),
    }


def turbulence(ctx: Context) -> dict:
    """ESC on P_r, P_g and P_r_hat in IEC Kaimal turbulence of 5, 10 and 15 %, three seeds."""
    tuned = {
        o: s.replace(K_tilde0_over_Kstar=START)
        for o, s in deployed(ctx).items()
        if o in TURBULENCE_OBJECTIVES
    }
    predictions = {
        o: predict_convergence(ctx.model, s, K_star=ctx.K_star) for o, s in tuned.items()
    }
    for prediction in predictions.values():
        ctx.rests_on_prediction(prediction)
    horizon, t_on = tuned["Pr"].horizon, tuned["Pr"].t_on
    cases, shown = {}, {}
    for intensity in INTENSITIES:
        rows = {o: [] for o in tuned}
        late = {o: [] for o in tuned}
        rotor_sigma = []
        scan = {}
        for seed in SEEDS:
            name = f"turbulence_ti{intensity:g}_seed{seed}"
            wind = {o: _turbulent(s, intensity, seed) for o, s in tuned.items()}
            fixed_start = ctx.run(f"{name}_fixedK0", wind["Pr"].replace(t_on=horizon))
            _, V = wind["Pr"].wind.series(
                ctx.op.V, horizon, ctx.turbine.radius, ctx.turbine.hub_height
            )
            rotor_sigma.append(float(V.std()))
            for o, s in wind.items():
                fixed_star = ctx.run(
                    f"{name}_fixedKstar_{o}", s.replace(K_tilde0_over_Kstar=1.0, t_on=horizon)
                )
                run = ctx.run(f"{name}_{o}", s)
                if seed == SEEDS[0]:
                    shown.setdefault(intensity, []).append(run)
                rows[o].append(_seed_row(ctx, run, fixed_star, fixed_start, t_on, s.omega_d))
                if _second_half(run) is not None:
                    late[o].append(_second_half(run))
            if seed == SEEDS[0]:
                for ratio in FIXED_SCAN:
                    fixed = ctx.run(
                        f"{name}_fixed{ratio:g}",
                        wind["Pr"].replace(K_tilde0_over_Kstar=ratio, t_on=horizon),
                    )
                    scan[f"{ratio:g}"] = fixed.energy(t_on, horizon)
        best = max(scan, key=scan.get)
        cases[f"{intensity:g}"] = {
            "intensity": intensity,
            "rotor_effective_sigma_m_s": float(np.mean(rotor_sigma)),
            "fixed_gain_energy_vs_Kstar_percent": {
                k: 100 * (v / scan["1"] - 1) for k, v in scan.items()
            },
            "best_fixed_over_Kstar": float(best),
            "objectives": {
                o: _objective_entry(ctx, o, tuned[o], predictions[o], rows[o], late[o])
                for o in tuned
            },
        }
    return {
        "V": ctx.op.V,
        "seeds": list(SEEDS),
        "horizon": horizon,
        "t_on": t_on,
        "K_tilde0_over_Kstar": START,
        "tuning": {
            o: {"psi_deg": s.psi_deg, "amplitude": s.amplitude, "kappa": s.kappa}
            for o, s in tuned.items()
        },
        "intensities": cases,
        "figures": _turbulence_figures(ctx, shown, cases),
    }


def _turbulence_figures(ctx: Context, shown: Mapping, cases: Mapping) -> list[str]:
    figure, axes = plt.subplots(
        len(INTENSITIES),
        1,
        figsize=(9, 2.6 * len(INTENSITIES) + 0.8),
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    for ax, intensity in zip(np.atleast_1d(axes), INTENSITIES, strict=True):
        runs = shown[intensity]
        labels = [
            _label(r.settings.objective) + ("" if r.status == "ok" else run_status_note(r))
            for r in runs
        ]
        t = np.array([0.0, runs[0].settings.horizon])
        plot_tracking(
            runs,
            t,
            np.full(2, ctx.K_star),
            ctx.K_star,
            ax=ax,
            labels=labels,
            reference=r"$K^*$",
            ylabel=r"$\tilde K / K^*$",
        )
        ax.legend(fontsize="small", loc="upper left", ncol=2)
        ax.set_title(f"TI {100 * intensity:g} %, seed {SEEDS[0]}", fontsize="medium")
        ax.set_xlabel("")
    np.atleast_1d(axes)[-1].set_xlabel("time (s)")
    figure.suptitle(
        f"ESC in IEC Kaimal turbulence, {ctx.turbine.name}, mean $V$ = {ctx.op.V:g} m/s\n"
        r"$\tilde K / K^*$ averaged over a dither period"
    )
    paths = [ctx.save_figure(figure, "turbulence_runs")]
    statistics = {
        _label(o): {
            "objective": o,
            "x": [100 * c["intensity"] for c in cases.values()],
            "mean": [c["objectives"][o]["mean_over_Kstar"] for c in cases.values()],
            "spread": [c["objectives"][o]["spread_over_Kstar"] for c in cases.values()],
            "predicted_mean": [
                c["objectives"][o]["predicted_K_inf_over_Kstar"] for c in cases.values()
            ],
            "predicted_spread": [
                c["objectives"][o]["predicted_spread_over_Kstar"] for c in cases.values()
            ],
            "energy": [c["objectives"][o]["energy_vs_fixed_Kstar_percent"] for c in cases.values()],
        }
        for o in TURBULENCE_OBJECTIVES
    }
    axes, _ = plot_gain_statistics(statistics, xlabel="turbulence intensity (%)", x_format="{:g} %")
    axes[0].figure.suptitle(
        "Gain over the second half of the horizon and energy against a fixed $K^*$; "
        f"{ctx.turbine.name}, mean $V$ = {ctx.op.V:g} m/s"
    )
    paths.append(ctx.save_figure(axes[0].figure, "turbulence_statistics"))
    return paths


def _number(value, spec: str = ".3f", none: str = "-") -> str:
    return none if value is None else format(value, spec)


#: How a run ended, in words (the report's; figures say it with ``run_status_note``).
_STATUS_WORDS = {
    "left_cp_table": "left the Cp table",
    "gain_not_positive": "K_tilde reached 0",
    "integrator_failed": "integrator failed",
}


def _status(status: str) -> str:
    return _STATUS_WORDS.get(status, status)


def _turbulence_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["turbulence"]
    lines = [
        f"The ESC as deployed at {s['V']:g} m/s (P_r at psi = {s['tuning']['Pr']['psi_deg']:.1f} "
        f"deg, P_g at its best psi = {s['tuning']['Pg']['psi_deg']:.2f} deg, P_r_hat at "
        f"{s['tuning']['Prhat']['psi_deg']:g} deg; Ad = {s['tuning']['Pr']['amplitude']:.3g} "
        f"N m s^2, kappa = {s['tuning']['Pr']['kappa']:.3g}), from K_tilde(0) = "
        f"{s['K_tilde0_over_Kstar']:g} K*, in rotor-effective IEC Kaimal turbulence of mean "
        f"{s['V']:g} m/s (seeds {', '.join(map(str, s['seeds']))}), horizon "
        f"{s['horizon']:g} s. Gain statistics over the second half of the horizon, pooled over "
        "the seeds that reached it; energy from switch-on to the run's end against fixed-gain "
        "runs in the same wind. The predicted spread is the stochastic averaging's "
        "kappa |HPF| sqrt(tau S_J(wd) / 4), with S_J measured on the fixed-K* run's objective.",
        "",
        "| TI | rotor sigma (m/s) | objective | reached horizon | mean K_tilde/K* | spread "
        "(std)/K* | predicted K_inf/K* | predicted spread/K* | energy vs fixed K* (%) | "
        "energy vs fixed K_tilde(0) (%) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    failures, losses = [], []
    for case in s["intensities"].values():
        for o, e in case["objectives"].items():
            lines.append(
                f"| {100 * case['intensity']:g} % | "
                f"{case['rotor_effective_sigma_m_s']:.3f} | {o} | "
                f"{e['finished']}/{len(e['runs'])} | {_number(e['mean_over_Kstar'])} | "
                f"{_number(e['spread_over_Kstar'])} | "
                f"{_number(e['predicted_K_inf_over_Kstar'], none='runaway')} | "
                f"{_number(e['predicted_spread_over_Kstar'])} | "
                f"{_number(e['energy_vs_fixed_Kstar_percent'], '+.3f')} | "
                f"{_number(e['energy_vs_fixed_start_percent'], '+.3f')} |"
            )
            stopped = [r for r in e["runs"] if r["status"] != "ok"]
            if stopped:
                failures.append(
                    f"{o} at TI {100 * case['intensity']:g} % ({len(stopped)} of "
                    f"{len(e['runs'])} seeds: "
                    + ", ".join(f"{_status(r['status'])} at {r['t_stop']:.0f} s" for r in stopped)
                    + ")"
                )
            if (e["energy_vs_fixed_Kstar_percent"] or 0.0) < 0:
                losses.append(
                    f"{o} at {100 * case['intensity']:g} % "
                    f"({e['energy_vs_fixed_Kstar_percent']:+.2f} %)"
                )
    lines += [""]
    lines.append(
        "*Runs that did not reach the horizon:* "
        + ("; ".join(failures) if failures else "none")
        + ". A run stops when the tip-speed ratio leaves the Cp table: the gain wandered so "
        "far that the rotor left the modelled operating range."
    )
    lines.append("")
    scans = "; ".join(
        f"TI {100 * c['intensity']:g} %: "
        + ", ".join(
            f"{k} K* {'(the reference)' if k == '1' else f'{v:+.3f} %'}"
            for k, v in c["fixed_gain_energy_vs_Kstar_percent"].items()
        )
        for c in s["intensities"].values()
    )
    lines.append(
        "*Energy:* against a fixed K* in the same wind, the ESC loses in "
        + (", ".join(losses) if losses else "no case")
        + f". Fixed gains in the same turbulence (seed {s['seeds'][0]}), energy against "
        f"fixed K*: {scans}; the best of them is "
        + ", ".join(
            f"{c['best_fixed_over_Kstar']:g} K* at {100 * c['intensity']:g} %"
            for c in s["intensities"].values()
        )
        + ": where it is K*, turbulence does not move the optimum the ESC should find, and "
        "all the ESC can win is what it gains over a mistuned fixed gain (the last column: "
        "the fixed K_tilde(0))."
    )
    ratios = [
        e["spread_over_Kstar"] / e["predicted_spread_over_Kstar"]
        for c in s["intensities"].values()
        for e in c["objectives"].values()
        if e["spread_over_Kstar"] is not None and e["predicted_spread_over_Kstar"]
    ]
    drift = [
        (o, 100 * c["intensity"], e["mean_over_Kstar"])
        for c in s["intensities"].values()
        for o, e in c["objectives"].items()
        if e["mean_over_Kstar"] is not None
    ]
    highest = max(drift, key=lambda d: d[2]) if drift else None
    lines += [
        "",
        "*Measured against predicted:* the simulated spread is "
        + (
            f"{min(ratios):.2f} to {max(ratios):.2f} times the predicted one over the "
            f"{len(ratios)} cases with runs reaching the horizon"
            if ratios
            else "not measured (no run reached the horizon)"
        )
        + ". The averaged equilibrium stays at K* in every case, while the pooled mean of the "
        "wandering gain rises with the intensity"
        + (f" (up to {highest[2]:.3f} K* for {highest[0]} at {highest[1]:g} %)" if highest else "")
        + ".",
    ]
    lines += [
        "",
        "*What the averaged analysis explains:* the turbulence puts power into the objective "
        "at the dither frequency; demodulated, it is a noise of PSD S_J(wd) / 2 in the "
        "gradient, and the integrator turns it into an Ornstein-Uhlenbeck wander of the gain "
        "with the averaged time constant tau: the predicted spread grows with the intensity "
        "as sigma_V, and scales as sqrt(kappa) at a given Ad (tau ~ 1 / kappa), as 1 / Ad at a "
        "given convergence time. Where the measured spread is far beyond the prediction, "
        "or runs leave the table, the wander has left the linear region of the gradient "
        "around K*: the averaged (linear) analysis no longer describes it, and it does not "
        "predict the mean of the wandering gain or the runs that run away.",
        "",
        *(f"![]({p.rsplit('/', 1)[-1]})" for p in s["figures"]),
    ]
    return lines


# --- td_tradeoff ---------------------------------------------------------------------------

#: Filtered-derivative time constants of the study (s), log-spaced.
TD_VALUES = tuple(float(f"{v:.4g}") for v in np.geomspace(0.002, 1.0, 9))

#: The controller's sample period (s): 100 Hz, a common turbine controller rate.
SAMPLE_PERIOD = 0.01

#: Noise levels: white (independent per sample) rotor-speed and power noise. A speed from
#: counting encoder pulses over one sample is quantized; 1024 pulses per revolution of a
#: generator at 97:1 sampled at 100 Hz quantize the rotor speed in steps of 2 pi / (1024 *
#: 0.01 s) / 97 = 6.3e-3 rad/s, a uniform error of std 1.8e-3 rad/s ("low"); "high" is a
#: sensor five times worse. Power noise 0.5 % and 1 % of a 5-MW rating.
NOISE_LEVELS: dict[str, dict[str, float]] = {
    "none": {},
    "low": {"w_std": 2e-3, "P_g_std": 2.5e4},
    "high": {"w_std": 1e-2, "P_g_std": 5e4},
}

#: Seeds of the noisy runs.
TD_SEEDS = (0, 1)

#: Horizon of the trade-off runs (s): from K*, five time constants of the averaged loop.
TD_HORIZON = 30_000.0


def td_tradeoff(ctx: Context) -> dict:
    """P_r_hat, sampled at 100 Hz with white sensor noise: bias and spread of K against Td."""
    base = deployed(ctx)["Prhat"].replace(
        method="fast", horizon=TD_HORIZON, K_tilde0_over_Kstar=1.0
    )
    wd = base.omega_d
    predicted = []
    for Td in TD_VALUES:
        # The backward-Euler estimator at Ts lags as a continuous one of Td + Ts / 2.
        effective = base.replace(Td=Td + SAMPLE_PERIOD / 2)
        p = predict_convergence(ctx.model, effective, K_star=ctx.K_star)
        ctx.rests_on_prediction(p)
        predicted.append(
            {
                "Td": Td,
                "bias": finite_or_none(p.reached - 1),
                "time_constant_s": finite_or_none(p.time_constant),
            }
        )
    small = predicted[0]
    coefficient = small["bias"] / ((small["Td"] + SAMPLE_PERIOD / 2) * wd**2)
    levels = {}
    for name, level in NOISE_LEVELS.items():
        rows = []
        for Td, p in zip(TD_VALUES, predicted, strict=True):
            late, statuses = [], []
            # From the averaged equilibrium, so the window holds the scatter, not the approach.
            start = base.replace(Td=Td, K_tilde0_over_Kstar=1 + (p["bias"] or 0.0))
            for seed in TD_SEEDS if level else TD_SEEDS[:1]:
                sensors = {"model": "white", "sample_period": SAMPLE_PERIOD, "seed": seed, **level}
                run = ctx.run(
                    f"td_tradeoff_{name}_Td{Td:g}_seed{seed}", start.replace(sensors=sensors)
                )
                statuses.append(run.status)
                if _second_half(run) is not None:
                    late.append(_second_half(run) / ctx.K_star)
            pooled = np.concatenate(late) if late else np.array([])
            bias = float(pooled.mean() - 1) if pooled.size else None
            spread = float(pooled.std()) if pooled.size else None
            rows.append(
                {
                    "Td": Td,
                    "statuses": statuses,
                    "bias": bias,
                    "spread": spread,
                    "total": None if bias is None else math.hypot(bias, spread),
                }
            )
        finished = [r for r in rows if r["total"] is not None]
        best = min(finished, key=lambda r: r["total"]) if finished else None
        levels[name] = {
            "noise": {"model": "white", **level},
            "rows": rows,
            "best_Td": None if best is None else best["Td"],
            "best_total": None if best is None else best["total"],
        }
    axes, _ = plot_td_tradeoff(
        TD_VALUES,
        {name: level["rows"] for name, level in levels.items()},
        [p["bias"] for p in predicted],
        {name: level["best_Td"] for name, level in levels.items()},
    )
    axes[0].figure.suptitle(
        f"$\\hat P_r$ sampled at {1 / SAMPLE_PERIOD:g} Hz with white sensor noise; "
        f"{ctx.label()}, $\\omega_d$ = {wd:g} rad/s"
    )
    return {
        "V": ctx.op.V,
        "omega_d": wd,
        "psi_deg": base.psi_deg,
        "sample_period": SAMPLE_PERIOD,
        "horizon": TD_HORIZON,
        "seeds": list(TD_SEEDS),
        "predicted": predicted,
        "predicted_bias_coefficient": coefficient,
        "levels": levels,
        "figure": ctx.save_figure(axes[0].figure, "td_tradeoff"),
    }


def _td_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["td_tradeoff"]
    names = list(s["levels"])
    lines = [
        f"P_r_hat at psi = {s['psi_deg']:g} deg, wd = {s['omega_d']:g} rad/s, V = {s['V']:g} "
        f"m/s, sampled at {1 / s['sample_period']:g} Hz (backward-Euler filtered derivative, "
        "Tustin filters, held gain), each run from the averaged equilibrium of its Td (so the "
        "window holds the scatter, not the approach); white noise per sample on the "
        "rotor speed and the generator power: "
        + "; ".join(
            f"{n}: "
            + (
                ", ".join(
                    f"{k} = {v:g} {'rad/s' if k == 'w_std' else 'W'}"
                    for k, v in s["levels"][n]["noise"].items()
                    if k != "model"
                )
                or "no noise"
            )
            for n in names
        )
        + f". Bias = mean K_tilde/K* - 1 and spread = std/K* over the second half of "
        f"{s['horizon']:g} s, pooled over seeds {', '.join(map(str, s['seeds']))} (one "
        "run without noise); total = sqrt(bias^2 + spread^2). Predicted: the averaged "
        "equilibrium without noise at Td + Ts/2, which is "
        f"{s['predicted_bias_coefficient']:.1f} Td wd^2 at small Td.",
        "",
        "| Td (s) | predicted bias | "
        + " | ".join(f"bias ({n}) | spread ({n}) | total ({n})" for n in names)
        + " |",
        "|---|---|" + "---|---|---|" * len(names),
    ]
    for i, p in enumerate(s["predicted"]):
        cells = []
        for n in names:
            r = s["levels"][n]["rows"][i]
            cells += [
                _number(r["bias"], "+.4f", "stopped"),
                _number(r["spread"], ".2e", "-"),
                _number(r["total"], ".4f", "-"),
            ]
        lines.append(f"| {p['Td']:g} | {_number(p['bias'], '+.4f')} | {' | '.join(cells)} |")
    quiet = s["levels"].get("none")
    gaps = (
        [
            abs(r["bias"] - p["bias"])
            for r, p in zip(quiet["rows"], s["predicted"], strict=True)
            if r["bias"] is not None and p["bias"] is not None
        ]
        if quiet
        else []
    )
    edges = (s["predicted"][0]["Td"], s["predicted"][-1]["Td"])

    def best(n: str) -> str:
        level = s["levels"][n]
        text = (
            f"{n}: Td = {_number(level['best_Td'], 'g')} s (total "
            f"{_number(level['best_total'], '.4f')} K*)"
        )
        if level["best_Td"] in edges:
            text += ", at the edge of the grid: the best Td lies at or beyond it"
        return text

    lines += [
        "",
        "*Best Td* (smallest total error on this grid): " + "; ".join(map(best, names)) + ".",
        "",
        "*What the averaged analysis explains:* the bias. Without noise the sampled runs sit "
        + (
            f"within {max(gaps):.4f} K* of the averaged equilibrium at Td + Ts/2 "
            if gaps
            else "near the averaged equilibrium at Td + Ts/2 "
        )
        + "(the rest: the hold's half-sample delay, which the continuous averaged loop "
        "lacks): the filtered derivative's lag turns P_r_hat's phase at the dither and moves "
        f"the equilibrium by about {s['predicted_bias_coefficient']:.1f} Td wd^2, and noise "
        "hardly moves the mean. *What it does not:* the spread. "
        "Noise of the rotor speed reaches the objective through the derivative, amplified by "
        "I w / (Td + Ts); the averaged loop sees only its spectrum at the dither frequency, "
        "where the derivative is small, and the product of the speed noise with its own "
        "derivative (I n_w a_hat_n, broadband) is a nonlinear term it leaves out. Both shrink "
        "as Td grows, while the bias grows with it: hence a best Td that rises with the noise.",
        "",
        f"![]({s['figure'].rsplit('/', 1)[-1]})",
    ]
    return lines


# --- log_power -----------------------------------------------------------------------------

#: Wind speeds of the log-power study (m/s).
LOG_SPEEDS = (5.0, 7.0, 9.0)

#: Objectives of the log-power study.
LOG_OBJECTIVES = ("Pr", "Prhat")

#: The log objective's gain makes both converge equally fast at this speed (m/s).
REFERENCE_SPEED = 7.0

#: Horizon (s): the plain objective at 5 m/s takes about ten hours.
LOG_HORIZON = 150_000.0

#: "Within 2 % of K*".
WITHIN = 0.02


def time_within(t: np.ndarray, ratio: np.ndarray, t_on: float) -> float | None:
    """Time after ``t_on`` (s) from which ``ratio`` stays within :data:`WITHIN` of 1 to the
    end; None if it is outside at the end."""
    after = t >= t_on
    outside = np.abs(ratio[after] - 1) > WITHIN
    if not outside.size or outside[-1]:
        return None
    if not outside.any():
        return 0.0
    return float(t[after][np.flatnonzero(outside)[-1] + 1] - t_on)


def _steady_power(ctx: Context, K: float, V: float) -> float:
    pitch = ctx.op.pitch(ctx.turbine)
    w = steady_rotor_speed(ctx.model, K, V, pitch)
    return float(ctx.model.power_outputs(w, K, V, pitch)[1])


def log_power(ctx: Context) -> dict:
    """Plain and log-power ESC at 5, 7 and 9 m/s with the same gains: time to 2 % of K*."""
    tuned = deployed(ctx)
    rows, rotor = [], {}
    for V in LOG_SPEEDS:
        op = OperatingPoint(V=V, pitch_deg=ctx.op.pitch_deg, Td=ctx.op.Td, Kd=ctx.op.Kd)
        lin = linearize(ctx.model, [ctx.K_star], op)[0]
        ctx.rests_on(ctx.K_star, V)
        rotor[f"{V:g}"] = {
            "pole_rad_s": float(lin.A[0, 0]),
            "time_constant_s": float(-1 / lin.A[0, 0]),
            "power_at_Kstar_W": _steady_power(ctx, ctx.K_star, V),
        }
    for o in LOG_OBJECTIVES:
        plain = tuned[o].replace(
            psi_deg=0.0, K_tilde0_over_Kstar=START, horizon=LOG_HORIZON, method="fast"
        )
        scale = _steady_power(ctx, ctx.K_star, REFERENCE_SPEED) / plain.objective_scale
        logged = plain.replace(log_power=True, kappa=plain.kappa * scale)
        for V in LOG_SPEEDS:
            for settings in (plain, logged):
                s = settings.replace(V=V)
                run = ctx.run(f"log_power_{o}{'_log' if s.log_power else ''}_V{V:g}", s)
                t, mean = run.period_mean(run.K_tilde)
                prediction = predict_convergence(ctx.model, s, K_star=ctx.K_star)
                ctx.rests_on_prediction(prediction)
                rows.append(
                    {
                        "objective": o,
                        "log_power": s.log_power,
                        "V": V,
                        "kappa": s.kappa,
                        "status": run.status,
                        "flags": list(run.flags),
                        "simulated_s": time_within(t, mean / ctx.K_star, s.t_on),
                        "predicted_s": time_within(
                            prediction.t, prediction.K_tilde_over_Kstar, s.t_on
                        ),
                        "time_constant_s": finite_or_none(prediction.time_constant),
                        "K_final_over_Kstar": run.K_final_over_Kstar,
                    }
                )
    series = {}
    for o in LOG_OBJECTIVES:
        for logged in (False, True):
            chosen = [r for r in rows if r["objective"] == o and r["log_power"] == logged]
            series[_label(o, logged)] = {
                "objective": o,
                "log_power": logged,
                "V": [r["V"] for r in chosen],
                "simulated": [r["simulated_s"] for r in chosen],
                "predicted": [r["predicted_s"] for r in chosen],
            }
    ax, _ = plot_convergence_times(series)
    ax.set_title(
        f"Time to within {100 * WITHIN:g} % of $K^*$ from {START:g} $K^*$, the same gains at "
        f"every $V$\n{ctx.turbine.name}, $\\omega_d$ = {tuned['Pr'].omega_d:g} rad/s, "
        f"$\\psi = 0^\\circ$"
    )
    ax.figure.tight_layout()
    return {
        "reference_speed": REFERENCE_SPEED,
        "horizon": LOG_HORIZON,
        "amplitude": tuned["Pr"].amplitude,
        "omega_d": tuned["Pr"].omega_d,
        "rows": rows,
        "rotor": rotor,
        "figure": ctx.save_figure(ax.figure, "log_power"),
    }


def _seconds(value: float | None) -> str:
    return "not within" if value is None else f"{value:.0f}"


def _log_report(studies: Mapping[str, dict], meta: Mapping) -> list[str]:
    s = studies["log_power"]
    lines = [
        f"From K_tilde(0) = {START:g} K* at psi = 0 deg, with the same Ad = "
        f"{s['amplitude']:.3g} N m s^2 and the same kappa at every wind speed; the log "
        f"objective's kappa is the plain one times the steady power at K* at "
        f"{s['reference_speed']:g} m/s (in objective units), so both converge equally fast "
        f"there. Time from switch-on until the period-averaged K_tilde stays within "
        f"{100 * WITHIN:g} % of K* (horizon {s['horizon']:g} s); predicted from the averaged "
        "trajectory.",
        "",
        "| objective | J | V (m/s) | simulated (s) | predicted (s) | averaged time constant "
        "at K* (s) | rotor time constant at K* (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in s["rows"]:
        rotor_tau = s["rotor"][f"{r['V']:g}"]["time_constant_s"]
        lines.append(
            f"| {r['objective']} | {'log P' if r['log_power'] else 'P'} | {r['V']:g} | "
            f"{_seconds(r['simulated_s'])} | {_seconds(r['predicted_s'])} | "
            f"{_number(r['time_constant_s'], '.0f')} | "
            f"{rotor_tau:.1f} |"
        )
    verdicts, factors = [], {}
    for o in LOG_OBJECTIVES:
        for logged in (False, True):
            taus = [
                r["time_constant_s"]
                for r in s["rows"]
                if r["objective"] == o and r["log_power"] == logged
            ]
            if None in taus:
                continue
            factors[(o, logged)] = max(taus) / min(taus)
            verdicts.append(
                f"{o} with {'log P' if logged else 'P'}: the averaged time constant varies "
                f"by a factor {max(taus) / min(taus):.2f} from "
                f"{min(LOG_SPEEDS):g} to {max(LOG_SPEEDS):g} m/s"
            )
    rotor = [s["rotor"][f"{V:g}"]["time_constant_s"] for V in LOG_SPEEDS]
    # P_r(s) = N / (I s + ...) is first order with the rotor's time constant tau_r: at psi = 0
    # the averaged gradient carries Re{1 / (1 + j wd tau_r)} = 1 / (1 + (wd tau_r)^2).
    dynamic = [1 / (1 + (s["omega_d"] * tau) ** 2) for tau in rotor]
    gaps = [
        abs(r["predicted_s"] / r["simulated_s"] - 1)
        for r in s["rows"]
        if r["predicted_s"] and r["simulated_s"]
    ]
    lines += [
        "",
        "*Rate against V:* "
        + "; ".join(verdicts)
        + ". "
        + " ".join(
            f"For {o}, the log objective "
            + (
                "makes the rate independent of V to within 10 %"
                if factors[(o, True)] <= 1.1
                else f"does not make the rate independent of V: it cuts the variation from "
                f"{factors[(o, False)]:.2f}x to {factors[(o, True)]:.2f}x"
            )
            + "."
            for o in LOG_OBJECTIVES
            if (o, True) in factors and (o, False) in factors
        ),
        "",
        "*Why:* the plain objective's gradient dP/dK scales with the wind power (V^3 at a "
        "given K/K*, since K* does not depend on V), so its rate does too; the log "
        "objective's gradient (dP/dK) / P removes that factor, and what remains is the "
        "rotor's dynamics at the dither frequency: the rotor's own time constant "
        f"({', '.join(f'{t:.1f} s' for t in rotor)} at {', '.join(f'{V:g}' for V in LOG_SPEEDS)} "
        "m/s) falls as 1/V, and the dither at wd sees the rotor through its pole: P_r's "
        "averaged gradient at psi = 0 carries the factor 1 / (1 + (wd tau_r)^2) = "
        + ", ".join(f"{d:.3f}" for d in dynamic)
        + f", a ratio {dynamic[-1] / dynamic[0]:.2f} between {max(LOG_SPEEDS):g} and "
        f"{min(LOG_SPEEDS):g} m/s: what is left of the log rate's dependence on V. The "
        "averaged analysis explains both: its predicted times are within "
        + (f"{100 * max(gaps):.1f} %" if gaps else "-")
        + " of the simulated ones (the rest: the dither ripple of K_tilde and the averaging's "
        "own error far from K*).",
        "",
        f"![]({s['figure'].rsplit('/', 1)[-1]})",
    ]
    return lines


STUDIES = [
    Study(
        "turbulence",
        "Turbulent wind: where the ESC goes, how far it scatters, what energy it captures",
        turbulence,
        report=_turbulence_report,
        group="beyond",
    ),
    Study(
        "td_tradeoff",
        "Noisy sampled sensors: the filtered derivative's Td against bias and scatter",
        td_tradeoff,
        report=_td_report,
        full=True,
        group="beyond",
    ),
    Study(
        "log_power",
        "Log-power ESC: does the convergence rate stop depending on V",
        log_power,
        report=_log_report,
        group="beyond",
    ),
]
