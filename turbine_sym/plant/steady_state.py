"""Steady rotor speed under the K w^2 torque law: ``dw/dt (w_bar; K, V, beta) = 0``."""

from __future__ import annotations

import numpy as np

from ..errors import NoSteadyStateError, ParameterError
from ..native import serialised
from ..validation import finite_array, positive
from .equations import CASADI, steady_gain
from .model import TurbineModel, rotor_constants

__all__ = [
    "gain_of_tsr",
    "largest_steady_gain",
    "region2_flags",
    "steady_rotor_speed",
    "steady_states",
]

_BRACKET_POINTS = 2001


@serialised
def gain_of_tsr(model: TurbineModel, tsr: np.ndarray, pitch: float | None = None) -> np.ndarray:
    """Torque gain ``K(lambda) = pi rho R^5 Cp(lambda, beta) / (2 lambda^3)``.

    The gain that makes ``lambda`` a steady state (paper eq. for K(Cp)); it does not depend
    on the wind speed.

    Parameters
    ----------
    model : TurbineModel
        The turbine's model (its Cp spline).
    tsr : array_like
        Tip-speed ratios (-).
    pitch : float, optional
        Pitch (rad); the turbine's fine pitch by default.

    Returns
    -------
    numpy.ndarray
        ``K(lambda)`` (N m s^2), of ``tsr``'s shape.
    """
    turbine = model.turbine
    pitch = turbine.fine_pitch if pitch is None else pitch
    tsr = np.asarray(tsr, dtype=float)
    grid = np.vstack([tsr.ravel(), np.full(tsr.size, pitch)])
    cp = np.asarray(turbine.surface.function(grid)).ravel()
    return steady_gain(CASADI, rotor_constants(turbine), cp, tsr.ravel()).reshape(tsr.shape)


