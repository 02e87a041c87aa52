"""The symbolic turbine model: rotor and ``K w^2`` controller as named CasADi functions.

:func:`build_model` instantiates the equations of :mod:`turbine_sym.plant.equations` with
CasADi SX over the turbine's spline Cp surface and returns a :class:`TurbineModel` whose
attributes are named ``casadi.Function`` objects, with the plant Jacobians derived once. The
ESC (:mod:`turbine_sym.control.esc`) and the objectives' augmented systems
(:mod:`turbine_sym.control.objective_system`) are built from :meth:`TurbineModel.signals`,
so every equation has one source.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import casadi as ca

from ..native import serialised
from .degradation import get_degradation
from .equations import CASADI, RotorConstants, plant_signals
from .turbine import Turbine

__all__ = ["TurbineModel", "build_model", "degraded_model", "rotor_constants"]


@dataclass(frozen=True, eq=False)
class TurbineModel:
    """Named CasADi functions of one turbine (equations in :mod:`~turbine_sym.plant.equations`).

    Parameters
    ----------
    turbine : Turbine
        The parameters the functions were built from.
    tip_speed_ratio : casadi.Function
        ``(w [rad/s], V [m/s]) -> lambda [-]``.
    rotor_dynamics : casadi.Function
        ``(w, K [N m s^2], V, beta [rad]) -> dw_dt [rad/s^2]``.
    power_outputs : casadi.Function
        ``(w, K, V, beta) -> (P_r, P_g)`` in W.
    plant_jacobians : casadi.Function
        ``(w, K, V, beta) -> (A, B, C, D)`` of the state ``w``, input ``K`` and outputs
        ``[P_r, P_g]``: A (1/s), B (rad/s^2 per N m s^2), C (W s/rad), D (W per N m s^2).
    steady_state_rootfinder : casadi.Function
        Newton rootfinder of ``dw_dt(w; K, V, beta) = 0`` (scaled by ``tau_g / I``):
        ``(x0 = w guess, p = [K, V, beta]) -> x = w_bar``; see
        :func:`turbine_sym.plant.steady_state.steady_rotor_speed`.
    cache : dict
        Functions derived from the model on demand (objective systems, ESC loops), built
        once per model.
    """

    turbine: Turbine
    tip_speed_ratio: ca.Function
    rotor_dynamics: ca.Function
    power_outputs: ca.Function
    plant_jacobians: ca.Function
    steady_state_rootfinder: ca.Function
    cache: dict = field(default_factory=dict, repr=False)

    def signals(self, w, K, V, beta, cp=None) -> dict:
        """The plant's signals as CasADi expressions.

        Parameters
        ----------
        w : casadi.SX or casadi.MX or float
            Rotor speed (rad/s).
        K : casadi.SX or casadi.MX or float
            Torque gain (N m s^2).
        V : casadi.SX or casadi.MX or float
            Wind speed (m/s).
        beta : casadi.SX or casadi.MX or float
            Pitch (rad).
        cp : callable, optional
            ``cp(lambda, beta)`` in place of the Cp surface: another representation of it,
            such as its slice at a fixed pitch (:func:`~turbine_sym.plant.cp_slice.cp_slice`),
            or one degraded with parameters that are inputs of the loop; None: the turbine's
            own.

        Returns
        -------
        dict
            :func:`~turbine_sym.plant.equations.plant_signals`: ``lambda``, ``Cp``,
            ``tau_r``, ``tau_g``, ``P_r``, ``P_g``, ``dw_dt``.
        """
        return _signals(self.turbine, w, K, V, beta, cp)


def rotor_constants(turbine: Turbine) -> RotorConstants:
    """The rotor's constants of a turbine, as numbers.

    Parameters
    ----------
    turbine : Turbine
        The turbine.

    Returns
    -------
    RotorConstants
        Air density (kg/m^3), radius (m) and shaft inertia (kg m^2).
    """
    return RotorConstants(rho=turbine.rho, R=turbine.radius, I=turbine.inertia)


def _signals(turbine: Turbine, w, K, V, beta, cp=None) -> dict:
    surface = turbine.surface.cp if cp is None else cp
    return plant_signals(CASADI, rotor_constants(turbine), surface, w, K, V, beta)


def build_model(turbine: Turbine) -> TurbineModel:
    """Build the named CasADi functions of ``turbine``.

    Parameters
    ----------
    turbine : Turbine
        Air density, radius, inertia and Cp surface.

    Returns
    -------
    TurbineModel
        The finished model; its functions accept numbers, ``SX`` and ``MX``.
    """
    w, K, V, beta = (ca.SX.sym(n) for n in ("w", "K", "V", "beta"))
    s = _signals(turbine, w, K, V, beta)
    dw_dt, outputs = s["dw_dt"], ca.vertcat(s["P_r"], s["P_g"])
    plant_in, plant_names = [w, K, V, beta], ["w", "K", "V", "beta"]
    return TurbineModel(
        turbine=turbine,
        tip_speed_ratio=ca.Function(
            "tip_speed_ratio", [w, V], [s["lambda"]], ["w", "V"], ["lambda"]
        ),
        rotor_dynamics=ca.Function("rotor_dynamics", plant_in, [dw_dt], plant_names, ["dw_dt"]),
        power_outputs=ca.Function(
            "power_outputs", plant_in, [s["P_r"], s["P_g"]], plant_names, ["P_r", "P_g"]
        ),
        plant_jacobians=ca.Function(
            "plant_jacobians",
            plant_in,
            [
                ca.jacobian(dw_dt, w),
                ca.jacobian(dw_dt, K),
                ca.jacobian(outputs, w),
                ca.jacobian(outputs, K),
            ],
            plant_names,
            ["A", "B", "C", "D"],
        ),
        steady_state_rootfinder=ca.rootfinder(
            "steady_state",
            "newton",
            {"x": w, "p": ca.vertcat(K, V, beta), "g": dw_dt / (s["tau_g"] / turbine.inertia)},
            {"abstol": 1e-13, "max_iter": 50, "error_on_fail": False},
        ),
    )


@serialised
def degraded_model(model: TurbineModel, degradation: str, levels: Mapping[str, float]):
    """The model of a turbine degraded to some levels.

    Parameters
    ----------
    model : TurbineModel
        The model of the turbine as given.
    degradation : str
        A registered degradation model.
    levels : mapping
        Parameter name -> value; a parameter left out is clean.

    Returns
    -------
    TurbineModel
        ``model`` itself when every level is clean, else the degraded turbine's model, built
        once per levels (kept in ``model.cache``).

    Raises
    ------
    UnknownNameError, ParameterError
        For an unknown model or parameter, or a level outside its valid range.
    """
    record = get_degradation(degradation)
    values = {p.name: float(levels.get(p.name, p.clean)) for p in record.parameters}
    if all(values[p.name] == p.clean for p in record.parameters):
        return model
    key = ("degraded_model", record.name, tuple(values.items()))
    if key not in model.cache:
        model.cache[key] = build_model(model.turbine.degraded(record.name, **values))
    return model.cache[key]
