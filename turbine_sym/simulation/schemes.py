"""Fixed-step schemes for the ESC loop, as CasADi step functions, and the rule that picks one.

Every scheme builds, from an :class:`~turbine_sym.control.esc.ESCLoop`, one step function ::

    step(x, t [s], h [s], on, p, u_start, u_end) -> (x_next, eta)

with the step ``h``, the switch ``on`` and the loop's parameters ``p`` as inputs (so one
compiled function serves every setting and step), the exogenous inputs linear from
``u_start`` at ``t`` to ``u_end`` at ``t + h``, and ``eta`` an estimate of the implicit
iteration's remaining error relative to ``1 + |x|`` (0 for the explicit schemes).

Schemes (:data:`SCHEMES`), in the order :func:`choose_scheme` tries them:

``rk4``
    The classical 4th-order Runge-Kutta scheme on every state. Chosen when the objective has
    no filter states, or every filter's time constant is at least :data:`RK4_RATIO` steps
    (RK4 is stable for ``h < 2.78 T``).
``exprk4``
    RK4 on the slow states; each filter state ``dx/dt = (u - x) / T`` updated exactly, as the
    convolution of its input's cubic Taylor polynomial (value, first and second time
    derivative along the flow at the stage, third from the change of the second over the
    step) with ``exp(-t / T)``. Chosen when every filter is at least :data:`EXP_RATIO` times
    faster than the step (the filtered derivative, ``Td = 0.01`` s, at 1-s steps): the
    filter then sits on its slow manifold ``x = u - T u' + T^2 u'' - ...``, which the update
    reproduces to ``O(T^4)``. It assumes a filter's input does not depend on filter states.
``radau2``
    The 2-stage Radau IIA scheme (order 3, L-stable) with three simplified Newton iterations
    on the exact Jacobian at the step start. Chosen otherwise: correct for any time constant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..control.esc import ESCLoop
from ..registry import Registry

__all__ = ["EXP_RATIO", "RK4_RATIO", "SCHEMES", "Scheme", "choose_scheme", "get_scheme"]

#: RK4 handles a filter whose time constant is at least this many steps.
RK4_RATIO = 5.0

#: The exponential scheme handles filters at least this many times faster than the step.
EXP_RATIO = 50.0

#: Simplified-Newton iterations of the implicit scheme.
NEWTON_ITERATIONS = 3


@dataclass(frozen=True)
class Scheme:
    """One fixed-step scheme.

    Parameters
    ----------
    name : str
        Registry key (``ESCSettings.scheme``).
    description : str
        One line: what it is.
    build : callable
        ``(loop) -> step`` (see the module docstring).
    chosen_when : callable
        ``(time_constants [s], h [s]) -> bool``: whether :func:`choose_scheme` picks it.
    reason : str
        Why it is picked, for the run's record.
    """

    name: str
    description: str
    build: Callable[[ESCLoop], ca.Function]
    chosen_when: Callable[[np.ndarray, float], bool]
    reason: str


def _symbols(loop: ESCLoop):
    n = len(loop.state_names)
    return (
        ca.SX.sym("x", n),
        ca.SX.sym("t"),
        ca.SX.sym("h"),
        ca.SX.sym("on"),
        ca.SX.sym("p", len(loop.parameter_names)),
        ca.SX.sym("u_start", len(loop.exogenous)),
        ca.SX.sym("u_end", len(loop.exogenous)),
    )


def _switched(loop: ESCLoop, p: ca.SX, on: ca.SX) -> ca.SX:
    """``p`` with its ``on`` entry replaced by the step's switch."""
    i = loop.parameter_names.index("on")
    return ca.vertcat(p[:i], on, p[i + 1 :])


def _step_function(args, x_next, eta) -> ca.Function:
    return ca.Function(
        "step",
        list(args),
        [ca.cse(x_next), ca.cse(eta)],
        ["x", "t", "h", "on", "p", "u_start", "u_end"],
        ["x_next", "eta"],
    )


def _build_rk4(loop: ESCLoop) -> ca.Function:
    args = x, t, h, on, p, ua, ub = _symbols(loop)
    q, um = _switched(loop, p, on), (ua + ub) / 2
    k1 = loop.rhs(x, t, q, ua)
    k2 = loop.rhs(x + h / 2 * k1, t + h / 2, q, um)
    k3 = loop.rhs(x + h / 2 * k2, t + h / 2, q, um)
    k4 = loop.rhs(x + h * k3, t + h, q, ub)
    return _step_function(args, x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), ca.SX(0))


