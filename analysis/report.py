"""``REPORT.md``: each claim of the paper beside what our runs and predictions show.

Every number and every verdict in the report is read from ``summary.json``; the text only
states the paper's claims and the comparisons that decide them.
"""

from __future__ import annotations

from turbine_sym.io import atomic_write_text

from .context import Context

NAN = float("nan")


def _runs(summary: dict, study: str) -> list[dict]:
    return [e for e in summary.get("esc", []) if e["study"] == study]


def _validation(summary: dict, study: str, objective: str, psi: float) -> dict:
    for v in summary.get("validation", []):
        if (v["study"], v["objective"], v["psi_deg"]) == (study, objective, psi):
            return v
    return {}


def _run_table(summary: dict, study: str) -> list[str]:
    lines = [
        "| objective | wd (rad/s) | psi (deg) | K_final/K* (simulated) | K_inf/K* (predicted) "
        "| time constant (s) | settled | status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in _runs(summary, study):
        v = _validation(summary, study, e["objective"], e["psi_deg"])
        pred = v.get("predicted_K_inf_over_Kstar")
        tau = v.get("time_constant_s", NAN)
        lines.append(
            f"| {e['objective']} | {e['omega_d']:g} | {e['psi_deg']:g} | "
            f"{e['K_final_over_Kstar']:.4f} | {'runaway' if pred is None else f'{pred:.4f}'} | "
            f"{tau:.0f} | {'yes' if v.get('settled') else 'no'} | {e['status']} |"
        )
    return lines


def _k(summary: dict, study: str, objective: str, psi: float) -> float:
    for e in _runs(summary, study):
        if e["objective"] == objective and e["psi_deg"] == psi:
            return e["K_final_over_Kstar"]
    return NAN


def _tau(summary: dict, study: str, objective: str, psi: float) -> float:
    return _validation(summary, study, objective, psi).get("time_constant_s", NAN)


def _verdict(holds: bool) -> str:
    return "reproduced" if holds else "NOT reproduced"


def write_report(ctx: Context) -> dict:
    """Write REPORT.md from summary.json: the paper's claims beside our numbers."""
    s = ctx.summary
    opt = s.get("optimum", {})
    phase = s.get("phase_compensation_deg", {})
    best = s.get("psi_best_deg", {})
    band = s.get("psi_within_1pct_deg", {})
    pg_psi = (-28.0, -23.0, -18.0)
    pg_fast = [_k(s, "esc_phase_fast", "Pg", p) for p in pg_psi]
    pg_slow = [_k(s, "esc_phase_slow", "Pg", p) for p in pg_psi]
    spread_fast, spread_slow = pg_fast[2] - pg_fast[0], pg_slow[2] - pg_slow[0]
    closed_err = max(
        (r["closed_form_max_rel_err"] for r in s.get("linearization", [])), default=NAN
    )
    bias = s.get("prhat_bias_K_inf_over_Kstar_minus_1", {})
    prhat_k = 1 + bias.get("Td=0.01", {}).get("0.1", NAN)
    crossing = s.get("zero_crossing_K_over_Kstar", NAN)
    pg_problem = _k(s, "esc_problem", "Pg", 0.0)
    best_slow = best.get("Pg", {}).get("0.01", NAN)
    slow_offset = min(abs(p - best_slow) for p in pg_psi)
    below_slow = sum(k < 0.99 for k in pg_slow)
    rows = s.get("linearization", [])
    complex_below = sum(
        all(abs(z[1]) > 0 for z in r["zeros_Prhat"]) for r in rows if r["K_over_Kstar"] < 1
    )
    real_above = sum(
        all(z[1] == 0 for z in r["zeros_Prhat"]) for r in rows if r["K_over_Kstar"] > 1
    )

    problem_ok = abs(_k(s, "esc_problem", "Pr", 0.0) - 1) < 0.01 and pg_problem > 1.01
    fast_ok = (
        all(abs(_k(s, "esc_phase_fast", "Pr", p) - 1) < 0.01 for p in (-23.0, 30.0))
        and min(pg_fast, key=lambda k: abs(k - 1)) == pg_fast[1]
        and spread_fast > 0.05
    )
    solution_ok = all(abs(_k(s, "esc_solution", "Prhat", p) - 1) < 0.01 for p in (-30.0, 0.0, 30.0))

    out = [
        "# Reproduction report",
        "",
        f"Turbine: {s.get('turbine', {}).get('name', '?')}, V = 8 m/s, fine pitch 0 deg. "
        f"K* = {opt.get('K_star', NAN):.6e} N m s^2 (lambda* = {opt.get('lambda_star', NAN):.5f}, "
        f"Cp* = {opt.get('cp_star', NAN):.5f}); the steady-state power NLP gives "
        f"{opt.get('K_star_nlp', NAN):.6e} (relative difference "
        f"{opt.get('K_star_relative_difference', NAN):.1e}).",
        "",
        "Every ESC run: Ad = 1e5 N m s^2, kappa = 4e4, K_tilde(0) = 0.7 K*, switch-on at 1000 s, "
        "horizon 40,000 s, objective in MW, high-pass wd/5, low-pass 2 wd. 'Predicted' is the "
        "averaged (phasor) equilibrium reached from K_tilde(0) (`turbine_sym.averaging`); a run "
        "counts as settled when the 39,000 s after switch-on exceed five time constants.",
        "",
        "## Problem illustration (paper Fig. 3)",
        "",
        "*Claim:* with psi = 0 and wd = 0.1 rad/s, ESC on P_r converges to K*, ESC on P_g "
        "converges but surpasses the optimum.",
        "",
        *_run_table(s, "esc_problem"),
        "",
        f"*Ours:* {_verdict(problem_ok)}. P_r reaches {_k(s, 'esc_problem', 'Pr', 0.0):.4f} K*, "
        f"P_g settles at {pg_problem:.4f} K*. ![](esc_problem.png)",
        "",
        "## Phase compensation at wd = 0.1 rad/s (paper Fig. 4a)",
        "",
        "*Claims:* psi = -23 deg compensates the phase loss of plant and high-pass for P_r; an "
        "arbitrary psi only changes the convergence rate of P_r; for P_g a unique phase "
        "converges to K* and small perturbations of it bias the result.",
        "",
        *_run_table(s, "esc_phase_fast"),
        "",
        f"*Ours:* {_verdict(fast_ok)}. The phase of HPF(j wd) P_r(j wd) just below K* is "
        f"{phase.get('Pr', {}).get('0.1', NAN):.2f} deg (paper: -23). P_r at psi = 30 deg ends "
        f"at {_k(s, 'esc_phase_fast', 'Pr', 30.0):.4f} K* with a time constant of "
        f"{_tau(s, 'esc_phase_fast', 'Pr', 30.0):.0f} s, against "
        f"{_tau(s, 'esc_phase_fast', 'Pr', -23.0):.0f} s at -23 deg. For P_g the equilibrium "
        f"moves by about {100 * spread_fast / 10:.1f}% of K* per degree of psi; the psi that "
        f"puts it exactly at K* is {best.get('Pg', {}).get('0.1', NAN):.3f} deg and it stays "
        f"within 1% of K* only for psi in {band.get('Pg', {}).get('0.1')} deg. "
        "![](esc_phase_fast.png)",
        "",
        "## Lower dither frequency, wd = 0.01 rad/s (paper Fig. 4b)",
        "",
        "*Claim:* lowering the dither frequency reduces the sensitivity of the P_g result to psi.",
        "",
        *_run_table(s, "esc_phase_slow"),
        "",
        f"*Ours:* {_verdict(spread_slow < spread_fast)} as a sensitivity: the spread of P_g's "
        f"K_final over psi = -28 ... -18 deg falls from {spread_fast:.3f} K* at wd = 0.1 to "
        f"{spread_slow:.3f} K* at wd = 0.01. With these psi values {below_slow} of the three "
        f"P_g runs settle more than 1% below K*: at wd = 0.01 the best psi for P_g is "
        f"{best_slow:.2f} deg (1% band {band.get('Pg', {}).get('0.01')} deg), "
        f"{slow_offset:.1f} deg from the nearest psi the study uses. The paper does not state "
        "its K_final values, so this is what to compare. ![](esc_phase_slow.png)",
        "",
        "## Dynamic analysis (paper Figs. 5-7)",
        "",
        "*Claim:* the zero of P_g(s) crosses the imaginary axis at K*; P_r_hat(s) has an "
        "anti-resonance (complex zero pair) below K*.",
        "",
        f"*Ours:* {_verdict(abs(crossing - 1) < 1e-9)}: the zero crosses at "
        f"K = {crossing:.15f} K*. P_r_hat(s) has complex zeros at {complex_below} of the "
        f"{sum(r['K_over_Kstar'] < 1 for r in rows)} gains below K* and real zeros at "
        f"{real_above} of the {sum(r['K_over_Kstar'] > 1 for r in rows)} above. Jacobian "
        f"linearizations match the paper's closed forms to {closed_err:.1e} (largest relative "
        "difference). ![](bode_pr_pg.png) ![](zero_map_pg.png) ![](bode_prhat.png)",
        "",
        "## Proposed solution (paper Fig. 8)",
        "",
        "*Claim:* with P_r_hat (Td = 0.01 s), ESC at wd = 0.1 rad/s converges to K* for psi in "
        "{-30, 0, 30} deg; psi only changes the rate.",
        "",
        *_run_table(s, "esc_solution"),
        "",
        f"*Ours:* {_verdict(solution_ok)} within 1% of K*. The averaged analysis predicts that "
        f"the filtered derivative shifts the equilibrium to {prhat_k:.4f} K* for every psi "
        f"(bias K_inf/K* - 1 by Td and wd: {bias}). ![](esc_solution.png)",
        "",
        "## Convergence maps",
        "",
        "K_inf/K* over psi and wd for each objective (grey: runaway out of 0.5 ... 3 K*; stars: "
        "the runs above). ![](convergence_maps.png)",
        "",
    ]
    path = atomic_write_text(ctx.out / "REPORT.md", "\n".join(out))
    return {"report": str(path)}
