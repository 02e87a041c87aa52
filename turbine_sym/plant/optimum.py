"""The optimal torque gain K*, by two independent Ipopt problems through CasADi.

Route (a) maximizes the Cp spline over the tip-speed ratio at the fine pitch and applies the
paper's formula ``K* = pi rho R^5 Cp* / (2 lambda*^3)``. Route (b) never uses that formula: it
maximizes the generator power ``K w^3`` over ``(w, K)`` subject to the steady-state rotor
equation ``dw/dt = 0``. Both must agree; a 2-D optimum over (lambda, beta) is reported too.

An optimum is reported only when it is one: a positive Cp*, a maximum inside the table's
tip-speed-ratio range (one on its edge says the optimum lies outside the table, or that
there is none), a single maximum (no plateau, no constant Cp, no two peaks of equal
height), and the two routes agreeing. Otherwise :class:`~turbine_sym.errors.NoOptimumError`
names the table file and says which condition failed; Ipopt failures
(:class:`~turbine_sym.errors.SolverError`) name it too.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NoReturn

import casadi as ca
import numpy as np

from ..errors import NoOptimumError, SolverError
from ..native import serialised
from .model import TurbineModel
from .operating_point import OperatingPoint
from .steady_state import gain_of_tsr

__all__ = ["ROUTES_TOLERANCE", "Optimum", "cp_optimum", "find_optimum"]

#: Largest relative difference of the two routes to K* (measured: ~1e-14 on the bundled
#: tables); beyond it the maximum is not well defined and no K* is reported.
ROUTES_TOLERANCE = 1e-6

#: A maximum closer to an end of the table's range than this fraction of the range is on
#: its edge (Ipopt stops within ~1e-9 of an active bound).
_EDGE_FRACTION = 1e-6

#: Table values within this relative distance of each other are equal (a plateau).
_PLATEAU = 1e-12

_IPOPT = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-14,
    "ipopt.acceptable_tol": 1e-12,
    "print_time": False,
}


@dataclass(frozen=True)
class Optimum:
    """The optimal operating point of a turbine at one pitch (its fine pitch by default).

    Parameters
    ----------
    tsr_star : float
        Tip-speed ratio maximizing the Cp spline at the pitch (-).
    cp_star : float
        The maximal power coefficient (-).
    K_star : float
        Optimal torque gain from the formula, route (a) (N m s^2).
    K_star_nlp : float
        Optimal torque gain from the steady-state power NLP, route (b) (N m s^2).
    omega_star_nlp : float
        Rotor speed at the NLP optimum (rad/s), at wind speed ``V``.
    V : float
        Wind speed of the NLP (m/s); K* does not depend on it.
    relative_difference : float
        ``|K_star_nlp - K_star| / K_star``, at most :data:`ROUTES_TOLERANCE`.
    tsr_2d, pitch_2d, cp_2d : float or None
        Maximum of the spline over both (lambda, beta) inside the table: lambda (-),
        beta (rad) and Cp (-), for information. None when that maximum lies on the table's
        edge (it is then no optimum); ``note_2d`` says where.
    note_2d : str
        Why the 2-D fields are None; empty when they are set.
    """

    tsr_star: float
    cp_star: float
    K_star: float
    K_star_nlp: float
    omega_star_nlp: float
    V: float
    relative_difference: float
    tsr_2d: float | None
    pitch_2d: float | None
    cp_2d: float | None
    note_2d: str = ""

    def as_dict(self) -> dict[str, float | str | None]:
        """The fields as a plain dictionary.

        Returns
        -------
        dict
            Field name -> value, in the fields' units; JSON-ready.
        """
        return asdict(self)


#: Ipopt's statuses of a solved problem.
_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: Largest constraint violation (scaled) of a point Ipopt stopped at without a better step,
#: accepted where another route checks the result.
_STALLED_VIOLATION = 1e-9


def _solve(
    source: str, name: str, nlp: dict, x0, lbx, ubx, lbg=None, ubg=None, *, checked: bool = False
) -> tuple[np.ndarray, float]:
    """Solve ``nlp`` with Ipopt; ``checked``: the caller compares the result with another
    route, so a feasible point where Ipopt found no better search direction is accepted."""
    solver = ca.nlpsol(name, "ipopt", nlp, _IPOPT)
    bounds = {"x0": x0, "lbx": lbx, "ubx": ubx}
    if lbg is not None:
        bounds.update(lbg=lbg, ubg=ubg)
    result = solver(**bounds)
    status = solver.stats()["return_status"]
    stalled = (
        checked
        and status == "Search_Direction_Becomes_Too_Small"
        and float(np.max(np.abs(np.asarray(result["g"])), initial=0.0)) <= _STALLED_VIOLATION
    )
    if status not in _SOLVED and not stalled:
        raise SolverError(f"{source}: {name}: Ipopt ended with status {status!r}")
    return np.asarray(result["x"]).ravel(), float(result["f"])


def _edge(value: float, low: float, high: float) -> float | None:
    """The end of ``[low, high]`` that ``value`` lies on (within :data:`_EDGE_FRACTION`)."""
    tolerance = _EDGE_FRACTION * (high - low)
    if value - low <= tolerance:
        return low
    if high - value <= tolerance:
        return high
    return None


def _no_interior_maximum(surface, pitch: float, edge: float) -> NoReturn:
    """Raise :class:`NoOptimumError`: the maximum over lambda lies on the table's ``edge``."""
    low, high = surface.tsr_range
    raise NoOptimumError(
        surface.table.source,
        None,
        f"the maximum of Cp over the tip-speed ratio at pitch {math.degrees(pitch):g} deg "
        f"lies on the table's edge, lambda = {edge:g} (range [{low:g}, {high:g}]): the "
        "optimum lies outside the table, or there is none; expected a maximum inside the range",
    )


