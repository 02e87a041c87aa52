"""The paper's closed-form linearization, written out by hand as an independent check.

Section IV of the paper gives ``A, B, C, D``, the transfer-function numerators ``N_r1``,
``N_g1``, ``N_g2`` and the denominator ``D(s) = I s + d0`` of the plant, and the three partial
derivatives of ``P_r_hat`` for the augmented system. They are evaluated here from the spline's
``Cp`` and ``dCp/dlambda`` only, with no model Jacobian, so that comparing them with
:mod:`turbine_sym.linear` checks both. The formulas are written once, as pure arithmetic
(:func:`paper_expressions`), so the same transcription is evaluated with floats here and
with SymPy symbols by the exact proofs of :mod:`turbine_sym.linear.symbolic_proofs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..plant.operating_point import OperatingPoint
from ..plant.turbine import Turbine
from ..validation import positive
from .linearization import Linearization

__all__ = ["ClosedForm", "closed_form", "max_relative_difference", "paper_expressions"]


@dataclass(frozen=True)
class ClosedForm:
    """The paper's closed-form expressions at one operating point (SI units).

    Parameters
    ----------
    A, B : float
        State matrix (1/s) and input matrix ((rad/s^2) per (N m s^2)).
    C1, C2 : float
        ``dP_r/dw`` and ``dP_g/dw`` (W s/rad).
    D1, D2 : float
        ``dP_r/dK`` (zero) and ``dP_g/dK`` (W per N m s^2).
    N_r1, N_g1, N_g2 : float
        Numerators: ``P_r(s) = N_r1 / D(s)``, ``P_g(s) = (N_g2 s + N_g1) / D(s)`` (W per
        N m s^2, times the N m s of ``D(s)``; ``N_g2`` times s too).
    D_s : tuple of float
        Denominator coefficients ``(I, d0)`` of ``D(s) = I s + d0`` (kg m^2, N m s).
    dPrhat_dw, dPrhat_dwf, dPrhat_dK : float
        Partial derivatives of ``P_r_hat`` w.r.t. ``w``, ``wf`` and ``K`` at the steady state.
    A_hat : numpy.ndarray, shape (2, 2)
        State matrix of the augmented system ``[w, wf]`` (1/s).
    """

    A: float
    B: float
    C1: float
    C2: float
    D1: float
    D2: float
    N_r1: float
    N_g1: float
    N_g2: float
    D_s: tuple[float, float]
    dPrhat_dw: float
    dPrhat_dwf: float
    dPrhat_dK: float
    A_hat: np.ndarray

    @property
    def pg_zero(self) -> float:
        """The zero ``-N_g1 / N_g2`` of ``P_g(s)`` (rad/s)."""
        return -self.N_g1 / self.N_g2


def paper_expressions(
    rho, R, I, V, K, omega, Cp, Cp_lambda, Td, Kd, pi=math.pi
) -> dict[str, object]:
    """The paper's Section IV and V formulas, typed by hand: pure arithmetic on the arguments.

    The same formulas serve :func:`closed_form` (floats) and the exact comparison of
    :mod:`turbine_sym.linear.symbolic_proofs` (SymPy symbols, with ``pi=sympy.pi``), so the
    numeric and the symbolic check read one transcription of the paper. Halves are written
    ``/ 2`` so that SymPy keeps them rational.

    Parameters
    ----------
    rho : float or sympy.Expr
        Air density (kg/m^3).
    R : float or sympy.Expr
        Rotor radius (m).
    I : float or sympy.Expr
        Shaft inertia (kg m^2).
    V : float or sympy.Expr
        Wind speed (m/s).
    K : float or sympy.Expr
        Torque gain (N m s^2).
    omega : float or sympy.Expr
        Rotor speed of the operating point, the paper's omega_bar (rad/s).
    Cp, Cp_lambda : float or sympy.Expr
        ``Cp`` and ``dCp/dlambda`` (-) at ``lambda = omega R / V``.
    Td : float or sympy.Expr
        Time constant of the filtered derivative (s).
    Kd : float or sympy.Expr
        Gain of the filtered derivative (-).
    pi : float or sympy.Expr
        The constant pi (``math.pi`` or ``sympy.pi``).

    Returns
    -------
    dict
        ``A`` (1/s), ``B`` ((rad/s^2) per N m s^2), ``C1``, ``C2`` (W s/rad), ``D1``, ``D2``
        (W per N m s^2), ``d0`` (N m s: ``D(s) = I s + d0``), ``N_r1`` and ``N_g1`` (W per
        N m s^2, times the N m s of ``D(s)``), ``N_g2`` (the same times s), ``dPrhat_dw`` and
        ``dPrhat_dwf`` (W s/rad), ``dPrhat_dK`` (W per N m s^2), ``A_hat`` (2x2 nested tuple,
        1/s) and ``B_hat`` (2-tuple), the augmented system's state and input matrices.
    """
    area = pi * R**2
    lam = omega * R / V
    dctau = (Cp_lambda * lam - Cp) / lam**2  # d(Cp / lambda) / d lambda

    A = (rho * area * R**2 * V * dctau / 2 - 2 * K * omega) / I
    B = -(omega**2) / I
    wf = Kd * omega  # steady state of the filtered-derivative state
    return {
        "A": A,
        "B": B,
        "C1": rho * area * R * V**2 * Cp_lambda / 2,
        "C2": 3 * K * omega**2,
        "D1": 0,
        "D2": omega**3,
        "N_r1": -rho * area * R * V**2 * Cp_lambda * omega**2 / 2,
        "N_g1": -rho * area * R**2 * V * dctau * omega**3 / 2 - K * omega**4,
        "N_g2": I * omega**3,
        "d0": 2 * K * omega - rho * area * V * dctau * R**2 / 2,
        "dPrhat_dw": I / Td * (2 * Kd * omega - wf) + 3 * K * omega**2,
        "dPrhat_dwf": -I / Td * omega,
        "dPrhat_dK": omega**3,
        "A_hat": ((A, 0), (Kd / Td, -1 / Td)),
        "B_hat": (B, 0),
    }


def closed_form(
    turbine: Turbine, K: float, omega_bar: float, op: OperatingPoint | None = None
) -> ClosedForm:
    """Evaluate the paper's closed forms at the steady state ``(K, omega_bar)``.

    Parameters
    ----------
    turbine : Turbine
        Parameters and Cp surface.
    K : float
        Torque gain (N m s^2), a finite number > 0.
    omega_bar : float
        Steady rotor speed of ``K`` (rad/s), a finite number > 0.
    op : OperatingPoint, optional
        Wind speed, pitch and estimator (the paper's by default).

    Returns
    -------
    ClosedForm
        The formulas of :func:`paper_expressions` with the spline's ``Cp`` and
        ``dCp/dlambda`` at ``lambda = omega_bar R / V``.

    Raises
    ------
    ParameterTypeError
        If ``K`` or ``omega_bar`` is not a real number (CasADi or SymPy symbols included:
        the exact expressions are :func:`turbine_sym.linear.symbolic.plant_linearization`).
    ParameterError
        If either is not finite and positive.
    """
    op = OperatingPoint() if op is None else op
    K, w = positive("K", K), positive("omega_bar", omega_bar)
    pitch = op.pitch(turbine)
    lam = w * turbine.radius / op.V
    f = paper_expressions(
        turbine.rho,
        turbine.radius,
        turbine.inertia,
        op.V,
        K,
        w,
        float(turbine.surface.cp(lam, pitch)),
        float(turbine.surface.dcp_dtsr(lam, pitch)),
        op.Td,
        op.Kd,
    )
    return ClosedForm(
        A=f["A"],
        B=f["B"],
        C1=f["C1"],
        C2=f["C2"],
        D1=float(f["D1"]),
        D2=f["D2"],
        N_r1=f["N_r1"],
        N_g1=f["N_g1"],
        N_g2=f["N_g2"],
        D_s=(turbine.inertia, f["d0"]),
        dPrhat_dw=f["dPrhat_dw"],
        dPrhat_dwf=f["dPrhat_dwf"],
        dPrhat_dK=f["dPrhat_dK"],
        A_hat=np.array(f["A_hat"], dtype=float),
    )


def max_relative_difference(
    plant: Linearization, augmented: Linearization, form: ClosedForm
) -> float:
    """Largest relative difference between Jacobian linearizations and the closed forms.

    Compares A, B, C, D of the plant, the transfer-function numerators and denominator
    rebuilt from the Jacobians (``N_r1 = C1 B I``, ``N_g1 = (C2 B - D2 A) I``, ``N_g2 = D2 I``,
    ``d0 = -A I``), and A, B, C, D of the augmented system. Each difference is divided by the
    magnitude of the closed-form value, or for quantities that vanish at K* (``C1``, ``N_r1``,
    ``N_g1``) by their natural scale (``P_r / w`` and its multiples), so that a value of zero
    is compared at the precision it carries.

    Parameters
    ----------
    plant : Linearization
        The plant's linearization (state ``w``, outputs ``P_r``, ``P_g``) at a gain.
    augmented : Linearization
        The ``Prhat`` objective's linearization (state ``[w, wf]``) at the same gain.
    form : ClosedForm
        The closed forms at the same steady state (:func:`closed_form`).

    Returns
    -------
    float
        The largest relative difference (expect a few machine epsilons).
    """
    inertia = form.D_s[0]
    w = plant.omega_bar
    A, B = plant.A[0, 0], plant.B[0, 0]
    (C1, C2), (D1, D2) = plant.C[:, 0], plant.D[:, 0]
    power_scale = abs(form.C2) * w  # 3 K w^3: the size of the powers involved
    pairs = [
        (A, form.A, abs(form.A)),
        (B, form.B, abs(form.B)),
        (C1, form.C1, power_scale / w),
        (C2, form.C2, abs(form.C2)),
        (D1, form.D1, abs(form.D2)),
        (D2, form.D2, abs(form.D2)),
        (C1 * B * inertia, form.N_r1, power_scale * w),
        ((C2 * B - D2 * A) * inertia, form.N_g1, power_scale * w),
        (D2 * inertia, form.N_g2, abs(form.N_g2)),
        (-A * inertia, form.D_s[1], abs(form.D_s[1])),
        (augmented.C[0, 0], form.dPrhat_dw, abs(form.dPrhat_dw)),
        (augmented.C[0, 1], form.dPrhat_dwf, abs(form.dPrhat_dwf)),
        (augmented.D[0, 0], form.dPrhat_dK, abs(form.dPrhat_dK)),
        (augmented.B[0, 0], form.B, abs(form.B)),
        (augmented.B[1, 0], 0.0, abs(form.B)),
    ]
    pairs += [
        (augmented.A[i, j], form.A_hat[i, j], np.abs(form.A_hat).max())
        for i in range(2)
        for j in range(2)
    ]
    return float(max(abs(jac - ref) / max(scale, 1e-300) for jac, ref, scale in pairs))
