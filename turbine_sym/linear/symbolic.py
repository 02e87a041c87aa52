"""The paper's Section IV and V linearizations as exact SymPy expressions.

Equations once, several backends
--------------------------------
The expressions here are not typed by hand. :mod:`turbine_sym.plant.equations` writes the
model's equations once, as arithmetic over an expression backend; the numeric model
(:mod:`turbine_sym.plant.model`) instantiates them with CasADi SX over the spline Cp surface,
and this module instantiates the same functions with SymPy, over the symbols ``rho, R, I, V,
K, omega, beta, Td, Kd`` and an undefined function ``C_p(lambda, beta)``. The objectives'
systems come from the same registry records (:mod:`turbine_sym.control.objectives`: their
``power`` and their first-order ``filters``) that the CasADi objective systems and the ESC
loop read. The Jacobians are then SymPy derivatives, and every value or derivative of
``C_p`` at the operating point ``lambda = omega R / V`` is replaced by a symbol: ``Cp``,
``Cp_lambda``, ``Cp_beta``, and for higher orders ``Cp_lambda_lambda``, ``Cp_lambda_beta``,
``Cp_beta_beta``, ... (:func:`cp_symbol`). The symbolic and the numeric views therefore
cannot drift apart; the paper's closed forms stay a separate, hand-written transcription
(:mod:`turbine_sym.linear.closed_form`) that checks both, exactly and numerically
(:mod:`turbine_sym.linear.symbolic_proofs`).

The expressions hold at any point ``(omega, K)``: the steady state (torque balance) and the
optimality of ``lambda*`` are not built in; the proofs state them as assumptions.

Public API: :func:`plant_linearization`, :func:`objective_linearization`,
:func:`prhat_linearization`, :func:`symbols`, :func:`cp_symbol`, :func:`replace_cp`,
:func:`operating_values`, :func:`transfer_polynomials`, :class:`PlantLinearization`,
:class:`ObjectiveLinearization`, :class:`NumericFunction`. The main names are exported at the
package top level too, imported on first use (SymPy loads only when they are used).

Units (SI): the symbols are in the library's units (rho kg/m^3, R m, I kg m^2, V m/s, K N m s^2,
omega rad/s, beta rad, Td s, Kd -, Cp -, Cp_lambda -, Cp_beta 1/rad, s rad/s).
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np
import sympy

from ..control.objectives import Objective, get_objective, signal_map
from ..errors import ParameterError, ParameterTypeError, UnknownNameError
from ..plant.equations import RotorConstants, plant_signals, sympy_backend
from ..plant.model import TurbineModel
from ..plant.operating_point import OperatingPoint
from ..plant.steady_state import steady_rotor_speed
from ..validation import finite_array

__all__ = [
    "CP_FUNCTION",
    "NumericFunction",
    "ObjectiveLinearization",
    "PlantLinearization",
    "cp_symbol",
    "objective_linearization",
    "operating_values",
    "plant_linearization",
    "prhat_linearization",
    "replace_cp",
    "symbols",
    "transfer_polynomials",
]

#: The model's parameters and operating point, in their canonical order.
_POSITIVE = ("rho", "R", "I", "V", "K", "omega", "Td", "Kd")
_BASE = {name: sympy.Symbol(name, positive=True) for name in _POSITIVE}
_BASE["beta"] = sympy.Symbol("beta", real=True)
_ORDER = ("rho", "R", "I", "V", "K", "omega", "beta", "Td", "Kd")

#: The Laplace variable (rad/s).
_S = sympy.Symbol("s")

#: The Cp surface of the proofs: an undefined function of (lambda, beta).
CP_FUNCTION = sympy.Function("C_p")

#: LaTeX names that SymPy would not guess (``Cp_lambda`` -> ``C_{p,\lambda}``).
_LATEX_BASE = {"Td": "T_d", "Kd": "K_d", "wf": r"\hat{\omega}"}

#: Highest derivative order of Cp that :func:`operating_values` supplies (the cubic spline's
#: second derivatives are continuous; its third are not).
_MAX_CP_ORDER = 2


def cp_symbol(lambda_order: int = 0, beta_order: int = 0) -> sympy.Symbol:
    """The symbol of ``d^(i+j) Cp / dlambda^i dbeta^j`` at the operating point (real).

    ``cp_symbol()`` is ``Cp``, ``cp_symbol(1)`` is ``Cp_lambda``, ``cp_symbol(0, 1)`` is
    ``Cp_beta``, ``cp_symbol(2)`` is ``Cp_lambda_lambda``, ``cp_symbol(1, 1)`` is
    ``Cp_lambda_beta`` (units 1/rad^j).

    Parameters
    ----------
    lambda_order : int
        Order ``i`` of the derivative in the tip-speed ratio.
    beta_order : int
        Order ``j`` of the derivative in the pitch.

    Returns
    -------
    sympy.Symbol
        The real symbol ``Cp`` + ``_lambda`` i times + ``_beta`` j times.

    Raises
    ------
    ParameterError
        If an order is negative or not an integer.
    """
    for field, order in (("lambda_order", lambda_order), ("beta_order", beta_order)):
        if isinstance(order, bool) or not isinstance(order, int) or order < 0:
            raise ParameterError(field, "an integer >= 0", order)
    return _cp_symbol(lambda_order, beta_order)


@functools.cache
def _cp_symbol(i: int, j: int) -> sympy.Symbol:
    return sympy.Symbol("Cp" + "_lambda" * i + "_beta" * j, real=True)


def _cp_latex(i: int, j: int) -> str:
    suffix = r"\lambda" * i + r"\beta" * j
    return "C_{p," + suffix + "}" if suffix else "C_p"


def symbols() -> dict[str, sympy.Symbol]:
    """The model's symbols by name.

    Returns
    -------
    dict
        Name -> ``sympy.Symbol``: ``rho, R, I, V, K, omega, beta, Td, Kd`` (positive, beta
        real), ``Cp, Cp_lambda, Cp_beta`` and the second derivatives (real), and ``s``.
    """
    table = {name: _BASE[name] for name in _ORDER}
    table.update({_cp_symbol(i, j).name: _cp_symbol(i, j) for i, j in _cp_orders()})
    table["s"] = _S
    return table


def _cp_orders(max_order: int = _MAX_CP_ORDER) -> list[tuple[int, int]]:
    return [(i, n - i) for n in range(max_order + 1) for i in range(n, -1, -1)]


def _tsr() -> sympy.Expr:
    return _BASE["omega"] * _BASE["R"] / _BASE["V"]


# --- Cp at the operating point -------------------------------------------------------------


def replace_cp(expr: sympy.Expr, at: tuple[sympy.Expr, sympy.Expr] | None = None) -> sympy.Expr:
    """Replace every value and partial derivative of :data:`CP_FUNCTION` by its symbol.

    ``C_p(lambda, beta)`` becomes ``Cp``, ``dC_p/dlambda`` (SymPy writes it as a ``Subs`` of a
    ``Derivative`` after the chain rule) becomes ``Cp_lambda``, and so on (:func:`cp_symbol`).

    Parameters
    ----------
    expr : sympy.Expr
        An expression built from :data:`CP_FUNCTION`.
    at : tuple of sympy.Expr, optional
        The point ``(lambda, beta)`` every occurrence must be evaluated at;
        ``(omega R / V, beta)`` by default.

    Returns
    -------
    sympy.Expr
        ``expr`` with the symbols of :func:`cp_symbol` in place of ``C_p`` and its
        derivatives.

    Raises
    ------
    ParameterError
        If ``C_p`` or a derivative of it appears at another point, or as a derivative this
        function cannot name (e.g. with respect to an expression).
    """
    point = (_tsr(), _BASE["beta"]) if at is None else tuple(sympy.sympify(a) for a in at)
    result = _replace(sympy.sympify(expr), point)
    if result.has(CP_FUNCTION):
        raise ParameterError("expr", "C_p only as values and partial derivatives", expr)
    return result


def _replace(e: sympy.Basic, point: tuple) -> sympy.Basic:
    if isinstance(e, sympy.Subs) and e.expr.has(CP_FUNCTION):
        return _cp_term(e.expr, dict(zip(e.variables, e.point, strict=True)), point)
    if isinstance(e, sympy.Derivative) and e.expr.func == CP_FUNCTION:
        return _cp_term(e, {}, point)
    if e.func == CP_FUNCTION:
        return _cp_term(e, {}, point)
    if not e.args or not e.has(CP_FUNCTION):
        return e
    return e.func(*(_replace(a, point) for a in e.args))


def _cp_term(e: sympy.Basic, substitution: dict, point: tuple) -> sympy.Symbol:
    """The symbol of one ``C_p`` value or derivative, after checking where it is taken."""
    call = e.expr if isinstance(e, sympy.Derivative) else e
    if call.func != CP_FUNCTION or len(call.args) != 2:
        raise ParameterError("expr", "C_p(lambda, beta) and its partial derivatives", e)
    orders = [0, 0]
    if isinstance(e, sympy.Derivative):
        for variable, count in e.variable_count:
            slots = [k for k, a in enumerate(call.args) if a == variable]
            if len(slots) != 1:
                raise ParameterError("expr", "partial derivatives of C_p in its arguments", e)
            orders[slots[0]] += int(count)
    where = tuple(sympy.sympify(a).xreplace(substitution) for a in call.args)
    if any(sympy.cancel(w - p) != 0 for w, p in zip(where, point, strict=True)):
        raise ParameterError("expr", f"C_p evaluated at {point}", where)
    return _cp_symbol(*orders)


# --- numeric functions ---------------------------------------------------------------------


class NumericFunction:
    """A lambdified expression (NumPy) with named, validated arguments.

    Call it with the symbols' values by name (``f(rho=1.225, R=63.0, ...)``) or in the order
    of ``arguments``; values broadcast like NumPy arrays. Matrices evaluate entry by
    entry and return shape ``broadcast + (rows, cols)``.

    Parameters
    ----------
    name : str
        The quantity.
    expression : sympy.Expr or sympy.ImmutableMatrix
        What is evaluated.

    Attributes
    ----------
    arguments : tuple of str
        The symbols it needs, in the canonical order (``s`` last).

    Raises
    ------
    ParameterTypeError
        On call, if an argument is not real numbers (complex allowed for ``s``): SymPy or
        CasADi symbols are rejected, not turned into NaN.
    ParameterError
        On call, if an argument is missing, unknown or not finite.
    """

    def __init__(self, name: str, expression: sympy.Basic) -> None:
        self.name = name
        self.expression = expression
        free = {symbol.name: symbol for symbol in expression.free_symbols}
        rank = {n: float(k) for k, n in enumerate(symbols())}  # "s" is last
        other = rank["s"] - 0.5  # filter states and the like: after the model's, before s
        self.arguments = tuple(sorted(free, key=lambda n: (rank.get(n, other), n)))
        args = [free[n] for n in self.arguments]
        entries = list(expression) if isinstance(expression, sympy.MatrixBase) else [expression]
        self._shape = expression.shape if isinstance(expression, sympy.MatrixBase) else ()
        self._entries = [sympy.lambdify(args, entry, modules="numpy") for entry in entries]

    def __call__(self, *args: Any, **kwargs: Any) -> np.ndarray:
        if len(args) > len(self.arguments):
            raise ParameterError(
                self.name, f"at most {len(self.arguments)} positional arguments", len(args)
            )
        values = dict(zip(self.arguments, args, strict=False))
        for key, value in kwargs.items():
            if key not in self.arguments:
                raise UnknownNameError(f"{self.name} argument", key, self.arguments)
            if key in values:
                raise ParameterError(key, "one value (given by position and by name)", value)
            values[key] = value
        missing = [n for n in self.arguments if n not in values]
        if missing:
            raise ParameterError(
                self.name, f"values for {', '.join(self.arguments)}", f"none for {missing}"
            )
        arrays = [finite_array(n, values[n], complex_ok=(n == "s")) for n in self.arguments]
        shape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else ()
        out = [np.broadcast_to(np.asarray(f(*arrays)), shape) for f in self._entries]
        if not self._shape:
            return out[0].copy()
        return np.stack(out, axis=-1).reshape(*shape, *self._shape)

    def __repr__(self) -> str:
        return f"NumericFunction({self.name}({', '.join(self.arguments)}))"


# --- result objects ------------------------------------------------------------------------


class _Expressions(Mapping):
    """Shared behaviour of the result objects: mapping access, LaTeX, lambdify, evaluate."""

    _KEYS: tuple[str, ...] = ()
    _TITLE = ""

    def __getitem__(self, key: str) -> sympy.Basic:
        if key not in self._KEYS:
            raise KeyError(f"{key!r}: expected one of {', '.join(self._KEYS)}")
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._KEYS)

    def __len__(self) -> int:
        return len(self._KEYS)

    def _latex_names(self) -> dict[sympy.Symbol, str]:
        names = {
            symbol: _LATEX_BASE[name]
            for name, symbol in self.symbols.items()
            if name in _LATEX_BASE
        }
        names.update({_cp_symbol(i, j): _cp_latex(i, j) for i, j in _cp_orders(4)})
        return names

    def latex(self, name: str | None = None) -> str | dict[str, str]:
        """``sympy.latex`` of one quantity, or of all of them.

        Parameters
        ----------
        name : str, optional
            A key; None for every one.

        Returns
        -------
        str or dict
            LaTeX (``C_{p,\\lambda}`` for ``Cp_lambda``, ``T_d`` for ``Td``), or a dict of
            it by key.
        """
        if name is None:
            return {key: self.latex(key) for key in self._KEYS}
        return sympy.latex(self[name], symbol_names=self._latex_names())

    def lambdify(self, name: str) -> NumericFunction:
        """A validated NumPy function of one quantity (see :class:`NumericFunction`).

        Parameters
        ----------
        name : str
            A key.

        Returns
        -------
        NumericFunction
            Its arguments are the symbols' values in SI units, its value in the quantity's.
        """
        return _numeric(self, name)

    def evaluate(
        self,
        model: TurbineModel,
        K: float | np.ndarray,
        op: OperatingPoint | None = None,
        *,
        s: complex | np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Every quantity at the steady states of the gains ``K``, with the spline's Cp.

        Parameters
        ----------
        model : TurbineModel
            The numeric model (its turbine and Cp spline).
        K : float or array_like
            Torque gains (N m s^2), finite and > 0.
        op : OperatingPoint, optional
            Wind speed, pitch and estimator (the paper's by default).
        s : complex or array_like, optional
            Laplace variable values (rad/s, finite); quantities that depend on ``s`` are
            included only when it is given, with shape ``(len(K), len(s))``.

        Returns
        -------
        dict
            Name -> array of shape ``(len(K),)`` (matrices: ``(len(K), rows, cols)``), in
            SI units.
        """
        values = operating_values(model, K, op)
        out = {}
        s_values = None if s is None else finite_array("s", np.atleast_1d(s), complex_ok=True)
        for key in self._KEYS:
            f = self.lambdify(key)
            if "s" in f.arguments:
                if s_values is None:
                    continue
                args = {n: values[n][:, None] for n in f.arguments if n != "s"}
                out[key] = f(**args, s=s_values[None, :])
            else:
                out[key] = f(**{n: _value(values, n, key) for n in f.arguments})
                if not f.arguments:  # a constant: one value per gain
                    out[key] = np.broadcast_to(out[key], values["K"].shape + out[key].shape)
        return out

    def __repr__(self) -> str:
        width = max(len(k) for k in self._KEYS)
        lines = [self._TITLE]
        for key in self._KEYS:
            value = self[key]
            text = sympy.sstr(value.tolist() if isinstance(value, sympy.MatrixBase) else value)
            lines.append(f"  {key:<{width}} = {text}")
        return "\n".join(lines)