def _check_plateau(surface, pitch: float) -> None:
    """Raise :class:`NoOptimumError` if the table has a plateau at its largest value at
    ``pitch`` (three or more equal values in a row: the spline wiggles through it, and its
    maximum would be an artefact)."""
    tsr = surface.table.tsr
    nodes = np.asarray(surface.function(np.vstack([tsr, np.full(tsr.size, pitch)]))).ravel()
    top = nodes >= nodes.max() - _PLATEAU * abs(nodes.max())
    bounds = np.flatnonzero(np.diff(np.concatenate([[0], top.astype(int), [0]])))
    starts, stops = bounds[::2], bounds[1::2]  # runs of top values: tsr[start:stop]
    longest = int(np.argmax(stops - starts))
    first, count = starts[longest], stops[longest] - starts[longest]
    if count >= 3:
        raise NoOptimumError(
            surface.table.source,
            None,
            f"Cp at pitch {math.degrees(pitch):g} deg has a flat top: its largest value "
            f"{nodes.max():.6g} holds at {count} table TSR values in a row (lambda = "
            f"{tsr[first]:g} to {tsr[first + count - 1]:g}); expected one maximum, so that "
            "lambda* and K* are unique",
        )


def _highest_peak(
    surface, pitch: float, grid: np.ndarray, cp_grid: np.ndarray
) -> tuple[float, float]:
    """``(lambda*, Cp*)``: every grid peak within 0.1% of the best, refined by Ipopt; the
    highest wins, and two of equal height (1e-9 relative) are a :class:`NoOptimumError`."""
    source = surface.table.source
    low, high = surface.tsr_range
    lam = ca.SX.sym("lambda")
    nlp = {"x": lam, "f": -surface.cp(lam, pitch)}
    inner = (cp_grid[1:-1] >= cp_grid[:-2]) & (cp_grid[1:-1] >= cp_grid[2:])
    peaks = set(np.flatnonzero(inner) + 1) | {int(np.argmax(cp_grid))}
    maxima = []
    for i in sorted(peaks):
        if cp_grid[i] >= (1 - 1e-3) * cp_grid.max():
            (x,), f = _solve(source, "cp_max", nlp, grid[i], low, high)
            maxima.append((-f, float(x)))
    maxima.sort(reverse=True)
    cp_star, tsr_star = maxima[0]
    for cp_other, tsr_other in maxima[1:]:
        apart = abs(tsr_other - tsr_star) > 2 * (grid[1] - grid[0])
        if apart and cp_star - cp_other <= 1e-9 * cp_star:
            raise NoOptimumError(
                source,
                None,
                f"Cp at pitch {math.degrees(pitch):g} deg has two maxima of equal height "
                f"({cp_star:.9g}) at lambda = {min(tsr_star, tsr_other):.6g} and "
                f"{max(tsr_star, tsr_other):.6g}: expected one, so that lambda* and K* are "
                "unique",
            )
    return tsr_star, cp_star