def _jets(loop: ESCLoop) -> ca.Function:
    """``(x, t, p, u, du_dt) -> (u_f, u_f', u_f'', T)`` of the filters: each input and its
    first two time derivatives along the loop's flow, and the time constants."""
    n = len(loop.state_names)
    x, t = ca.SX.sym("x", n), ca.SX.sym("t")
    p, u = ca.SX.sym("p", len(loop.parameter_names)), ca.SX.sym("u", len(loop.exogenous))
    du = ca.SX.sym("du", len(loop.exogenous))
    inputs, constants = loop.filter_inputs(x, t, p, u)
    point = ca.vertcat(x, t, u)
    flow = ca.vertcat(loop.rhs(x, t, p, u), 1, du)
    first = ca.jtimes(inputs, point, flow)
    second = ca.jtimes(first, point, flow)
    return ca.Function("filter_jets", [x, t, p, u, du], [inputs, first, second, constants])


def _exponential_update(start, value, slope, curvature, curvature_start, D, T):
    """Exact solution at ``D`` of ``dx/dt = (u - x) / T``, ``x(0) = start``, for the cubic
    ``u`` with value, slope and curvature at ``D`` and third derivative
    ``(curvature - curvature_start) / D``: the particular solution
    ``x_p = u - T u' + T^2 u'' - T^3 u'''`` plus the decaying ``(start - x_p(0)) e^(-D/T)``."""
    third = (curvature - curvature_start) / D
    at_end = value - T * slope + T**2 * curvature - T**3 * third
    u0 = value - slope * D + curvature * D**2 / 2 - third * D**3 / 6
    du0 = slope - curvature * D + third * D**2 / 2
    ddu0 = curvature - third * D
    at_start = u0 - T * du0 + T**2 * ddu0 - T**3 * third
    return at_end + (start - at_start) * ca.exp(-D / T)


def _build_exprk4(loop: ESCLoop) -> ca.Function:
    args = x, t, h, on, p, ua, ub = _symbols(loop)
    q, du = _switched(loop, p, on), (ub - ua) / h
    n = len(loop.state_names)
    fast = [i for i, _ in loop.filters]
    slow = [i for i in range(n) if i not in fast]
    jets = _jets(loop)
    x_f = ca.vertcat(*(x[i] for i in fast))
    _, _, curvature_start, _ = jets(x, t, q, ua, du)

    def full(y: ca.SX, D) -> ca.SX:
        """The state at a stage ``D`` into the step: slow states ``y``, filters updated."""
        parts = [None] * n
        for k, i in enumerate(slow):
            parts[i] = y[k]
        for i in fast:
            parts[i] = x[i]  # the jets do not depend on filter states (module docstring)
        guess = ca.vertcat(*parts)
        value, slope, curvature, T = jets(guess, t + D, q, ua + du * D, du)
        filtered = _exponential_update(x_f, value, slope, curvature, curvature_start, D, T)
        for k, i in enumerate(fast):
            parts[i] = filtered[k]
        return ca.vertcat(*parts)

    def rate(state: ca.SX, D) -> ca.SX:
        r = loop.rhs(state, t + D, q, ua + du * D)
        return ca.vertcat(*(r[i] for i in slow))

    y0 = ca.vertcat(*(x[i] for i in slow))
    k1 = rate(x, 0)
    k2 = rate(full(y0 + h / 2 * k1, h / 2), h / 2)
    k3 = rate(full(y0 + h / 2 * k2, h / 2), h / 2)
    k4 = rate(full(y0 + h * k3, h), h)
    return _step_function(args, full(y0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), h), ca.SX(0))


def _lu(matrix: ca.SX) -> list[list[ca.SX]]:
    """Dense LU factors (no pivoting) of a symbolic matrix, skipping structural zeros.

    The Newton matrix ``I - h A (x) J`` has a dominant diagonal for the stiff states, which
    is why no pivoting is needed."""
    n = matrix.shape[0]
    a = [[matrix[i, j] for j in range(n)] for i in range(n)]
    for k in range(n):
        for i in range(k + 1, n):
            if a[i][k].is_zero():
                continue
            factor = a[i][k] / a[k][k]
            a[i][k] = factor
            for j in range(k + 1, n):
                if not a[k][j].is_zero():
                    a[i][j] = a[i][j] - factor * a[k][j]
    return a