def _gain_scan(model: TurbineModel, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """``K(lambda)`` on a fine grid over the table (a property of the surface, kept in the
    model's cache)."""
    key = ("steady_state_brackets", pitch)
    if key not in model.cache:
        tsr = np.linspace(*model.turbine.surface.tsr_range, _BRACKET_POINTS)
        model.cache[key] = (tsr, gain_of_tsr(model, tsr, pitch))
    return model.cache[key]


@serialised
def largest_steady_gain(model: TurbineModel, pitch: float | None = None) -> float:
    """The largest gain with a steady state inside the Cp table.

    Parameters
    ----------
    model : TurbineModel
        The turbine's model.
    pitch : float, optional
        Pitch (rad); the turbine's fine pitch by default.

    Returns
    -------
    float
        The maximum of ``K(lambda)`` over the table's tip-speed ratios, on a scan grid of
        2001 points (N m s^2).
    """
    pitch = model.turbine.fine_pitch if pitch is None else float(pitch)
    return float(np.max(_gain_scan(model, pitch)[1]))


def _stable_brackets(model: TurbineModel, gains: np.ndarray, pitch: float) -> np.ndarray:
    """Tip-speed-ratio bracket midpoints of the stable steady state for each gain (NaN: none).

    The rotor accelerates where ``K(lambda) > K`` (aerodynamic torque above the generator's),
    so the stable steady state is a crossing of ``K(lambda) - K`` from positive to negative as
    lambda grows; the one at the highest lambda is the operating branch.
    """
    tsr, gain = _gain_scan(model, pitch)
    excess = gain[None, :] - gains[:, None]
    down = (excess[:, :-1] > 0) & (excess[:, 1:] <= 0)
    guess = np.full(gains.size, np.nan)
    for row in np.flatnonzero(down.any(axis=1)):
        i = np.flatnonzero(down[row])[-1]
        guess[row] = 0.5 * (tsr[i] + tsr[i + 1])
    return guess


@serialised
def steady_rotor_speed(
    model: TurbineModel,
    K: float | np.ndarray,
    V: float | np.ndarray,
    pitch: float | None = None,
) -> float | np.ndarray:
    """Stable steady rotor speed ``w_bar`` for the torque gain(s) ``K`` at wind speed(s) ``V``.

    A grid scan of the Cp spline brackets the stable root inside the table's TSR range (in
    lambda: once per gain, whatever the wind speed); the model's CasADi Newton rootfinder then
    solves ``dw/dt = 0`` to machine precision (vectorized over every (K, V) pair with
    ``Function.map``).

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    K : float or array_like
        Torque gain(s) (N m s^2), > 0.
    V : float or array_like
        Wind speed(s) (m/s), > 0, broadcast against ``K``.
    pitch : float, optional
        Pitch angle (rad); the turbine's fine pitch by default.

    Returns
    -------
    float or numpy.ndarray
        ``w_bar`` (rad/s): a float for a scalar ``K`` and ``V``, else an array of their
        broadcast shape.

    Raises
    ------
    ParameterTypeError
        If ``K`` or ``V`` is not real numbers (CasADi and SymPy symbols included).
    ParameterError
        If a gain or a wind speed is not finite and positive.
    NoSteadyStateError
        If for some gain no stable steady state lies inside the table's TSR range.
    """
    if np.ndim(V) == 0:
        V = positive("V", V)
    winds = finite_array("V", V)
    if np.any(winds <= 0):
        raise ParameterError("V", "finite wind speeds > 0 (m/s)", V)
    gains = np.atleast_1d(finite_array("K", K))
    if np.any(gains <= 0):
        raise ParameterError("K", "finite torque gains > 0 (N m s^2)", K)
    shape = np.broadcast_shapes(np.shape(K), np.shape(V))
    pitch = model.turbine.fine_pitch if pitch is None else float(pitch)
    radius = model.turbine.radius
    low, high = model.turbine.surface.tsr_range
    unique, index = np.unique(gains.ravel(), return_inverse=True)
    guess_unique = _stable_brackets(model, unique, pitch)
    if np.any(np.isnan(guess_unique)):
        bad = unique[np.isnan(guess_unique)][0]
        raise NoSteadyStateError(
            f"K = {bad:.6g} N m s^2 at V = {_speeds(winds)} m/s: no stable steady state inside "
            f"the table's TSR range [{low:g}, {high:g}]; the torque law K w^2 is above or below "
            f"the aerodynamic torque over the whole range"
        )
    guess = guess_unique[index].reshape(np.shape(K))
    gains, winds, guess = (
        np.broadcast_to(a, shape).ravel() for a in (gains.reshape(np.shape(K)), winds, guess)
    )
    n = gains.size
    solve = model.steady_state_rootfinder.map(n)
    params = np.vstack([gains, winds, np.full(n, pitch)])
    omega = np.asarray(solve(guess * winds / radius, params)).ravel()
    tsr = omega * radius / winds
    residual = np.asarray(model.rotor_dynamics.map(n)(omega, gains, winds, pitch)).ravel()
    ok = np.isfinite(omega) & (tsr >= low) & (tsr <= high) & (np.abs(residual) < 1e-9)
    if not np.all(ok):
        bad = int(np.flatnonzero(~ok)[0])
        raise NoSteadyStateError(
            f"K = {gains[bad]:.6g} N m s^2 at V = {winds[bad]:g} m/s: the rootfinder found no "
            f"steady state inside the table's TSR range [{low:g}, {high:g}]"
        )
    return omega.reshape(shape) if shape else float(omega[0])


def region2_flags(
    model: TurbineModel,
    K: float | np.ndarray,
    V: float,
    pitch: float | None = None,
    *,
    omega: float | np.ndarray | None = None,
) -> list[str]:
    """Why the steady states of the gains ``K`` lie outside region 2 (the turbine's limits).

    :meth:`~turbine_sym.plant.turbine.RegionLimits.flags` of their steady rotor speeds and
    generator powers: the same sentences as ``optimum`` and a run's ``flags``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    K : float or array_like
        Torque gain(s) (N m s^2), > 0.
    V : float
        Wind speed (m/s), > 0.
    pitch : float, optional
        Pitch angle (rad); the turbine's fine pitch by default.
    omega : float or array_like, optional
        The steady rotor speeds of ``K`` if already known (rad/s).

    Returns
    -------
    list of str
        One sentence per limit exceeded (by the fastest, the slowest or the most powerful
        of the states); empty inside region 2 or when the turbine's limits are not known.

    Raises
    ------
    NoSteadyStateError
        If a gain has no steady state (as :func:`steady_rotor_speed`).
    """
    return model.turbine.limits.flags(*steady_states(model, K, V, pitch, omega=omega))


def steady_states(
    model: TurbineModel,
    K: float | np.ndarray,
    V: float,
    pitch: float | None = None,
    *,
    omega: float | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The steady rotor speeds and generator powers of the gains ``K``: what
    :func:`region2_flags` checks against the turbine's limits.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    K : float or array_like
        Torque gain(s) (N m s^2), > 0.
    V : float
        Wind speed (m/s), > 0.
    pitch : float, optional
        Pitch angle (rad); the turbine's fine pitch by default.
    omega : float or array_like, optional
        The steady rotor speeds of ``K`` if already known (rad/s).

    Returns
    -------
    omega, power : numpy.ndarray
        Rotor speeds (rad/s) and generator powers (W), one per gain.

    Raises
    ------
    NoSteadyStateError
        If a gain has no steady state (as :func:`steady_rotor_speed`).
    """
    gains = np.atleast_1d(finite_array("K", K)).ravel()
    pitch = model.turbine.fine_pitch if pitch is None else float(pitch)
    if omega is None:
        omega = steady_rotor_speed(model, gains, V, pitch)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    power = model.power_outputs.map(gains.size)(omega, gains, V, pitch)[1]
    return omega, np.asarray(power, dtype=float).ravel()


def _speeds(winds: np.ndarray) -> str:
    """A wind speed, or the range of several, for a message (m/s)."""
    return f"{winds.min():g}" if winds.min() == winds.max() else f"{winds.min():g}-{winds.max():g}"
