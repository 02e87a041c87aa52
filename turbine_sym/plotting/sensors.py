"""Figures of noisy sampled sensors: the filtered derivative's Td against bias and scatter."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np

from .style import _floats, _shade, objective_color

__all__ = ["plot_td_tradeoff"]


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
