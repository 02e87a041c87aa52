"""Proofs of the paper's Section IV and V: exact identities, and the Jacobians at machine precision.

:func:`verify` checks three things, per quantity, and returns a :class:`Verification`:

1. **Exact, against the paper.** Each expression derived from the model's equations
   (:mod:`turbine_sym.linear.symbolic`) minus the paper's closed form, typed by hand in
   :func:`turbine_sym.linear.closed_form.paper_expressions` and evaluated there with SymPy
   symbols, is exactly zero: written over one denominator (``sympy.together``), its
   numerator expands to the zero polynomial (``pi`` counted as one more indeterminate). That
   decides the identity of two rational functions; it is a proof, not a sample.
2. **Numeric, against CasADi.** The CasADi Jacobians of the numeric model
   (:func:`turbine_sym.linear.linearization.linearize`) equal the symbolic expressions,
   lambdified and evaluated with the spline's Cp and its exact derivatives (CasADi AD of the
   B-spline), at every gain of the sweep (0.96-1.04 K*, 9 gains), to machine precision.
3. **Proofs** (:class:`Proof`) of the paper's statements about the transfer functions, with
   the steady state and the optimality of ``lambda*`` as stated assumptions.

Assumptions, named in every proof that uses them:

- ``S`` (steady state, torque balance): ``dw/dt = 0``, i.e. ``K = pi rho R^5 Cp / (2
  lambda^3)`` at the steady ``lambda = omega R / V`` (proof S derives it from the equations).
- ``O`` (optimum): at ``lambda*``, ``Cp_lambda = 0`` (first-order condition), ``Cp > 0``
  and ``Cp_lambda_lambda < 0`` (second-order condition, strict).

Along the steady branch every quantity is a function of ``lambda`` alone (``omega = lambda V /
R``, ``K = K(lambda)``), so a derivative with respect to ``K`` at K* is ``(d/dlambda) /
(dK/dlambda)`` at ``lambda*``, with ``dK/dlambda = -3 pi rho R^5 Cp / (2 lambda^4) != 0``
there (proof a4).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy

from ..control.settings import ESCSettings
from ..errors import ParameterError, ParameterTypeError
from ..plant.equations import RotorConstants, steady_gain, sympy_backend
from ..plant.model import TurbineModel
from ..plant.operating_point import OperatingPoint
from ..plant.steady_state import gain_of_tsr
from ..registry import Registry
from ..validation import finite_array, positive
from .averaging import best_phase
from .closed_form import paper_expressions
from .linearization import linearize, pg_zero, phase_compensation
from .symbolic import (
    CP_FUNCTION,
    NumericFunction,
    ObjectiveLinearization,
    PlantLinearization,
    cp_symbol,
    objective_linearization,
    operating_values,
    plant_linearization,
    prhat_linearization,
    replace_cp,
    symbols,
    transfer_polynomials,
)

__all__ = [
    "DITHER_FREQUENCIES",
    "RATIOS",
    "TOLERANCE",
    "ExactCheck",
    "NumericCheck",
    "Proof",
    "Verification",
    "exact_checks",
    "numeric_checks",
    "proofs",
    "verify",
]

#: The gains of the numeric comparison, over K*: 0.96 to 1.04 in steps of 0.01.
RATIOS = np.linspace(0.96, 1.04, 9)

#: Default bound on the relative errors against the Jacobians: 64 machine epsilons (the
#: measured maximum is a few epsilons; see :attr:`Verification.max_relative_error`).
TOLERANCE = 64 * np.finfo(float).eps

#: Dither frequencies (rad/s) of the numeric evidence for proof b4: the paper's two.
DITHER_FREQUENCIES = (0.1, 0.01)

_ASSUME_S = "S: steady state, K = pi rho R^5 Cp / (2 lambda^3) with lambda = omega R / V"
_ASSUME_O = "O: optimum, Cp_lambda = 0, Cp > 0 and Cp_lambda_lambda < 0 at lambda*"
_CURVATURE = "6 Cp + lambda*^2 Cp_lambda_lambda >= 0 at lambda* (so d0 grows with K at K*)"


def _is_zero(e: Any) -> bool:
    """Exactly zero as a rational function (entrywise for matrices).

    ``together`` writes ``e`` as one fraction ``p / q`` with polynomial ``p`` and ``q``
    (``pi`` is one more indeterminate); ``e`` is identically zero if and only if ``p``
    expands to the zero polynomial. This decides the identity, and skips the polynomial
    GCDs that ``cancel`` would compute.
    """
    if isinstance(e, sympy.MatrixBase):
        return all(_is_zero(x) for x in e)
    numerator, _ = sympy.fraction(sympy.together(sympy.sympify(e)))
    return sympy.expand(numerator) == 0


def _residual(a: Any, b: Any) -> Any:
    """``a - b``: exactly 0 when :func:`_is_zero` proves it, else cancelled for display."""
    if isinstance(a, sympy.MatrixBase):
        entries = [_residual(x, y) for x, y in zip(a, sympy.Matrix(b), strict=True)]
        return sympy.ImmutableMatrix(*a.shape, entries)
    difference = sympy.sympify(a) - sympy.sympify(b)
    return sympy.Integer(0) if _is_zero(difference) else sympy.cancel(difference)


def _text(e: Any) -> str:
    """Plain text of an expression, factored where that is shorter."""
    if isinstance(e, sympy.MatrixBase):
        return sympy.sstr(e.tolist())
    e = sympy.sympify(e)
    factored = sympy.factor(e)
    return sympy.sstr(factored if len(str(factored)) < len(str(e)) else e)


# --- result records ------------------------------------------------------------------------


@dataclass(frozen=True)
class ExactCheck:
    """One quantity derived from the model's equations against the paper, exactly.

    Parameters
    ----------
    system : str
        ``"plant"`` or ``"Prhat"``.
    quantity : str
        The key in the symbolic result (``"N_g1"``, ``"numerator"``, ...).
    derived : sympy.Expr
        From :mod:`turbine_sym.linear.symbolic` (the model's equations).
    reference : sympy.Expr
        From the paper's closed forms
        (:func:`~turbine_sym.linear.closed_form.paper_expressions` with SymPy symbols).
    source : str
        Where the reference comes from.
    residual : sympy.Expr
        ``derived - reference``: exactly 0 when proved identical, else the cancelled
        difference.
    """

    system: str
    quantity: str
    derived: Any
    reference: Any
    source: str
    residual: Any

    @property
    def proved(self) -> bool:
        """Whether the residual is exactly zero."""
        return _is_zero(self.residual)


@dataclass(frozen=True)
class NumericCheck:
    """One quantity, symbolic (lambdified) against the CasADi Jacobians, over the sweep.

    Parameters
    ----------
    system : str
        ``"plant"`` or ``"Prhat"``.
    quantity : str
        The key in the symbolic result.
    max_relative_error : float
        ``max |symbolic - Jacobian| / scale`` over the gains (and entries).
    scale : str
        ``"|value|"``, or ``"sum of |terms|"`` for a quantity that the Jacobian route
        computes as a sum that cancels (``N_g1`` vanishes at K*): the magnitude of the
        terms summed, the precision the value carries.
    gains : int
        How many gains were compared.
    """

    system: str
    quantity: str
    max_relative_error: float
    scale: str
    gains: int


@dataclass(frozen=True)
class Proof:
    """One statement of the paper, proved exactly or shown numerically.

    Parameters
    ----------
    key : str
        Short label (``"a1"``, ``"b4"``, ...).
    statement : str
        What is shown.
    assumptions : tuple of str
        What the statement rests on (``S``, ``O`` and any property of the Cp table).
    exact : bool
        True: the statement follows from its assumptions by exact symbolic identities
        (``sympy`` cancellation and SymPy's sign assumptions). False: only numeric.
    holds : bool
        Whether every identity cancelled to zero and every numeric check passed.
    result : str
        The derived formula(s), plain text.
    evidence : str
        Numeric evidence on the turbine verified (or an independent numeric route).
    numeric_assumptions : tuple of str
        The assumptions that are properties of the Cp table, which no closed form gives:
        checked numerically on the spline (in ``evidence``), not proved.
    """

    key: str
    statement: str
    assumptions: tuple[str, ...]
    exact: bool
    holds: bool
    result: str
    evidence: str = ""
    numeric_assumptions: tuple[str, ...] = ()


@dataclass(frozen=True)
class Verification:
    """Everything :func:`verify` checked; ``str()`` is a readable report.

    Parameters
    ----------
    exact : tuple of ExactCheck
        Model-derived expressions against the paper's closed forms.
    numeric : tuple of NumericCheck
        Symbolic expressions against the CasADi Jacobians over the sweep.
    proofs : tuple of Proof
        The paper's statements (a), (b) and the related identities.
    K_star : float
        Optimal gain of the turbine verified (N m s^2).
    ratios : numpy.ndarray
        Gains of the numeric comparison over K* (-).
    tolerance : float
        Bound on the numeric relative errors.
    timings : mapping
        Seconds spent in each part (``"derivation"``, ``"exact"``, ``"numeric"``,
        ``"proofs"``, ``"total"``).
    """

    exact: tuple[ExactCheck, ...]
    numeric: tuple[NumericCheck, ...]
    proofs: tuple[Proof, ...]
    K_star: float
    ratios: np.ndarray
    tolerance: float
    timings: Mapping[str, float] = field(default_factory=dict)

    @property
    def max_relative_error(self) -> float:
        """Largest relative error against the Jacobians over every quantity and gain."""
        return max(c.max_relative_error for c in self.numeric)

    @property
    def ok(self) -> bool:
        """Every exact residual zero, every numeric error within tolerance, every proof holds."""
        return (
            all(c.proved for c in self.exact)
            and self.max_relative_error <= self.tolerance
            and all(p.holds for p in self.proofs)
        )

    def summary(self) -> dict[str, object]:
        """The verdicts, the largest error and the timings.

        Returns
        -------
        dict
            ``ok``, ``exact_proved`` and ``exact_total`` (counts), ``max_relative_error``,
            ``tolerance``, ``proofs`` (key -> ``exact``, ``holds``,
            ``numeric_assumptions``) and ``timings_s``; JSON-ready.
        """
        return {
            "ok": self.ok,
            "exact_proved": sum(c.proved for c in self.exact),
            "exact_total": len(self.exact),
            "max_relative_error": self.max_relative_error,
            "tolerance": self.tolerance,
            "proofs": {
                p.key: {
                    "exact": p.exact,
                    "holds": p.holds,
                    "numeric_assumptions": list(p.numeric_assumptions),
                }
                for p in self.proofs
            },
            "timings_s": dict(self.timings),
        }

    def __str__(self) -> str:
        numeric = {(c.system, c.quantity): c for c in self.numeric}
        exact = {(c.system, c.quantity): c for c in self.exact}
        keys = list(exact) + [k for k in numeric if k not in exact]
        ratios = f"{self.ratios.min():g}-{self.ratios.max():g} K*"
        lines = [
            f"Symbolic verification: K* = {self.K_star:.10g} N m s^2, {len(self.ratios)} gains "
            f"in {ratios}; {'OK' if self.ok else 'FAILED'} "
            f"(total {self.timings.get('total', math.nan):.2f} s)",
            "",
            f"{'system':<7}{'quantity':<19}{'model - paper (exact)':<24}"
            f"{'vs Jacobians (max rel. err)':<28}scale",
        ]
        for key in keys:
            e, n = exact.get(key), numeric.get(key)
            residual = "-" if e is None else ("0" if e.proved else _text(e.residual)[:20])
            error = "-" if n is None else f"{n.max_relative_error:.2e}"
            lines.append(
                f"{key[0]:<7}{key[1]:<19}{residual:<24}{error:<28}{'' if n is None else n.scale}"
            )
        lines += [
            "",
            f"max relative error vs Jacobians: {self.max_relative_error:.2e} "
            f"(tolerance {self.tolerance:.1e})",
            "",
            "Proofs",
        ]
        for p in self.proofs:
            how = "proved exactly" if p.exact else "numeric evidence only"
            if p.exact and p.numeric_assumptions:
                how += " (table properties checked numerically)"
            verdict = how if p.holds else f"FAILED ({how})"
            lines.append(f"[{p.key}] {verdict}: {p.statement}")
            lines.append(f"     assumptions: {'; '.join(p.assumptions) or 'none'}")
            if p.numeric_assumptions:
                lines.append(f"     checked numerically: {'; '.join(p.numeric_assumptions)}")
            lines.append(f"     result: {p.result}")
            if p.evidence:
                lines.append(f"     evidence: {p.evidence}")
        return "\n".join(lines)


# --- 1. exact comparison with the paper ----------------------------------------------------


def _paper(table: Mapping[str, sympy.Symbol]) -> dict[str, Any]:
    names = ("rho", "R", "I", "V", "K", "omega", "Cp", "Cp_lambda", "Td", "Kd")
    return paper_expressions(*(table[n] for n in names), pi=sympy.pi)


_PAPER = "paper Sec. IV (closed_form.paper_expressions)"
_PAPER_V = "paper Sec. V (closed_form.paper_expressions)"


def exact_checks(
    plant: PlantLinearization | None = None, prhat: ObjectiveLinearization | None = None
) -> tuple[ExactCheck, ...]:
    """Every quantity of Sections IV and V, model-derived minus the paper's, cancelled.

    Parameters
    ----------
    plant : PlantLinearization, optional
        The plant's symbolic linearization
        (:func:`~turbine_sym.linear.symbolic.plant_linearization` by default).
    prhat : ObjectiveLinearization, optional
        The ``Prhat`` system's (:func:`~turbine_sym.linear.symbolic.prhat_linearization` by
        default).

    Returns
    -------
    tuple of ExactCheck
        One per quantity, each with its residual (exactly 0 when proved).
    """
    plant = plant_linearization() if plant is None else plant
    prhat = prhat_linearization() if prhat is None else prhat
    f = _paper(plant.symbols)
    s, inertia = plant.s, plant.symbols["I"]
    D_s = inertia * s + f["d0"]
    paper = {
        **{k: (f[k], _PAPER) for k in ("A", "B", "C1", "C2", "D1", "D2", "d0")},
        **{k: (f[k], _PAPER) for k in ("N_r1", "N_g1", "N_g2")},
        "D_s": (D_s, _PAPER + ": D(s) = I s + d0"),
        "P_r": (f["N_r1"] / D_s, _PAPER + ": P_r = N_r1 / D(s)"),
        "P_g": ((f["N_g2"] * s + f["N_g1"]) / D_s, _PAPER + ": P_g = (N_g2 s + N_g1) / D(s)"),
        "pg_zero": (-f["N_g1"] / f["N_g2"], _PAPER + ": root of N_g2 s + N_g1"),
    }
    checks = [
        ExactCheck("plant", k, plant[k], ref, src, _residual(plant[k], ref))
        for k, (ref, src) in paper.items()
    ]
    # Section V: the paper's matrices, and the transfer function they imply, computed with
    # SymPy's matrix inverse (not the adjugate route of the model's polynomials).
    A_hat = sympy.ImmutableMatrix(f["A_hat"])
    B_hat = sympy.ImmutableMatrix(f["B_hat"])
    C_hat = sympy.ImmutableMatrix([[f["dPrhat_dw"], f["dPrhat_dwf"]]])
    tf = (C_hat * (s * sympy.eye(2) - A_hat).inv() * B_hat)[0, 0] + f["dPrhat_dK"]
    den = (inertia * s + f["d0"]) * (plant.symbols["Td"] * s + 1)
    augmented = {
        "A": (A_hat, _PAPER_V + ": A_hat"),
        "B": (B_hat, _PAPER_V + ": B_hat"),
        "dJ_domega": (f["dPrhat_dw"], _PAPER_V + ": dP_r_hat/domega"),
        "dJ_dwf": (f["dPrhat_dwf"], _PAPER_V + ": dP_r_hat/dwf"),
        "dJ_dK": (f["dPrhat_dK"], _PAPER_V + ": dP_r_hat/dK"),
        "denominator": (den, _PAPER_V + ": (I s + d0)(Td s + 1), A_hat block-triangular"),
        "numerator": (tf * den, _PAPER_V + ": C_hat (sI - A_hat)^-1 B_hat + D_hat, times it"),
        "transfer_function": (tf, _PAPER_V + ": C_hat (sI - A_hat)^-1 B_hat + D_hat"),
    }
    checks += [
        ExactCheck("Prhat", k, prhat[k], ref, src, _residual(prhat[k], ref))
        for k, (ref, src) in augmented.items()
    ]
    return tuple(checks)


# --- 2. numeric comparison with the CasADi Jacobians ---------------------------------------


@functools.lru_cache(maxsize=4)
def _generic_polynomials(n: int) -> tuple[list[Callable], list[Callable], list[Callable], list]:
    """Coefficient functions of ``C (sI - A)^-1 B + D`` in the entries of ``A, B, C, D`` and
    the lead, with the sum of the magnitudes of their terms (the precision they carry)."""
    a = sympy.Matrix(n, n, lambda i, j: sympy.Symbol(f"a{i}{j}", real=True))
    b = sympy.Matrix(n, 1, lambda i, _: sympy.Symbol(f"b{i}", real=True))
    c = sympy.Matrix(1, n, lambda _, j: sympy.Symbol(f"c{j}", real=True))
    d, lead = sympy.Symbol("d", real=True), sympy.Symbol("lead", positive=True)
    args = [*a, *b, *c, d, lead]
    num, den = transfer_polynomials(a, b, c, d, lead)
    s = symbols()["s"]

    def functions(poly: sympy.Expr) -> tuple[list[Callable], list[Callable]]:
        coefficients = sympy.Poly(poly, s).all_coeffs()
        values = [sympy.lambdify(args, x, "numpy") for x in coefficients]
        magnitude = [
            sympy.Add(*(sympy.Abs(t) for t in sympy.Add.make_args(sympy.expand(x))))
            for x in coefficients
        ]
        return values, [sympy.lambdify(args, x, "numpy") for x in magnitude]

    num_values, num_scales = functions(num)
    den_values, den_scales = functions(den)
    return num_values, num_scales, den_values, den_scales


def _jacobian_polynomials(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, lead: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Numerator and denominator coefficients (highest power first) from numeric matrices,
    with the magnitude of the terms each one sums."""
    args = [*A.ravel(), *B.ravel(), *C.ravel(), D, lead]
    groups = _generic_polynomials(A.shape[0])
    num, num_scale, den, den_scale = (
        np.array([f(*args) for f in group], dtype=float) for group in groups
    )
    return num, num_scale, den, den_scale


def _relative(symbolic: np.ndarray, reference: np.ndarray, scale: np.ndarray) -> float:
    symbolic, reference = np.asarray(symbolic, float), np.asarray(reference, float)
    difference = np.abs(symbolic - reference)
    scale = np.broadcast_to(np.abs(scale), difference.shape)
    exact = difference == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(exact, 0.0, difference / np.where(scale > 0, scale, 0.0))
    return float(np.max(ratio)) if ratio.size else 0.0


def numeric_checks(
    model: TurbineModel,
    K_star: float,
    ratios: np.ndarray = RATIOS,
    op: OperatingPoint | None = None,
) -> tuple[NumericCheck, ...]:
    """The symbolic expressions, lambdified with the spline's Cp, against the Jacobians.

    Parameters
    ----------
    model : TurbineModel
        The numeric model.
    K_star : float
        Optimal gain (N m s^2).
    ratios : array_like
        Gains over K*.
    op : OperatingPoint, optional
        Operating point (the paper's by default).

    Returns
    -------
    tuple of NumericCheck
        One per quantity, with its largest relative error over the gains.

    Raises
    ------
    ParameterTypeError, ParameterError
        As :func:`verify`.
    """
    K_star, ratios = _checked(model, K_star, ratios)
    op = OperatingPoint() if op is None else op
    gains = K_star * ratios
    m = gains.size
    plant, prhat = plant_linearization(), prhat_linearization()
    sym = plant.evaluate(model, gains, op)
    lins = linearize(model, gains, op)
    inertia = model.turbine.inertia
    A = np.array([lin.A[0, 0] for lin in lins])
    B = np.array([lin.B[0, 0] for lin in lins])
    C = np.array([lin.C[:, 0] for lin in lins])
    D = np.array([lin.D[:, 0] for lin in lins])
    direct = {"A": A, "B": B, "C1": C[:, 0], "C2": C[:, 1], "D1": D[:, 0], "D2": D[:, 1]}
    checks = [
        NumericCheck("plant", k, _relative(sym[k], v, v), "|value|", m) for k, v in direct.items()
    ]
    # Numerators and the denominator from the Jacobian matrices, as polynomials.
    r = [_jacobian_polynomials(lin.A, lin.B, lin.C[:1], lin.D[0, 0], inertia) for lin in lins]
    g = [_jacobian_polynomials(lin.A, lin.B, lin.C[1:], lin.D[1, 0], inertia) for lin in lins]
    from_jacobians = {
        "d0": (np.array([x[2][-1] for x in r]), np.array([x[3][-1] for x in r])),
        "N_r1": (np.array([x[0][-1] for x in r]), np.array([x[1][-1] for x in r])),
        "N_g1": (np.array([x[0][-1] for x in g]), np.array([x[1][-1] for x in g])),
        "N_g2": (np.array([x[0][0] for x in g]), np.array([x[1][0] for x in g])),
    }
    checks += [
        NumericCheck("plant", k, _relative(sym[k], v, scale), "sum of |terms|", m)
        for k, (v, scale) in from_jacobians.items()
    ]
    zero = np.array([pg_zero(lin) for lin in lins])
    zero_scale = np.abs(A) + np.abs(C[:, 1] * B / D[:, 1])
    checks.append(
        NumericCheck(
            "plant", "pg_zero", _relative(sym["pg_zero"], zero, zero_scale), "sum of |terms|", m
        )
    )

    aug = linearize(model, gains, op, objective="Prhat")
    sym_hat = prhat.evaluate(model, gains, op)
    matrices = {
        "A": np.array([lin.A for lin in aug]),
        "B": np.array([lin.B for lin in aug]),
        "dJ_domega": np.array([lin.C[0, 0] for lin in aug]),
        "dJ_dwf": np.array([lin.C[0, 1] for lin in aug]),
        "dJ_dK": np.array([lin.D[0, 0] for lin in aug]),
    }
    checks += [
        NumericCheck("Prhat", k, _relative(sym_hat[k], v, v), "|value|", m)
        for k, v in matrices.items()
    ]
    lead = inertia * op.Td
    polys = [_jacobian_polynomials(lin.A, lin.B, lin.C, lin.D[0, 0], lead) for lin in aug]
    values = operating_values(model, gains, op)
    for key, index in (("numerator", 0), ("denominator", 2)):
        coefficients = prhat.coefficients(key)
        symbolic = np.array([_evaluate(c, values, m) for c in coefficients]).T
        jac = np.array([p[index] for p in polys])
        scale = np.array([p[index + 1] for p in polys])
        checks.append(
            NumericCheck("Prhat", key, _relative(symbolic, jac, scale), "sum of |terms|", m)
        )
    return tuple(checks)


def _evaluate(expr: sympy.Expr, values: Mapping[str, np.ndarray], m: int) -> np.ndarray:
    """A coefficient at every gain, through the validated :class:`NumericFunction`."""
    f = NumericFunction("coefficient", sympy.sympify(expr))
    return np.broadcast_to(f(**{n: values[n] for n in f.arguments}), (m,))


# --- 3. proofs -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Branch:
    """The steady branch parametrized by lambda: substitutions and derivatives in K."""

    lam: sympy.Symbol
    substitution: Mapping[sympy.Symbol, sympy.Expr]
    K: sympy.Expr
    dK_dlambda: sympy.Expr

    def of(self, e: sympy.Expr) -> sympy.Expr:
        """``e`` along the branch, as a function of ``lambda`` (Cp an undefined function)."""
        return sympy.sympify(e).subs(self.substitution)

    def back(self, e: sympy.Expr) -> sympy.Expr:
        """Cp values and derivatives at ``lambda`` back to symbols."""
        return sympy.cancel(replace_cp(e, at=(self.lam, symbols()["beta"])))

    def d_dK_at_optimum(self, e: sympy.Expr) -> sympy.Expr:
        """``de/dK`` along the branch at ``lambda*`` (``Cp_lambda = 0``)."""
        derivative = self.back(sympy.diff(self.of(e), self.lam)) / self.dK_dlambda
        return sympy.factor(sympy.cancel(derivative.subs(cp_symbol(1), 0)))

    def at_optimum(self, e: sympy.Expr) -> sympy.Expr:
        """``e`` on the branch at ``lambda*``."""
        return sympy.factor(sympy.cancel(self.back(self.of(e)).subs(cp_symbol(1), 0)))


def _branch(steady_K: sympy.Expr) -> _Branch:
    """The steady branch: ``K`` by torque balance (proof S), then ``omega = lambda V / R``
    and the Cp symbols as the undefined function of ``lambda`` and its derivatives (applied
    in this order by ``subs``)."""
    t = symbols()
    lam = sympy.Symbol("lambda", positive=True)
    cp = CP_FUNCTION(lam, t["beta"])
    constants = RotorConstants(rho=t["rho"], R=t["R"], I=t["I"])
    K_of_lambda = steady_gain(sympy_backend(), constants, cp, lam)
    substitution = {
        t["K"]: steady_K,
        t["omega"]: lam * t["V"] / t["R"],
        cp_symbol(): cp,
        cp_symbol(1): sympy.diff(cp, lam),
        cp_symbol(2): sympy.diff(cp, lam, 2),
    }
    dK = sympy.cancel(replace_cp(sympy.diff(K_of_lambda, lam), at=(lam, t["beta"])))
    return _Branch(lam, MappingProxyType(substitution), K_of_lambda, dK)


def _under_O(e: sympy.Expr) -> sympy.Expr:
    """``e`` with ``Cp_lambda_lambda = -q`` and ``Cp = p``, ``q, p > 0`` (assumption O), so
    that SymPy's assumptions decide its sign (the other symbols are positive already)."""
    q = sympy.Symbol("q", positive=True)
    p = sympy.Symbol("p", positive=True)
    return sympy.sympify(e).subs({cp_symbol(2): -q, cp_symbol(): p})


def _steady_state_proof(plant: PlantLinearization) -> tuple[Proof, sympy.Expr]:
    """Proof S: dw/dt = 0 solved for K is the paper's K(Cp)."""
    from .symbolic import _plant_equations  # the same equations the derivations use

    t = plant.symbols
    rate = replace_cp(_plant_equations()["dw_dt"])
    (solution,) = sympy.solve(rate, t["K"])
    constants = RotorConstants(rho=t["rho"], R=t["R"], I=t["I"])
    paper = steady_gain(sympy_backend(), constants, t["Cp"], plant.tsr)
    holds = _is_zero(solution - paper)
    return (
        Proof(
            "S",
            "torque balance dw/dt = 0 holds exactly where K = pi rho R^5 Cp / (2 lambda^3)",
            (),
            True,
            holds,
            f"K = {_text(solution)}",
        ),
        solution,
    )


@dataclass(frozen=True)
class _Context:
    """What the proofs share: the model and operating point, the plant's expressions, the
    steady branch and the linearizations at K* and the paper's gains near it."""

    model: TurbineModel
    K_star: float
    op: OperatingPoint
    plant: PlantLinearization
    K_steady: sympy.Expr
    branch: _Branch
    at_k_star: Mapping[str, np.ndarray]
    lins: tuple
    zeros: np.ndarray

    def on_steady(self, e: sympy.Expr) -> sympy.Expr:
        """``e`` with ``K`` by torque balance (proof S), cancelled."""
        return sympy.cancel(sympy.sympify(e).subs({self.plant.symbols["K"]: self.K_steady}))

    @functools.cached_property
    def c(self) -> sympy.Expr:
        """``dN_r1/dK`` at K* along the branch (proofs b2-b4)."""
        return self.branch.d_dK_at_optimum(self.plant.N_r1)

    @functools.cached_property
    def D_branch(self) -> sympy.Expr:
        """``D*(s)``, the denominator on the branch at ``lambda*`` (proofs b2, b3)."""
        return self.branch.at_optimum(self.plant.D_s)


#: The paper's gains over K* other than 1, for the numeric evidence of a1, a2 and a4.
_NEAR = np.array([0.96, 0.98, 1.02, 1.04])


def _context(model: TurbineModel, K_star: float, op: OperatingPoint) -> _Context:
    plant = plant_linearization()
    _, K_steady = _steady_state_proof(plant)
    lins = tuple(linearize(model, K_star * np.concatenate([[1.0], _NEAR]), op))
    return _Context(
        model=model,
        K_star=K_star,
        op=op,
        plant=plant,
        K_steady=K_steady,
        branch=_branch(K_steady),
        at_k_star=operating_values(model, K_star, op),
        lins=lins,
        zeros=np.array([pg_zero(lin) for lin in lins]),
    )


@dataclass(frozen=True)
class _ProofStep:
    """One registered proof: its key (the :attr:`Proof.key`) and the function that builds it
    from the shared :class:`_Context`."""

    name: str
    build: Callable[[_Context], Proof]


#: The proofs :func:`proofs` gives, in its order (registration order).
_PROOFS: Registry[_ProofStep] = Registry("proof", _ProofStep)


def _proof(name: str) -> Callable[[Callable[[_Context], Proof]], Callable[[_Context], Proof]]:
    """Register the decorated function as proof ``name``."""

    def register(build: Callable[[_Context], Proof]) -> Callable[[_Context], Proof]:
        _PROOFS.register(_ProofStep(name, build))
        return build

    return register


@_proof("S")
def _proof_s(ctx: _Context) -> Proof:
    """S: torque balance solved for K is the paper's K(Cp)."""
    return _steady_state_proof(ctx.plant)[0]


@_proof("O")
def _proof_o(ctx: _Context) -> Proof:
    """O: the spline's lambda* satisfies assumption O (numeric)."""
    return _optimum_evidence(ctx.model, ctx.op, ctx.at_k_star)


@_proof("a1")
def _proof_a1(ctx: _Context) -> Proof:
    """(a1): the DC gains vanish at K*."""
    plant, lins = ctx.plant, ctx.lins
    omega, Cp_l = plant.symbols["omega"], cp_symbol(1)
    N_r1, N_g1, d0 = (ctx.on_steady(plant[k]).subs(Cp_l, 0) for k in ("N_r1", "N_g1", "d0"))
    d0_ratio = sympy.cancel(d0 / (3 * ctx.K_steady * omega))
    dc_r, dc_g = sympy.cancel(N_r1 / d0), sympy.cancel(N_g1 / d0)
    return Proof(
        "a1",
        "at K* the DC gains P_r(0) = N_r1/d0 and P_g(0) = N_g1/d0 vanish, d0 = 3 K* w* > 0",
        (_ASSUME_S, _ASSUME_O),
        True,
        N_r1 == 0 and N_g1 == 0 and dc_r == 0 and dc_g == 0 and d0_ratio == 1,
        f"N_r1 = {N_r1}, N_g1 = {N_g1}, d0 = 3 K w = {_text(d0)}",
        f"linearize: max |P(0)| at K* / at 0.96 K* = "
        f"{abs(lins[0].dc_gain()).max() / abs(lins[1].dc_gain()).max():.1e} "
        "(rounding of lambda*)",
    )


@_proof("a2")
def _proof_a2(ctx: _Context) -> Proof:
    """(a2): the zero of P_g is at s = 0 at K*."""
    zero_opt = ctx.on_steady(ctx.plant.pg_zero).subs(cp_symbol(1), 0)
    return Proof(
        "a2",
        "at K* the zero of P_g(s) is at s = 0",
        (_ASSUME_S, _ASSUME_O),
        True,
        zero_opt == 0,
        f"pg_zero = {zero_opt}",
        f"pg_zero at K* = {ctx.zeros[0]:.2e} rad/s vs {ctx.zeros[1]:.2e} at 0.96 K*",
    )


@_proof("a3")
def _proof_a3(ctx: _Context) -> Proof:
    """(a3): equal DC gains on the whole branch; the zero has the sign of Cp_lambda."""
    plant, Cp_l = ctx.plant, cp_symbol(1)
    difference = ctx.on_steady(plant.N_g1 - plant.N_r1)
    zero_steady = sympy.factor(ctx.on_steady(plant.pg_zero))
    factor = sympy.cancel(zero_steady / Cp_l)
    return Proof(
        "a3",
        "on the steady branch N_g1 = N_r1 (P_r and P_g have equal DC gains at every K) "
        "and the zero of P_g has the sign of Cp_lambda",
        (_ASSUME_S,),
        True,
        difference == 0 and not factor.has(Cp_l) and bool(factor.is_positive),
        f"N_g1 - N_r1 = {difference}; pg_zero = -N_g1/N_g2 = {_text(zero_steady)}",
    )


@_proof("a4")
def _proof_a4(ctx: _Context) -> Proof:
    """(a4): the local sign relation, zero = (K - K*) * positive + o(K - K*)."""
    branch, K_star = ctx.branch, ctx.K_star
    dzero_dK = branch.d_dK_at_optimum(ctx.plant.pg_zero)
    dK_opt = sympy.factor(branch.dK_dlambda.subs(cp_symbol(1), 0))
    crossing = _crossing(ctx.model, K_star, ctx.op)
    signs = bool(np.all(np.sign(ctx.zeros[1:]) == np.sign(_NEAR - 1)))
    return Proof(
        "a4",
        "near K* the zero's sign is the sign of K - K*: d(zero)/dK > 0 at K*",
        (_ASSUME_S, _ASSUME_O),
        True,
        bool(_under_O(dzero_dK).is_positive) and bool(_under_O(dK_opt).is_negative),
        f"dK/dlambda = {_text(dK_opt)} < 0 at lambda*; d(zero)/dK = {_text(dzero_dK)} > 0 at K*",
        f"sign(zero) = sign(K - K*) at K/K* = 0.96, 0.98, 1.02, 1.04: {signs}; the "
        f"zero crosses s = 0 at K/K* = 1 {crossing / K_star - 1:+.1e} "
        "(pg_zero_crossing_gain)",
    )


@_proof("a5")
def _proof_a5(ctx: _Context) -> Proof:
    """(a5): the global sign relation, which needs properties of the table."""
    branch, t = ctx.branch, ctx.plant.symbols
    lam = branch.lam
    omega_branch = lam * t["V"] / t["R"]
    stability = sympy.cancel(
        branch.back(branch.of(ctx.plant.d0)) + omega_branch * lam * branch.dK_dlambda
    )
    interval = _sign_interval(ctx.model, ctx.op, ctx.K_star)
    table = (
        "d0 > 0 (stable steady states) between lambda and lambda*",
        "Cp(., beta) unimodal there: sign(Cp_lambda) = sign(lambda* - lambda)",
    )
    return Proof(
        "a5",
        "globally, sign(zero) = sign(K - K*) on every stretch of the steady branch around "
        "lambda* that is stable and on which Cp(., beta) rises below lambda* and falls above",
        (_ASSUME_S, _ASSUME_O, *table),
        True,
        stability == 0 and interval["holds"],
        "d0 = -omega lambda dK/dlambda on the branch (exact), so d0 > 0 makes K(lambda) "
        "decreasing: sign(K - K*) = sign(lambda* - lambda) = sign(Cp_lambda) = "
        "sign(zero) (a3)",
        "on the spline both table properties hold for K/K* in [{:.4g}, {:.4g}], i.e. "
        "lambda in [{:.4g}, {:.4g}] of the table's [{:g}, {:g}] (2001-point grid), so "
        "there the sign relation is global".format(
            *interval["K"], *interval["lambda"], *interval["table"]
        ),
        table,
    )


@_proof("b1")
def _proof_b1(ctx: _Context) -> Proof:
    """(b1): P_g at K* is N_g2 s / D(s)."""
    plant, Cp_l = ctx.plant, cp_symbol(1)
    Pg_opt = sympy.factor(sympy.cancel(ctx.on_steady(plant.P_g).subs(Cp_l, 0)))
    N_g2 = ctx.on_steady(plant.N_g2)
    D_opt = ctx.on_steady(plant.D_s).subs(Cp_l, 0)
    return Proof(
        "b1",
        "at K*, P_g(s) = N_g2 s / D(s)",
        (_ASSUME_S, _ASSUME_O),
        True,
        _is_zero(Pg_opt - N_g2 * plant.s / D_opt),
        f"P_g(s) = {_text(Pg_opt)}",
    )


@_proof("b2")
def _proof_b2(ctx: _Context) -> Proof:
    """(b2): P_r / (K - K*) tends to c / D*(s)."""
    c = ctx.c
    return Proof(
        "b2",
        "P_r(s) / (K - K*) tends to c / D*(s) as K -> K*: the same denominator as P_g at K*",
        (_ASSUME_S, _ASSUME_O),
        True,
        bool(_under_O(c).is_negative) and not c.has(ctx.plant.s),
        f"c = dN_r1/dK at K* = {_text(c)} < 0; D*(s) = {_text(ctx.D_branch)}",
    )


@_proof("b3")
def _proof_b3(ctx: _Context) -> Proof:
    """(b3): the phase relation at K*, P_g leading the limit of P_r by 90 degrees."""
    s = ctx.plant.s
    limit = ctx.c / ctx.D_branch  # lim P_r(s) / (K - K*): N_r1 has no s, D(s) is continuous in K
    ratio = sympy.factor(sympy.cancel(ctx.branch.at_optimum(ctx.plant.P_g) / (-limit)))
    k = sympy.cancel(ratio / s)
    return Proof(
        "b3",
        "arg P_g(jw) at K* = arg lim_{K -> K*-} P_r(jw) / (K* - K) + 90 deg, for every w > 0 "
        "(= arg of the limit of P_r(jw)/(K - K*) - 90 deg)",
        (_ASSUME_S, _ASSUME_O),
        True,
        not k.has(s) and bool(_under_O(k).is_positive),
        f"P_g*(s) / (-c / D*(s)) = {_text(ratio)}: k s with k > 0, arg(j k w) = +90 deg",
    )


@_proof("b4")
def _proof_b4(ctx: _Context) -> Proof:
    """(b4): the best demodulation phase of P_g is P_r's phase compensation."""
    return _best_phase_proof(
        ctx.plant, ctx.branch, ctx.c, ctx.model, ctx.K_star, ctx.op, ctx.at_k_star
    )


@_proof("c1")
def _proof_c1(ctx: _Context) -> Proof:
    """(c1): with the exact acceleration the estimated power is P_r."""
    plant = ctx.plant
    exact = objective_linearization("Prhat_exact")
    same = _is_zero(exact.transfer_function - plant.P_r)
    registry = _is_zero(objective_linearization("Pr").transfer_function - plant.P_r) and (
        _is_zero(objective_linearization("Pg").transfer_function - plant.P_g)
    )
    return Proof(
        "c1",
        "with the exact acceleration, P_r_hat(s) = P_r(s) (paper Sec. V-A); the registry's "
        "Pr and Pg systems give the plant's P_r(s) and P_g(s)",
        (),
        True,
        same and registry,
        "Prhat_exact - P_r cancels to 0; Pr - P_r and Pg - P_g cancel to 0",
    )


@_proof("c2")
def _proof_c2(ctx: _Context) -> Proof:
    """(c2): with Kd = 1 the estimated power blends P_r below 1/Td and P_g above."""
    plant, t, s = ctx.plant, ctx.plant.symbols, ctx.plant.s
    prhat = prhat_linearization()
    Td = t["Td"]
    blend = plant.P_r / (1 + Td * s) + plant.P_g * Td * s / (1 + Td * s)
    split = ctx.on_steady((prhat.transfer_function - blend).subs(t["Kd"], 1))
    return Proof(
        "c2",
        "with Kd = 1, P_r_hat(s) = P_r(s) / (1 + Td s) + P_g(s) Td s / (1 + Td s): P_r below "
        "1/Td, P_g above (the paper's Fig. 5 reading), and P_r_hat -> P_r as Td -> 0",
        (_ASSUME_S, "Kd = 1 (the paper's)"),
        True,
        split == 0,
        f"P_r_hat - [P_r/(1 + Td s) + P_g Td s/(1 + Td s)] = {split}",
    )


def proofs(
    model: TurbineModel, K_star: float, op: OperatingPoint | None = None
) -> tuple[Proof, ...]:
    """The paper's statements (a) and (b), and the identities they rest on.

    Parameters
    ----------
    model : TurbineModel
        The numeric model, for the numeric evidence.
    K_star : float
        Optimal gain (N m s^2).
    op : OperatingPoint, optional
        Operating point (the paper's by default).

    Returns
    -------
    tuple of Proof
        Each statement with its assumptions, verdict, formulas and numeric evidence, in the
        order of the proofs' registry (S, O, a1-a5, b1-b4, c1, c2).

    Raises
    ------
    ParameterTypeError, ParameterError
        As :func:`verify`.
    """
    K_star, _ = _checked(model, K_star, RATIOS)
    ctx = _context(model, K_star, OperatingPoint() if op is None else op)
    return tuple(step.build(ctx) for step in _PROOFS.values())


def _optimum_evidence(
    model: TurbineModel, op: OperatingPoint, at_k_star: Mapping[str, np.ndarray]
) -> Proof:
    """Assumption O on the spline: a property of the table, so numeric only."""
    cp, slope, curvature = (float(at_k_star[n][0]) for n in ("Cp", "Cp_lambda", "Cp_lambda_lambda"))
    lam = float(at_k_star["omega"][0] * model.turbine.radius / op.V)
    relative = abs(slope) * lam / cp  # d ln Cp / d ln lambda: 0 at the optimum
    return Proof(
        "O",
        "the spline's lambda* (Ipopt, find_optimum) satisfies assumption O",
        (),
        False,
        cp > 0 and curvature < 0 and relative < 1e-10,
        f"lambda* = {lam:.12g}, Cp* = {cp:.12g}",
        f"Cp_lambda = {slope:.2e} (lambda Cp_lambda / Cp = {relative:.1e}: zero to the "
        f"accuracy of Ipopt's lambda*), Cp_lambda_lambda = {curvature:.6g} < 0 (exact spline "
        "derivatives)",
        (_ASSUME_O,),
    )


def _crossing(model: TurbineModel, K_star: float, op: OperatingPoint) -> float:
    from .linearization import pg_zero_crossing_gain

    return pg_zero_crossing_gain(model, (0.96 * K_star, 1.04 * K_star), op)


def _sign_interval(model: TurbineModel, op: OperatingPoint, K_star: float) -> dict[str, Any]:
    """The K/K* and lambda intervals around the optimum on which the branch is stable and Cp
    is unimodal (``K``, ``lambda``), whether they are not empty (``holds``) and the table's
    tip-speed-ratio range (``table``)."""
    plant = plant_linearization()
    turbine = model.turbine
    low, high = turbine.surface.tsr_range
    pitch = op.pitch(turbine)
    lam = np.linspace(low, high, 2001)
    K = gain_of_tsr(model, lam, pitch)
    omega = lam * op.V / turbine.radius
    grid = np.vstack([lam, np.full(lam.size, pitch)])
    cp = np.asarray(turbine.surface.function(grid)).ravel()
    dcp = np.asarray(turbine.surface.dcp_dtsr(lam, np.full(lam.size, pitch))).ravel()
    d0 = plant.lambdify("d0")(
        rho=turbine.rho, R=turbine.radius, V=op.V, K=K, omega=omega, Cp=cp, Cp_lambda=dcp
    )
    star = int(np.argmax(cp))
    good = (d0 > 0) & (np.sign(dcp) == np.sign(lam[star] - lam))
    good[star] = d0[star] > 0
    i, j = star, star
    while i > 0 and good[i - 1]:
        i -= 1
    while j < lam.size - 1 and good[j + 1]:
        j += 1
    return {
        "K": (float(K[j] / K_star), float(K[i] / K_star)),
        "lambda": (float(lam[i]), float(lam[j])),
        "holds": bool(good[star]) and j > star and i < star,
        "table": (float(low), float(high)),
    }


def _best_phase_proof(
    plant: PlantLinearization,
    branch: _Branch,
    c: sympy.Expr,
    model: TurbineModel,
    K_star: float,
    op: OperatingPoint,
    at_k_star: Mapping[str, np.ndarray],
) -> Proof:
    """(b4): with the averaged ESC, the best psi for P_g is P_r's phase compensation."""
    t = plant.symbols
    s, inertia = plant.s, t["I"]
    wd, wH = sympy.symbols("omega_d omega_H", positive=True)
    j = sympy.I
    # Values at K* along the branch, exact: N_g1 = 0 (a1), its slope c (b2), N_g2, d0, d0'.
    n2 = branch.at_optimum(plant.N_g2)
    d = branch.at_optimum(plant.d0)
    dp = branch.d_dK_at_optimum(plant.d0)
    n1 = branch.at_optimum(plant.N_g1)
    n1p = branch.d_dK_at_optimum(plant.N_g1)
    # H(K; s) = HPF(s) P_g(s; K), P_g = (N_g2 s + N_g1) / (I s + d0): dH/dK at K* by the
    # quotient rule, in placeholders (the expressions above are substituted afterwards).
    c_, n2_, n2p_, d_, dp_ = sympy.symbols("c_ n2_ n2p_ d_ dp_", real=True)
    hpf = s / (s + wH)
    dH = hpf * ((n2p_ * s + c_) * (inertia * s + d_) - n2_ * s * dp_) / (inertia * s + d_) ** 2
    # psi_r = arg(HPF(j wd) (-c) / D*(j wd)) = arg(HPF / D*) since -c > 0; its rotation
    # e^{-j psi_r} is conj(u) / |u|, u = HPF(j wd) / D*(j wd); conj(u(j wd)) = u(-j wd).
    u = hpf / (inertia * s + d_)
    X = dH.subs(s, j * wd) * u.subs(s, -j * wd)
    Q = sympy.cancel(sympy.expand((X + sympy.conjugate(X)) / 2))  # |u| dg/dK at K*
    D2 = inertia**2 * wd**2 + d_**2
    expected = wd**2 / (wd**2 + wH**2) / D2 * (c_ - n2_ * inertia * wd**2 * dp_ / D2)
    identity = _is_zero(Q - expected)
    # Sign: c < 0 (b2), N_g2 > 0, and d0' has the sign of 6 Cp + lambda^2 Cp_lambda_lambda.
    curvature = sympy.factor(dp / (6 * cp_symbol() + branch.lam**2 * cp_symbol(2)))
    sign_ok = (
        bool(_under_O(curvature).is_positive)
        and bool(_under_O(c).is_negative)
        and bool(_under_O(n2).is_positive)
        and bool(_under_O(d).is_positive)
    )
    holds = identity and n1 == 0 and _is_zero(n1p - c) and sign_ok

    # Numeric evidence: the averaged best_phase against the closed form of psi_r.
    lam_star = float(at_k_star["omega"][0] * model.turbine.radius / op.V)
    margin = float(6 * at_k_star["Cp"][0] + lam_star**2 * at_k_star["Cp_lambda_lambda"][0])
    psi_closed = sympy.lambdify(
        [wd, wH, inertia, t["K"], t["omega"]],
        sympy.atan2(wH, wd) - sympy.atan2(inertia * wd, 3 * t["K"] * t["omega"]),
    )
    parts, worst = [], 0.0
    for w in DITHER_FREQUENCIES:
        settings = ESCSettings(objective="Pg", omega_d=w, **op.as_dict())
        closed = math.degrees(
            psi_closed(
                w,
                settings.high_pass_corner,
                model.turbine.inertia,
                K_star,
                float(at_k_star["omega"][0]),
            )
        )
        averaged = best_phase(model, settings, K_star=K_star)["psi_best_deg"]
        compensation = phase_compensation(model, settings.replace(objective="Pr"), K_star)
        worst = max(worst, abs(averaged - closed))
        parts.append(
            f"wd = {w:g}: best_phase(Pg) {averaged:.6f}, closed form {closed:.6f}, "
            f"phase_compensation(Pr) {compensation:.6f} deg"
        )
    holds = holds and worst < 1e-6 and margin >= 0
    return Proof(
        "b4",
        "the best demodulation phase for P_g (equilibrium of the averaged ESC exactly at K*, "
        "stable) equals P_r's phase compensation psi_r = arg(HPF(j wd) D*(j wd)^-1) = "
        "90 deg - atan(wd/wH) - atan(I wd / (3 K* w*))",
        (
            _ASSUME_S,
            _ASSUME_O,
            "averaging: the ESC settles where Re{H(j wd; K) e^(-j psi)} = 0 with negative slope",
            _CURVATURE,
        ),
        True,
        holds,
        "psi in {arg H_g(K*) - 90, + 90} = {psi_r, psi_r + 180} by b3; at psi_r "
        f"|u| dg/dK = wd^2 (c |D*|^2 - I N_g2 wd^2 d0') / ((wd^2 + wH^2) |D*|^4) < 0, with "
        f"d0' = dd0/dK = {_text(dp)}; the other candidate has the opposite slope",
        "; ".join(parts)
        + f"; 6 Cp* + lambda*^2 Cp_lambda_lambda = {margin:.4f} on the spline"
        + f"; max |best_phase - closed form| = {worst:.1e} deg",
        (_CURVATURE,),
    )


# --- verify --------------------------------------------------------------------------------


def _checked(model: object, K_star: object, ratios: object) -> tuple[float, np.ndarray]:
    """Validate the numeric inputs of the checks (no symbol or NaN gets through)."""
    if not isinstance(model, TurbineModel):
        raise ParameterTypeError("model", "a TurbineModel (build_model(turbine))", model)
    K_star = positive("K_star", K_star)
    ratios = finite_array("ratios", ratios).ravel()
    if ratios.size == 0 or np.any(ratios <= 0):
        raise ParameterError("ratios", "finite gains over K* > 0", ratios)
    return K_star, ratios


def verify(
    model: TurbineModel | None = None,
    *,
    K_star: float | None = None,
    ratios: np.ndarray = RATIOS,
    op: OperatingPoint | None = None,
    tolerance: float = TOLERANCE,
) -> Verification:
    """Prove Section IV and V: exact against the paper, numeric against the Jacobians.

    Parameters
    ----------
    model : TurbineModel, optional
        The numeric model; the paper's NREL 5-MW by default.
    K_star : float, optional
        Optimal gain (N m s^2); :func:`~turbine_sym.plant.optimum.find_optimum` by default.
    ratios : array_like
        Gains of the numeric comparison over K* (default 0.96-1.04, 9 gains).
    op : OperatingPoint, optional
        Operating point (the paper's by default).
    tolerance : float
        Bound on the numeric relative errors (default 64 machine epsilons).

    Returns
    -------
    Verification
        ``str(result)`` is the report; ``result.ok`` the verdict.

    Raises
    ------
    ParameterTypeError
        If ``model`` is not a :class:`TurbineModel`, or ``K_star`` / ``ratios`` are not real.
    ParameterError
        If ``K_star`` or a ratio is not finite and positive.
    """
    start = time.perf_counter()
    if model is None:
        from ..plant.model import build_model
        from ..plant.turbine_file import load_turbine

        model = build_model(load_turbine("nrel5mw"))
    if not isinstance(model, TurbineModel):
        raise ParameterTypeError("model", "a TurbineModel (build_model(turbine))", model)
    op = OperatingPoint() if op is None else op
    if K_star is None:
        from ..plant.optimum import find_optimum

        K_star = find_optimum(model, op).K_star
    K_star, ratios = _checked(model, K_star, ratios)
    tolerance = positive("tolerance", tolerance)
    timings = {}

    def timed(name: str, f: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        value = f()
        timings[name] = time.perf_counter() - t0
        return value

    plant, prhat = timed("derivation", lambda: (plant_linearization(), prhat_linearization()))
    exact = timed("exact", lambda: exact_checks(plant, prhat))
    numeric = timed("numeric", lambda: numeric_checks(model, K_star, ratios, op))
    found = timed("proofs", lambda: proofs(model, K_star, op))
    timings["total"] = time.perf_counter() - start
    return Verification(
        exact=exact,
        numeric=numeric,
        proofs=found,
        K_star=K_star,
        ratios=ratios,
        tolerance=tolerance,
        timings=MappingProxyType(timings),
    )