def _value(values: Mapping[str, np.ndarray], name: str, key: str) -> np.ndarray:
    if name not in values:
        raise ParameterError(
            key, f"symbols with numeric values ({', '.join(values)})", f"{name} (no value)"
        )
    return values[name]


@functools.lru_cache(maxsize=256)
def _numeric_cached(name: str, expression: sympy.Basic) -> NumericFunction:
    return NumericFunction(name, expression)


def _numeric(owner: _Expressions, name: str) -> NumericFunction:
    return _numeric_cached(name, owner[name])


@dataclass(frozen=True, eq=False, repr=False)
class PlantLinearization(_Expressions):
    """The plant's exact linearization (state ``omega``, input ``K``, outputs ``P_r, P_g``).

    Mapping keys and attributes are SymPy expressions in the symbols of ``symbols``,
    valid at any point ``(omega, K)``; the Cp symbols are taken at ``lambda = omega R / V``.

    Parameters
    ----------
    A : sympy.Expr
        ``d(dw/dt)/dw`` (1/s).
    B : sympy.Expr
        ``d(dw/dt)/dK`` ((rad/s^2) per N m s^2).
    C1, C2 : sympy.Expr
        ``dP_r/dw``, ``dP_g/dw`` (W s/rad).
    D1, D2 : sympy.Expr
        ``dP_r/dK``, ``dP_g/dK`` (W per N m s^2).
    d0 : sympy.Expr
        Constant term of the denominator (N m s).
    D_s : sympy.Expr
        ``D(s) = I s + d0 = I det(s - A)`` (N m s).
    N_r1 : sympy.Expr
        ``P_r(s) = N_r1 / D(s)`` (W per N m s^2, times N m s).
    N_g1, N_g2 : sympy.Expr
        ``P_g(s) = (N_g2 s + N_g1) / D(s)`` (as ``N_r1``; ``N_g2`` times s).
    P_r, P_g : sympy.Expr
        The transfer functions from ``K`` to ``P_r`` and ``P_g``, rational in ``s``
        (W per N m s^2).
    pg_zero : sympy.Expr
        The zero of ``P_g(s)``, the root of its numerator (rad/s).
    tsr : sympy.Expr
        The tip-speed ratio ``omega R / V`` (-) at which the Cp symbols are taken.
    s : sympy.Symbol
        The Laplace variable (rad/s).
    symbols : mapping
        Every symbol by name (see :func:`symbols`).
    """

    A: sympy.Expr
    B: sympy.Expr
    C1: sympy.Expr
    C2: sympy.Expr
    D1: sympy.Expr
    D2: sympy.Expr
    d0: sympy.Expr
    D_s: sympy.Expr
    N_r1: sympy.Expr
    N_g1: sympy.Expr
    N_g2: sympy.Expr
    P_r: sympy.Expr
    P_g: sympy.Expr
    pg_zero: sympy.Expr
    tsr: sympy.Expr
    s: sympy.Symbol
    symbols: Mapping[str, sympy.Symbol]

    _KEYS = ("A", "B", "C1", "C2", "D1", "D2", "d0", "D_s", "N_r1", "N_g1", "N_g2")
    _KEYS += ("P_r", "P_g", "pg_zero")
    _TITLE = "PlantLinearization (state omega, input K, outputs P_r, P_g; Cp at R*omega/V)"