def _lu_solve(a: list[list[ca.SX]], b: ca.SX) -> ca.SX:
    n = len(a)
    y = [b[i] for i in range(n)]
    for i in range(n):
        for j in range(i):
            if not a[i][j].is_zero():
                y[i] = y[i] - a[i][j] * y[j]
    for i in reversed(range(n)):
        for j in range(i + 1, n):
            if not a[i][j].is_zero():
                y[i] = y[i] - a[i][j] * y[j]
        y[i] = y[i] / a[i][i]
    return ca.vertcat(*y)


def _build_radau2(loop: ESCLoop) -> ca.Function:
    args = x, t, h, on, p, ua, ub = _symbols(loop)
    q, du = _switched(loop, p, on), (ub - ua) / h
    n = len(loop.state_names)
    A = ((5 / 12, -1 / 12), (3 / 4, 1 / 4))
    c = (1 / 3, 1.0)
    f0 = loop.rhs(x, t, q, ua)
    jacobian = ca.jacobian(loop.rhs(x, t, q, ua), x)
    eye = ca.SX.eye(n)
    newton = ca.vertcat(
        ca.horzcat(eye - h * A[0][0] * jacobian, -h * A[0][1] * jacobian),
        ca.horzcat(-h * A[1][0] * jacobian, eye - h * A[1][1] * jacobian),
    )
    factors = _lu(newton)
    Z = [c[0] * h * f0, c[1] * h * f0]
    scale = ca.vertcat(1 + ca.fabs(x), 1 + ca.fabs(x))
    norms = []
    for _ in range(NEWTON_ITERATIONS):
        F = [loop.rhs(x + Z[i], t + c[i] * h, q, ua + du * c[i] * h) for i in range(2)]
        residual = ca.vertcat(*(Z[i] - h * (A[i][0] * F[0] + A[i][1] * F[1]) for i in range(2)))
        dZ = _lu_solve(factors, -residual)
        Z = [Z[0] + dZ[:n], Z[1] + dZ[n:]]
        norms.append(ca.mmax(ca.fabs(dZ) / scale))
    # Remaining iteration error theta / (1 - theta) |dZ| with the contraction theta of the
    # last two corrections (Hairer & Wanner IV.8); infinite when it does not contract.
    theta = norms[-1] / (norms[-2] + 1e-300)
    eta = ca.if_else(
        norms[-1] < 1e-12,
        norms[-1],
        ca.if_else(theta < 0.9, theta / (1 - theta) * norms[-1], math.inf),
    )
    return _step_function(args, x + Z[1], eta)  # stiffly accurate: the last stage


#: The schemes by name, in the order :func:`choose_scheme` tries them.
SCHEMES: Registry[Scheme] = Registry("scheme", Scheme)
for _scheme in (
    Scheme(
        "rk4",
        "classical Runge-Kutta, order 4, explicit",
        _build_rk4,
        lambda T, h: T.size == 0 or bool(np.min(T) >= RK4_RATIO * h),
        f"no filter state faster than {RK4_RATIO:g} steps",
    ),
    Scheme(
        "exprk4",
        "RK4 on the slow states, exact exponential update of the filter states",
        _build_exprk4,
        lambda T, h: bool(np.max(T) * EXP_RATIO <= h),
        f"every filter state at least {EXP_RATIO:g} times faster than the step",
    ),
    Scheme(
        "radau2",
        "2-stage Radau IIA, order 3, L-stable, three simplified Newton iterations",
        _build_radau2,
        lambda T, h: True,
        "filter states neither slow nor much faster than the step (L-stable scheme)",
    ),
):
    SCHEMES.register(_scheme)
del _scheme


def get_scheme(name: object) -> Scheme:
    """The registered scheme ``name``.

    Parameters
    ----------
    name : object
        ``"rk4"``, ``"exprk4"`` or ``"radau2"``.

    Returns
    -------
    Scheme
        Its record.

    Raises
    ------
    ParameterTypeError
        If ``name`` is not a string.
    UnknownNameError
        If there is none of that name.
    """
    return SCHEMES.lookup(name)


def choose_scheme(time_constants: np.ndarray, h: float) -> Scheme:
    """The first scheme of :data:`SCHEMES` that suits the objective's filters at a step.

    Parameters
    ----------
    time_constants : numpy.ndarray
        The filter states' time constants (s); empty without filter states.
    h : float
        The step (s).

    Returns
    -------
    Scheme
        ``rk4``, ``exprk4`` or, when neither suits, ``radau2``.
    """
    T = np.asarray(time_constants, dtype=float).ravel()
    return next(s for s in SCHEMES.values() if s.chosen_when(T, h))
