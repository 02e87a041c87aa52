"""A run's signals at its output times: ``K``, ``J``, ``P_r`` and ``P_g``, for every method.

The signals are the loop's own (``ESCLoop.signals``) at the run's fixed pitch, evaluated in
compiled blocks of :data:`BLOCK` points (:mod:`~turbine_sym.simulation.compiled`): a 40,000-s
run has 40,001 output points, which CasADi's virtual machine takes about 0.1 s to evaluate
and machine code a few milliseconds.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..control.esc import ESCLoop, loop_at_pitch
from .compiled import Compiled, compile_function
from .problem import RunProblem

__all__ = ["BLOCK", "output_signals", "signal_function"]

#: Output points per call of the compiled signals.
BLOCK = 2000


def _block_function(loop: ESCLoop) -> ca.Function:
    n = len(loop.state_names)
    x = ca.MX.sym("x", n, BLOCK)
    t, on = ca.MX.sym("t", 1, BLOCK), ca.MX.sym("on", 1, BLOCK)
    p = ca.MX.sym("p", len(loop.parameter_names))
    u = ca.MX.sym("u", len(loop.exogenous), BLOCK)
    i = loop.parameter_names.index("on")
    parameters = ca.vertcat(ca.repmat(p[:i], 1, BLOCK), on, ca.repmat(p[i + 1 :], 1, BLOCK))
    values = loop.signals.map(BLOCK)(x, t, parameters, u)
    log = "_log" if loop.log_power else ""
    name = f"signals_{loop.controller.name}_{loop.objective.name}{log}"
    return ca.Function(
        name, [x, t, on, p, u], [ca.vertcat(*values)], ["x", "t", "on", "p", "u"], ["signals"]
    )


def signal_function(problem: RunProblem) -> tuple[Compiled, float]:
    """The compiled signals of a run's loop at its pitch, built once per model and process.

    Parameters
    ----------
    problem : RunProblem
        The run.

    Returns
    -------
    function : Compiled
        The compiled block function.
    seconds : float
        The time this call spent building it (s); 0 when it existed.
    """
    pitch = problem.settings.operating_point.pitch(problem.model.turbine)
    loop = loop_at_pitch(problem.model, problem.loop, pitch)
    key = ("output_signals", *loop.key)
    cache = problem.model.cache
    if key in cache:
        return cache[key], 0.0
    started = time.perf_counter()
    cache[key] = compile_function(_block_function(loop))
    return cache[key], time.perf_counter() - started


def output_signals(
    problem: RunProblem, states: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The signals of a run at its output times, the ESC switched on from ``t_on``.

    Parameters
    ----------
    problem : RunProblem
        The run.
    states : numpy.ndarray
        States, shape ``(n, len(t))``.
    t : numpy.ndarray
        Their times (s).

    Returns
    -------
    K, J, P_r, P_g : numpy.ndarray
        Torque gain (N m s^2), objective fed to the ESC (objective units), aerodynamic and
        generator power (W), one per time.
    """
    function = signal_function(problem)[0].function
    n, m = states.shape
    on = (t >= problem.settings.t_on).astype(float)
    u = problem.exogenous(t)
    # Arguments and result bound once as numpy arrays (C order (BLOCK, k) is CasADi's
    # column-major (k, BLOCK)); a short last block repeats its last point.
    x_block, t_block, on_block = np.zeros((BLOCK, n)), np.zeros(BLOCK), np.zeros(BLOCK)
    p, u_block = problem.parameters(1.0), np.zeros((BLOCK, u.shape[0]))
    result = np.zeros((BLOCK, 4))
    buffer, evaluate = function.buffer()
    for i, array in enumerate((x_block, t_block, on_block, p, u_block)):
        buffer.set_arg(i, memoryview(array))
    buffer.set_res(0, memoryview(result))
    out = np.empty((4, m))
    for start in range(0, m, BLOCK):
        stop = min(m, start + BLOCK)
        size = stop - start
        x_block[:size], x_block[size:] = states[:, start:stop].T, states[:, stop - 1]
        t_block[:size], t_block[size:] = t[start:stop], t[stop - 1]
        on_block[:size], on_block[size:] = on[start:stop], on[stop - 1]
        u_block[:size], u_block[size:] = u[:, start:stop].T, u[:, stop - 1]
        evaluate()
        out[:, start:stop] = result[:size].T
    return out[0], out[1], out[2], out[3]