@dataclass(frozen=True, eq=False, repr=False)
class ObjectiveLinearization(_Expressions):
    """The exact linearization of one objective's system (state ``[omega, filter states]``,
    input ``K``, output the objective's power ``J`` in W), at the filters' steady state.

    For ``"Prhat"``: the paper's augmented system, ``A`` its ``A_hat``, ``C`` the partial
    derivatives of ``P_r_hat`` with respect to ``omega`` and ``wf``, ``D`` the one with
    respect to ``K``.

    Parameters
    ----------
    objective : str
        The registry name.
    states : tuple of str
        ``("omega", *filter states)``.
    A : sympy.ImmutableMatrix
        State matrix, (n, n) (1/s).
    B : sympy.ImmutableMatrix
        Input matrix, (n, 1) (state units per s per N m s^2).
    C : sympy.ImmutableMatrix
        Output matrix, (1, n): ``dJ/dx`` (W per state unit).
    D : sympy.Expr
        ``dJ/dK`` (W per N m s^2).
    partials : mapping
        The partial derivatives of ``J`` by name, also attributes and keys: ``dJ_domega``
        (W s/rad), ``dJ_d<state>`` for each filter state (e.g. ``dJ_dwf``, W per state
        unit) and ``dJ_dK`` (W per N m s^2).
    numerator, denominator : sympy.Expr
        Polynomials in ``s`` with ``J(s)/K(s) = numerator / denominator``, normalized as
        ``denominator = I prod(T_i) det(s I - A)`` (``T_i`` the filters' time constants; for
        ``"Prhat"`` it is ``(I s + d0)(Td s + 1)``).
    transfer_function : sympy.Expr
        ``numerator / denominator`` (W per N m s^2).
    steady_states : mapping
        Each filter state's steady value (the point of the linearization).
    s : sympy.Symbol
        The Laplace variable (rad/s).
    symbols : mapping
        Every symbol by name, filter states included.
    """

    objective: str
    states: tuple[str, ...]
    A: sympy.ImmutableMatrix
    B: sympy.ImmutableMatrix
    C: sympy.ImmutableMatrix
    D: sympy.Expr
    partials: Mapping[str, sympy.Expr]
    numerator: sympy.Expr
    denominator: sympy.Expr
    transfer_function: sympy.Expr
    steady_states: Mapping[str, sympy.Expr]
    s: sympy.Symbol
    symbols: Mapping[str, sympy.Symbol]

    @property
    def _KEYS(self) -> tuple[str, ...]:  # type: ignore[override]
        tail = ("numerator", "denominator", "transfer_function")
        return ("A", "B", "C", "D", *self.partials, *tail)

    @property
    def _TITLE(self) -> str:  # type: ignore[override]
        return (
            f"ObjectiveLinearization {self.objective!r} (states {', '.join(self.states)}, "
            "input K, output J in W; Cp at R*omega/V)"
        )

    def __getattr__(self, name: str) -> sympy.Expr:
        partials = self.__dict__.get("partials", {})
        if name in partials:
            return partials[name]
        raise AttributeError(name)

    def coefficients(self, which: str = "numerator") -> tuple[sympy.Expr, ...]:
        """Coefficients of the numerator or the denominator in ``s``, highest power first.

        Parameters
        ----------
        which : str
            ``"numerator"`` or ``"denominator"``.

        Returns
        -------
        tuple of sympy.Expr
            The coefficients, from ``s^n`` down to ``s^0``.

        Raises
        ------
        UnknownNameError
            For another ``which``.
        """
        if which not in ("numerator", "denominator"):
            raise UnknownNameError("which", which, ("numerator", "denominator"))
        return tuple(sympy.Poly(self[which], self.s).all_coeffs())


