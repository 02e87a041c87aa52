"""The fast path (``method="fast"``): a compiled fixed-step integration of the ESC loop.

One function per turbine, objective, scheme and pitch performs :data:`CHUNK` steps
(``casadi.Function.mapaccum`` of a step of :mod:`~turbine_sym.simulation.schemes`), with
every setting, the step sizes, the switch and the inputs as its arguments; it is compiled
once (:mod:`~turbine_sym.simulation.compiled`, cached on disk by content), so a sweep
compiles nothing after its first run. The Cp surface enters through its slice at the run's
pitch (:mod:`~turbine_sym.plant.cp_slice`), so the pitch is part of the compiled code.

Steps. The step grid holds every output time, the switch-on time and every breakpoint of the
inputs; each interval between them is cut into equal steps of at most the step ``h``
(:func:`step_size`: from the dither frequency, the filter corners and the rotor's pole), so
a step never crosses a kink of an input, and the inputs enter every step as their values at
its start (after a jump there) and end (before a jump there), linear within it. The run's
states are the states at the output times.

Safe stops. After every chunk, every step's state is checked with the same rule as every
other method (:func:`~turbine_sym.simulation.problem.first_invalid`); the run ends at the last
valid output time before the first invalid state. A non-finite state or an implicit
iteration that does not converge is retried from the last good step with the step halved, up
to :data:`MAX_HALVINGS` times, and is ``integrator_failed`` after that.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..control.esc import ESCLoop, loop_at_pitch
from ..control.settings import ESCSettings
from ..errors import ParameterError
from ..plant.model import TurbineModel
from .compiled import Compiled, compile_function
from .outputs import signal_function
from .problem import Integration, RunProblem, first_invalid
from .schemes import Scheme, choose_scheme, get_scheme

__all__ = [
    "CHUNK",
    "MAX_HALVINGS",
    "MAX_STEPS",
    "FastFunction",
    "fast_function",
    "integrate_fast",
    "step_size",
]

#: Steps per call of the compiled function.
CHUNK = 500

#: Halvings of the step tried on a non-finite state or a non-converging iteration.
MAX_HALVINGS = 3

#: Largest remaining iteration error of the implicit scheme (relative to ``1 + |x|``).
ETA_LIMIT = 1e-5

#: Most steps one run may take.
MAX_STEPS = 10_000_000


def step_size(settings: ESCSettings, rotor_rate: float) -> float:
    """The step ``h`` of the fast path: ``settings.step``, or automatic.

    Automatic: ``h = min(0.1 / wd, 0.2 / wL, 0.02 / wH, 0.5 / |a|)`` with ``a = d(dw/dt)/dw``
    the rotor's pole (``rotor_rate = |a|``, 1/s). The error of RK4 grows as ``(wd h)^4``:
    ``wd h = 0.1`` keeps K_final within 3e-6 K* of CVODES on the paper's runs, and
    ``|a| h = 0.5`` resolves the rotor (NREL 5-MW: ``|a|`` = 0.13 to 0.17 1/s; its error is
    below 1e-8 K*). With the default 1-s output step this is 1 s up to wd = 0.1 rad/s and
    0.1 / wd above.

    Parameters
    ----------
    settings : ESCSettings
        The run's settings (``step``, wd, the filter corners, ``output_step``).
    rotor_rate : float
        ``|d(dw/dt)/dw|`` of the plant at the start (1/s).

    Returns
    -------
    float
        The step (s), never longer than ``settings.output_step``.
    """
    if settings.step is not None:
        target = settings.step
    else:
        target = min(
            0.1 / settings.omega_d,
            0.2 / settings.low_pass_corner,
            0.02 / settings.high_pass_corner,
            0.5 / rotor_rate,
        )
    return min(target, settings.output_step)


def _rotor_rate(problem: RunProblem) -> float:
    """|d(dw/dt)/dw| (1/s) of the plant at the initial state and inputs."""
    x0, settings = problem.x0, problem.settings
    w = x0[problem.loop.state_names.index("w")]
    K = x0[problem.loop.state_names.index("K_tilde")]
    V = problem.exogenous(np.array([0.0]))[problem.loop.exogenous.index("V"), 0]
    pitch = settings.operating_point.pitch(problem.model.turbine)
    return abs(float(problem.model.plant_jacobians(w, K, V, pitch)[0]))


@dataclass(frozen=True, eq=False)
class FastFunction:
    """The compiled chunk of one loop and scheme.

    Parameters
    ----------
    loop : ESCLoop
        The loop (built for the fixed pitch).
    scheme : Scheme
        The step scheme.
    build_seconds : float
        Time it took to build (s): the symbolic graph, code generation, compilation (or the
        disk cache) and loading.
    compiled : Compiled
        The function ``(x0, t, h, on, p, u_start, u_end) -> (X, eta, tsr)`` over
        :data:`CHUNK` steps (``t``, ``h``, ``on``: one value per step; ``u_*``: one column
        per step; ``tsr``: the tip-speed ratio after each step) and what building it cost.
    """

    loop: ESCLoop
    scheme: Scheme
    build_seconds: float
    compiled: Compiled


def _chunk_function(model: TurbineModel, loop: ESCLoop, scheme: Scheme) -> ca.Function:
    step = scheme.build(loop)
    chunk = step.mapaccum("chunk", CHUNK)
    n, n_u = len(loop.state_names), len(loop.exogenous)
    x0 = ca.MX.sym("x0", n)
    t, h, on = (ca.MX.sym(name, 1, CHUNK) for name in ("t", "h", "on"))
    p = ca.MX.sym("p", len(loop.parameter_names))
    ua, ub = ca.MX.sym("u_start", n_u, CHUNK), ca.MX.sym("u_end", n_u, CHUNK)
    X, eta = chunk(x0, t, h, on, ca.repmat(p, 1, CHUNK), ua, ub)
    V = ub[loop.exogenous.index("V"), :]
    tsr = model.tip_speed_ratio.map(CHUNK)(X[loop.state_names.index("w"), :], V)
    log = "_log" if loop.log_power else ""
    name = f"{loop.controller.name}_{loop.objective.name}{log}_{scheme.name}"
    return ca.Function(
        name,
        [x0, t, h, on, p, ua, ub],
        [X, eta, tsr],
        ["x0", "t", "h", "on", "p", "u_start", "u_end"],
        ["X", "eta", "tsr"],
    )


def fast_function(
    model: TurbineModel, loop: ESCLoop, pitch: float, scheme: str
) -> tuple[FastFunction, bool]:
    """The compiled chunk of a loop at a fixed pitch, built once per model and process.

    Parameters
    ----------
    model : TurbineModel
        The turbine (the function is kept in ``model.cache``).
    loop : ESCLoop
        A loop of the objective, log-power option, degradation and noise inputs wanted (its
        pitch does not matter: the loop is rebuilt for ``pitch``).
    pitch : float
        The fixed pitch (rad), baked into the compiled code.
    scheme : str
        A registered scheme (``"rk4"``, ``"exprk4"``, ``"radau2"``).

    Returns
    -------
    fast : FastFunction
        The function (compiled once per machine: the disk cache).
    built : bool
        Whether this call built it (False: it was in ``model.cache``).
    """
    loop = loop_at_pitch(model, loop, pitch)
    record = get_scheme(scheme)
    key = ("fast_function", *loop.key, record.name)
    if key in model.cache:
        return model.cache[key], False
    started = time.perf_counter()
    compiled = compile_function(_chunk_function(model, loop, record))
    model.cache[key] = FastFunction(loop, record, time.perf_counter() - started, compiled)
    return model.cache[key], True


@dataclass
class _Steps:
    """The step grid: start, size and switch of every step; the step ending at each output."""

    t: np.ndarray
    h: np.ndarray
    on: np.ndarray
    u_start: np.ndarray  # (n_u, steps)
    u_end: np.ndarray
    output_end: np.ndarray  # index of the step that ends at grid[1:]


def _steps(problem: RunProblem, h: float) -> _Steps:
    grid, inputs = problem.grid, problem.inputs
    inside = inputs.t[(inputs.t > grid[0]) & (inputs.t < grid[-1])]
    nodes = np.union1d(grid, inside) if inside.size else grid
    lengths = np.diff(nodes)
    counts = np.maximum(1, np.ceil(lengths / h - 1e-9).astype(np.int64))
    total = int(counts.sum())
    if total > MAX_STEPS:
        raise ParameterError(
            "step",
            f"a step giving at most {MAX_STEPS:.0e} steps over the horizon",
            f"{h:g} s ({total:.3g} steps)",
        )
    sizes = np.repeat(lengths / counts, counts)
    first = np.cumsum(counts) - counts
    within = np.arange(total) - np.repeat(first, counts)
    t = np.repeat(nodes[:-1], counts) + within * sizes
    ends = np.cumsum(counts) - 1  # the step ending at nodes[1:]
    on = (t >= problem.settings.t_on).astype(float)
    return _Steps(
        t=t,
        h=sizes,
        on=on,
        u_start=problem.exogenous(t),
        u_end=problem.inputs.at(t + sizes, left=True),  # before a jump at the step's end
        output_end=ends[np.searchsorted(nodes, grid[1:]) - 1],
    )


class _Buffers:
    """The compiled function's arguments and results as numpy arrays bound once
    (``Function.buffer``): one call costs microseconds of overhead."""

    def __init__(self, function: ca.Function, n: int, n_p: int, n_u: int) -> None:
        self.x0 = np.zeros(n)
        self.t, self.h, self.on = np.zeros(CHUNK), np.zeros(CHUNK), np.zeros(CHUNK)
        self.p = np.zeros(n_p)
        self.u_start, self.u_end = np.zeros((CHUNK, n_u)), np.zeros((CHUNK, n_u))
        self.X, self.eta, self.tsr = np.zeros((CHUNK, n)), np.zeros(CHUNK), np.zeros(CHUNK)
        self._buffer, self._evaluate = function.buffer()
        arguments = (self.x0, self.t, self.h, self.on, self.p, self.u_start, self.u_end)
        for i, array in enumerate(arguments):
            self._buffer.set_arg(i, memoryview(array))
        # C order (CHUNK, n) is CasADi's column-major (n, CHUNK).
        self._buffer.set_res(0, memoryview(self.X))
        self._buffer.set_res(1, memoryview(self.eta))
        self._buffer.set_res(2, memoryview(self.tsr))

    def run(self, x: np.ndarray, t, h, on, u_start, u_end) -> tuple[np.ndarray, np.ndarray, int]:
        """Steps from ``x``; returns the states and tip-speed ratios after each (copies) and
        how many steps are good (finite, implicit iteration converged), from the first."""
        m = t.size
        self.x0[:] = x
        # Pad a short chunk by continuing its last step; the padding is discarded.
        self.t[:m], self.h[:m], self.on[:m] = t, h, on
        self.u_start[:m], self.u_end[:m] = u_start.T, u_end.T
        if m < CHUNK:
            pad = np.arange(1, CHUNK - m + 1)
            self.t[m:] = t[-1] + pad * h[-1]
            self.h[m:], self.on[m:] = h[-1], on[-1]
            self.u_start[m:], self.u_end[m:] = u_end[:, -1], u_end[:, -1]
        self._evaluate()
        X = self.X[:m].copy()
        good = np.isfinite(X).all(axis=1) & (self.eta[:m] <= ETA_LIMIT)
        return X, self.tsr[:m].copy(), m if good.all() else int(np.argmin(good))


def _substeps(steps: _Steps, start: int, count: int, split: int) -> tuple[np.ndarray, ...]:
    """Steps ``start .. start + count`` each cut into ``split`` equal substeps."""
    sl = slice(start, start + count)
    fraction = np.tile(np.arange(split) / split, count)
    h = np.repeat(steps.h[sl] / split, split)
    t = np.repeat(steps.t[sl], split) + fraction * np.repeat(steps.h[sl], split)
    du = np.repeat(steps.u_end[:, sl] - steps.u_start[:, sl], split, axis=1)
    u0 = np.repeat(steps.u_start[:, sl], split, axis=1) + fraction * du
    return t, h, np.repeat(steps.on[sl], split), u0, u0 + du / split


def integrate_fast(problem: RunProblem) -> Integration:
    """Integrate a run on the fast path (see the module docstring).

    Parameters
    ----------
    problem : RunProblem
        The run.

    Returns
    -------
    Integration
        The states at the output times up to the last valid one, the status, and a record
        of the scheme (and why it was chosen), the step, the steps taken, the halvings, the
        compilation and its cache, and the setup time.

    Raises
    ------
    ParameterError
        If the step would give more than :data:`MAX_STEPS` steps over the horizon.
    """
    settings, model, loop = problem.settings, problem.model, problem.loop
    started = time.perf_counter()
    h = step_size(settings, _rotor_rate(problem))
    if settings.scheme is None:
        u0 = problem.exogenous(np.array([0.0]))[:, 0]
        _, constants = loop.filter_inputs(problem.x0, 0.0, problem.parameters(1.0), u0)
        scheme = choose_scheme(np.asarray(constants).ravel(), h)
        reason = scheme.reason
    else:
        scheme, reason = get_scheme(settings.scheme), "given in the settings"
    pitch = settings.operating_point.pitch(model.turbine)
    fast, built = fast_function(model, loop, pitch, scheme.name)
    _, signals_seconds = signal_function(problem)  # built here, so its cost is reported
    build_seconds = (fast.build_seconds if built else 0.0) + signals_seconds
    setup_seconds = time.perf_counter() - started

    steps = _steps(problem, h)
    total = steps.t.size
    states = np.empty((total, problem.x0.size))
    buffers = _Buffers(
        fast.compiled.function, problem.x0.size, len(loop.parameter_names), len(loop.exogenous)
    )
    buffers.p[:] = problem.parameters(1.0)
    x, done, halvings = problem.x0, 0, 0
    status, message = "ok", ""
    while done < total:
        count = min(CHUNK, total - done)
        sl = slice(done, done + count)
        X, tsr, good = buffers.run(
            x, steps.t[sl], steps.h[sl], steps.on[sl], steps.u_start[:, sl], steps.u_end[:, sl]
        )
        split = 1
        while good == 0 and split < 2**MAX_HALVINGS:
            split *= 2
            halvings += 1
            count = max(1, CHUNK // split)
            count = min(count, total - done)
            t, hs, on, ua, ub = _substeps(steps, done, count, split)
            X_sub, tsr_sub, good_sub = buffers.run(x, t, hs, on, ua, ub)
            X, tsr = X_sub[split - 1 :: split], tsr_sub[split - 1 :: split]
            good = good_sub // split
        if good == 0:
            status = "integrator_failed"
            message = (
                f"the {scheme.name} step failed (non-finite state or implicit iteration not "
                f"converging) at t = {steps.t[done]:.6g} s, also at h / {2**MAX_HALVINGS}"
            )
            break
        X = X[:good]
        ends = steps.t[done : done + good] + steps.h[done : done + good]
        invalid = first_invalid(problem, X.T, ends, tsr[:good])
        if invalid is not None:
            j, status, message = invalid
            states[done : done + j] = X[:j]
            done += j
            break
        states[done : done + good] = X
        done += good
        x = X[-1]
    outputs = np.flatnonzero(steps.output_end < done)
    trajectory = np.vstack([problem.x0, states[steps.output_end[outputs]]]).T
    compiled = fast.compiled
    return Integration(
        trajectory,
        status,
        message,
        {
            "method": "fast",
            "scheme": scheme.name,
            "scheme_reason": reason,
            "step": float(np.max(steps.h)) if total else h,
            "steps": int(done),
            "halvings": halvings,
            "compiled": compiled.compiled,
            "cache": compiled.cache if built else "process",
            "compile_seconds": build_seconds,
            "setup_seconds": setup_seconds,
        },
    )