def _optimum_2d(surface, grid: np.ndarray) -> tuple[float | None, float | None, float | None, str]:
    """``(lambda, beta, Cp, "")`` at the maximum of the spline over both axes, or three Nones
    and why: the maximum lies on the table's edge, or Ipopt did not converge (this optimum
    is for information only, so neither stops K* from being reported)."""
    ranges = (surface.tsr_range, surface.pitch_range)
    lam, beta = ca.SX.sym("lambda"), ca.SX.sym("beta")
    x, cp = ca.vertcat(lam, beta), surface.cp(lam, beta)
    tt, bb = np.meshgrid(grid[::10], np.linspace(*surface.pitch_range, 201), indexing="ij")
    cp_grid = np.asarray(surface.function(np.vstack([tt.ravel(), bb.ravel()]))).ravel()
    best = int(np.argmax(cp_grid))
    point = np.array([tt.ravel()[best], bb.ravel()[best]])
    slope = np.asarray(ca.Function("grad_cp", [x], [ca.gradient(cp, x)])(point)).ravel()
    # The grid's best point on an edge with Cp rising out of the table: no maximum inside.
    edges = [
        i
        for i, (value, rise, (low, high)) in enumerate(zip(point, slope, ranges, strict=True))
        if (value == low and rise < 0) or (value == high and rise > 0)
    ]
    value = None
    if not edges:
        try:
            point, f = _solve(
                surface.table.source,
                "cp_max_2d",
                {"x": x, "f": -cp},
                point,
                [r[0] for r in ranges],
                [r[1] for r in ranges],
            )
        except SolverError as err:
            return None, None, None, f"not computed: {err}"
        value = -f
        edges = [i for i, r in enumerate(ranges) if _edge(point[i], *r) is not None]
    if edges:
        where = ", ".join(
            f"lambda = {point[0]:g}" if i == 0 else f"pitch = {math.degrees(point[1]):g} deg"
            for i in edges
        )
        note = f"the maximum of Cp over (lambda, pitch) lies on the table's edge ({where})"
        return None, None, None, note
    return float(point[0]), float(point[1]), float(value), ""


def _route_a(surface, pitch: float) -> tuple[np.ndarray, float, float, float]:
    """Route (a): the grid over the table, its best point ``tsr0`` and ``(lambda*, Cp*)``,
    with every check that the maximum is defined (see :func:`find_optimum`)."""
    source = surface.table.source
    low, high = surface.tsr_range
    # Start the NLPs at the best points of a fine grid over the spline so Ipopt finds the
    # global maximum even when the surface has local ones.
    grid = np.linspace(low, high, 1001)
    cp_grid = np.asarray(surface.function(np.vstack([grid, np.full(grid.size, pitch)]))).ravel()
    if cp_grid.max() <= 0.0:
        raise NoOptimumError(
            source,
            None,
            f"Cp at pitch {math.degrees(pitch):g} deg is at most {cp_grid.max():.6g} over the "
            f"table's TSR range [{low:g}, {high:g}]: expected a positive maximum (a rotor that "
            "extracts power); there is no optimal gain",
        )
    if np.ptp(cp_grid) <= 1e-12 * cp_grid.max():
        raise NoOptimumError(
            source,
            None,
            f"Cp at pitch {math.degrees(pitch):g} deg is constant ({cp_grid.max():.6g}) over "
            "the tip-speed ratio: expected a maximum at one lambda; lambda* and K* are undefined",
        )
    _check_plateau(surface, pitch)
    tsr0 = float(grid[np.argmax(cp_grid)])
    slope = float(surface.dcp_dtsr(tsr0, pitch))
    if (tsr0 == low and slope < 0) or (tsr0 == high and slope > 0):
        _no_interior_maximum(surface, pitch, tsr0)

    tsr_star, cp_star = _highest_peak(surface, pitch, grid, cp_grid)
    edge = _edge(tsr_star, low, high)
    if edge is not None:
        _no_interior_maximum(surface, pitch, edge)
    return grid, tsr0, tsr_star, cp_star


