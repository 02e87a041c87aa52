"""Figures: each function takes result objects (and optionally axes) and returns the artists.

Nothing here computes model quantities; the analysis functions produce the objects drawn here.
Conventions: operating points below K* in blues, K* itself in black, above K* in reds and
dashed (so curves that coincide in magnitude stay visible); symbols in mathtext.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from .control.objectives import OBJECTIVES
from .linear.linearization import BodeData
from .plant.degradation import get_degradation
from .simulation.result import dither_band

__all__ = [
    "degradation_label",
    "gain_label",
    "gain_style",
    "map_legend_handles",
    "objective_color",
    "objective_label",
    "plot_annual_losses",
    "plot_bode",
    "plot_convergence_map",
    "plot_convergence_times",
    "plot_esc_run",
    "plot_gain_statistics",
    "plot_horizon_energy",
    "plot_optimum_drift",
    "plot_td_tradeoff",
    "plot_tracking",
    "plot_zero_map",
    "run_status_note",
]


def objective_label(name: str, log_power: bool = False) -> str:
    """Mathtext label of a registered objective or of a linearization output.

    Parameters
    ----------
    name : str
        An objective's name, or a linearization output (``"P_r"`` is labelled as the
        objective ``"Pr"``).
    log_power : bool
        Label the log of it.

    Returns
    -------
    str
        The registry's label, or ``name`` if the objective has none.
    """
    record = OBJECTIVES.get(name) or OBJECTIVES.get(name.replace("_", ""))
    label = record.label if record is not None and record.label else name
    return rf"$\log$ {label}" if log_power else label


def objective_color(name: str) -> str:
    """Colour of an objective in every figure.

    Parameters
    ----------
    name : str
        A registered objective.

    Returns
    -------
    str
        Its place in the registry in the colour cycle (P_r ``C0``, P_g ``C1``, P_r_hat
        ``C2``, ...); ``C9`` for a name not registered.
    """
    names = list(OBJECTIVES)
    return f"C{names.index(name) % 9}" if name in names else "C9"


def _shade(color, index: int, count: int):
    """``color`` darkened (first of ``count``) to lightened (last), itself when alone."""
    rgb = np.array(to_rgb(color))
    amount = 0.0 if count < 2 else 0.7 * (index / (count - 1) - 0.5)
    target = np.ones(3) if amount > 0 else np.zeros(3)
    return tuple(rgb + abs(amount) * (target - rgb))


#: What a run's status means, for legends.
_STATUS_TEXT = {
    "left_cp_table": "left the $C_p$ table",
    "stalled": "stalled",
    "gain_not_positive": r"$\tilde K$ reached 0",
    "integrator_failed": "integrator failed",
}


def run_status_note(result) -> str:
    """How a run ended, for its legend label.

    Parameters
    ----------
    result : ESCResult
        The run.

    Returns
    -------
    str
        ``" [left the $C_p$ table at 4825 s]"`` for a run that stopped, ``" [not settled]"``
        for one that has not settled at the horizon, else ``""``.
    """
    if result.status != "ok":
        return f" [{_STATUS_TEXT.get(result.status, result.status)} at {result.t_stop:.0f} s]"
    return "" if result.settled else " [not settled]"


def gain_style(ratio: float, ratios: Sequence[float]) -> dict:
    """Line style of the operating point ``K = ratio K*`` among ``ratios``.

    K* is black, gains below it blue and solid, above it red and dashed, darker the farther
    from K*. The nearer a gain is to K*, the wider its line and the lower it is drawn, so
    curves that coincide (the phases of 0.96 and 0.98 K*, say) stay visible as a dark line
    on a light one (dashes scale with the width, so coinciding dashed lines differ too).

    Parameters
    ----------
    ratio : float
        The operating point, K/K* (-); one of ``ratios``.
    ratios : sequence of float
        Every operating point drawn (K/K*).

    Returns
    -------
    dict
        ``color``, ``lw``, ``ls`` and ``zorder`` for matplotlib.
    """
    if abs(ratio - 1) <= 1e-9:
        return {"color": "black", "lw": 3.0, "ls": "-", "zorder": 2.0}
    below = ratio < 1
    side = sorted(
        (r for r in ratios if abs(r - 1) > 1e-9 and (r < 1) == below), key=lambda r: abs(r - 1)
    )
    rank = int(np.argmin([abs(r - ratio) for r in side]))
    far = rank / max(len(side) - 1, 1)  # 0: nearest K*, 1: farthest
    return {
        "color": plt.get_cmap("Blues" if below else "Reds")(0.45 + 0.5 * far),
        "lw": 2.8 - 1.5 * far,
        "ls": "-" if below else "--",
        "zorder": 2.1 + 0.1 * far,
    }


def gain_label(ratio: float) -> str:
    """Legend label of an operating point.

    Parameters
    ----------
    ratio : float
        The gain over K* (-).

    Returns
    -------
    str
        ``"$K = 0.96\\,K^*$"``, the ratio to two decimals.
    """
    return rf"$K = {ratio:.2f}\,K^*$"


def plot_bode(
    data: BodeData,
    axes: Sequence[Axes] | None = None,
    title: str | None = None,
    legend: bool = True,
):
    """Bode plot (magnitude in dB, phase in deg) of one output at several gains.

    A response that is zero at every frequency (``P_r(s)`` at K*) is not drawn as rounding
    noise: the axes say it is identically zero. Points below numerical resolution (NaN in
    ``data``) are left out, and where a curve starts above the lowest frequency the
    magnitude axes say so.

    Parameters
    ----------
    data : BodeData
        From :func:`turbine_sym.linear.linearization.bode_data`.
    axes : (Axes, Axes), optional
        Magnitude and phase axes; a new figure when None.
    title : str, optional
        Title of the magnitude axes (the output's Bode plot by default).
    legend : bool
        Draw the legend below the phase axes (off for one figure legend of several plots:
        the lines returned carry the labels).

    Returns
    -------
    (Axes, Axes), list of Line2D
        The magnitude and phase axes, and the lines drawn.
    """
    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 6.5), layout="constrained")
    mag_ax, phase_ax = axes
    lines = []
    ratios = list(data.K_over_Kstar)
    symbol = objective_label(data.output).strip("$")
    notes = {mag_ax: [], phase_ax: []}
    for ratio, mag, phase, zero in zip(
        data.K_over_Kstar, data.magnitude, data.phase_deg, data.identically_zero, strict=True
    ):
        style = gain_style(ratio, ratios)
        if zero:
            lines.append(Line2D([], [], **style, label=f"{gain_label(ratio)} (not drawn)"))
            notes[mag_ax].append(rf"at $K = {ratio:.2f}\,K^*$, ${symbol}(s) \equiv 0$: not drawn")
            notes[phase_ax].append(rf"at $K = {ratio:.2f}\,K^*$ the phase is undefined")
            continue
        lines += mag_ax.semilogx(data.omega, 20 * np.log10(mag), label=gain_label(ratio), **style)
        phase_ax.semilogx(data.omega, phase, **style)
        resolved = np.flatnonzero(~np.isnan(mag))
        if resolved.size and resolved[0] > 0:
            first = resolved[0]
            mag_ax.annotate(
                "below numerical\nresolution: not drawn",
                xy=(data.omega[first], 20 * np.log10(mag[first])),
                xytext=(-8, 0),
                textcoords="offset points",
                ha="right",
                va="center",
                fontsize="small",
                color=style["color"],
            )
    drawn = ~data.identically_zero
    for ax, values, tolerance in (
        (mag_ax, 20 * np.log10(data.magnitude[drawn]), 0.3),
        (phase_ax, data.phase_deg[drawn], 0.5),
    ):
        pairs = _coinciding(data.K_over_Kstar[drawn], values, tolerance)
        if pairs:
            notes[ax].append("coincide: " + "; ".join(pairs))
    for ax, texts in notes.items():
        if texts:
            ax.text(
                0.02,
                0.04,
                "\n".join(texts),
                transform=ax.transAxes,
                fontsize="small",
                bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9},
                zorder=5,
            )
    mag_ax.set_ylabel("magnitude (dB re 1 W per N m s$^2$)")
    phase_ax.set_ylabel("phase (deg)")
    phase_ax.set_xlabel(r"frequency $\omega$ (rad/s)")
    if legend:
        phase_ax.legend(
            handles=lines,
            fontsize="small",
            loc="upper center",
            bbox_to_anchor=(0.5, -0.2),
            ncol=min(len(lines), 5),
            frameon=False,
        )
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    mag_ax.set_title(title or f"Bode plot of ${symbol}(s)$")
    return (mag_ax, phase_ax), lines


def _coinciding(ratios: np.ndarray, values: np.ndarray, tolerance: float) -> list[str]:
    """Groups of operating points whose curves (rows of ``values``) lie within ``tolerance``
    of one another wherever both are resolved: ``"0.96 and 0.98 $K^*$"``."""
    group = list(range(len(ratios)))
    for i in range(len(ratios)):
        for j in range(i + 1, len(ratios)):
            both = ~np.isnan(values[i]) & ~np.isnan(values[j])
            if both.any() and np.max(np.abs(values[i][both] - values[j][both])) <= tolerance:
                old, new = group[j], group[i]
                group = [new if g == old else g for g in group]
    texts = []
    for g in dict.fromkeys(group):
        members = [f"{r:.2f}" for r, h in zip(ratios, group, strict=True) if h == g]
        if len(members) > 1:
            texts.append(f"{', '.join(members[:-1])} and {members[-1]} $K^*$")
    return texts


def plot_zero_map(
    K_over_Kstar: np.ndarray,
    zeros: np.ndarray,
    poles: np.ndarray | None = None,
    ax: Axes | None = None,
):
    """Zeros of ``P_g(s)`` in the complex plane, coloured by K/K*, with K* marked.

    The axes are in the zeros' own scale (``10^-3 rad/s`` for the paper's case).

    Parameters
    ----------
    K_over_Kstar : ndarray
        Operating points.
    zeros : ndarray of complex
        The zero at each operating point (rad/s).
    poles : ndarray of complex, optional
        The pole at each operating point (rad/s); outside the zeros' range they are noted
        by an arrow at the left edge of the axes with their values.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    Axes, PathCollection
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    zeros = np.asarray(zeros, dtype=complex)
    span = 1.25 * max(np.abs(zeros.real).max(), 1e-12)
    exponent = int(np.floor(np.log10(span)))
    exponent = exponent if exponent < -1 else 0
    scale = 10.0**-exponent
    unit = "rad/s" if exponent == 0 else f"$10^{{{exponent}}}$ rad/s"
    scatter = ax.scatter(
        scale * zeros.real,
        scale * zeros.imag,
        c=K_over_Kstar,
        cmap="coolwarm",
        marker="o",
        s=30,
        edgecolors="none",
        label="zero of $P_g(s)$",
        zorder=3,
    )
    at_optimum = int(np.argmin(np.abs(np.asarray(K_over_Kstar) - 1)))
    ax.plot(
        scale * zeros.real[at_optimum],
        scale * zeros.imag[at_optimum],
        marker="*",
        ms=15,
        color="black",
        mec="white",
        ls="none",
        label=f"$K = K^*$: zero at the origin (computed {zeros.real[at_optimum]:+.1e} rad/s)",
        zorder=4,
    )
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlim(-scale * span, scale * span)
    ax.set_ylim(-0.6 * scale * span, 0.6 * scale * span)
    if poles is not None:
        poles = np.asarray(poles, dtype=complex)
        ax.annotate(
            f"pole of $P_g(s)$ at {poles.real.min():.3g} ... {poles.real.max():.3g} rad/s\n"
            "(off scale, to the left)",
            xy=(0.0, 0.18),
            xytext=(0.1, 0.18),
            xycoords="axes fraction",
            textcoords="axes fraction",
            va="center",
            fontsize="small",
            arrowprops={"arrowstyle": "-|>", "color": "0.3"},
        )
    ax.text(
        0.02,
        0.36,
        "minimum phase ($K < K^*$)",
        transform=ax.transAxes,
        fontsize="small",
        color="C0",
    )
    ax.text(
        0.98,
        0.36,
        "non-minimum phase ($K > K^*$)",
        transform=ax.transAxes,
        fontsize="small",
        color="C3",
        ha="right",
    )
    ax.set_xlabel(f"real part of $s$ ({unit})")
    ax.set_ylabel(f"imaginary part of $s$ ({unit})")
    ax.figure.colorbar(scatter, ax=ax, label="$K / K^*$")
    ax.legend(fontsize="small", loc="upper left")
    ax.set_title("Zero of $P_g(s)$ as $K$ crosses $K^*$: minimum phase below, non-minimum above")
    return ax, scatter


