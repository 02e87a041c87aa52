"""Each objective's system from ``K`` to ``J``, as CasADi functions built from the registry.

For an objective with filter states ``x_f`` the system has the state ``x = [w, x_f]``, the
input ``K`` and the output ``J``: the objective's power in objective units (``P /
objective_scale``), or ``log(P / objective_scale)`` for log-power ESC. Its steady state, its
dynamics and the exact Jacobians ``A, B, C, D`` come from the model's signals and the
objective's record (:mod:`~turbine_sym.control.objectives`), so a registered objective is
linearized, averaged and simulated without touching any other module.

Inputs of every function: ``x``, ``K`` (N m s^2) and the operating parameters
``q = [V (m/s), beta (rad), Td (s), Kd (-), scale (W per unit)]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..native import serialised
from ..plant.equations import CASADI
from ..plant.model import TurbineModel
from ..plant.operating_point import OperatingPoint
from .objectives import Objective, get_objective, signal_map

__all__ = [
    "OPERATING_PARAMETERS",
    "ObjectiveSystem",
    "objective_signals",
    "objective_system",
    "operating_parameters",
]

#: Names of the operating parameters ``q``, in order.
OPERATING_PARAMETERS = ("V", "beta", "Td", "Kd", "scale")


def objective_signals(
    model: TurbineModel,
    objective: Objective,
    w: Any,
    filter_states: Mapping[str, Any],
    K: Any,
    V: Any,
    beta: Any,
    Td: Any,
    Kd: Any,
    measured: Mapping[str, Any] | None = None,
    cp: Any = None,
) -> dict[str, Any]:
    """The signals an objective's expressions see (see :mod:`~turbine_sym.control.objectives`).

    Parameters
    ----------
    model : TurbineModel
        The turbine.
    objective : Objective
        The objective (its record; the signals do not depend on it beyond its filter
        states).
    w : expression or float
        Rotor speed (rad/s).
    filter_states : mapping
        The objective's filter states by name.
    K : expression or float
        Torque gain (N m s^2).
    V : expression or float
        Wind speed (m/s).
    beta : expression or float
        Pitch (rad).
    Td, Kd : expression or float
        Filtered-derivative time constant (s) and gain (-).
    measured : mapping or None
        Replaces measured signals (``w``, ``P_g``) by what a sensor reports; the plant
        itself always runs on the true values.
    cp : callable or None
        Replaces the Cp surface (see :meth:`~turbine_sym.plant.model.TurbineModel.signals`).

    Returns
    -------
    dict
        Signal name -> CasADi expression or value (the table of
        :mod:`~turbine_sym.control.objectives`).
    """
    return signal_map(
        model.signals(w, K, V, beta, cp),
        w=w,
        K=K,
        V=V,
        I=model.turbine.inertia,
        Td=Td,
        Kd=Kd,
        filter_states=filter_states,
        measured=measured,
    )


def objective_value(power: Any, log_power: bool, scale: Any) -> Any:
    """What the ESC is fed: ``P / scale``, or ``log(P / scale)`` for log-power ESC."""
    value = power / scale
    return CASADI.log(value) if log_power else value


@dataclass(frozen=True)
class ObjectiveSystem:
    """The system from ``K`` to one objective (see the module docstring).

    Parameters
    ----------
    objective : Objective
        The registry record.
    log_power : bool
        Whether the output is ``log(P / scale)``.
    state_names : tuple of str
        ``("w", *filter states)``.
    dynamics : casadi.Function
        ``(x, K, q) -> dx_dt``.
    output : casadi.Function
        ``(x, K, q) -> J``.
    steady_state : casadi.Function
        ``(w_bar, K, q) -> x_bar``: every filter at rest on its input.
    jacobians : casadi.Function
        ``(x, K, q) -> (A, B, C, D)``.
    """

    objective: Objective
    log_power: bool
    state_names: tuple[str, ...]
    dynamics: ca.Function
    output: ca.Function
    steady_state: ca.Function
    jacobians: ca.Function


@serialised
def objective_system(model: TurbineModel, name: str, log_power: bool = False) -> ObjectiveSystem:
    """The :class:`ObjectiveSystem` of objective ``name`` (built once per model).

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    name : str
        A registered objective.
    log_power : bool
        Log-power output.

    Returns
    -------
    ObjectiveSystem
        The system, cached on ``model``.
    """
    objective = get_objective(name)
    key = ("objective_system", objective, log_power)
    if key not in model.cache:
        model.cache[key] = _build(model, objective, log_power)
    return model.cache[key]


def operating_parameters(
    op: OperatingPoint, *, pitch: float, scale: float, V: float | None = None
) -> np.ndarray:
    """The parameter vector ``q`` of an objective system, by name, in
    :data:`OPERATING_PARAMETERS` order.

    Parameters
    ----------
    op : OperatingPoint
        Wind speed and filtered derivative (``Td``, ``Kd``).
    pitch : float
        The pitch (rad), already resolved for the turbine.
    scale : float
        Watts per objective unit.
    V : float, optional
        A wind speed (m/s) that replaces ``op.V`` (a run's wind at t = 0).

    Returns
    -------
    numpy.ndarray
        ``q``.
    """
    values = {
        "V": op.V if V is None else V,
        "beta": pitch,
        "Td": op.Td,
        "Kd": op.Kd,
        "scale": scale,
    }
    return np.array([values[name] for name in OPERATING_PARAMETERS], dtype=float)


def _build(model: TurbineModel, objective: Objective, log_power: bool) -> ObjectiveSystem:
    names = ("w", *objective.state_names)
    x = ca.SX.sym("x", len(names))
    K = ca.SX.sym("K")
    q = ca.SX.sym("q", len(OPERATING_PARAMETERS))
    V, beta, Td, Kd, scale = ca.vertsplit(q)
    w, *filters = ca.vertsplit(x)
    states = dict(zip(objective.state_names, filters, strict=True))
    signals = objective_signals(model, objective, w, states, K, V, beta, Td, Kd)
    rates = [f.rate(signals) for f in objective.filters]
    dx = ca.vertcat(signals["dw_dt"], *rates)
    J = objective_value(objective.power(signals), log_power, scale)

    w_bar = ca.SX.sym("w_bar")
    rest = objective_signals(model, objective, w_bar, {}, K, V, beta, Td, Kd)
    steady = [w_bar, *objective.steady_filter_states(rest).values()]

    inputs, labels = [x, K, q], ["x", "K", "q"]
    return ObjectiveSystem(
        objective=objective,
        log_power=log_power,
        state_names=names,
        dynamics=ca.Function(f"{objective.name}_dynamics", inputs, [dx], labels, ["dx_dt"]),
        output=ca.Function(f"{objective.name}_output", inputs, [J], labels, ["J"]),
        steady_state=ca.Function(
            f"{objective.name}_steady_state",
            [w_bar, K, q],
            [ca.vertcat(*steady)],
            ["w_bar", "K", "q"],
            ["x_bar"],
        ),
        jacobians=ca.Function(
            f"{objective.name}_jacobians",
            inputs,
            [ca.jacobian(dx, x), ca.jacobian(dx, K), ca.jacobian(J, x), ca.jacobian(J, K)],
            labels,
            ["A", "B", "C", "D"],
        ),
    )
