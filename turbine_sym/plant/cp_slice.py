"""The Cp surface at one pitch: the same spline, as a piecewise cubic in the tip-speed ratio.

At a fixed pitch ``beta0`` the tensor-product cubic B-spline of
:class:`~turbine_sym.plant.cp_surface.CpSurface` is a cubic B-spline in ``lambda`` on the
same knots, ``Cp(lambda, beta0) = sum_i d_i B_i(lambda)``. Its coefficients ``d`` are found
by interpolating the surface's own values at the table's tip-speed ratios (a spline on these
knots is fixed by its values there), converted to one cubic polynomial per knot interval,
and checked against the surface on a fine grid: a slice that does not reproduce the surface
to rounding is never returned.

The slice is evaluated in CasADi without branches: the interval is chosen by comparisons
(``lambda >= knot``) that switch the coefficients on, then Horner. That costs a fraction of
the 2-D interpolant in compiled code, which is why the fixed-step fast path
(:mod:`turbine_sym.simulation.fast`) bakes the run's pitch into its compiled function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .cp_surface import CpSurface

__all__ = ["SLICE_TOLERANCE", "CpSlice", "cp_slice"]

#: Largest ``|slice - surface|`` accepted on the check grid (Cp is O(0.5); rounding is ~1e-16).
SLICE_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class CpSlice:
    """``Cp(lambda)`` at the fixed pitch ``pitch``, one cubic per knot interval.

    Calling it, ``slice(tsr, pitch=None)``, gives Cp at ``tsr`` (a number, CasADi SX or MX);
    ``pitch`` is ignored (it is fixed). The signature matches
    :meth:`~turbine_sym.plant.cp_surface.CpSurface.cp`, so the slice stands in for the
    surface in the model's equations.

    Parameters
    ----------
    pitch : float
        The pitch (rad).
    breaks : numpy.ndarray, shape (m + 1,)
        Interval ends in tip-speed ratio (-), the table's first and last ratio outermost.
    coefficients : numpy.ndarray, shape (m, 4)
        ``c0 + c1 s + c2 s^2 + c3 s^3`` with ``s = lambda - breaks[i]`` on interval ``i``.
    max_error : float
        Largest ``|slice - surface|`` on the check grid (-).
    """

    pitch: float
    breaks: np.ndarray
    coefficients: np.ndarray
    max_error: float

    def __call__(self, tsr, pitch=None):
        """Cp at ``tsr`` (number, SX or MX); ``pitch`` is ignored (it is fixed).

        The signature matches :meth:`CpSurface.cp`, so the slice stands in for the surface
        in the model's equations.
        """
        steps = [tsr >= b for b in self.breaks[1:-1]]

        def select(values: np.ndarray):
            expr = float(values[0])
            for step, jump in zip(steps, np.diff(values), strict=True):
                if jump != 0.0:
                    expr = expr + step * float(jump)
            return expr

        s = tsr - select(self.breaks[:-1])
        c0, c1, c2, c3 = (select(self.coefficients[:, k]) for k in range(4))
        return ((c3 * s + c2) * s + c1) * s + c0


def _not_a_knot(x: np.ndarray) -> np.ndarray:
    """Cubic knots of an interpolant through ``x``: the ends fourfold, ``x[2:-2]`` inside
    (CasADi's ``bspline`` interpolant; the check against the surface confirms it)."""
    return np.r_[[x[0]] * 4, x[2:-2], [x[-1]] * 4]


def cp_slice(surface: CpSurface, pitch: float) -> CpSlice:
    """The slice of a Cp surface at one pitch, checked against the surface.

    Parameters
    ----------
    surface : CpSurface
        The spline surface.
    pitch : float
        The pitch (rad), inside the table's range.

    Returns
    -------
    CpSlice
        The piecewise cubic, with its largest error on the check grid.

    Raises
    ------
    ParameterError
        If the pitch is outside the table, or the slice does not reproduce the surface to
        :data:`SLICE_TOLERANCE` (an interpolant whose knots differ from the expected ones).
    """
    from scipy.interpolate import BSpline

    low, high = surface.pitch_range
    if not low <= pitch <= high:
        raise ParameterError("pitch", f"an angle in [{low:g}, {high:g}] rad", pitch)
    x = np.asarray(surface.table.tsr, dtype=float)
    values = _surface_at(surface, x, pitch)
    knots = _not_a_knot(x)
    design = BSpline.design_matrix(x, knots, 3).toarray()
    spline = BSpline(knots, np.linalg.solve(design, values), 3)
    breaks = np.unique(knots)
    coefficients = np.array(
        [[spline(a, nu=k) / [1, 1, 2, 6][k] for k in range(4)] for a in breaks[:-1]]
    )
    # Right limits at each interval start are the interval's own polynomial (the spline's
    # derivatives are taken from the right, except at the last break, which is not used).
    check = np.linspace(x[0], x[-1], 20 * x.size + 1)
    piece = np.clip(np.searchsorted(breaks, check, side="right") - 1, 0, breaks.size - 2)
    s = check - breaks[piece]
    c = coefficients[piece]
    mine = ((c[:, 3] * s + c[:, 2]) * s + c[:, 1]) * s + c[:, 0]
    error = float(np.max(np.abs(mine - _surface_at(surface, check, pitch))))
    if not error <= SLICE_TOLERANCE:
        raise ParameterError(
            "Cp slice", f"the surface reproduced to {SLICE_TOLERANCE:g}", f"error {error:.3g}"
        )
    return CpSlice(pitch=float(pitch), breaks=breaks, coefficients=coefficients, max_error=error)


def _surface_at(surface: CpSurface, tsr: np.ndarray, pitch: float) -> np.ndarray:
    points = np.vstack([tsr, np.full(tsr.size, pitch)])
    return np.asarray(surface.function(points)).ravel()
