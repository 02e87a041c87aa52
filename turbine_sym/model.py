"""The symbolic turbine model: rotor, K w^2 controller and filtered derivative, in CasADi.

:func:`build_model` returns a :class:`TurbineModel` whose attributes are named
``casadi.Function`` objects (named inputs and outputs), with the Jacobians of the linearization
derived once. Every equation is written here once; the ESC, the steady state, the optimum and
the linearization all call these functions.

Equations (SI units)::

    lambda = w R / V
    tau_r  = 1/2 rho A R V^2 Cp(lambda, beta) / lambda        P_r = tau_r w = Cp 1/2 rho A V^3
    I dw/dt = tau_r - K w^2                                   P_g = K w^3
    dwf/dt = (Kd w - wf) / Td = a_hat                         P_r_hat = I w a_hat + P_g
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .turbine import Turbine

__all__ = ["TurbineModel", "build_model"]


@dataclass(frozen=True)
class TurbineModel:
    """Named CasADi functions of one turbine (see the module docstring for the equations).

    Attributes
    ----------
    turbine : Turbine
        The parameters the functions were built from.
    tip_speed_ratio : casadi.Function
        ``(w [rad/s], V [m/s]) -> lambda [-]``.
    rotor_dynamics : casadi.Function
        ``(w, K [N m s^2], V, beta [rad]) -> dw_dt [rad/s^2]``.
    power_outputs : casadi.Function
        ``(w, K, V, beta) -> (P_r, P_g)`` in W.
    augmented_dynamics : casadi.Function
        ``(x = [w, wf], K, V, beta, Td [s], Kd [-]) -> dx_dt``.
    estimated_power : casadi.Function
        ``(x, K, V, beta, Td, Kd) -> P_r_hat`` in W.
    plant_jacobians : casadi.Function
        ``(w, K, V, beta) -> (A, B, C, D)`` of the state ``w``, input ``K`` and outputs
        ``[P_r, P_g]``: A (1/s), B (rad/s^2 per N m s^2), C (W s/rad), D (W per N m s^2).
    augmented_jacobians : casadi.Function
        ``(x, K, V, beta, Td, Kd) -> (A, B, C, D)`` of the state ``[w, wf]`` and output
        ``P_r_hat``.
    steady_state_rootfinder : casadi.Function
        Newton rootfinder of ``dw_dt(w; K, V, beta) = 0``: ``(x0 = w guess, p = [K, V, beta])
        -> x = w_bar``; see :func:`turbine_sym.steady_state.steady_rotor_speed`.
    """

    turbine: Turbine
    tip_speed_ratio: ca.Function
    rotor_dynamics: ca.Function
    power_outputs: ca.Function
    augmented_dynamics: ca.Function
    estimated_power: ca.Function
    plant_jacobians: ca.Function
    augmented_jacobians: ca.Function
    steady_state_rootfinder: ca.Function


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
    rho, radius, inertia, area = turbine.rho, turbine.radius, turbine.inertia, turbine.area
    w, wf, K, V, beta, Td, Kd = (ca.SX.sym(n) for n in ("w", "wf", "K", "V", "beta", "Td", "Kd"))

    lam = w * radius / V
    cp = turbine.surface.cp(lam, beta)
    tau_r = 0.5 * rho * area * radius * V**2 * cp / lam
    p_r = 0.5 * rho * area * V**3 * cp
    p_g = K * w**3
    dw_dt = (tau_r - K * w**2) / inertia
    a_hat = (Kd * w - wf) / Td
    p_r_hat = inertia * w * a_hat + p_g
    x = ca.vertcat(w, wf)
    dx_dt = ca.vertcat(dw_dt, a_hat)
    outputs = ca.vertcat(p_r, p_g)

    plant_in, plant_names = [w, K, V, beta], ["w", "K", "V", "beta"]
    aug_in, aug_names = [x, K, V, beta, Td, Kd], ["x", "K", "V", "beta", "Td", "Kd"]
    return TurbineModel(
        turbine=turbine,
        tip_speed_ratio=ca.Function("tip_speed_ratio", [w, V], [lam], ["w", "V"], ["lambda"]),
        rotor_dynamics=ca.Function("rotor_dynamics", plant_in, [dw_dt], plant_names, ["dw_dt"]),
        power_outputs=ca.Function(
            "power_outputs", plant_in, [p_r, p_g], plant_names, ["P_r", "P_g"]
        ),
        augmented_dynamics=ca.Function("augmented_dynamics", aug_in, [dx_dt], aug_names, ["dx_dt"]),
        estimated_power=ca.Function("estimated_power", aug_in, [p_r_hat], aug_names, ["P_r_hat"]),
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
        augmented_jacobians=ca.Function(
            "augmented_jacobians",
            aug_in,
            [
                ca.jacobian(dx_dt, x),
                ca.jacobian(dx_dt, K),
                ca.jacobian(p_r_hat, x),
                ca.jacobian(p_r_hat, K),
            ],
            aug_names,
            ["A", "B", "C", "D"],
        ),
        steady_state_rootfinder=ca.rootfinder(
            "steady_state",
            "newton",
            {"x": w, "p": ca.vertcat(K, V, beta), "g": dw_dt * inertia / (K * w**2)},
            {"abstol": 1e-13, "max_iter": 50, "error_on_fail": False},
        ),
    )
