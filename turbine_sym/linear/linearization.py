"""Exact linearization of the turbine model from CasADi Jacobians, and what follows from it.

For the plant (state ``w``, input ``K``, outputs ``[P_r, P_g]``) and for the system of any
registered objective (state ``[w, filter states]``, output ``J``; see
:mod:`turbine_sym.control.objective_system`), the matrices ``A, B, C, D`` come from CasADi
Jacobians at the steady state of each gain, vectorized with ``casadi.Function.map``. From them:
python-control ``StateSpace`` and ``TransferFunction`` objects, frequency responses, the zero
of ``P_g(s)`` and the gain at which it crosses the imaginary axis, and the phase compensation
of the high-pass filter and plant at the dither frequency.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..control.objective_system import objective_system, operating_parameters
from ..control.settings import ESCSettings
from ..errors import ParameterError, UnknownNameError
from ..native import serialised
from ..plant.model import TurbineModel
from ..plant.operating_point import OperatingPoint
from ..plant.steady_state import region2_flags, steady_rotor_speed
from ..validation import finite_array

if TYPE_CHECKING:
    import control

__all__ = [
    "BELOW_OPTIMUM",
    "RESOLUTION",
    "BodeData",
    "Linearization",
    "batch_frequency_response",
    "bode_data",
    "dither_response",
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

    Parameters
    ----------
    K : float
        Torque gain of the operating point (N m s^2).
    operating_point : OperatingPoint
        Wind speed, pitch and estimator settings.
    omega_bar : float
        Steady rotor speed (rad/s).
    A, B, C, D : numpy.ndarray
        State, input, output and feedthrough matrices, shapes (n, n), (n, 1), (p, n), (p, 1):
        A in 1/s, B in (rad/s^2) per (N m s^2), C in output units per state unit, D in output
        units per (N m s^2); powers in W.
    states, outputs : tuple of str
        Names of the states and outputs.
    x_bar : numpy.ndarray, shape (n,)
        The steady state (state units).
    y_bar : numpy.ndarray, shape (p,)
        The outputs at the steady state (W, or the log of W).
    flags : tuple of str
        Why the steady state lies outside region 2
        (:func:`~turbine_sym.plant.steady_state.region2_flags`); empty inside it.
    inertia : float or None
        The shaft inertia I (kg m^2), for the paper's form of the transfer functions.
    """

    K: float
    operating_point: OperatingPoint
    omega_bar: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    x_bar: np.ndarray
    y_bar: np.ndarray
    flags: tuple[str, ...] = ()
    inertia: float | None = None

    @property
    def V(self) -> float:
        """Wind speed of the operating point (m/s)."""
        return self.operating_point.V

    def statespace(self) -> control.StateSpace:
        """The model as a python-control ``StateSpace`` (input ``K``, every output).

        For one output, use ``lin.output("P_g").statespace()``: python-control computes the
        zeros of single-output systems only (``control.zeros`` of a SIMO system needs slycot).

        Returns
        -------
        control.StateSpace
            Input ``K``, the outputs and states named as in ``outputs`` and ``states``.
        """
        import control

        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            inputs=["K"],
            outputs=list(self.outputs),
            states=list(self.states),
        )

    def as_dict(self) -> dict[str, object]:
        """The linearization as a JSON-ready dictionary.

        Returns
        -------
        dict
            ``K`` (N m s^2), ``omega_bar`` (rad/s), ``states``, ``A``, ``B``, the ``poles``
            (1/s, as [real, imag] pairs), per output its ``C``, ``D``, ``zeros`` (1/s, sorted
            [real, imag] pairs) and ``dc_gain`` (output units per N m s^2), and ``flags``.
        """
        import control

        outputs = {}
        for name in self.outputs:
            single = self.output(name)
            zeros = np.sort_complex(control.zeros(single.statespace()))
            outputs[name] = {
                "C": single.C.tolist(),
                "D": single.D.tolist(),
                "zeros": [[z.real, z.imag] for z in zeros],
                "dc_gain": float(single.dc_gain()[0]),
            }
        return {
            "K": self.K,
            "omega_bar": self.omega_bar,
            "states": list(self.states),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "poles": [[p.real, p.imag] for p in np.linalg.eigvals(self.A)],
            "outputs": outputs,
            "flags": list(self.flags),
        }

    def transfer_function(
        self, output: str | None = None, *, form: str = "monic"
    ) -> control.TransferFunction:
        """The transfer function from ``K`` to one output.

        Parameters
        ----------
        output : str or None
            The output's name (``"P_r"``, ``"P_g"``, ...); None: the only output of a
            single-output linearization.
        form : str
            ``"monic"``: python-control's normalised form (``b / (s + a)``). ``"paper"``:
            Section IV's ``N(s) / D(s)`` with ``D(s) = (I s + d0)`` times ``(T s + 1)`` for
            each filter state of time constant ``T`` (``P_r = N_r1 / (I s + d0)``,
            ``P_g = (N_g2 s + N_g1) / (I s + d0)``); the same system, the coefficients scaled
            by ``I`` and the filters' time constants.

        Returns
        -------
        control.TransferFunction
            From ``K`` (N m s^2) to the output (W, or objective units).

        Raises
        ------
        ParameterError
            If ``output`` is None and there are several outputs.
        UnknownNameError
            If there is no output of that name.
        """
        import control

        single = self.output(output) if output is not None else self
        if len(single.outputs) != 1:
            raise ParameterError(
                "output", f"one of {', '.join(self.outputs)} (transfer_function(output=...))", None
            )
        monic = control.ss2tf(single.statespace())
        if form == "monic":
            return monic
        if form != "paper":
            raise UnknownNameError("form", form, ("monic", "paper"))
        if self.inertia is None:
            raise ParameterError("inertia", "the shaft inertia (linearize sets it)", None)
        # A is triangular (the filters read the rotor, not each other's future): its diagonal
        # holds the rotor pole -d0 / I and each filter's -1 / T.
        constants = [-1.0 / a for a in np.diag(self.A)[1:]]
        leading = self.inertia * float(np.prod(constants))
        num, den = (np.asarray(c[0][0], dtype=float) * leading for c in (monic.num, monic.den))
        return control.tf(num, den, inputs=monic.input_labels, outputs=monic.output_labels)

    def output(self, name: str) -> Linearization:
        """The single-output linearization of one output.

        Parameters
        ----------
        name : str
            The output's name (``"P_r"``, ``"P_g"``, ...).

        Returns
        -------
        Linearization
            The same states and matrices ``A``, ``B``; the output's rows of ``C``, ``D``
            and ``y_bar``.

        Raises
        ------
        UnknownNameError
            If there is no output of that name.
        """
        if name not in self.outputs:
            raise UnknownNameError("output", name, self.outputs)
        row = self.outputs.index(name)
        return replace(
            self,
            C=self.C[row : row + 1],
            D=self.D[row : row + 1],
            outputs=(name,),
            y_bar=self.y_bar[row : row + 1],
        )

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """The frequency response ``C (j omega I - A)^-1 B + D``.

        Parameters
        ----------
        omega : array_like
            Frequencies (rad/s).

        Returns
        -------
        numpy.ndarray
            Complex, shape ``(p, len(omega))``: output units per N m s^2.
        """
        return batch_frequency_response(
            self.A[None], self.B[None], self.C[None], self.D[None], 1j * np.asarray(omega)
        )[0]

    def dc_gain(self) -> np.ndarray:
        """The DC gain ``-C A^-1 B + D`` of each output.

        Returns
        -------
        numpy.ndarray
            Shape ``(p,)``: output units per N m s^2 (``dP/dK`` in steady state).
        """
        return self.frequency_response(np.array([0.0]))[:, 0].real


