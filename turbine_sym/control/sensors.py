"""What the controller measures: sensor noise models in one registry, and the sample period.

The measured signals are the rotor speed ``w`` and the generator power ``P_g``
(:data:`~turbine_sym.control.objectives.MEASURABLE`). A :class:`Sensors` setting
(``ESCSettings.sensors``) adds to each a seeded, stationary noise of a registered model
(:data:`SENSOR_MODELS`) with a standard deviation in the signal's unit, and optionally samples
both at a controller period ``sample_period``. The objective's expressions then see the
measured signals (:func:`~turbine_sym.control.objective_system.objective_signals`'s
``measured``); the plant runs on the true ones, and an objective that uses no measured signal
(``P_r``) sees no noise.

What the controller sees:

- ``sample_period`` None (continuous control): each noise is sampled every ``noise_step``
  seconds and joined linearly, an exogenous input of the loop
  (:func:`~turbine_sym.simulation.inputs.run_inputs`) whose breakpoints every integrator
  respects; its spectrum is that of the model up to about ``pi / noise_step``.
- ``sample_period = Ts``: the controller is discrete (:mod:`~turbine_sym.simulation.sampled`):
  at ``t_k = k Ts`` it reads ``w(t_k) + n_w[k]`` and ``P_g(t_k) + n_P[k]`` (the noise drawn
  at the sample instants), updates its filters and sets the torque gain held until the next
  sample.

The registered models (each noise has a stationary standard deviation ``std``):

``white``
    Independent Gaussian samples at the noise's spacing ``dt``: white noise band-limited by
    the sampling (flat up to ``pi / dt``).
``lowpass``
    White noise through a first-order low-pass of corner ``bandwidth`` (rad/s): the
    Ornstein-Uhlenbeck process, sampled exactly (``x[k] = a x[k-1] + std sqrt(1 - a^2)
    e[k]``, ``a = exp(-bandwidth dt)``), starting in its stationary distribution.

The noises are reproducible: ``seed`` and the channel fix each sequence, and a sequence is
the same whether drawn at once or in pieces.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, ParameterTypeError, UnknownNameError
from ..registry import Registry
from ..validation import bounded

__all__ = [
    "NOISE_CHANNELS",
    "SENSOR_MODELS",
    "NoiseStream",
    "SensorModel",
    "Sensors",
    "get_sensor_model",
    "register_sensor_model",
]

#: The noisy measured signals, in the order of the noise channels.
NOISE_CHANNELS = ("w", "P_g")

#: Units of the noise levels, per channel.
NOISE_UNITS = {"w": "rad/s", "P_g": "W"}

#: Common parameters of every sensor setting: name -> (unit, default, low, high, description).
COMMON: dict[str, tuple[str, float | None, float, float, str]] = {
    "w_std": ("rad/s", 0.0, 0.0, 10.0, "standard deviation of the rotor-speed noise"),
    "P_g_std": ("W", 0.0, 0.0, 1e9, "standard deviation of the generator-power noise"),
    "sample_period": (
        "s",
        None,
        1e-4,
        10.0,
        "controller sample period Ts (None: continuous control)",
    ),
    "noise_step": (
        "s",
        0.1,
        1e-4,
        100.0,
        "spacing of the noise samples in continuous control (joined linearly)",
    ),
}


@dataclass(frozen=True)
class SensorModel:
    """One noise model (see the module docstring for the registered ones).

    Parameters
    ----------
    name : str
        Registry key.
    description : str
        What the model is.
    parameters : mapping
        Its own parameters besides the common ones (``w_std``, ``P_g_std``,
        ``sample_period``, ``noise_step``): name -> (unit, default, low, high,
        description).
    draw : callable
        ``(values, std, dt, normal, state) -> (samples, state)``: the next ``normal.size``
        samples of a noise of standard deviation ``std`` at spacing ``dt`` (s) from the
        standard normal draws ``normal``, and the state to continue from (None at the start).
    """

    name: str
    description: str
    parameters: Mapping[str, tuple[str, float | None, float, float, str]]
    draw: Callable[[Mapping[str, Any], float, float, np.ndarray, Any], tuple[np.ndarray, Any]]


#: Sensor noise models by name.
SENSOR_MODELS: Registry[SensorModel] = Registry("sensors.model", SensorModel)


def register_sensor_model(model: SensorModel, *, replace: bool = False) -> SensorModel:
    """Add ``model`` to :data:`SENSOR_MODELS`.

    Parameters
    ----------
    model : SensorModel
        The record to register under its name.
    replace : bool
        Replace a model already registered under that name.

    Returns
    -------
    SensorModel
        ``model``.

    Raises
    ------
    ParameterTypeError
        If ``model`` is not a :class:`SensorModel`.
    ParameterError
        If its name is not an identifier or is taken (and not ``replace``).
    """
    return SENSOR_MODELS.register(model, replace=replace)


def get_sensor_model(name: object) -> SensorModel:
    """The registered sensor model ``name``.

    Parameters
    ----------
    name : object
        A sensor model name (``"white"``, ``"lowpass"``, ...).

    Returns
    -------
    SensorModel
        The registry's record.

    Raises
    ------
    ParameterTypeError, UnknownNameError
        For a name that is not a string or not registered (with the nearest name).
    """
    return SENSOR_MODELS.lookup(name)


@dataclass(frozen=True)
class Sensors:
    """The sensors of a run: a noise model, its levels and seed, and the sample period.

    Parameters
    ----------
    model : str
        A registered noise model (``"white"``, ``"lowpass"``).
    values : mapping, optional
        ``w_std`` (rad/s), ``P_g_std`` (W), ``seed``, ``sample_period`` (s, None:
        continuous), ``noise_step`` (s) and the model's own parameters; those left out take
        their defaults.

    Raises
    ------
    UnknownNameError, ParameterError, ParameterTypeError
        For an unknown model or parameter, or a value outside its range.
    """

    model: str
    values: tuple[tuple[str, object], ...]

    def __init__(self, model: str, values: Mapping[str, object] | None = None) -> None:
        record = get_sensor_model(model)
        if not isinstance(values, Mapping | None):
            raise ParameterTypeError("sensors", "a mapping of parameter values", values)
        given = dict(values or {})
        known = {**COMMON, **record.parameters}
        for name in given:
            if name not in known and name != "seed":
                raise UnknownNameError(f"sensors ({record.name}) parameter", name, [*known, "seed"])
        checked: dict[str, object] = {"seed": _seed(given.get("seed", 0))}
        for name, (unit, default, low, high, _) in known.items():
            value = given.get(name, default)
            checked[name] = (
                None
                if value is None and default is None
                else bounded(f"sensors.{name}", value, low, high, unit, closed=True)
            )
        object.__setattr__(self, "model", record.name)
        object.__setattr__(self, "values", tuple(checked.items()))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, object]) -> Sensors:
        """Sensors from their JSON form.

        Parameters
        ----------
        mapping : mapping
            ``{"model": name, <parameter>: value, ...}``; ``model`` defaults to
            ``"lowpass"``.

        Returns
        -------
        Sensors
            The validated sensors.

        Raises
        ------
        ParameterTypeError
            If ``mapping`` is not a mapping (and as the constructor).
        UnknownNameError, ParameterError
            As the constructor.
        """
        if not isinstance(mapping, Mapping):
            raise ParameterTypeError("sensors", "a mapping of sensor parameters", mapping)
        rest = {k: v for k, v in mapping.items() if k != "model"}
        return cls(mapping.get("model", "lowpass"), rest)

    @property
    def record(self) -> SensorModel:
        """The registry record."""
        return get_sensor_model(self.model)

    def value(self, name: str) -> Any:
        """The value of one parameter.

        Parameters
        ----------
        name : str
            A parameter name (``"w_std"``, ``"seed"``, ``"bandwidth"``, ...).

        Returns
        -------
        object
            Its value (in its unit; None for a continuous ``sample_period``).

        Raises
        ------
        KeyError
            If the model has no such parameter.
        """
        return dict(self.values)[name]

    @property
    def sample_period(self) -> float | None:
        """Controller sample period Ts (s), None for continuous control."""
        return self.value("sample_period")

    @property
    def stds(self) -> dict[str, float]:
        """Noise standard deviation per measured signal (rad/s, W)."""
        return {channel: self.value(f"{channel}_std") for channel in NOISE_CHANNELS}

    @property
    def noisy(self) -> bool:
        """Whether any measured signal carries noise."""
        return any(std > 0 for std in self.stds.values())

    def as_dict(self) -> dict[str, object]:
        """The JSON form, which :meth:`from_mapping` reads.

        Returns
        -------
        dict
            ``{"model": name, <parameter>: value, ...}``, every parameter included.
        """
        return {"model": self.model, **dict(self.values)}

    @property
    def label(self) -> str:
        """``model(name=value, ...)`` for titles and logs (None values left out)."""
        shown = ", ".join(f"{k}={v!r}" for k, v in self.values if v is not None)
        return f"{self.model}({shown})"

    def stream(self, dt: float) -> NoiseStream:
        """The noises at one spacing, from the first sample on.

        Parameters
        ----------
        dt : float
            Spacing of the samples (s).

        Returns
        -------
        NoiseStream
            A stream to draw the samples from, in pieces.
        """
        return NoiseStream(self, float(dt))

    def series(self, dt: float, n: int) -> np.ndarray:
        """The first samples of every noise.

        Parameters
        ----------
        dt : float
            Spacing of the samples (s).
        n : int
            Number of samples.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(NOISE_CHANNELS), n)``: the rotor-speed noise (rad/s), then the
            generator-power noise (W).
        """
        return self.stream(dt).take(n)


def _seed(value: object) -> int:
    whole = isinstance(value, float) and value.is_integer()
    if (isinstance(value, bool) or not isinstance(value, int | np.integer)) and not whole:
        raise ParameterTypeError("sensors.seed", "an integer", value)
    if not 0 <= int(value) < 2**32:
        raise ParameterError("sensors.seed", "an integer in [0, 2^32)", value)
    return int(value)


class NoiseStream:
    """The noises of a :class:`Sensors` at one spacing, drawn in order, in any pieces.

    Each channel has its own generator (``numpy.random.default_rng([seed, channel])``), so
    the sequences do not depend on how they are drawn or on the other channel's level.

    Parameters
    ----------
    sensors : Sensors
        The noise model, its levels and seed.
    dt : float
        Spacing of the samples (s).
    """

    def __init__(self, sensors: Sensors, dt: float) -> None:
        self.sensors, self.dt = sensors, dt
        self._rngs = [
            np.random.default_rng([sensors.value("seed"), i]) for i in range(len(NOISE_CHANNELS))
        ]
        self._states: list[Any] = [None] * len(NOISE_CHANNELS)

    def take(self, n: int) -> np.ndarray:
        """The next samples of every noise.

        Parameters
        ----------
        n : int
            Number of samples.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(NOISE_CHANNELS), n)``, in rad/s and W (zeros for a channel whose
            standard deviation is zero).
        """
        out = np.zeros((len(NOISE_CHANNELS), n))
        values = dict(self.sensors.values)
        for i, std in enumerate(self.sensors.stds.values()):
            normal = self._rngs[i].standard_normal(n)
            if std > 0:
                out[i], self._states[i] = self.sensors.record.draw(
                    values, std, self.dt, normal, self._states[i]
                )
        return out


def _white(values, std, dt, normal, state):
    return std * normal, state


def _lowpass(values, std, dt, normal, state):
    a = math.exp(-values["bandwidth"] * dt)
    if state is None:  # the first sample from the stationary distribution
        first = std * normal[:1]
        rest, final = _ar1(a, std, normal[1:], first[0])
        return np.concatenate([first, rest]), final
    return _ar1(a, std, normal, state)


def _ar1(a: float, std: float, normal: np.ndarray, previous: float):
    """``x[k] = a x[k-1] + std sqrt(1 - a^2) e[k]`` from ``x[-1] = previous``."""
    from scipy.signal import lfilter

    if not normal.size:
        return normal, previous
    x, _ = lfilter([std * math.sqrt(1 - a * a)], [1.0, -a], normal, zi=[a * previous])
    return x, float(x[-1])


register_sensor_model(
    SensorModel(
        name="white",
        description="independent Gaussian samples (white noise band-limited by its sampling)",
        parameters={},
        draw=_white,
    )
)
register_sensor_model(
    SensorModel(
        name="lowpass",
        description="white noise through a first-order low-pass (Ornstein-Uhlenbeck), "
        "sampled exactly",
        parameters={
            "bandwidth": ("rad/s", 10.0, 1e-3, 1e4, "corner of the first-order low-pass"),
        },
        draw=_lowpass,
    )
)