def _psi_text(psi_deg: float, digits: str = "g") -> str:
    return rf"$\psi = {psi_deg:{digits}}^\circ$"


def _run_label(result) -> str:
    s = result.settings
    label = (
        f"{objective_label(s.objective, s.log_power)}, {_psi_text(s.psi_deg)}, "
        rf"$\omega_d = {s.omega_d:g}$ rad/s"
    )
    return label + run_status_note(result)


def _run_colors(results: Sequence) -> list:
    """One colour per run: its objective's, shaded apart among the runs of one objective."""
    names = [r.settings.objective for r in results]
    return [
        _shade(objective_color(name), names[:i].count(name), names.count(name))
        for i, name in enumerate(names)
    ]


def plot_esc_run(results: Sequence, axes: Sequence[Axes] | None = None, labels=None, **style):
    """ESC runs: the objective (top) and ``K_tilde / K*`` (below, K* marked), each averaged
    over a dither period (the dither's own swing of the objective, which would hide the
    traces, is stated in the title); the legend below the axes.

    Each run is drawn in its objective's colour (:func:`objective_color`), shaded apart
    among runs of the same objective, with a dash pattern of its own.

    Parameters
    ----------
    results : sequence of ESCResult
        The runs to draw.
    axes : (Axes, Axes), optional
        Where to draw; a new figure when None.
    labels : sequence of str, optional
        One label per run (objective, psi and wd by default).
    **style
        Passed to the K_tilde lines.

    Returns
    -------
    (Axes, Axes), list of Line2D
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 7), layout="constrained")
    top, bottom = axes
    lines = []
    dashes = ["-", "--", "-.", ":"]
    swing = 0.0
    for i, (result, color) in enumerate(zip(results, _run_colors(results), strict=True)):
        label = labels[i] if labels else _run_label(result)
        period = 2 * np.pi / result.settings.omega_d
        low, high = dither_band(result.t, result.J, period)
        swing = max(swing, float(np.nanmax(high - low)) / 2)
        top.plot(*result.period_mean(result.J), color=color, lw=1.6, ls=dashes[i % 4])
        times, K_mean = result.period_mean(result.K_tilde)
        lines += bottom.plot(
            times,
            K_mean / result.K_star,
            color=color,
            lw=1.6,
            ls=dashes[i % 4],
            label=label,
            **style,
        )
    bottom.axhline(1.0, color="k", ls=(0, (1, 1)), lw=1.2, label="$K^*$", zorder=3)
    scale = results[0].settings.objective_scale if results else 1e6
    logs = results and results[0].settings.log_power
    unit = "MW" if scale == 1e6 else f"W / {scale:g}"
    top.set_ylabel(f"objective $J$ (log of {unit})" if logs else f"objective $J$ ({unit})")
    top.set_title(
        "objective averaged over a dither period (the dither moves it by up to "
        f"±{swing:.3g}{'' if logs else ' ' + unit})",
        fontsize="small",
    )
    bottom.set_ylabel(r"$\tilde K / K^*$ (mean over a dither period)")
    bottom.set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    bottom.legend(
        fontsize="small",
        loc="upper center",
        bbox_to_anchor=(0.5, -0.18),
        ncol=2 if len(results) > 2 else 3,
        frameon=False,
    )
    return (top, bottom), lines


def map_legend_handles(with_points: bool) -> list[Line2D]:
    """Legend entries of :func:`plot_convergence_map` (for one legend beside several maps).

    Parameters
    ----------
    with_points : bool
        Include the entry of the marked operating points.

    Returns
    -------
    list of Line2D
        Proxy artists for a legend.
    """
    handles = [
        Line2D([], [], color="k", lw=1.2, label="$K_\\infty$ within ±1% of $K^*$ (inside)"),
        Line2D([], [], marker="s", ms=9, color="0.72", ls="none", label="runaway (no equilibrium)"),
    ]
    if with_points:
        handles.append(
            Line2D(
                [],
                [],
                marker="o",
                ms=_POINT_SIZE,
                mfc="white",
                mec="black",
                ls="none",
                label="time-domain runs of the ESC studies",
            )
        )
    return handles


#: Marker size of the operating points on a map: 5 deg apart stay apart at 4 in per 180 deg.
_POINT_SIZE = 4.5

#: Colour scale of the maps (K / K*) and its limits.
_MAP_COLOURS = plt.get_cmap("RdBu_r").with_extremes(over="#4a0010", under="#001a40")
_MAP_LIMITS = (0.5, 1.5)


def plot_convergence_map(
    cmap, ax: Axes | None = None, points=(), legend: bool = True, colorbar: bool = True
):
    """K_inf / K* over (psi, wd) as a colour map; runaway (no equilibrium) in grey; the
    contours K_inf / K* = 0.99 and 1.01 drawn and labelled.

    Parameters
    ----------
    cmap : ConvergenceMap
        From :func:`turbine_sym.linear.averaging.convergence_map`.
    ax : Axes, optional
        Where to draw.
    points : iterable of (psi_deg, omega_d)
        Operating points to mark (e.g. the time-domain runs).
    legend : bool
        Draw the legend on ``ax`` (off for a figure legend of :func:`map_legend_handles`).
    colorbar : bool
        Draw a colour bar beside ``ax`` (off for one colour bar of several maps on the
        same scale: pass the returned mesh to ``Figure.colorbar`` with ``extend="both"``).

    Returns
    -------
    Axes, QuadMesh
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 5), layout="constrained")
    ax.set_facecolor("0.72")  # NaN cells: the flow leaves the range (runaway)
    mesh = ax.pcolormesh(
        cmap.psi_deg,
        cmap.omega_d,
        cmap.K_inf_over_Kstar,
        cmap=_MAP_COLOURS,
        vmin=_MAP_LIMITS[0],
        vmax=_MAP_LIMITS[1],
        shading="nearest",
    )
    contours = ax.contour(
        cmap.psi_deg,
        cmap.omega_d,
        cmap.K_inf_over_Kstar,
        levels=[0.99, 1.01],
        colors="k",
        linewidths=1.2,
    )
    ax.clabel(contours, fmt="%.2f", fontsize=8, inline_spacing=3)
    for psi, wd in points:
        ax.plot(psi, wd, marker="o", ms=_POINT_SIZE, mfc="white", mec="black", mew=1.0, ls="none")
    ax.set_yscale("log")
    ax.set_xlabel(r"demodulation phase $\psi$ (deg)", fontsize=11)
    ax.set_ylabel(r"dither frequency $\omega_d$ (rad/s)", fontsize=11)
    ax.set_title(f"{objective_label(cmap.objective)}: $K_\\infty / K^*$", fontsize=12)
    ax.tick_params(labelsize=10)
    if legend:
        ax.legend(handles=map_legend_handles(bool(len(points))), fontsize=8, loc="lower right")
    if colorbar:
        bar = ax.figure.colorbar(mesh, ax=ax, extend="both")
        bar.set_label("$K_\\infty / K^*$", fontsize=11)
    return ax, mesh


