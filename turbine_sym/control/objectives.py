"""The ESC objectives as plug-ins: one record per objective, in one registry.

An :class:`Objective` says what the extremum seeking controller maximizes: its power as an
expression of the model's signals, the measured signals it uses, and the extra states it
needs (each a first-order filter of a signal, such as the filtered derivative of ``P_r_hat``
or a sensor lag). The ESC loop (:mod:`~turbine_sym.control.esc`), the linearization and the
averaging (:mod:`~turbine_sym.control.objective_system`), the command line and the report all
read this registry; adding an objective is one :func:`register_objective` call.

The signals an objective's expressions receive (a mapping, CasADi or SymPy expressions):

========== ==============================================================================
``w``      rotor speed as measured (rad/s)
``P_g``    generator power as measured, ``K w^3`` (W)
``P_r``    aerodynamic power (W), not measurable on a real turbine
``K``      torque gain with dither (N m s^2)
``V``      wind speed (m/s)
``dw_dt``  the exact rotor acceleration (rad/s^2), not measurable
``tau_r``  aerodynamic torque (N m)
``I``      shaft inertia (kg m^2)
``Td``     filtered-derivative time constant (s)
``Kd``     filtered-derivative gain (-)
(state)    each of the objective's filter states, by name
========== ==============================================================================
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..errors import ParameterError, UnknownNameError
from ..plant.equations import estimated_power, filtered_derivative
from ..registry import Registry

__all__ = [
    "MEASURABLE",
    "OBJECTIVES",
    "SETTING_SIGNALS",
    "FilterState",
    "Objective",
    "get_objective",
    "objective_parameters",
    "parse_objective",
    "register_objective",
    "signal_map",
]

Signals = Mapping[str, Any]

#: Signals a turbine controller can measure, with what they are.
MEASURABLE: dict[str, str] = {
    "w": "rotor speed (rad/s)",
    "P_g": "generator power (W)",
}

#: Signals an objective expression may use besides its own filter states.
SIGNALS = ("w", "P_g", "P_r", "K", "V", "dw_dt", "tau_r", "I", "Td", "Kd")


@dataclass(frozen=True)
class FilterState:
    """An extra state ``x`` of an objective: a first-order filter ``dx/dt = (u - x) / T``.

    Its steady state is ``x = u``. Declaring the structure lets the fast integrator treat a
    stiff filter (``T`` far below the step) exactly.

    Parameters
    ----------
    name : str
        State name (a valid identifier, distinct from the signal names).
    input : callable
        ``signals -> u``, the filtered signal (in the state's unit).
    time_constant : callable
        ``signals -> T`` (s), > 0.
    description : str
        What the state is, with its unit.
    """

    name: str
    input: Callable[[Signals], Any]
    time_constant: Callable[[Signals], Any]
    description: str = ""

    def rate(self, signals: Signals) -> Any:
        """The state's rate ``dx/dt = (u - x) / T``, ``x`` being ``signals[self.name]``.

        Arithmetic only, so it builds CasADi and SymPy expressions alike.

        Parameters
        ----------
        signals : mapping
            The objective's signals (:func:`signal_map`), this state included.

        Returns
        -------
        expression or float
            ``dx/dt`` (the state's unit per s), of the signals' kind.
        """
        return (self.input(signals) - signals[self.name]) / self.time_constant(signals)


@dataclass(frozen=True)
class Objective:
    """One ESC objective.

    Parameters
    ----------
    name : str
        Registry key (``"Pr"``, ``"Pg"``, ...); used by settings, the CLI and reports.
    description : str
        One line: what the objective is.
    power : callable
        ``signals -> J`` (W): the objective as an expression of the signals (see the
        module docstring) and the objective's filter states.
    measured : tuple of str
        The measured signals it uses (keys of :data:`MEASURABLE`); empty when it needs a
        quantity no turbine measures (``P_r``), which the report says.
    filters : tuple of FilterState
        Extra states it needs.
    label : str
        Mathtext label for figures, e.g. ``r"$\\hat P_r$"``.
    """

    name: str
    description: str
    power: Callable[[Signals], Any]
    measured: tuple[str, ...]
    filters: tuple[FilterState, ...] = ()
    label: str = ""

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the extra (filter) states."""
        return tuple(f.name for f in self.filters)

    def steady_filter_states(self, signals: Signals) -> dict[str, Any]:
        """Each filter state at rest on its input, in order (a later filter may use an
        earlier one).

        Parameters
        ----------
        signals : mapping
            The objective's signals without the filter states.

        Returns
        -------
        dict
            Filter state name -> its steady value (its input), of the signals' kind.
        """
        rest, steady = dict(signals), {}
        for f in self.filters:
            rest[f.name] = steady[f.name] = f.input(rest)
        return steady


def signal_map(
    plant: Signals,
    *,
    w: Any,
    K: Any,
    V: Any,
    I: Any,
    Td: Any,
    Kd: Any,
    filter_states: Signals | None = None,
    measured: Signals | None = None,
) -> dict[str, Any]:
    """The signals an objective's expressions see (the table of the module docstring).

    Parameters
    ----------
    plant : mapping
        :func:`~turbine_sym.plant.equations.plant_signals` of any backend (CasADi, SymPy).
    w, K, V, I, Td, Kd : expression or float
        Rotor speed (rad/s), torque gain (N m s^2), wind speed (m/s), shaft inertia
        (kg m^2), filtered-derivative time constant (s) and gain (-).
    filter_states : mapping, optional
        The objective's filter states by name.
    measured : mapping, optional
        Replaces measured signals (``w``, ``P_g``) by what a sensor reports.

    Returns
    -------
    dict
        Signal name -> expression or value: the plant's, the measured ones replaced, then the
        filter states.
    """
    signals = {
        "w": w,
        "P_g": plant["P_g"],
        "P_r": plant["P_r"],
        "K": K,
        "V": V,
        "dw_dt": plant["dw_dt"],
        "tau_r": plant["tau_r"],
        "I": I,
        "Td": Td,
        "Kd": Kd,
    }
    signals.update(measured or {})
    signals.update(filter_states or {})
    return signals


#: The signals that are run settings rather than plant quantities: an objective whose
#: expressions read one owns that setting (``Prhat`` owns ``Td`` and ``Kd``).
SETTING_SIGNALS = ("Td", "Kd")


def objective_parameters(objective: Objective) -> tuple[str, ...]:
    """The run settings an objective's expressions read (it owns them).

    Derived, never declared: the objective's power and filter expressions are evaluated on
    symbols and checked for dependence on each of :data:`SETTING_SIGNALS`.

    Parameters
    ----------
    objective : Objective
        A record.

    Returns
    -------
    tuple of str
        The settings it reads, in :data:`SETTING_SIGNALS` order (``("Td", "Kd")`` for
        ``Prhat``, empty for ``Pr`` and ``Pg``).
    """
    symbols = {name: ca.SX.sym(name) for name in (*SIGNALS, *objective.state_names)}
    expressions = [objective.power(symbols)]
    for f in objective.filters:
        expressions += [f.input(symbols), f.time_constant(symbols)]
    used = ca.vertcat(*(ca.SX(e) for e in expressions))
    return tuple(n for n in SETTING_SIGNALS if ca.depends_on(used, symbols[n]))


def _check_objective(objective: Objective) -> None:
    """Refuse filter states that are not identifiers or collide with a signal, and measured
    signals that are not measurable."""
    for state in objective.filters:
        if not state.name.isidentifier() or state.name in SIGNALS:
            raise ParameterError(
                "filter state name", f"an identifier other than {', '.join(SIGNALS)}", state.name
            )
    for signal in objective.measured:
        if signal not in MEASURABLE:
            raise UnknownNameError("measured signal", signal, MEASURABLE)


#: The registry: name -> objective.
OBJECTIVES: Registry[Objective] = Registry("objective", Objective, _check_objective)


def register_objective(objective: Objective, *, replace: bool = False) -> Objective:
    """Add ``objective`` to :data:`OBJECTIVES` (every module reads the registry).

    Parameters
    ----------
    objective : Objective
        The record to register under its name.
    replace : bool
        Replace an objective already registered under that name.

    Returns
    -------
    Objective
        ``objective``.

    Raises
    ------
    ParameterTypeError
        If ``objective`` is not an :class:`Objective`.
    ParameterError
        If the name is not an identifier or is taken (and not ``replace``), a filter
        state's name is not an identifier or collides with a signal, or a measured signal
        is not measurable (:class:`~turbine_sym.errors.UnknownNameError`).
    """
    return OBJECTIVES.register(objective, replace=replace)


def get_objective(name: object) -> Objective:
    """The registered objective ``name``.

    Parameters
    ----------
    name : object
        An objective name (``"Pr"``, ``"Pg"``, ``"Prhat"``, ...).

    Returns
    -------
    Objective
        The registry's record.

    Raises
    ------
    ParameterTypeError
        If ``name`` is not a string.
    UnknownNameError
        If no objective of that name is registered (with the nearest name).
    """
    return OBJECTIVES.lookup(name)


def parse_objective(name: object) -> str:
    """Return ``name`` if it is a registered objective, else raise as :func:`get_objective`.

    Parameters
    ----------
    name : object
        An objective name.

    Returns
    -------
    str
        ``name``.
    """
    return get_objective(name).name


register_objective(
    Objective(
        name="Pr",
        description="aerodynamic power P_r = tau_r w",
        power=lambda s: s["P_r"],
        measured=(),
        label="$P_r$",
    )
)
register_objective(
    Objective(
        name="Pg",
        description="generator power P_g = K w^3",
        power=lambda s: s["P_g"],
        measured=("P_g",),
        label="$P_g$",
    )
)
register_objective(
    Objective(
        name="Prhat",
        description="estimated aerodynamic power I w a_hat + P_g, a_hat from the filtered "
        "derivative of the rotor speed",
        power=lambda s: estimated_power(
            s["I"], s["w"], filtered_derivative(s["w"], s["wf"], s["Td"], s["Kd"]), s["P_g"]
        ),
        measured=("w", "P_g"),
        filters=(
            FilterState(
                name="wf",
                input=lambda s: s["Kd"] * s["w"],
                time_constant=lambda s: s["Td"],
                description="state of the filtered derivative (rad/s)",
            ),
        ),
        label=r"$\hat P_r$",
    )
)
register_objective(
    Objective(
        name="Prhat_exact",
        description="estimated aerodynamic power with the exact acceleration (equals P_r)",
        power=lambda s: estimated_power(s["I"], s["w"], s["dw_dt"], s["P_g"]),
        measured=("w", "P_g"),
        label=r"$\hat P_r$ (exact $\dot\omega$)",
    )
)