def batch_frequency_response(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """Transfer function values ``C (s I - A)^-1 B + D`` of a batch of systems.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (m, n, n), (m, n, 1), (m, p, n), (m, p, 1).
    s : numpy.ndarray
        Complex frequencies (rad/s), shape (f,).

    Returns
    -------
    numpy.ndarray
        Complex, shape (m, p, f).
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = A.shape[-1]
    resolvent = s[None, :, None, None] * np.eye(n) - A[:, None]
    x = np.linalg.solve(resolvent, np.broadcast_to(B[:, None], (*resolvent.shape[:2], n, 1)))
    values = C[:, None] @ x + D[:, None]
    return np.moveaxis(values[..., 0], 1, -1)


def _gains(K: float | np.ndarray) -> np.ndarray:
    """Gains as a flat float array; symbols and non-numbers raise ``ParameterTypeError``."""
    return np.atleast_1d(finite_array("K", K)).ravel()


def _steady_states(model, system, gains, op, scale, omega_bar=None):
    """Operating parameters ``q``, steady states ``x`` (n, m) and rotor speeds of ``gains``."""
    op = OperatingPoint() if op is None else op
    pitch = op.pitch(model.turbine)
    if omega_bar is None:
        omega_bar = np.atleast_1d(steady_rotor_speed(model, gains, op.V, pitch))
    q = operating_parameters(op, pitch=pitch, scale=scale)
    return q, np.asarray(system.steady_state.map(gains.size)(omega_bar, gains, q)), omega_bar


@serialised
def objective_matrices(
    model: TurbineModel,
    objective: str,
    K: float | np.ndarray,
    op: OperatingPoint | None = None,
    *,
    log_power: bool = False,
    scale: float = 1.0,
    omega_bar: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stacked exact ``A, B, C, D`` from ``K`` to one objective, for many gains at once.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    objective : str
        A registered objective (``"Pr"``, ``"Pg"``, ``"Prhat"``, ...).
    K : float or array_like
        Torque gains (N m s^2).
    op : OperatingPoint, optional
        Wind speed, pitch and estimator (the paper's by default).
    log_power : bool
        Linearize ``log(J)`` instead of ``J``.
    scale : float
        Watts per objective unit of the output.
    omega_bar : numpy.ndarray, optional
        Steady rotor speeds of ``K`` if already known (rad/s).

    Returns
    -------
    A, B, C, D, omega_bar : numpy.ndarray
        Shapes (m, n, n), (m, n, 1), (m, 1, n), (m, 1, 1) and (m,), with ``m = len(K)`` and
        ``n`` the objective system's state count (1 for ``Pr`` and ``Pg``).
    """
    system = objective_system(model, objective, log_power)
    gains = _gains(K)
    m, n = gains.size, len(system.state_names)
    q, x, omega_bar = _steady_states(model, system, gains, op, scale, omega_bar)
    A, B, C, D = system.jacobians.map(m)(x, gains, q)
    # map() concatenates the per-gain results horizontally: [A_0, A_1, ...].
    return (
        np.asarray(A).reshape(n, m, n).transpose(1, 0, 2),
        np.asarray(B).T.reshape(m, n, 1),
        np.asarray(C).reshape(1, m, n).transpose(1, 0, 2),
        np.asarray(D).reshape(m, 1, 1),
        omega_bar,
    )


@serialised
def linearize(
    model: TurbineModel,
    K: float | np.ndarray,
    op: OperatingPoint | None = None,
    *,
    objective: str | None = None,
    log_power: bool = False,
) -> list[Linearization]:
    """Exact linearizations at the steady states of the gains ``K``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    K : float or array_like
        Torque gains (N m s^2), e.g. ``K_star * [0.96, 0.98, 1, 1.02, 1.04]``.
    op : OperatingPoint, optional
        Wind speed, pitch and estimator (the paper's by default).
    objective : str, optional
        None: the plant, state ``w``, outputs ``[P_r, P_g]`` (W). A registered objective:
        its system (``"Prhat"``: state ``[w, wf]``, output ``P_r_hat`` in W).
    log_power : bool
        With ``objective``: linearize ``log(J)``.

    Returns
    -------
    list of Linearization
        One per gain, with the region-2 flags of its steady state.
    """
    op = OperatingPoint() if op is None else op
    gains = _gains(K)
    pitch = op.pitch(model.turbine)
    omega_bar = np.atleast_1d(steady_rotor_speed(model, gains, op.V, pitch))
    if objective is None:
        A, B, C, D = model.plant_jacobians.map(gains.size)(omega_bar, gains, op.V, pitch)
        m = gains.size
        A, B = np.asarray(A).reshape(m, 1, 1), np.asarray(B).reshape(m, 1, 1)
        C = np.asarray(C).T.reshape(m, 2, 1)
        D = np.asarray(D).T.reshape(m, 2, 1)
        states, outputs = ("w",), ("P_r", "P_g")
        x_bar = omega_bar.reshape(m, 1)
        powers = model.power_outputs.map(m)(omega_bar, gains, op.V, pitch)
        y_bar = np.vstack([np.asarray(p).ravel() for p in powers]).T
    else:
        A, B, C, D, _ = objective_matrices(
            model, objective, gains, op, log_power=log_power, omega_bar=omega_bar
        )
        system = objective_system(model, objective, log_power)
        q, x, _ = _steady_states(model, system, gains, op, 1.0, omega_bar)
        states = system.state_names
        outputs = (f"log_{objective}" if log_power else objective,)
        x_bar = x.T
        y_bar = np.asarray(system.output.map(gains.size)(x, gains, q)).reshape(-1, 1)
    flags = [
        region2_flags(model, k, op.V, pitch, omega=w) for k, w in zip(gains, omega_bar, strict=True)
    ]
    return [
        Linearization(
            float(k),
            op,
            float(w),
            A[i],
            B[i],
            C[i],
            D[i],
            states,
            outputs,
            x_bar[i],
            y_bar[i],
            tuple(flags[i]),
            model.turbine.inertia,
        )
        for i, (k, w) in enumerate(zip(gains, omega_bar, strict=True))
    ]


def pg_zero(lin: Linearization) -> float:
    """The zero of ``P_g(s)``, ``A - C_g B / D_g``, of a plant linearization.

    Parameters
    ----------
    lin : Linearization
        A plant linearization (:func:`linearize` without an objective).

    Returns
    -------
    float
        The zero (rad/s): negative below K* (minimum phase), positive above.

    Raises
    ------
    UnknownNameError
        If ``lin`` has no ``P_g`` output.
    """
    pg = lin.output("P_g")
    return float(pg.A[0, 0] - pg.C[0, 0] * pg.B[0, 0] / pg.D[0, 0])


@serialised
def pg_zero_crossing_gain(
    model: TurbineModel, bracket: tuple[float, float], op: OperatingPoint | None = None
) -> float:
    """The torque gain at which the zero of ``P_g(s)`` crosses the imaginary axis (N m s^2).

    Solved by Brent's method on the exact zero of the linearization, to about 1e-15 relative.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    bracket : tuple of float
        Gains (N m s^2) on either side of the crossing, e.g. ``(0.96 K*, 1.04 K*)``.
    op : OperatingPoint, optional
        Wind speed and pitch (the paper's by default).

    Returns
    -------
    float
        The crossing gain (N m s^2); K* for a smooth Cp surface.

    Raises
    ------
    ValueError
        If the zero has the same sign at both ends of ``bracket`` (from scipy's ``brentq``).
    """
    from scipy.optimize import brentq

    def zero_at(gain: float) -> float:
        return pg_zero(linearize(model, gain, op)[0])

    return float(brentq(zero_at, *bracket, xtol=1e-15 * bracket[1], rtol=1e-15))


@serialised
def phase_compensation(model: TurbineModel, settings: ESCSettings, K_star: float) -> float:
    """Phase of ``HPF(j wd) P(j wd)`` just below K*, the paper's phase compensation (deg).

    At K* the gradient, and with it ``P_r(s)``, vanishes; the phase is its limit from below,
    evaluated at ``K* (1 - 1e-7)`` where every objective's phase is already constant to
    better than 1e-4 deg.

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    settings : ESCSettings
        The objective, the dither frequency, the high-pass corner and the operating point
        (psi, gains and the rest are not used).
    K_star : float
        Optimal torque gain (N m s^2).

    Returns
    -------
    float
        Phase in degrees, in (-180, 180].
    """
    response = dither_response(model, settings, np.array([K_star * (1 - BELOW_OPTIMUM)]))[0]
    return float(np.degrees(np.angle(response)))


@serialised
def dither_response(
    model: TurbineModel,
    settings: ESCSettings,
    K: np.ndarray,
    omega_bar: np.ndarray | None = None,
) -> np.ndarray:
    """``H(j wd; K) = HPF(j wd) P(j wd; K)``: from ``K`` to the high-passed objective.

    The linearized response at the dither frequency of the objective fed to the ESC (in
    objective units, log-power included) through the high-pass filter, at the steady state of
    each gain. Its phase is the phase compensation; ``Re{H e^{-j psi}}`` drives the averaged
    ESC (:mod:`turbine_sym.linear.averaging`).

    Parameters
    ----------
    model : TurbineModel
        The symbolic model.
    settings : ESCSettings
        Objective, log-power flag, dither frequency, high-pass corner, operating point, scale.
    K : array_like
        Torque gains (N m s^2).
    omega_bar : ndarray, optional
        Their steady rotor speeds if already known (rad/s).

    Returns
    -------
    numpy.ndarray
        Complex, objective units per N m s^2, one per gain.
    """
    A, B, C, D, _ = objective_matrices(
        model,
        settings.objective,
        K,
        settings.operating_point,
        log_power=settings.log_power,
        scale=settings.objective_scale,
        omega_bar=omega_bar,
    )
    wd = settings.omega_d
    plant = batch_frequency_response(A, B, C, D, np.array([1j * wd]))[:, 0, 0]
    return high_pass_response(wd, settings.high_pass_corner) * plant


def high_pass_response(omega: float | np.ndarray, omega_h: float) -> complex | np.ndarray:
    """The ESC's first-order high-pass ``s / (s + wH)`` at ``s = j omega``.

    Parameters
    ----------
    omega : float or numpy.ndarray
        Frequency (rad/s).
    omega_h : float
        The corner wH (rad/s).

    Returns
    -------
    complex or numpy.ndarray
        The complex response (-), of ``omega``'s shape.
    """
    jw = 1j * np.asarray(omega, dtype=float)
    return jw / (jw + omega_h)


#: Relative size below which a frequency response is zero to the precision it is computed
#: with. The scale is the larger of the summands of ``C (sI - A)^-1 B + D`` (cancellation
#: between them, as in P_r_hat's DC gain at K*) and the response the output would have if
#: each Jacobian entry had its natural size ``y_bar / x_bar`` (a Jacobian entry that vanishes,
#: as dP_r/dw at K* where dCp/dlambda = 0, is zero to ~1e-12 of that size: the precision of
#: lambda*).
RESOLUTION = 1e-9


@dataclass(frozen=True)
class BodeData:
    """Frequency responses of one output at several operating points.

    Parameters
    ----------
    omega : numpy.ndarray, shape (f,)
        Frequencies (rad/s).
    K_over_Kstar : numpy.ndarray, shape (m,)
        Operating points: gains over K* (-).
    magnitude : numpy.ndarray, shape (m, f)
        ``|P(j omega)|`` (output units per N m s^2, W for powers); NaN where the response is
        below numerical resolution (:data:`RESOLUTION`), never rounding noise drawn as a
        value.
    phase_deg : numpy.ndarray, shape (m, f)
        Unwrapped phase (deg), starting in (-180, 180] at the lowest resolved frequency; NaN
        where the magnitude is.
    output : str
        Output name.
    """

    omega: np.ndarray
    K_over_Kstar: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    output: str

    @property
    def identically_zero(self) -> np.ndarray:
        """Per operating point: the response is zero at every frequency (shape (m,))."""
        return np.all(np.isnan(self.magnitude), axis=1)


def bode_data(
    linearizations: list[Linearization], output: str, omega: np.ndarray, K_star: float
) -> BodeData:
    """Magnitude and unwrapped phase of one output for each linearization.

    Parameters
    ----------
    linearizations : list of Linearization
        The operating points (from :func:`linearize`).
    output : str
        The output's name (``"P_r"``, ``"P_g"``, ``"Prhat"``, ...).
    omega : array_like
        Frequencies (rad/s).
    K_star : float
        Optimal gain (N m s^2), for ``K_over_Kstar``.

    Returns
    -------
    BodeData
        Magnitudes and phases, NaN where a response is zero to numerical resolution.
    """
    omega = np.asarray(omega, dtype=float)
    magnitude, phase = [], []
    for lin in linearizations:
        single = lin.output(output)
        response = single.frequency_response(omega)[0]
        state_response = np.array(
            [np.linalg.solve(1j * w * np.eye(len(lin.states)) - lin.A, lin.B)[:, 0] for w in omega]
        )
        summands = np.abs(state_response) @ np.abs(single.C[0]) + abs(single.D[0, 0])
        natural = abs(single.y_bar[0]) * (
            np.abs(state_response) @ (1 / np.maximum(np.abs(lin.x_bar), 1e-300)) + 1 / lin.K
        )
        resolved = np.abs(response) > RESOLUTION * np.maximum(summands, natural)
        angle = np.full(omega.size, np.nan)
        if resolved.any():
            angle[resolved] = np.degrees(np.unwrap(np.angle(response[resolved])))
        magnitude.append(np.where(resolved, np.abs(response), np.nan))
        phase.append(angle)
    return BodeData(
        omega=omega,
        K_over_Kstar=np.array([lin.K / K_star for lin in linearizations]),
        magnitude=np.array(magnitude),
        phase_deg=np.array(phase),
        output=output,
    )