def plot_optimum_drift(drifts: Sequence, axes=None):
    """K*/K*_clean, lambda* and Cp*/Cp*_clean over each degradation model's levels.

    Parameters
    ----------
    drifts : sequence of OptimumDrift
        One per column (:func:`turbine_sym.plant.drift.optimum_drift`).
    axes : array of Axes, shape (3, len(drifts)), optional
        Where to draw.

    Returns
    -------
    ndarray of Axes, list of Line2D
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if axes is None:
        _, axes = plt.subplots(
            3, len(drifts), figsize=(5.0 * len(drifts), 8), sharex="col", squeeze=False
        )
    lines = []
    for column, drift in enumerate(drifts):
        spec = get_degradation(drift.model).parameter(drift.parameter)
        k_ax, tsr_ax, cp_ax = axes[:, column]
        lines += k_ax.plot(drift.levels, drift.K_ratio, "o-", ms=4)
        lines += tsr_ax.plot(drift.levels, drift.tsr_star, "o-", ms=4, color="C1")
        lines += cp_ax.plot(drift.levels, drift.cp_star / drift.cp_clean, "o-", ms=4, color="C2")
        k_ax.axhline(1.0, color="k", lw=0.8, ls="--", label="clean rotor")
        tsr_ax.axhline(drift.tsr_clean, color="k", lw=0.8, ls="--")
        if np.ptp(drift.tsr_star) <= 1e-9 * drift.tsr_clean:
            tsr_ax.text(
                0.5,
                0.6,
                r"$\lambda^*$ unchanged by this model",
                transform=tsr_ax.transAxes,
                ha="center",
                fontsize="small",
            )
        k_ax.set_title(degradation_label(drift.model), fontsize="medium")
        if column == 0:
            k_ax.legend(fontsize="small", loc="best")
        k_ax.set_ylabel(r"$K^* / K^*_\mathrm{clean}$")
        tsr_ax.set_ylabel(r"$\lambda^*$")
        cp_ax.set_ylabel(r"$C_p^* / C_{p,\mathrm{clean}}^*$")
        unit = "" if spec.unit == "-" else f" ({spec.unit})"
        cp_ax.set_xlabel(f"{spec.symbol}{unit}")
        for ax in axes[:, column]:
            ax.grid(True, alpha=0.3)
    return axes, lines


def degradation_label(name: str) -> str:
    """Title of a degradation model in figures.

    Parameters
    ----------
    name : str
        A registered degradation model.

    Returns
    -------
    str
        Its description up to its formula, with Cp and Cd/Cl in mathtext.
    """
    text = get_degradation(name).description.split(":")[0].split(" as ")[0]
    return text.replace("Cd/Cl", "$C_d/C_l$").replace("Cp", "$C_p$")


def plot_tracking(
    results: Sequence,
    t: np.ndarray,
    K_star: np.ndarray,
    K_ref: float,
    ax=None,
    labels=None,
    reference: str = r"moving $K^*$",
    ylabel: str = r"$\tilde K / K^*_\mathrm{clean}$ (mean over a dither period)",
):
    """ESC gains against the moving optimum: ``K_tilde / K_ref`` of each run, averaged over a
    dither period (:meth:`ESCResult.period_mean`), and ``K*(t) / K_ref``.

    Each run in its objective's colour (:func:`objective_color`); a run that stopped before
    the horizon ends in a cross.

    Parameters
    ----------
    results : sequence of ESCResult
        The runs (on one degradation scenario).
    t, K_star : ndarray
        The moving optimum (s, N m s^2).
    K_ref : float
        The gain the ratios refer to (the clean K*, N m s^2).
    ax : Axes, optional
        Where to draw.
    labels : sequence of str, optional
        One per run (its objective and psi by default).
    reference, ylabel : str
        Legend label of the optimum and the y-axis label.

    Returns
    -------
    Axes, list of Line2D
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4))
    lines = []
    for i, (result, color) in enumerate(zip(results, _run_colors(results), strict=True)):
        label = labels[i] if labels else _run_label(result)
        times, mean = result.period_mean(result.K_tilde)
        lines += ax.plot(times, mean / K_ref, lw=1.4, color=color, label=label)
        if result.status != "ok" and times.size:
            ax.plot(times[-1], mean[-1] / K_ref, marker="X", ms=8, color=color, mec="k", mew=0.6)
    lines += ax.plot(t, K_star / K_ref, "k--", lw=1.2, label=reference)
    if any(r.status != "ok" for r in results):
        lines += ax.plot([], [], "X", color="0.5", mec="k", mew=0.6, label="run stopped")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax, lines


