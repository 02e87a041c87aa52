"""Convergence maps: the averaged equilibrium over the dither phase and frequency."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from .style import objective_label

__all__ = ["map_legend_handles", "plot_convergence_map"]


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