# --- derivations ---------------------------------------------------------------------------


def _tidy(e: sympy.Expr) -> sympy.Expr:
    """A readable canonical form: the sum of the terms of the cancelled rational function."""
    return sympy.expand(sympy.cancel(e))


def _polynomial(e: sympy.Expr) -> sympy.Expr:
    """``e`` as a polynomial in ``s``, each coefficient in canonical form."""
    coefficients = sympy.Poly(sympy.cancel(e), _S).all_coeffs()
    degree = len(coefficients) - 1
    return sum(_tidy(c) * _S ** (degree - k) for k, c in enumerate(coefficients))


def _plant_equations() -> dict[str, sympy.Expr]:
    constants = RotorConstants(rho=_BASE["rho"], R=_BASE["R"], I=_BASE["I"])
    return plant_signals(
        sympy_backend(),
        constants,
        CP_FUNCTION,
        _BASE["omega"],
        _BASE["K"],
        _BASE["V"],
        _BASE["beta"],
    )


def transfer_polynomials(
    A: sympy.MatrixBase, B: sympy.MatrixBase, C: sympy.MatrixBase, D: sympy.Expr, lead: sympy.Expr
) -> tuple[sympy.Expr, sympy.Expr]:
    """A single-input single-output ``C (sI - A)^-1 B + D`` as two polynomials in ``s``.

    Parameters
    ----------
    A, B, C : sympy.Matrix
        Shapes (n, n), (n, 1), (1, n).
    D : sympy.Expr
        Feedthrough.
    lead : sympy.Expr
        Leading coefficient of the denominator (the paper's ``I`` for the plant).

    Returns
    -------
    numerator, denominator : sympy.Expr
        ``lead (C adj(sI - A) B + D det(sI - A))`` and ``lead det(sI - A)``, expanded in
        ``s`` (the Laplace variable of :func:`symbols`).
    """
    resolvent = _S * sympy.eye(A.shape[0]) - A
    det = resolvent.det(method="berkowitz")
    numerator = lead * ((C * resolvent.adjugate() * B)[0, 0] + D * det)
    return _polynomial(numerator), _polynomial(lead * det)


