"""Time-domain ESC runs with CasADi integrators (CVODES by default), stopping safely.

A run integrates the closed loop of :mod:`turbine_sym.esc` over the output grid in chunks.
After every chunk each output point is checked; the run ends early at the last valid point
when the tip-speed ratio leaves the Cp table (``left_cp_table``: the spline is never used
outside it in a returned value), the rotor speed reaches ``omega_min`` (``stalled``) or the
integrator fails or returns non-finite values (``integrator_failed``). Returned arrays hold
only valid points, never NaN.
"""

from __future__ import annotations

import json
import logging
import zipfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import ParameterError, TurbineSymError
from .esc import ESCDynamics, ESCSettings, build_esc
from .io import atomic_write
from .model import TurbineModel
from .optimum import find_optimum
from .solver_output import captured_solver_output
from .steady_state import steady_rotor_speed

__all__ = ["STATUSES", "ESCResult", "ResultFileError", "simulate_esc"]

logger = logging.getLogger(__name__)

#: Every status a run can end with.
STATUSES = ("ok", "left_cp_table", "stalled", "integrator_failed")

_CHUNK = 400


class ResultFileError(TurbineSymError, ValueError):
    """A saved result file is not a complete turbine_sym ESC result."""


@dataclass(frozen=True, eq=False)
class ESCResult:
    """One ESC run: trajectories, how it ended, and the settings that produced it.

    Attributes
    ----------
    settings : ESCSettings
        Every setting of the run.
    K_star : float
        Optimal torque gain used for the ratios (N m s^2).
    turbine_name : str
        Name of the simulated turbine.
    t : ndarray
        Output times up to the stop (s).
    states : ndarray, shape (len(t), n)
        State trajectories, columns named by ``state_names``.
    state_names : tuple of str
        ``w`` (rad/s), optionally ``wf`` (rad/s), ``z_high_pass`` and ``x_low_pass``
        (objective units) and ``K_tilde`` (N m s^2).
    K : ndarray
        Torque gain with dither (N m s^2).
    J : ndarray
        Objective fed to the ESC (W / ``settings.objective_scale``).
    status : str
        One of :data:`STATUSES`.
    t_stop : float
        Time of the last valid state (s); the horizon when ``status == "ok"``.
    message : str
        Why the run stopped (empty when ``ok``).
    """

    settings: ESCSettings
    K_star: float
    turbine_name: str
    t: np.ndarray
    states: np.ndarray
    state_names: tuple[str, ...]
    K: np.ndarray
    J: np.ndarray
    status: str
    t_stop: float
    message: str = ""

    def state(self, name: str) -> np.ndarray:
        """The trajectory of state ``name``."""
        return self.states[:, self.state_names.index(name)]

    @property
    def omega(self) -> np.ndarray:
        """Rotor speed (rad/s)."""
        return self.state("w")

    @property
    def K_tilde(self) -> np.ndarray:
        """Integrator state, the torque gain without dither (N m s^2)."""
        return self.state("K_tilde")

    @property
    def last_state(self) -> dict[str, float]:
        """The last valid state, by name."""
        return dict(zip(self.state_names, map(float, self.states[-1]), strict=True))

    @property
    def K_final_over_Kstar(self) -> float:
        """K_tilde at the stop time over K* (-)."""
        return float(self.K_tilde[-1] / self.K_star)

    def summary(self) -> dict[str, object]:
        """Scalars describing the run (JSON-ready)."""
        return {
            "objective": self.settings.objective,
            "omega_d": self.settings.omega_d,
            "psi_deg": self.settings.psi_deg,
            "T": self.settings.horizon,
            "K_final_over_Kstar": self.K_final_over_Kstar,
            "status": self.status,
            "t_stop": self.t_stop,
            "message": self.message,
        }

    def plot(self, axes=None, **style):
        """Plot through :func:`turbine_sym.plotting.plot_esc_run`; returns its artists."""
        from .plotting import plot_esc_run

        return plot_esc_run([self], axes=axes, **style)

    def save(self, path: str | Path) -> Path:
        """Save to ``.npz`` atomically, without loss (arrays exact, settings as JSON)."""
        meta = {
            "format": "turbine_sym.ESCResult/1",
            "settings": self.settings.as_dict(),
            "K_star": self.K_star,
            "turbine_name": self.turbine_name,
            "state_names": list(self.state_names),
            "status": self.status,
            "t_stop": self.t_stop,
            "message": self.message,
        }
        arrays = {"t": self.t, "states": self.states, "K": self.K, "J": self.J}
        return atomic_write(
            path, lambda stream: np.savez(stream, meta=np.array(json.dumps(meta)), **arrays)
        )

    @classmethod
    def load(cls, path: str | Path) -> ESCResult:
        """Load a result written by :meth:`save`.

        Raises
        ------
        ResultFileError
            If the file is missing, truncated or not an ESC result.
        """
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                arrays = {k: np.array(data[k]) for k in ("t", "states", "K", "J")}
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as err:
            raise ResultFileError(f"{path}: not a complete ESC result file ({err})") from None
        if meta.get("format") != "turbine_sym.ESCResult/1":
            raise ResultFileError(f"{path}: unknown format {meta.get('format')!r}")
        return cls(
            settings=ESCSettings.from_mapping(meta["settings"]),
            K_star=float(meta["K_star"]),
            turbine_name=meta["turbine_name"],
            state_names=tuple(meta["state_names"]),
            status=meta["status"],
            t_stop=float(meta["t_stop"]),
            message=meta["message"],
            **arrays,
        )


