"""The closed ESC loop as a python-control ``NonlinearIOSystem``.

For users of python-control: the same loop :func:`~turbine_sym.simulation.simulate.simulate_esc`
integrates (the controller's law around the plant, :mod:`~turbine_sym.control.esc`), with the
run's exogenous inputs (the wind speed first, then a degradation's levels) as the system's
inputs and ``K`` (N m s^2), ``J`` (objective units), ``P_r`` and ``P_g`` (W) as its outputs.
The switch-on at ``t_on`` is part of the update function. :meth:`ESCIOSystem.response` runs
``control.input_output_response`` from the run's initial state with the run's inputs;
CVODES through :func:`simulate_esc` is the faster and safer route (it stops at the Cp table's
edge), this one is for composing the loop with other python-control systems.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..control.esc import ESCLoop, loop_parameters
from ..control.settings import ESCSettings
from ..linear.design import resolve_settings
from ..native import serialised
from ..plant.model import TurbineModel
from ..plant.optimum import find_optimum
from .inputs import InputSignal
from .simulate import run_start

__all__ = ["ESCIOSystem", "esc_iosystem"]


@dataclass(frozen=True, eq=False)
class ESCIOSystem:
    """A run's closed loop as a python-control system, with its start and inputs.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        States named as the loop's, inputs the run's exogenous inputs, outputs ``K``,
        ``J``, ``P_r``, ``P_g``.
    x0 : numpy.ndarray
        The run's initial state (steady state at ``K_tilde(0)``).
    settings : ESCSettings
        The resolved settings.
    inputs : InputSignal
        The run's exogenous inputs over time.
    loop : ESCLoop
        The loop the system evaluates.
    """

    system: control.NonlinearIOSystem
    x0: np.ndarray
    settings: ESCSettings
    inputs: InputSignal
    loop: ESCLoop

    def response(
        self, t: np.ndarray, *, rtol: float = 1e-8, atol: float = 1e-8, method: str = "LSODA"
    ) -> control.TimeResponseData:
        """``control.input_output_response`` of the loop from its start under its inputs.

        Parameters
        ----------
        t : numpy.ndarray
            Output times (s), increasing from 0.
        rtol, atol : float
            Tolerances of ``scipy.integrate.solve_ivp`` (-, the states' units).
        method : str
            The ``solve_ivp`` method (LSODA handles the stiff filtered derivative).

        Returns
        -------
        control.TimeResponseData
            States, outputs and inputs at ``t``.
        """
        t = np.asarray(t, dtype=float)
        return control.input_output_response(
            self.system,
            t,
            U=self.inputs.at(t),
            X0=self.x0,
            solve_ivp_method=method,
            solve_ivp_kwargs={"rtol": rtol, "atol": atol},
        )


@serialised
def esc_iosystem(
    model: TurbineModel, settings: ESCSettings | None = None, *, K_star: float | None = None
) -> ESCIOSystem:
    """The closed loop of a run as a python-control ``NonlinearIOSystem``.

    Parameters
    ----------
    model : TurbineModel
        The turbine.
    settings : ESCSettings, optional
        The run's settings (the paper's when omitted); unset amplitude and kappa are
        resolved as for a run. Continuous runs only: no sample period.
    K_star : float, optional
        Optimal gain (N m s^2); computed when None.

    Returns
    -------
    ESCIOSystem
        The system, its initial state, the resolved settings and the inputs.
    """
    settings = ESCSettings() if settings is None else settings
    if K_star is None:
        K_star = find_optimum(model, settings.operating_point).K_star
    settings, _ = resolve_settings(model, settings, K_star=K_star)
    loop, inputs, x0 = run_start(model, settings, K_star)
    before, after = (loop_parameters(settings, model, on=on) for on in (0.0, 1.0))
    t_on = settings.t_on

    def update(t, x, u, params):
        return np.asarray(loop.rhs(x, t, after if t >= t_on else before, u)).ravel()

    def output(t, x, u, params):
        p = after if t >= t_on else before
        return np.array([float(v) for v in loop.signals(x, t, p, u)])

    system = control.nlsys(
        update,
        output,
        states=list(loop.state_names),
        inputs=list(loop.exogenous),
        outputs=["K", "J", "P_r", "P_g"],
        name=f"esc_{loop.controller.name}_{loop.objective.name}",
    )
    return ESCIOSystem(system=system, x0=x0, settings=settings, inputs=inputs, loop=loop)