def cp_optimum(surface, pitch: float) -> tuple[float, float]:
    """The maximum of a Cp surface over the tip-speed ratio at one pitch.

    Route (a) of :func:`find_optimum` alone, its checks included.

    Parameters
    ----------
    surface : CpSurface
        The Cp surface (degraded or not).
    pitch : float
        Pitch (rad).

    Returns
    -------
    tuple of float
        ``(lambda*, Cp*)`` (-).

    Raises
    ------
    NoOptimumError
        As :func:`find_optimum`, for a maximum that is not defined.
    SolverError
        If Ipopt does not converge.
    """
    return _route_a(surface, pitch)[2:]


@serialised
def find_optimum(model: TurbineModel, op: OperatingPoint | None = None) -> Optimum:
    """Compute K* by the two routes and the 2-D Cp optimum.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model of the turbine.
    op : OperatingPoint, optional
        Wind speed of the steady-state power NLP, route (b), and the pitch (the paper's
        operating point by default). K* itself does not depend on the wind speed.

    Returns
    -------
    Optimum
        lambda*, Cp*, K* by both routes and their relative difference, and the 2-D optimum.

    Raises
    ------
    NoOptimumError
        If Cp is nowhere positive at the pitch, constant in lambda, has its maximum on the
        table's edge, a flat top or two equal peaks, or the routes differ by more than
        :data:`ROUTES_TOLERANCE`; the message names the table file.
    SolverError
        If Ipopt does not converge (naming the table file).
    """
    op = OperatingPoint() if op is None else op
    V = op.V
    turbine = model.turbine
    surface = turbine.surface
    source = surface.table.source
    low, high = surface.tsr_range
    pitch = op.pitch(turbine)
    grid, tsr0, tsr_star, cp_star = _route_a(surface, pitch)
    k_star = float(gain_of_tsr(model, np.array([tsr_star]), pitch)[0])

    # Route (b): scaled variables (w in rad/s, k = K / K_ref) keep Ipopt well conditioned.
    omega0 = tsr0 * V / turbine.radius
    tau_r0 = float(model.rotor_dynamics(omega0, 0.0, V, pitch)) * turbine.inertia
    k_ref = tau_r0 / omega0**2  # the gain that balances the torque at the start point
    p_ref = 0.5 * turbine.rho * turbine.area * V**3
    w, k = ca.SX.sym("w"), ca.SX.sym("k")
    gain = k * k_ref
    nlp = {
        "x": ca.vertcat(w, k),
        "f": -gain * w**3 / p_ref,
        "g": model.rotor_dynamics(w, gain, V, pitch) * turbine.inertia / p_ref,
    }
    (omega_nlp, k_nlp), _ = _solve(
        source,
        "steady_power_max",
        nlp,
        [omega0, 1.0],
        [low * V / turbine.radius, 1e-6],
        [high * V / turbine.radius, 1e6],
        0.0,
        0.0,
        checked=True,  # against route (a), to ROUTES_TOLERANCE, below
    )
    k_star_nlp = k_nlp * k_ref
    difference = abs(k_star_nlp - k_star) / k_star
    if not difference <= ROUTES_TOLERANCE:
        raise NoOptimumError(
            source,
            None,
            f"the two routes to K* disagree at V = {V:g} m/s: {k_star:.6g} from the Cp "
            f"maximum, {k_star_nlp:.6g} from the steady-state power NLP at V (relative "
            f"difference {difference:.2g}, expected at most {ROUTES_TOLERANCE:g}): the maximum "
            "is not well defined there (K* itself does not depend on V; check V and its unit)",
        )

    tsr_2d, pitch_2d, cp_2d, note = _optimum_2d(surface, grid)
    return Optimum(
        tsr_star=float(tsr_star),
        cp_star=float(cp_star),
        K_star=float(k_star),
        K_star_nlp=float(k_star_nlp),
        omega_star_nlp=float(omega_nlp),
        V=V,
        relative_difference=float(difference),
        tsr_2d=tsr_2d,
        pitch_2d=pitch_2d,
        cp_2d=cp_2d,
        note_2d=note,
    )