def plot_horizon_energy(energies: Mapping[str, Mapping[str, object]], ax=None):
    """Energy over a horizon relative to the oracle: the fixed gain and each ESC, by scenario.

    Parameters
    ----------
    energies : mapping of str to mapping of str to HorizonEnergy
        Scenario label -> objective label -> comparison
        (:class:`turbine_sym.energy.horizon.HorizonEnergy`); the fixed gain is shared.
    ax : Axes, optional
        Where to draw.

    Returns
    -------
    Axes, list of BarContainer
        The ESC bars show their dither loss hatched, the rest of their gap to the oracle plain;
        the legend beside the axes, where it hides no bar.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
    to_kwh = 1 / 3.6e6
    bars, width, x0 = [], 0.8, 0.0
    ticks, names = [], []
    for scenario, by_objective in energies.items():
        first = next(iter(by_objective.values()))
        items = [("fixed clean $K^*$", (first.fixed - first.oracle) * to_kwh, 0.0, "0.5")]
        for i, (objective, e) in enumerate(by_objective.items()):
            items.append(
                (f"ESC {objective}", (e.esc - e.oracle) * to_kwh, e.dither * to_kwh, f"C{i}")
            )
        for j, (name, gap, dither, color) in enumerate(items):
            x = x0 + j * width / len(items)
            bars.append(
                ax.bar(
                    x, gap, width / len(items) * 0.9, color=color, label=name if x0 == 0 else None
                )
            )
            if dither:
                ax.bar(
                    x,
                    -dither,
                    width / len(items) * 0.9,
                    fill=False,
                    hatch="//",
                    edgecolor="k",
                    lw=0,
                )
        ticks.append(x0 + width / 2 - width / len(items) / 2)
        names.append(scenario)
        x0 += 1.0
    ax.axhline(0.0, color="k", lw=0.8)
    ax.use_sticky_edges = False
    ax.margins(x=0.03, y=0.05)
    ax.set_xticks(ticks, names)
    ax.set_ylabel("energy $-$ oracle (kWh)")
    ax.legend(
        fontsize="small",
        title="hatched: dither loss",
        title_fontsize="small",
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
    )
    ax.grid(True, axis="y", alpha=0.3)
    return ax, bars


def plot_annual_losses(
    levels: np.ndarray,
    losses: Mapping[str, np.ndarray],
    ax=None,
    xlabel: str = "degradation level",
    marks: Mapping[str, Sequence[float]] | None = None,
    log: bool = False,
    legend: bool = True,
):
    """Annual energy lost to the oracle by each strategy over degradation levels.

    Parameters
    ----------
    levels : ndarray
        Degradation levels.
    losses : mapping of str to ndarray
        Strategy label -> loss at each level (any unit; the caller labels the axis).
    ax : Axes, optional
        Where to draw.
    xlabel : str
        Label of the level axis.
    marks : mapping of str to sequence of float, optional
        Levels to mark with a vertical line per strategy (break-even points).
    log : bool
        A logarithmic loss axis; a loss that is exactly zero (the fixed clean K* on the
        clean rotor is the oracle) is then marked by a triangle on the axis' lower edge,
        not drawn as a line plunging off the scale.
    legend : bool
        Draw the legend on ``ax`` (off for one figure legend of several panels: the lines
        returned carry the labels).

    Returns
    -------
    Axes, list of Line2D
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    lines = []
    markers, dashes = "osv^D", ("-", "-", "-.", ":")
    zeros = []
    for i, (label, values) in enumerate(losses.items()):
        color = "0.4" if i == 0 else f"C{i - 1}"
        style = {"ls": "--"} if i == 0 else {"ls": dashes[(i - 1) % len(dashes)]}
        values = np.asarray(values, dtype=float)
        if log:
            zeros += [(level, color) for level in np.asarray(levels)[values == 0.0]]
            values = np.where(values > 0.0, values, np.nan)
        lines += ax.plot(
            levels,
            values,
            marker=markers[i % 5],
            ms=4,
            mfc="none",
            color=color,
            label=label,
            **style,
        )
        for level in (marks or {}).get(label, ()):
            ax.axvline(level, lw=0.9, ls=":", color=color)
    if log:
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        edge = ax.get_xaxis_transform()
        for level, color in zeros:
            ax.plot(level, 0.0, "v", ms=8, color=color, transform=edge, clip_on=False)
        if zeros:
            lines += ax.plot([], [], "v", ms=8, color="0.4", label="exactly 0 (on the lower edge)")
    ax.set_xlabel(xlabel)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize="small")
    return ax, lines


