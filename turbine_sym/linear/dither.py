"""The ESC's own cost: the mean power the dither loses, to second order in its amplitude.

With ``K = K_tilde + Ad sin(wd t)`` the rotor speed oscillates about its steady value at
``K_tilde``. The mean generator power equals the mean aerodynamic power (the rotor's kinetic
energy is periodic), and that falls below the steady power because ``P_r(w)`` is curved (at
K*, maximal) in ``w``. To second order in ``Ad``, expanding ``dw/dt = f(w, K)`` (linear in
``K``: ``f_KK = 0``) about the steady state ``w_bar``::

    x1     = Ad Im{G e^(j wd t)},   G = f_K / (j wd - f_w)             first order
    <x2>   = -(f_ww <x1^2> / 2 + f_wK <x1 u>) / f_w                    mean of the second order
    loss   = -(P_r' <x2> + P_r'' <x1^2> / 2),
    <x1^2> = Ad^2 |G|^2 / 2,   <x1 u> = Ad^2 Re(G) / 2,   u = Ad sin(wd t)

(derivatives at ``(w_bar, K_tilde)``, from CasADi). As ``wd -> 0`` this is the quasi-static
loss ``-P''(K) Ad^2 / 4`` of the steady map ``P(K)``
(:attr:`ESCDesign.dither_loss <turbine_sym.linear.design.ESCDesign>`); a dither faster than
the rotor (``wd`` beyond ``-f_w``) loses less, since the rotor follows it less. The ripple of
``K_tilde`` at twice the dither frequency adds a loss of fourth order in ``Ad``, neglected.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..native import serialised
from ..plant.model import TurbineModel
from ..plant.steady_state import steady_rotor_speed
from ..validation import positive

__all__ = ["DitherLoss", "dither_loss"]


@dataclass(frozen=True)
class DitherLoss:
    """The dither's mean power loss at steady gains and wind speeds (arrays broadcast).

    Parameters
    ----------
    K : numpy.ndarray
        Mean gains ``K_tilde`` (N m s^2).
    V : numpy.ndarray
        Wind speeds (m/s).
    amplitude : float
        Dither amplitude Ad (N m s^2).
    omega_d : float
        Dither frequency (rad/s).
    steady_power : numpy.ndarray
        Steady power at ``K`` without dither (W).
    loss : numpy.ndarray
        Mean power lost to the dither (W), with the rotor's dynamics.
    quasi_static_loss : numpy.ndarray
        The same for a dither slow against the rotor (``wd -> 0``), ``-P''(K) Ad^2 / 4`` (W).
    """

    K: np.ndarray
    V: np.ndarray
    amplitude: float
    omega_d: float
    steady_power: np.ndarray
    loss: np.ndarray
    quasi_static_loss: np.ndarray

    @property
    def relative(self) -> np.ndarray:
        """``loss / steady_power`` (-)."""
        return self.loss / self.steady_power


def _derivatives(model: TurbineModel) -> ca.Function:
    """``(w, K, V, beta) -> (f_w, f_K, f_ww, f_wK, P_r', P_r'', P_r)``, built once per model."""
    key = "dither_derivatives"
    if key not in model.cache:
        w, K, V, beta = (ca.SX.sym(n) for n in ("w", "K", "V", "beta"))
        s = model.signals(w, K, V, beta)
        f_w, f_K = ca.jacobian(s["dw_dt"], w), ca.jacobian(s["dw_dt"], K)
        p_w = ca.jacobian(s["P_r"], w)
        model.cache[key] = ca.Function(
            "dither_derivatives",
            [w, K, V, beta],
            [
                f_w,
                f_K,
                ca.jacobian(f_w, w),
                ca.jacobian(f_w, K),
                p_w,
                ca.jacobian(p_w, w),
                s["P_r"],
            ],
            ["w", "K", "V", "beta"],
            ["f_w", "f_K", "f_ww", "f_wK", "P_w", "P_ww", "P_r"],
        )
    return model.cache[key]


def _loss(d: dict[str, np.ndarray], amplitude: float, omega: float) -> np.ndarray:
    G = d["f_K"] / (1j * omega - d["f_w"])
    x1_squared = amplitude**2 * np.abs(G) ** 2 / 2
    x1_u = amplitude**2 * G.real / 2
    x2_mean = -(d["f_ww"] * x1_squared / 2 + d["f_wK"] * x1_u) / d["f_w"]
    return -(d["P_w"] * x2_mean + d["P_ww"] * x1_squared / 2)


@serialised
def dither_loss(
    model: TurbineModel,
    K: float | np.ndarray,
    V: float | np.ndarray,
    *,
    amplitude: float,
    omega_d: float,
    pitch: float | None = None,
) -> DitherLoss:
    """The mean power lost to a dither of amplitude ``amplitude`` and frequency ``omega_d``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model (a degraded turbine's works the same).
    K : float or array_like
        Mean gains ``K_tilde`` (N m s^2), > 0.
    V : float or array_like
        Wind speeds (m/s), broadcast against ``K``.
    amplitude : float
        Dither amplitude Ad (N m s^2), > 0.
    omega_d : float
        Dither frequency (rad/s), > 0.
    pitch : float, optional
        Pitch (rad); the turbine's fine pitch by default.

    Returns
    -------
    DitherLoss
        Arrays of the broadcast shape of ``K`` and ``V``.

    Raises
    ------
    NoSteadyStateError
        If a gain has no steady state at its wind speed inside the Cp table.
    """
    amplitude = positive("amplitude", amplitude)
    omega_d = positive("omega_d", omega_d)
    pitch = model.turbine.fine_pitch if pitch is None else float(pitch)
    gains, winds = np.broadcast_arrays(np.asarray(K, dtype=float), np.asarray(V, dtype=float))
    gains, winds = gains.ravel(), winds.ravel()
    omega = np.atleast_1d(steady_rotor_speed(model, gains, winds, pitch))
    n = gains.size
    values = _derivatives(model).map(n)(omega, gains, winds, np.full(n, pitch))
    d = dict(
        zip(
            ("f_w", "f_K", "f_ww", "f_wK", "P_w", "P_ww"),
            (np.asarray(v).ravel() for v in values[:6]),
            strict=True,
        )
    )
    shape = np.broadcast_shapes(np.shape(K), np.shape(V))
    return DitherLoss(
        K=gains.reshape(shape),
        V=winds.reshape(shape),
        amplitude=amplitude,
        omega_d=omega_d,
        steady_power=np.asarray(values[6]).ravel().reshape(shape),
        loss=_loss(d, amplitude, omega_d).reshape(shape),
        quasi_static_loss=_loss(d, amplitude, 0.0).reshape(shape),
    )
