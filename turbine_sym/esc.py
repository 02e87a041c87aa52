"""The dither-demodulation extremum seeking controller as CasADi dynamics around the plant.

Loop (DESIGN.md section 2), with ``tau = t - t_on`` the time since switch-on and ``on`` = 1
after it::

    K      = K_tilde + on * Ad sin(wd tau)                  torque gain fed to the K w^2 law
    J      = objective(w, wf, K) / scale                    MW by default
    dz     = wH (J - z),          y_H = J - z               high-pass s / (s + wH)
    dx_L   = wL (on * y_H sin(wd tau + psi) - x_L)          demodulation, low-pass wL / (s + wL)
    dK_tilde = on * kappa x_L                               integrator

The dither starts at zero phase at switch-on, so ``K`` is continuous there.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import casadi as ca

from .errors import ParameterError, SettingsError
from .model import TurbineModel
from .objectives import parse_objective
from .validation import check_keys, finite, positive

__all__ = ["ESCDynamics", "ESCSettings", "build_esc"]


@dataclass(frozen=True)
class ESCSettings:
    """Every setting of one ESC run; the defaults are the paper's (SI units, psi in deg).

    Parameters
    ----------
    objective : {"Pr", "Pg", "Prhat", "Prhat_exact"}
        The power the ESC maximizes.
    omega_d : float
        Dither frequency wd (rad/s).
    amplitude : float
        Dither amplitude Ad (N m s^2).
    psi_deg : float
        Demodulation phase psi (deg).
    kappa : float
        Integrator gain (N m s^2 per s per objective unit).
    omega_h, omega_l : float or None
        High-pass and low-pass corners (rad/s); ``wd / 5`` and ``2 wd`` when None.
    K_tilde0_over_Kstar : float
        Initial integrator state over K*; the plant starts in steady state there.
    t_on : float
        Switch-on time of dither and integrator (s).
    horizon : float
        End time (s).
    V : float
        Wind speed (m/s).
    Td, Kd : float
        Filtered-derivative time constant (s) and gain (-), for ``Prhat``.
    objective_scale : float
        Watts per objective unit fed to the ESC (1e6: MW).
    output_step : float
        Spacing of the output grid (s).
    rtol, atol : float
        CVODES relative and absolute tolerances.
    omega_min : float
        Rotor speed (rad/s) at or below which the run stops as ``stalled``.
    """

    objective: str = "Pr"
    omega_d: float = 0.1
    amplitude: float = 1e5
    psi_deg: float = 0.0
    kappa: float = 4e4
    omega_h: float | None = None
    omega_l: float | None = None
    K_tilde0_over_Kstar: float = 0.7
    t_on: float = 1000.0
    horizon: float = 40_000.0
    V: float = 8.0
    Td: float = 0.01
    Kd: float = 1.0
    objective_scale: float = 1e6
    output_step: float = 1.0
    rtol: float = 1e-8
    atol: float = 1e-8
    omega_min: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "objective", parse_objective(self.objective))
        for name in (
            "omega_d",
            "amplitude",
            "kappa",
            "K_tilde0_over_Kstar",
            "horizon",
            "V",
            "Td",
            "Kd",
            "objective_scale",
            "output_step",
            "rtol",
            "atol",
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in ("psi_deg", "t_on", "omega_min"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        for name in ("omega_h", "omega_l"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive(name, getattr(self, name)))
        if not 0.0 <= self.t_on < self.horizon:
            raise ParameterError("t_on", f"a time in [0, horizon = {self.horizon:g}) s", self.t_on)
        if self.omega_min < 0.0:
            raise ParameterError("omega_min", "a rotor speed >= 0 rad/s", self.omega_min)
        if self.output_step > self.horizon:
            raise ParameterError(
                "output_step", f"a step <= horizon = {self.horizon:g} s", self.output_step
            )

    @property
    def high_pass_corner(self) -> float:
        """wH (rad/s)."""
        return self.omega_d / 5 if self.omega_h is None else self.omega_h

    @property
    def low_pass_corner(self) -> float:
        """wL (rad/s)."""
        return 2 * self.omega_d if self.omega_l is None else self.omega_l

    @property
    def uses_filtered_derivative(self) -> bool:
        """Whether the objective needs the filtered-derivative state ``wf``."""
        return self.objective == "Prhat"

    def as_dict(self) -> dict[str, object]:
        """The settings as a plain dictionary (JSON-ready)."""
        return asdict(self)

    @classmethod
    def from_file(cls, path: str | Path) -> ESCSettings:
        """Read settings from a JSON file holding one object of setting names to values.

        Raises
        ------
        SettingsError
            If the file cannot be read, is not valid JSON (with the line and column), is not
            an object, or has unknown keys.
        """
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise SettingsError(f"{path}: cannot read the settings file ({err})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise SettingsError(
                f"{path}, line {err.lineno}, column {err.colno}: expected JSON, {err.msg}"
            ) from None
        if not isinstance(data, dict):
            raise SettingsError(f"{path}: expected a JSON object, got {type(data).__name__}")
        try:
            return cls.from_mapping(data)
        except SettingsError as err:
            raise SettingsError(f"{path}: {err}") from None

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, object]) -> ESCSettings:
        """Build settings from a mapping, rejecting unknown keys (with the closest valid one)."""
        check_keys("ESC settings", mapping, [f.name for f in fields(cls)])
        return cls(**mapping)  # type: ignore[arg-type]


@dataclass(frozen=True)
class ESCDynamics:
    """The closed loop as CasADi expressions, ready for an integrator.

    Attributes
    ----------
    state_names : tuple of str
        Names of the states, in order.
    dae : dict
        ``{"x", "p", "t", "ode"}`` for ``casadi.integrator``; ``p = [t_offset, on]`` where the
        integrator's own time plus ``t_offset`` is the absolute time.
    signals : casadi.Function
        ``(x, t_abs, on) -> (K, J)``: torque gain with dither (N m s^2) and objective
        (objective units).
    """

    state_names: tuple[str, ...]
    dae: dict
    signals: ca.Function


def build_esc(model: TurbineModel, settings: ESCSettings) -> ESCDynamics:
    """Build the ESC closed loop of ``settings`` around ``model``.

    Parameters
    ----------
    model : TurbineModel
        The symbolic turbine model.
    settings : ESCSettings
        Objective, dither, filters, gains and wind speed.

    Returns
    -------
    ESCDynamics
    """
    s = settings
    pitch = model.turbine.fine_pitch
    names = ["w", "wf", "z_high_pass", "x_low_pass", "K_tilde"]
    if not s.uses_filtered_derivative:
        names.remove("wf")
    x = ca.SX.sym("x", len(names))
    state = dict(zip(names, ca.vertsplit(x), strict=True))
    t_abs, on = ca.SX.sym("t_abs"), ca.SX.sym("on")
    tau = t_abs - s.t_on
    w = state["w"]
    gain = state["K_tilde"] + on * s.amplitude * ca.sin(s.omega_d * tau)
    dw_dt = model.rotor_dynamics(w, gain, s.V, pitch)
    p_r, p_g = model.power_outputs(w, gain, s.V, pitch)
    derivatives = {"w": dw_dt}
    if s.objective == "Pr":
        power = p_r
    elif s.objective == "Pg":
        power = p_g
    elif s.objective == "Prhat_exact":
        power = model.turbine.inertia * w * dw_dt + p_g
    else:
        aug = ca.vertcat(w, state["wf"])
        power = model.estimated_power(aug, gain, s.V, pitch, s.Td, s.Kd)
        derivatives["wf"] = model.augmented_dynamics(aug, gain, s.V, pitch, s.Td, s.Kd)[1]
    objective = power / s.objective_scale
    high_passed = objective - state["z_high_pass"]
    demodulation = ca.sin(s.omega_d * tau + math.radians(s.psi_deg))
    derivatives["z_high_pass"] = s.high_pass_corner * high_passed
    derivatives["x_low_pass"] = s.low_pass_corner * (
        on * high_passed * demodulation - state["x_low_pass"]
    )
    derivatives["K_tilde"] = on * s.kappa * state["x_low_pass"]
    rhs = ca.Function("esc_rhs", [x, t_abs, on], [ca.vertcat(*(derivatives[n] for n in names))])
    signals = ca.Function(
        "esc_signals",
        [x, t_abs, on],
        [gain, objective],
        ["x", "t", "on"],
        ["K", "J"],
    )
    t, t_offset = ca.SX.sym("t"), ca.SX.sym("t_offset")
    return ESCDynamics(
        state_names=tuple(names),
        dae={"x": x, "p": ca.vertcat(t_offset, on), "t": t, "ode": rhs(x, t + t_offset, on)},
        signals=signals,
    )
