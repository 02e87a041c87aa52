"""Exact linearization of the turbine model from CasADi Jacobians, and what follows from it.

For the plant (state ``w``, input ``K``, outputs ``[P_r, P_g]``) and for the augmented system
with the filtered derivative (state ``[w, wf]``, output ``P_r_hat``), the matrices ``A, B, C, D``
come from the model's Jacobian functions at the steady state of each gain, vectorized with
``casadi.Function.map``. From them: python-control ``StateSpace`` objects, frequency responses,
the zero of ``P_g(s)`` and the gain at which it crosses the imaginary axis, and the phase
compensation of the high-pass filter and plant at the dither frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from .model import TurbineModel
from .objectives import parse_objective
from .steady_state import steady_rotor_speed
from .validation import positive

__all__ = [
    "BodeData",
    "Linearization",
    "batch_frequency_response",
    "bode_data",
    "high_pass_response",
    "linearize",
    "objective_matrices",
    "pg_zero",
    "pg_zero_crossing_gain",
    "phase_compensation",
]

#: Relative distance below K* at which "the limit from below" is evaluated.
BELOW_OPTIMUM = 1e-7


@dataclass(frozen=True)
class Linearization:
    """The linear model ``dx = A x + B u, y = C x + D u`` at one operating point (SI units).

    Attributes
    ----------
    K : float
        Torque gain of the operating point (N m s^2).
    V : float
        Wind speed (m/s).
    omega_bar : float
        Steady rotor speed (rad/s).
    A, B, C, D : ndarray
        State, input, output and feedthrough matrices, shapes (n, n), (n, 1), (p, n), (p, 1):
        A in 1/s, B in (rad/s^2) per (N m s^2), C in W per state unit, D in W per (N m s^2).
    states, outputs : tuple of str
        Names of the states and outputs.
    """

    K: float
    V: float
    omega_bar: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    outputs: tuple[str, ...]

    def statespace(self) -> control.StateSpace:
        """The model as a python-control ``StateSpace`` (input ``K``)."""
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            inputs=["K"],
            outputs=list(self.outputs),
            states=list(self.states),
        )

    def output(self, name: str) -> Linearization:
        """The single-output linearization of output ``name``."""
        row = self.outputs.index(name)
        return Linearization(
            self.K,
            self.V,
            self.omega_bar,
            self.A,
            self.B,
            self.C[row : row + 1],
            self.D[row : row + 1],
            self.states,
            (name,),
        )

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """``C (j omega I - A)^-1 B + D``, shape (p, len(omega)), at ``omega`` (rad/s)."""
        return batch_frequency_response(
            self.A[None], self.B[None], self.C[None], self.D[None], 1j * np.asarray(omega)
        )[0]


def batch_frequency_response(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """Transfer function values ``C (s I - A)^-1 B + D`` of a batch of systems.

    Parameters
    ----------
    A, B, C, D : ndarray
        Shapes (m, n, n), (m, n, 1), (m, p, n), (m, p, 1).
    s : ndarray
        Complex frequencies, shape (f,).

    Returns
    -------
    ndarray
        Shape (m, p, f).
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = A.shape[-1]
    resolvent = s[None, :, None, None] * np.eye(n) - A[:, None]
    x = np.linalg.solve(resolvent, np.broadcast_to(B[:, None], (*resolvent.shape[:2], n, 1)))
    values = C[:, None] @ x + D[:, None]
    return np.moveaxis(values[..., 0], 1, -1)


def _gains(K: float | np.ndarray) -> np.ndarray:
    return np.atleast_1d(np.asarray(K, dtype=float)).ravel()