@functools.lru_cache(maxsize=1)
def plant_linearization() -> PlantLinearization:
    """The plant's exact linearization, derived from :mod:`turbine_sym.plant.equations`.

    Returns
    -------
    PlantLinearization
        ``A, B, C1, C2, D1, D2, d0, D_s, N_r1, N_g1, N_g2, P_r, P_g, pg_zero`` as SymPy
        expressions (built once; the object is immutable).
    """
    eq = _plant_equations()
    omega, K, inertia = _BASE["omega"], _BASE["K"], _BASE["I"]

    def jac(signal: str, x: sympy.Symbol) -> sympy.Expr:
        return _tidy(replace_cp(sympy.diff(eq[signal], x)))

    A, B = jac("dw_dt", omega), jac("dw_dt", K)
    C1, C2, D1, D2 = jac("P_r", omega), jac("P_g", omega), jac("P_r", K), jac("P_g", K)
    a, b = sympy.Matrix([[A]]), sympy.Matrix([[B]])
    num_r, D_s = transfer_polynomials(a, b, sympy.Matrix([[C1]]), D1, inertia)
    num_g, _ = transfer_polynomials(a, b, sympy.Matrix([[C2]]), D2, inertia)
    poly_r, poly_g = sympy.Poly(num_r, _S), sympy.Poly(num_g, _S)
    if poly_r.degree() > 0 or poly_g.degree() != 1:
        raise ParameterError("plant", "P_r of relative degree 1, P_g biproper", (num_r, num_g))
    (zero,) = sympy.roots(poly_g, multiple=True)
    d0 = _tidy(D_s - inertia * _S)
    return PlantLinearization(
        A=A,
        B=B,
        C1=C1,
        C2=C2,
        D1=D1,
        D2=D2,
        d0=d0,
        D_s=D_s,
        N_r1=_tidy(poly_r.coeff_monomial(1)),
        N_g1=_tidy(poly_g.coeff_monomial(1)),
        N_g2=_tidy(poly_g.coeff_monomial(_S)),
        P_r=num_r / D_s,
        P_g=num_g / D_s,
        pg_zero=_tidy(zero),
        tsr=_tsr(),
        s=_S,
        symbols=MappingProxyType(symbols()),
    )