def _output_grid(settings: ESCSettings, t_out: np.ndarray | None) -> np.ndarray:
    if t_out is None:
        grid = np.arange(0.0, settings.horizon, settings.output_step)
        grid = np.union1d(grid, [settings.t_on, settings.horizon])
        return grid
    grid = np.asarray(t_out, dtype=float)
    if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)):
        raise ParameterError("t_out", "a 1-D array of at least 2 finite times (s)", t_out)
    if grid[0] != 0.0 or np.any(np.diff(grid) <= 0):
        raise ParameterError("t_out", "strictly increasing times starting at 0 s", grid[:5])
    return np.union1d(grid, [settings.t_on]) if settings.t_on < grid[-1] else grid


class _Integrators:
    """CasADi integrators over relative output grids, created once per distinct grid."""

    def __init__(self, dynamics: ESCDynamics, settings: ESCSettings, method: str) -> None:
        self._dae = dynamics.dae
        self._method = method
        sundials = method in ("cvodes", "idas")
        self._options = (
            {"reltol": settings.rtol, "abstol": settings.atol, "max_num_steps": 200_000}
            if sundials
            else {}
        )
        self._cache: dict[bytes, ca.Function] = {}

    def __call__(self, relative_grid: np.ndarray) -> ca.Function:
        key = np.round(relative_grid, 12).tobytes()
        if key not in self._cache:
            self._cache[key] = ca.integrator(
                "esc", self._method, self._dae, 0.0, relative_grid.tolist(), self._options
            )
        return self._cache[key]


def _first_invalid(
    states: np.ndarray, settings: ESCSettings, model: TurbineModel
) -> tuple[int, str, str] | None:
    """Index, status and message of the first invalid column of ``states`` (n, m), or None."""
    w = states[0]
    finite = np.all(np.isfinite(states), axis=0)
    tsr = np.asarray(model.tip_speed_ratio.map(w.size)(w, settings.V)).ravel()
    low, high = model.turbine.surface.tsr_range
    for j in range(states.shape[1]):
        if not finite[j]:
            return j, "integrator_failed", "the integrator returned non-finite values"
        if w[j] <= settings.omega_min:
            return (
                j,
                "stalled",
                (f"rotor speed {w[j]:.4g} rad/s reached omega_min = {settings.omega_min:g} rad/s"),
            )
        if not low <= tsr[j] <= high:
            return (
                j,
                "left_cp_table",
                (f"tip-speed ratio {tsr[j]:.4g} left the Cp table's range [{low:g}, {high:g}]"),
            )
    return None