def objective_matrices(
    model: TurbineModel,
    objective: str,
    K: float | np.ndarray,
    V: float = 8.0,
    Td: float = 0.01,
    Kd: float = 1.0,
    pitch: float | None = None,
    omega_bar: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stacked exact ``A, B, C, D`` from ``K`` to one objective, for many gains at once.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    objective : {"Pr", "Pg", "Prhat", "Prhat_exact"}
        The output. ``Prhat_exact`` (exact acceleration) is ``P_r`` itself.
    K : float or array_like
        Torque gains (N m s^2).
    V, Td, Kd : float
        Wind speed (m/s), filter time constant (s) and gain (-) of the derivative.
    pitch : float, optional
        Pitch angle (rad); the turbine's fine pitch by default.
    omega_bar : ndarray, optional
        Steady rotor speeds of ``K`` if already known (rad/s).

    Returns
    -------
    A, B, C, D, omega_bar : ndarray
        Shapes (m, n, n), (m, n, 1), (m, 1, n), (m, 1, 1) and (m,), with ``m = len(K)`` and
        ``n`` = 1 (plant) or 2 (with the filtered derivative).
    """
    objective = parse_objective(objective)
    gains = _gains(K)
    m = gains.size
    pitch = model.turbine.fine_pitch if pitch is None else pitch
    if omega_bar is None:
        omega_bar = np.atleast_1d(steady_rotor_speed(model, gains, V, pitch))
    if objective == "Prhat":
        Td, Kd = positive("Td", Td), positive("Kd", Kd)
        x = np.vstack([omega_bar, Kd * omega_bar])
        A, B, C, D = model.augmented_jacobians.map(m)(x, gains, V, pitch, Td, Kd)
        n = 2
        # map() concatenates the per-gain results horizontally: [A_0, A_1, ...].
        A = np.asarray(A).reshape(n, m, n).transpose(1, 0, 2)
        B = np.asarray(B).T[:, :, None]
        C = np.asarray(C).reshape(1, m, n).transpose(1, 0, 2)
        D = np.asarray(D).reshape(m, 1, 1)
        return A, B, C, D, omega_bar
    A, B, C, D = model.plant_jacobians.map(m)(omega_bar, gains, V, pitch)
    row = 1 if objective == "Pg" else 0
    C = np.asarray(C)[row]
    D = np.asarray(D)[row]
    return (
        np.asarray(A).reshape(m, 1, 1),
        np.asarray(B).reshape(m, 1, 1),
        C.reshape(m, 1, 1),
        D.reshape(m, 1, 1),
        omega_bar,
    )


def linearize(
    model: TurbineModel,
    K: float | np.ndarray,
    V: float = 8.0,
    *,
    augmented: bool = False,
    Td: float = 0.01,
    Kd: float = 1.0,
    pitch: float | None = None,
) -> list[Linearization]:
    """Exact linearizations at the steady states of the gains ``K``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    K : float or array_like
        Torque gains (N m s^2), e.g. ``K_star * [0.96, 0.98, 1, 1.02, 1.04]``.
    V : float
        Wind speed (m/s).
    augmented : bool
        False: state ``w``, outputs ``[P_r, P_g]``. True: state ``[w, wf]`` with the
        filtered derivative ``(Td, Kd)``, output ``P_r_hat``.
    Td, Kd : float
        Filtered-derivative time constant (s) and gain (-), used when ``augmented``.
    pitch : float, optional
        Pitch angle (rad); the turbine's fine pitch by default.

    Returns
    -------
    list of Linearization
        One per gain.
    """
    gains = _gains(K)
    omega_bar = np.atleast_1d(steady_rotor_speed(model, gains, V, pitch))
    if augmented:
        A, B, C, D, _ = objective_matrices(model, "Prhat", gains, V, Td, Kd, pitch, omega_bar)
        states, outputs = ("w", "wf"), ("P_r_hat",)
    else:
        A, B, Cr, Dr, _ = objective_matrices(
            model, "Pr", gains, V, pitch=pitch, omega_bar=omega_bar
        )
        _, _, Cg, Dg, _ = objective_matrices(
            model, "Pg", gains, V, pitch=pitch, omega_bar=omega_bar
        )
        C, D = np.concatenate([Cr, Cg], axis=1), np.concatenate([Dr, Dg], axis=1)
        states, outputs = ("w",), ("P_r", "P_g")
    return [
        Linearization(float(k), float(V), float(w), A[i], B[i], C[i], D[i], states, outputs)
        for i, (k, w) in enumerate(zip(gains, omega_bar, strict=True))
    ]


def pg_zero(lin: Linearization) -> float:
    """The zero of ``P_g(s)`` (rad/s): ``A - C_g B / D_g`` of a plant linearization."""
    pg = lin.output("P_g")
    return float(pg.A[0, 0] - pg.C[0, 0] * pg.B[0, 0] / pg.D[0, 0])


def pg_zero_crossing_gain(
    model: TurbineModel, bracket: tuple[float, float], V: float = 8.0
) -> float:
    """The torque gain at which the zero of ``P_g(s)`` crosses the imaginary axis (N m s^2).

    Solved by Brent's method on the exact zero of the linearization, to about 1e-15 relative.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    bracket : (float, float)
        Gains (N m s^2) on either side of the crossing, e.g. ``(0.96 K*, 1.04 K*)``.
    V : float
        Wind speed (m/s).
    """

    def zero_at(gain: float) -> float:
        return pg_zero(linearize(model, gain, V)[0])

    return float(brentq(zero_at, *bracket, xtol=1e-15 * bracket[1], rtol=1e-15))


def phase_compensation(
    model: TurbineModel,
    objective: str,
    omega_d: float,
    K_star: float,
    V: float = 8.0,
    *,
    omega_h: float | None = None,
    Td: float = 0.01,
    Kd: float = 1.0,
) -> float:
    """Phase of ``HPF(j wd) P(j wd)`` just below K*, the paper's phase compensation (deg).

    At K* the gradient, and with it ``P_r(s)``, vanishes; the phase is its limit from below,
    evaluated at ``K* (1 - 1e-7)`` where every objective's phase is already constant to
    better than 1e-4 deg.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    objective : {"Pr", "Pg", "Prhat", "Prhat_exact"}
        The ESC objective.
    omega_d : float
        Dither frequency (rad/s).
    K_star : float
        Optimal torque gain (N m s^2).
    V : float
        Wind speed (m/s).
    omega_h : float, optional
        High-pass corner (rad/s), ``omega_d / 5`` by default.
    Td, Kd : float
        Filtered-derivative settings for ``Prhat``.

    Returns
    -------
    float
        Phase in degrees, in (-180, 180].
    """
    omega_d = positive("omega_d", omega_d)
    omega_h = omega_d / 5 if omega_h is None else positive("omega_h", omega_h)
    A, B, C, D, _ = objective_matrices(model, objective, K_star * (1 - BELOW_OPTIMUM), V, Td, Kd)
    plant = batch_frequency_response(A, B, C, D, np.array([1j * omega_d]))[0, 0, 0]
    return float(np.degrees(np.angle(high_pass_response(omega_d, omega_h) * plant)))


def high_pass_response(omega: float | np.ndarray, omega_h: float) -> complex | np.ndarray:
    """The ESC's first-order high-pass ``s / (s + wH)`` at ``s = j omega`` (rad/s)."""
    jw = 1j * np.asarray(omega, dtype=float)
    return jw / (jw + omega_h)


@dataclass(frozen=True)
class BodeData:
    """Frequency responses of one output at several operating points.

    Attributes
    ----------
    omega : ndarray, shape (f,)
        Frequencies (rad/s).
    K_over_Kstar : ndarray, shape (m,)
        Operating points.
    magnitude : ndarray, shape (m, f)
        |P(j omega)| (W per N m s^2).
    phase_deg : ndarray, shape (m, f)
        Unwrapped phase (deg), starting in (-180, 180] at the lowest frequency.
    output : str
        Output name.
    """

    omega: np.ndarray
    K_over_Kstar: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    output: str


def bode_data(
    linearizations: list[Linearization], output: str, omega: np.ndarray, K_star: float
) -> BodeData:
    """Magnitude and unwrapped phase of ``output`` for each linearization over ``omega``."""
    omega = np.asarray(omega, dtype=float)
    response = np.array([lin.output(output).frequency_response(omega)[0] for lin in linearizations])
    phase = np.degrees(np.unwrap(np.angle(response), axis=1))
    return BodeData(
        omega=omega,
        K_over_Kstar=np.array([lin.K / K_star for lin in linearizations]),
        magnitude=np.abs(response),
        phase_deg=phase,
        output=output,
    )
