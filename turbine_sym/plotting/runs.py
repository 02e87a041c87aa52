"""Time-domain figures of ESC runs."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from ..simulation.result import dither_band
from .style import _run_colors, _run_label

__all__ = ["plot_esc_run"]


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