def simulate_esc(
    model: TurbineModel,
    settings: ESCSettings | None = None,
    *,
    K_star: float | None = None,
    t_out: np.ndarray | None = None,
    method: str = "cvodes",
) -> ESCResult:
    """Run the ESC closed loop from steady state at ``K_tilde(0)``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic turbine model.
    settings : ESCSettings, optional
        The run's settings (the paper's defaults when omitted).
    K_star : float, optional
        Optimal gain (N m s^2); computed by :func:`~turbine_sym.optimum.find_optimum` if None.
    t_out : array_like, optional
        Output times (s), strictly increasing from 0; a uniform grid of
        ``settings.output_step`` up to the horizon when None. ``t_on`` is always added.
    method : str
        CasADi integrator plugin (``"cvodes"``, ``"idas"``, ``"rk"``, ...); the tolerances
        of ``settings`` apply to the SUNDIALS ones.

    Returns
    -------
    ESCResult
        With ``status`` in :data:`STATUSES`; arrays end at the last valid point.
    """
    settings = ESCSettings() if settings is None else settings
    if K_star is None:
        K_star = find_optimum(model, settings.V).K_star
    grid = _output_grid(settings, t_out)
    dynamics = build_esc(model, settings)
    names = dynamics.state_names

    k0 = settings.K_tilde0_over_Kstar * K_star
    w0 = steady_rotor_speed(model, k0, settings.V)
    start = {"w": w0, "wf": settings.Kd * w0, "z_high_pass": 0.0, "x_low_pass": 0.0, "K_tilde": k0}
    x0 = np.array([start[n] for n in names], dtype=float)
    # The high-pass starts settled on the steady objective, so its output is zero at t = 0.
    x0[names.index("z_high_pass")] = float(dynamics.signals(x0, 0.0, 0.0)[1])

    integrators = _Integrators(dynamics, settings, method)
    collected, status, message = [x0], "ok", ""
    index = 0  # position in grid of the last valid state
    while index < grid.size - 1 and status == "ok":
        on = 1.0 if grid[index] >= settings.t_on else 0.0
        stop = grid.size - 1 if on else int(np.searchsorted(grid, settings.t_on))
        stop = min(stop, index + _CHUNK)
        relative = grid[index + 1 : stop + 1] - grid[index]
        try:
            with captured_solver_output(logger):
                xf = integrators(relative)(x0=collected[-1], p=[grid[index], on])["xf"]
            states = np.asarray(xf).reshape(len(names), -1)
        except RuntimeError:
            states, failure = _step_through(integrators, collected[-1], grid, index, stop, on)
            if failure is not None:
                status, message = "integrator_failed", f"the integrator failed: {failure}"
        invalid = _first_invalid(states, settings, model)
        if invalid is not None:
            j, status, message = invalid
            states = states[:, :j]
        collected.extend(states.T)
        index += states.shape[1]
    if status != "ok":
        logger.info("ESC run stopped at t = %g s: %s (%s)", grid[index], status, message)

    states = np.vstack(collected)
    t = grid[: index + 1]
    on = (t >= settings.t_on).astype(float)
    n = t.size
    gain, objective = dynamics.signals.map(n)(states.T, t, on)
    return ESCResult(
        settings=settings,
        K_star=float(K_star),
        turbine_name=model.turbine.name,
        t=t,
        states=states,
        state_names=names,
        K=np.asarray(gain).ravel(),
        J=np.asarray(objective).ravel(),
        status=status,
        t_stop=float(t[-1]),
        message=message,
    )


def _step_through(
    integrators: _Integrators, x: np.ndarray, grid: np.ndarray, index: int, stop: int, on: float
) -> tuple[np.ndarray, str | None]:
    """Integrate one output step at a time after a chunk failed.

    Returns the states reached, shape (n, k), and the failing step's error (None if none).
    """
    reached = []
    for k in range(index, stop):
        try:
            with captured_solver_output(logger):
                step = integrators(np.array([grid[k + 1] - grid[k]]))
                x = np.asarray(step(x0=x, p=[grid[k], on])["xf"]).ravel()
        except RuntimeError as err:
            return np.array(reached).T.reshape(len(x), -1), str(err).strip().splitlines()[0]
        reached.append(x)
    return np.array(reached).T, None