def objective_linearization(name: str) -> ObjectiveLinearization:
    """The exact linearization of a registered objective's system, from its registry record.

    The objective's ``power`` and its first-order ``filters``
    (:mod:`~turbine_sym.control.objectives`) are instantiated over the SymPy plant signals,
    exactly as the CasADi objective systems are; the Jacobians are taken at the filters'
    steady state.

    Parameters
    ----------
    name : str
        A registered objective (``"Pr"``, ``"Pg"``, ``"Prhat"``, ``"Prhat_exact"``, ...).

    Returns
    -------
    ObjectiveLinearization
        ``A, B, C, D``, the partial derivatives, numerator, denominator and transfer function
        as SymPy expressions (built once per objective; immutable).

    Raises
    ------
    ParameterTypeError, UnknownNameError
        If ``name`` is not a registered objective's name.
    """
    return _objective_linearization(get_objective(name))


def prhat_linearization() -> ObjectiveLinearization:
    """The paper's augmented system with the filtered derivative.

    Returns
    -------
    ObjectiveLinearization
        ``objective_linearization("Prhat")``: states ``[omega, wf]``, output ``P_r_hat``.
    """
    return objective_linearization("Prhat")


@functools.lru_cache(maxsize=32)
def _objective_linearization(objective: Objective) -> ObjectiveLinearization:
    eq = _plant_equations()
    b = _BASE
    filters = {f.name: sympy.Symbol(f.name, real=True) for f in objective.filters}
    for state in filters:
        if state in _BASE or state == "s" or state.startswith("Cp"):
            raise ParameterError("filter state name", "a name that is not a model symbol", state)

    def signals(states: Mapping[str, Any]) -> dict[str, Any]:
        return signal_map(
            eq,
            w=b["omega"],
            K=b["K"],
            V=b["V"],
            I=b["I"],
            Td=b["Td"],
            Kd=b["Kd"],
            filter_states=states,
        )

    live = signals(filters)
    x = [b["omega"], *filters.values()]
    f = sympy.Matrix([live["dw_dt"], *(flt.rate(live) for flt in objective.filters)])
    J = sympy.sympify(objective.power(live))
    steady = {
        filters[k]: sympy.sympify(v) for k, v in objective.steady_filter_states(signals({})).items()
    }

    def at_rest(e: sympy.Expr) -> sympy.Expr:
        return _tidy(replace_cp(sympy.sympify(e).subs(steady)))

    A = sympy.ImmutableMatrix(f.jacobian(x).applyfunc(at_rest))
    B = sympy.ImmutableMatrix(f.jacobian([b["K"]]).applyfunc(at_rest))
    C = sympy.ImmutableMatrix(sympy.Matrix([J]).jacobian(x).applyfunc(at_rest))
    D = at_rest(sympy.diff(J, b["K"]))
    lead = b["I"] * sympy.Mul(
        *(sympy.sympify(flt.time_constant(live)) for flt in objective.filters)
    )
    numerator, denominator = transfer_polynomials(A, B, C, D, at_rest(lead))
    states = ("omega", *filters)
    partials = {f"dJ_d{n}": C[0, k] for k, n in enumerate(states)}
    partials["dJ_dK"] = D
    table = symbols()
    table.update(filters)
    return ObjectiveLinearization(
        objective=objective.name,
        states=states,
        A=A,
        B=B,
        C=C,
        D=D,
        partials=MappingProxyType(partials),
        numerator=numerator,
        denominator=denominator,
        transfer_function=numerator / denominator,
        steady_states=MappingProxyType({k.name: _tidy(v) for k, v in steady.items()}),
        s=_S,
        symbols=MappingProxyType(table),
    )


