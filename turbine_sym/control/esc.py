"""The dither-demodulation extremum seeking loop around the plant, as parametric CasADi functions.

Loop, with ``tau = t - t_on`` the time since switch-on and ``on`` = 1 after it::

    K        = K_tilde + on Ad sin(wd tau)                  torque gain fed to the K w^2 law
    J        = objective(w, filter states, K) / scale       (or its log), see the registry
    dz/dt    = wH (J - z),          y_H = J - z             high-pass s / (s + wH)
    dx_L/dt  = wL (on y_H sin(wd tau + psi) - x_L)          demodulation, low-pass wL / (s + wL)
    dK_tilde/dt = on kappa x_L                              integrator

The dither starts at zero phase at switch-on, so ``K`` is continuous there. Every setting is
an input of the functions (:data:`LOOP_PARAMETERS`), so one loop per turbine and objective
serves every run and every sweep; :func:`loop_parameters` maps settings to that vector. The
wind speed is an exogenous input (:data:`EXOGENOUS`), so it may vary in time; a loop built for a
degradation model (:mod:`~turbine_sym.plant.degradation`) takes that model's parameters as
further exogenous inputs, its Cp degraded by them as they change; a loop built with sensor
noise (``noise=True``) takes the noises of the measured signals last (:data:`NOISE_INPUTS`):
the objective sees ``w + n_w`` and ``P_g + n_P``, the plant the true signals.

A loop built for one fixed pitch (``esc_loop(..., pitch=beta)``) evaluates the Cp surface
through its slice at that pitch (:mod:`~turbine_sym.plant.cp_slice`): the same spline, cheaper
in compiled code; its ``beta`` parameter is then unused.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..native import serialised
from ..plant.cp_slice import cp_slice
from ..plant.degradation import DegradationModel, DegradedSurface, get_degradation
from ..plant.model import TurbineModel
from .objective_system import objective_signals, objective_value
from .objectives import FilterState, Objective, get_objective
from .sensors import NOISE_CHANNELS
from .settings import ESCSettings

__all__ = [
    "EXOGENOUS",
    "LOOP_PARAMETERS",
    "NOISE_INPUTS",
    "ESCLoop",
    "esc_loop",
    "loop_parameters",
    "loop_surface",
]

#: The loop's parameters, in order (SI units, psi in rad, ``on`` 0 or 1).
LOOP_PARAMETERS = (
    "omega_d",
    "amplitude",
    "psi",
    "kappa",
    "omega_h",
    "omega_l",
    "beta",
    "Td",
    "Kd",
    "objective_scale",
    "t_on",
    "on",
)

#: The loop's exogenous inputs, in order (a loop built for a degradation model appends that
#: model's parameters).
EXOGENOUS = ("V",)

#: The exogenous inputs a loop with sensor noise appends: the noise of each measured signal
#: (rad/s, W), in the order of :data:`~turbine_sym.control.sensors.NOISE_CHANNELS`.
NOISE_INPUTS = tuple(f"{channel}_noise" for channel in NOISE_CHANNELS)

#: The loop's own states after the plant and the objective's filters.
CONTROLLER_STATES = ("z_high_pass", "x_low_pass", "K_tilde")


@dataclass(frozen=True)
class ESCLoop:
    """The closed loop of one objective around one turbine.

    Parameters
    ----------
    objective : Objective
        The registry record.
    log_power : bool
        Whether the ESC is fed ``log(J)``.
    state_names : tuple of str
        ``("w", *filter states, "z_high_pass", "x_low_pass", "K_tilde")``.
    filters : tuple of (int, FilterState)
        The objective's filter states with their index in the state vector.
    rhs : casadi.Function
        ``(x, t [s], p, u) -> dx_dt``, ``p`` in :data:`LOOP_PARAMETERS` order, ``u`` in
        ``exogenous`` order.
    signals : casadi.Function
        ``(x, t, p, u) -> (K [N m s^2], J [objective units], P_r [W], P_g [W])``.
    filter_inputs : casadi.Function
        ``(x, t, p, u) -> (inputs, time_constants)`` of the filter states, in ``filters``
        order: each filter's ``u`` and ``T`` (s) of ``dx/dt = (u - x) / T``.
    pitch : float or None
        The fixed pitch (rad) the Cp surface is sliced at, or None (the 2-D surface, the
        pitch a parameter).
    exogenous : tuple of str
        The exogenous inputs ``u``: :data:`EXOGENOUS`, then the degradation's parameters, then
        (with noise) :data:`NOISE_INPUTS`.
    degradation : str or None
        The degradation model whose parameters are inputs (None: the turbine's own surface).
    noise : bool
        Whether the measured signals carry the noise inputs.
    """

    objective: Objective
    log_power: bool
    state_names: tuple[str, ...]
    filters: tuple[tuple[int, FilterState], ...]
    rhs: ca.Function
    signals: ca.Function
    filter_inputs: ca.Function
    pitch: float | None = None
    exogenous: tuple[str, ...] = EXOGENOUS
    degradation: str | None = None
    noise: bool = False


def loop_parameters(settings: ESCSettings, model: TurbineModel, *, on: float) -> np.ndarray:
    """The parameter vector of the loop for ``settings``.

    Parameters
    ----------
    settings : ESCSettings
        Resolved settings (amplitude and kappa set).
    model : TurbineModel
        The turbine (for its fine pitch when ``settings.pitch_deg`` is None).
    on : float
        The ``on`` parameter: 0 before switch-on, 1 after.

    Returns
    -------
    numpy.ndarray
        The values of :data:`LOOP_PARAMETERS`, in order (SI units, psi in rad).

    Raises
    ------
    ParameterError
        If the amplitude or kappa is unset (see
        :func:`~turbine_sym.linear.design.resolve_settings`).
    """
    if not settings.is_resolved:
        raise ParameterError(
            "amplitude/kappa",
            "both set (resolve_settings fills them for a turbine)",
            (settings.amplitude, settings.kappa),
        )
    values = {
        "omega_d": settings.omega_d,
        "amplitude": settings.amplitude,
        "psi": settings.psi,
        "kappa": settings.kappa,
        "omega_h": settings.high_pass_corner,
        "omega_l": settings.low_pass_corner,
        "beta": settings.operating_point.pitch(model.turbine),
        "Td": settings.Td,
        "Kd": settings.Kd,
        "objective_scale": settings.objective_scale,
        "t_on": settings.t_on,
        "on": on,
    }
    return np.array([values[name] for name in LOOP_PARAMETERS], dtype=float)


@serialised
def esc_loop(
    model: TurbineModel,
    objective: str,
    log_power: bool = False,
    *,
    pitch: float | None = None,
    degradation: str | None = None,
    noise: bool = False,
) -> ESCLoop:
    """The ESC loop of ``objective`` around ``model`` (built once per model and objective).

    Parameters
    ----------
    model : TurbineModel
        The turbine.
    objective : str
        A registered objective.
    log_power : bool
        Feed ``log(J)`` to the ESC.
    pitch : float, optional
        Build the loop for this fixed pitch (rad), with the Cp surface sliced there.
    degradation : str, optional
        A registered degradation model whose parameters become exogenous inputs after the
        wind speed, degrading the turbine's surface as they change; None: the surface as it
        is.
    noise : bool
        Take the noises of the measured signals as the last exogenous inputs.

    Returns
    -------
    ESCLoop
        The loop, cached on ``model`` (the same object for the same arguments).
    """
    record = get_objective(objective)
    degraded = None if degradation is None else get_degradation(degradation)
    key = ("esc_loop", record, log_power, pitch, degradation, noise)
    if key not in model.cache:
        surface = loop_surface(model, pitch, degradation)
        model.cache[key] = _build(model, record, log_power, surface, pitch, degraded, noise)
    return model.cache[key]


def loop_surface(
    model: TurbineModel, pitch: float | None = None, degradation: str | None = None
) -> Callable[[Mapping[str, Any]], Callable | None]:
    """The Cp surface a loop evaluates, as a function of its exogenous inputs.

    Parameters
    ----------
    model : TurbineModel
        The turbine.
    pitch : float or None
        A fixed pitch (rad): the surface's slice there; None: the 2-D surface.
    degradation : str or None
        A registered degradation model whose parameters, read from the inputs, degrade the
        surface; None: the surface as it is.

    Returns
    -------
    callable
        ``inputs -> cp``: from the exogenous inputs by name to a callable
        ``cp(lambda, beta)``, or to None for the turbine's own 2-D surface.
    """
    base = None if pitch is None else _slice(model, pitch)
    if degradation is None:
        return lambda inputs: base
    degraded = get_degradation(degradation)
    clean = model.turbine.surface.cp if base is None else base

    def surface(inputs: Mapping[str, Any]) -> Callable:
        levels = {n: inputs[n] for n in degraded.parameter_names}

        def degraded_cp(tsr, pitch_):
            """The loop's Cp degraded by the input levels."""
            return degraded.cp(clean, tsr, pitch_, levels)

        return degraded_cp

    return surface


def _slice(model: TurbineModel, pitch: float) -> Callable:
    key = ("cp_slice", pitch)
    if key not in model.cache:
        model.cache[key] = _pitch_slice(model.turbine.surface, pitch)
    return model.cache[key]


def _pitch_slice(surface, pitch: float) -> Callable:
    """The surface at ``pitch`` as a callable ``cp(lambda, beta)``: its spline slice; for a
    degraded surface (not a spline on the table's knots) the degradation applied to the slice
    of its clean surface."""
    if not isinstance(surface, DegradedSurface):
        return cp_slice(surface, pitch)
    clean = _pitch_slice(surface.clean, pitch)

    def cp(tsr, _pitch=None):
        """The degraded Cp at the fixed pitch."""
        return surface.degradation.cp(clean, tsr, pitch)

    return cp


def _build(
    model: TurbineModel,
    objective: Objective,
    log_power: bool,
    surface: Callable[[Mapping[str, Any]], Callable | None],
    pitch: float | None,
    degraded: DegradationModel | None,
    noise: bool,
) -> ESCLoop:
    names = ("w", *objective.state_names, *CONTROLLER_STATES)
    exogenous = (
        EXOGENOUS
        + (() if degraded is None else degraded.parameter_names)
        + (NOISE_INPUTS if noise else ())
    )
    x = ca.SX.sym("x", len(names))
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", len(LOOP_PARAMETERS))
    u = ca.SX.sym("u", len(exogenous))
    state = dict(zip(names, ca.vertsplit(x), strict=True))
    par = dict(zip(LOOP_PARAMETERS, ca.vertsplit(p), strict=True))
    inputs = dict(zip(exogenous, ca.vertsplit(u), strict=True))
    V = inputs["V"]
    cp = surface(inputs)

    tau = t - par["t_on"]
    gain = state["K_tilde"] + par["on"] * par["amplitude"] * ca.sin(par["omega_d"] * tau)
    filters = {name: state[name] for name in objective.state_names}
    point = (gain, V, par["beta"], par["Td"], par["Kd"])
    true = objective_signals(model, objective, state["w"], filters, *point, cp=cp)
    measured = None
    if noise:
        measured = {
            "w": state["w"] + inputs["w_noise"],
            "P_g": true["P_g"] + inputs["P_g_noise"],
        }
    signals = objective_signals(
        model, objective, state["w"], filters, *point, measured=measured, cp=cp
    )
    J = objective_value(objective.power(signals), log_power, par["objective_scale"])
    high_passed = J - state["z_high_pass"]
    demodulation = ca.sin(par["omega_d"] * tau + par["psi"])
    rates = {
        "w": true["dw_dt"],
        "z_high_pass": par["omega_h"] * high_passed,
        "x_low_pass": par["omega_l"]
        * (par["on"] * high_passed * demodulation - state["x_low_pass"]),
        "K_tilde": par["on"] * par["kappa"] * state["x_low_pass"],
    }
    inputs = [f.input(signals) for f in objective.filters]
    constants = [f.time_constant(signals) for f in objective.filters]
    for f in objective.filters:
        rates[f.name] = f.rate(signals)
    args, labels = [x, t, p, u], ["x", "t", "p", "u"]
    return ESCLoop(
        objective=objective,
        log_power=log_power,
        state_names=names,
        filters=tuple((names.index(f.name), f) for f in objective.filters),
        rhs=ca.Function(
            "esc_rhs", args, [ca.vertcat(*(rates[n] for n in names))], labels, ["dx_dt"]
        ),
        signals=ca.Function(
            "esc_signals",
            args,
            [gain, J, true["P_r"], true["P_g"]],
            labels,
            ["K", "J", "P_r", "P_g"],
        ),
        filter_inputs=ca.Function(
            "esc_filter_inputs",
            args,
            [ca.vertcat(*inputs), ca.vertcat(*constants)],
            labels,
            ["inputs", "time_constants"],
        ),
        pitch=pitch,
        exogenous=exogenous,
        degradation=None if degraded is None else degraded.name,
        noise=noise,
    )
