"""How far disturbances in the objective scatter the ESC's gain: stochastic averaging.

Near its equilibrium the averaged ESC (:mod:`~turbine_sym.linear.averaging`) is
``dK/dt = -(K - K_inf) / tau + kappa xi(t)``, where ``xi`` is what a disturbance ``n(t)`` of the
objective (turbulence, sensor noise: anything not driven by the dither) leaves after the
high-pass, the demodulation and the low-pass. Demodulation shifts ``n``'s spectrum by the
dither frequency: ``n(t) sin(wd t + psi)`` has, near zero frequency, the two-sided power
spectral density ``S_n(wd) / 2``, and the low-pass passes it with gain 1. For a disturbance
whose spectrum is smooth over the low-pass's band (``2 wd``) ``xi`` acts as white noise, and
``K`` is an Ornstein-Uhlenbeck process of standard deviation::

    sigma_K = kappa |HPF(j wd)| sqrt(tau S_n(wd) / 4)

with ``S_n`` two-sided, per rad/s (``var n = (1 / 2 pi) integral S_n d omega``), in objective
units squared per (rad/s). So the scatter grows with sqrt(kappa) at a given amplitude (``tau``
falls as ``1 / kappa``) and falls as ``1 / Ad`` at a given convergence time. It is a linear,
small-signal result: it holds while ``sigma_K`` is small against the width of the gradient's
linear region around ``K_inf``; beyond it the gain wanders on the nonlinear ``g(K)`` (and
may leave the Cp table).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from .averaging import ConvergencePrediction
from .linearization import high_pass_response

__all__ = ["gain_spread", "psd_at"]


def psd_at(t: np.ndarray, y: np.ndarray, omega: float, periods: float = 8.0) -> float:
    """Two-sided power spectral density of a uniformly sampled signal at one frequency.

    By Welch's method (Hann windows of ``periods`` periods of ``omega``, half overlapping),
    interpolated between its frequencies; the mean is removed first.

    Parameters
    ----------
    t : numpy.ndarray
        Uniformly spaced sample times (s).
    y : numpy.ndarray
        The signal at ``t`` (any unit).
    omega : float
        The frequency (rad/s).
    periods : float
        Periods of ``omega`` per window.

    Returns
    -------
    float
        The two-sided PSD at ``omega``: ``y``'s unit squared per rad/s (``var y = (1 / 2 pi)
        integral S d omega``).

    Raises
    ------
    ParameterError
        If ``t`` is not uniform or too short for one window.
    """
    from scipy.signal import welch

    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    step = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), step, rtol=1e-6, atol=0.0):
        raise ParameterError("t", "uniformly sampled times (s)", t[:5])
    window = round(periods * 2 * math.pi / omega / step)
    if window > y.size:
        raise ParameterError(
            "y", f"at least one window of {window} samples ({periods:g} periods)", y.size
        )
    f, one_sided = welch(y - y.mean(), fs=1.0 / step, nperseg=window, scaling="density")
    # one-sided per Hz G(f) = 2 S(2 pi f), S two-sided per rad/s with R(0) = (1/2pi) int S
    return float(np.interp(omega / (2 * math.pi), f, one_sided) / 2)


def gain_spread(prediction: ConvergencePrediction, psd: float) -> float:
    """Standard deviation of the ESC's gain about its averaged equilibrium under a disturbance.

    ``sigma_K = kappa |HPF(j wd)| sqrt(tau S_n(wd) / 4)`` (see the module docstring).

    Parameters
    ----------
    prediction : ConvergencePrediction
        The averaged ESC (its settings and the time constant at the equilibrium reached).
    psd : float
        Two-sided PSD of the objective's disturbance at the dither frequency (objective
        units squared per rad/s), e.g. from :func:`psd_at`.

    Returns
    -------
    float
        The gain's standard deviation (N m s^2); NaN where the averaged ESC reaches no
        equilibrium (runaway).
    """
    s = prediction.settings
    tau = prediction.time_constant
    if math.isnan(tau):
        return math.nan
    hpf = abs(high_pass_response(s.omega_d, s.high_pass_corner))
    return float(s.kappa * hpf * math.sqrt(tau * psd / 4))