def plot_gain_statistics(
    statistics: Mapping[str, Mapping[str, list]], axes=None, xlabel="", x_format="{:g}"
):
    """Mean and spread of the gain against a swept quantity, measured and predicted, and the
    energy against a reference, one colour per objective.

    The objectives' points sit side by side at each value swept, each predicted
    equilibrium beside its measured mean; where no run of an objective reached the
    horizon its legend entry says so.

    Parameters
    ----------
    statistics : mapping
        Label -> ``{"x", "mean", "spread", "predicted_mean", "predicted_spread", "energy"}``
        lists (gains over K*, energy in percent; None where undefined), and optionally
        ``"objective"``, the registered objective (its colour, :func:`objective_color`).
    axes : three Axes, optional
        Where to draw the mean, the spread and the energy.
    xlabel : str
        The swept quantity.
    x_format : str
        Format of a swept value in the legend (``"{:g} %"``, say).

    Returns
    -------
    ndarray of Axes, list of artists
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(13.5, 4.4), layout="constrained")
    mean_ax, spread_ax, energy_ax = axes
    artists = []
    for i, (label, d) in enumerate(statistics.items()):
        color = objective_color(d["objective"]) if "objective" in d else f"C{i}"
        x = np.array(d["x"], dtype=float)
        step = 0.03 * (np.ptp(x) if x.size > 1 else 1.0)
        offset = (i - (len(statistics) - 1) / 2) * step
        mean = _floats(d["mean"])
        missing = [x_format.format(v) for v, m in zip(x, mean, strict=True) if np.isnan(m)]
        note = f" (none reached the horizon at {', '.join(missing)})" if missing else ""
        artists.append(
            mean_ax.errorbar(
                x + offset,
                mean,
                yerr=_floats(d["spread"]),
                fmt="o",
                color=color,
                capsize=4,
                label=f"{label}: mean $\\pm$ std{note}",
            )
        )
        artists += mean_ax.plot(
            x + offset + step / 3,
            _floats(d["predicted_mean"]),
            "x",
            ms=8,
            mew=1.8,
            color=color,
        )
        artists += spread_ax.plot(x, _floats(d["spread"]), "o-", color=color, label=label)
        artists += spread_ax.plot(x, _floats(d["predicted_spread"]), "x--", color=color)
        artists += energy_ax.plot(x, _floats(d["energy"]), "o-", color=color, label=label)
    artists += mean_ax.plot([], [], "kx", ms=8, mew=1.8, label="averaged equilibrium")
    artists += spread_ax.plot([], [], "k-", marker="o", label="simulated")
    artists += spread_ax.plot([], [], "k--", marker="x", label="stochastic averaging")
    mean_ax.axhline(1.0, color="k", lw=0.8, zorder=1)
    mean_ax.set_ylabel(r"$\tilde K / K^*$")
    spread_ax.set_ylabel(r"std$(\tilde K) / K^*$")
    energy_ax.axhline(0.0, color="k", lw=0.8)
    energy_ax.set_ylabel(r"energy against a fixed $K^*$ (%)")
    for ax in axes:
        ax.set_xlabel(xlabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    return np.asarray(axes), artists


def _floats(values: Sequence) -> np.ndarray:
    """A list with None (undefined) as floats with NaN."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def plot_td_tradeoff(
    td: Sequence[float],
    rows: Mapping[str, Sequence[Mapping]],
    predicted_bias: Sequence[float | None],
    best: Mapping[str, float | None],
    axes=None,
    objective: str = "Prhat",
):
    """Bias, spread and total error of the gain against the filtered derivative's Td.

    Every axis is logarithmic. Where every bias is negative (the equilibrium below K*, as
    the derivative's lag puts it) the first panel shows its size ``1 - K_mean / K*``;
    otherwise the bias itself on a symmetric-log axis. Each noise level has a marker of its
    own; its best Td is starred on its total-error curve.

    Parameters
    ----------
    td : sequence of float
        Time constants (s).
    rows : mapping
        Noise level -> one ``{"bias", "spread", "total"}`` per Td (over K*; None where the
        runs stopped), from the quietest level to the noisiest.
    predicted_bias : sequence
        The averaged prediction of the bias per Td (over K*).
    best : mapping
        Noise level -> the Td of the smallest total error (s).
    axes : three Axes, optional
        Where to draw (bias, spread, total error); a new figure when None.
    objective : str
        The objective of the runs: the levels are drawn in its colour, the quietest
        lightest.

    Returns
    -------
    ndarray of Axes, list of artists
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if axes is None:
        _, axes = plt.subplots(1, 3, figsize=(13.5, 4.4), layout="constrained")
    td = np.asarray(td, dtype=float)
    biases = [_floats([r["bias"] for r in level]) for level in rows.values()]
    known = np.concatenate([*biases, _floats(predicted_bias)])
    below = bool(np.all(known[np.isfinite(known)] < 0))
    sign = -1.0 if below else 1.0
    artists = list(
        axes[0].semilogx(
            td, sign * 100 * _floats(predicted_bias), "k--", lw=1.4, label="averaged prediction"
        )
    )
    count = len(rows)
    for i, (name, level) in enumerate(rows.items()):
        color = _shade(objective_color(objective), count - 1 - i, count)
        marker = "os^Dv"[i % 5]
        style = {"color": color, "marker": marker, "ms": 5, "label": f"noise: {name}"}
        values = {
            key: 100 * _floats([r[key] for r in level]) for key in ("bias", "spread", "total")
        }
        values["bias"] = sign * values["bias"]
        for ax, key in zip(axes, ("bias", "spread", "total"), strict=True):
            artists += ax.semilogx(td, values[key], **style)
        if best.get(name) is not None:
            j = int(np.argmin(np.abs(td - best[name])))
            artists += axes[2].plot(
                td[j], values["total"][j], "*", ms=16, color=color, mec="k", zorder=4
            )
    artists += axes[2].plot([], [], "*", ms=12, color="0.6", mec="k", label="best $T_d$")
    bias_label = (
        r"bias below $K^*$: $1 - \bar K / K^*$ (%)" if below else r"bias $\bar K / K^* - 1$ (%)"
    )
    for ax, text in zip(
        axes,
        (
            bias_label,
            r"spread std$(\tilde K) / K^*$ (%)",
            r"total $\sqrt{\mathrm{bias}^2 + \mathrm{spread}^2}$ (%)",
        ),
        strict=True,
    ):
        ax.set_xlabel(r"filtered-derivative time constant $T_d$ (s)")
        ax.set_ylabel(text)
        ax.set_yscale("log")
    if not below:
        axes[0].set_yscale("symlog", linthresh=0.05)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    return np.asarray(axes), artists


def plot_convergence_times(series: Mapping[str, Mapping[str, list]], ax=None):
    """Convergence time against wind speed, simulated (solid) and predicted (dashed).

    Parameters
    ----------
    series : mapping
        Label -> ``{"V": [m/s], "simulated": [s or None], "predicted": [s or None]}``, and
        optionally ``"objective"`` (drawn in its colour, :func:`objective_color`) and
        ``"log_power"`` (a log objective: darker, square markers).
    ax : Axes, optional
        Where to draw; a new figure when None.

    Returns
    -------
    Axes, list of Line2D
        The axes drawn on and the artists drawn (for legends and further styling).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.6))
    lines = []
    for i, (label, d) in enumerate(series.items()):
        logged = bool(d.get("log_power", False))
        color = objective_color(d["objective"]) if "objective" in d else f"C{i}"
        color = _shade(color, 0, 2) if logged else color
        marker = "s" if logged else "o"
        lines += ax.semilogy(
            d["V"], _floats(d["simulated"]), marker=marker, ls="-", color=color, label=label
        )
        lines += ax.semilogy(d["V"], _floats(d["predicted"]), ls="--", lw=1.2, color=color)
    lines += ax.plot([], [], "k-", label="simulated")
    lines += ax.plot([], [], "k--", lw=1.2, label="averaged prediction")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:,.0f}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("wind speed $V$ (m/s)")
    ax.set_ylabel("time to within 2 % of $K^*$ (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    return ax, lines