# --- numeric values at an operating point --------------------------------------------------


def _cp_derivatives(model: TurbineModel) -> ca.Function:
    """``[lambda; beta] -> (Cp, its gradient, its Hessian)`` of the spline, exact (CasADi AD)."""
    key = "symbolic.cp_derivatives"
    if key not in model.cache:
        x = ca.SX.sym("x", 2)
        cp = model.turbine.surface.function(x)
        hessian, gradient = ca.hessian(cp, x)
        model.cache[key] = ca.Function(
            "cp_derivatives", [x], [cp, gradient, hessian], ["x"], ["cp", "grad", "hess"]
        )
    return model.cache[key]


def operating_values(
    model: TurbineModel, K: float | np.ndarray, op: OperatingPoint | None = None
) -> dict[str, np.ndarray]:
    """Numeric values of every symbol at the steady states of the gains ``K``.

    Parameters
    ----------
    model : TurbineModel
        The numeric model: its turbine's ``rho``, ``R``, ``I`` and Cp spline.
    K : float or array_like
        Torque gains (N m s^2), finite and > 0.
    op : OperatingPoint, optional
        Wind speed, pitch, ``Td`` and ``Kd`` (the paper's by default).

    Returns
    -------
    dict
        Symbol name -> array of shape ``(len(K),)``: ``rho, R, I, V, K, omega`` (the steady
        rotor speed), ``beta`` (rad), ``Td, Kd`` and the spline's ``Cp`` with its first and
        second derivatives at ``lambda = omega R / V`` (CasADi's exact spline derivatives).

    Raises
    ------
    ParameterTypeError
        If ``model`` is not a :class:`TurbineModel` or ``K`` is not real numbers.
    ParameterError
        If a gain is not finite and positive.
    NoSteadyStateError
        If a gain has no steady state inside the table.
    """
    if not isinstance(model, TurbineModel):
        raise ParameterTypeError("model", "a TurbineModel (build_model(turbine))", model)
    op = OperatingPoint() if op is None else op
    gains = finite_array("K", K).ravel()
    if gains.size == 0 or np.any(gains <= 0):
        raise ParameterError("K", "finite torque gains > 0 (N m s^2)", K)
    turbine = model.turbine
    pitch = op.pitch(turbine)
    omega = np.atleast_1d(steady_rotor_speed(model, gains, op.V, pitch))
    tsr = omega * turbine.radius / op.V
    n = gains.size
    cp, grad, hess = _cp_derivatives(model).map(n)(np.vstack([tsr, np.full(n, pitch)]))
    cp, grad, hess = np.asarray(cp).ravel(), np.asarray(grad), np.asarray(hess)
    hess = hess.reshape(2, n, 2)  # map() places the per-gain 2x2 blocks side by side
    full = np.full(n, 1.0)
    values = {
        "rho": turbine.rho * full,
        "R": turbine.radius * full,
        "I": turbine.inertia * full,
        "V": op.V * full,
        "K": gains,
        "omega": omega,
        "beta": pitch * full,
        "Td": op.Td * full,
        "Kd": op.Kd * full,
    }
    derivatives = {
        (0, 0): cp,
        (1, 0): grad[0],
        (0, 1): grad[1],
        (2, 0): hess[0, :, 0],
        (1, 1): hess[0, :, 1],
        (0, 2): hess[1, :, 1],
    }
    values.update({_cp_symbol(*k).name: v for k, v in derivatives.items()})
    if not all(np.all(np.isfinite(v)) for v in values.values()):  # pragma: no cover
        raise ParameterError("K", "gains whose steady states have finite Cp values", K)
    return values
