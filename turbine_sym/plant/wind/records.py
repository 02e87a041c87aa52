"""The records of the wind models and their registry: :class:`WindParameter`,
:class:`WindModel`, :data:`WIND_MODELS`, and :class:`Wind`, a model with its parameter values.

The models themselves are registered by :mod:`~turbine_sym.plant.wind.deterministic`,
:mod:`~turbine_sym.plant.wind.turbulent` and :mod:`~turbine_sym.plant.wind.recorded`
(see :mod:`turbine_sym.plant.wind`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ...errors import ParameterError, ParameterTypeError, UnknownNameError
from ...registry import Registry
from ...validation import bounded

__all__ = [
    "WIND_MODELS",
    "Wind",
    "WindContext",
    "WindModel",
    "WindParameter",
    "get_wind_model",
    "register_wind_model",
]

#: The wind speeds a series may hold (m/s).
SPEED_RANGE = (0.0, 100.0)


@dataclass(frozen=True)
class WindParameter:
    """One parameter of a wind model.

    Parameters
    ----------
    name : str
        Key in the wind's mapping.
    unit : str
        Unit ("-" when dimensionless).
    kind : str
        ``"float"``, ``"int"`` or ``"str"``.
    default : object
        Value when not given (None: optional, the model says what None means).
    description : str
        What it is (with what None means, when it may be None).
    low, high : float
        Valid range of a number, both ends included.
    choices : tuple of str
        Valid values of a string parameter (empty: any non-empty string).
    """

    name: str
    unit: str
    kind: str
    default: object
    description: str
    low: float = -math.inf
    high: float = math.inf
    choices: tuple[str, ...] = ()

    def checked(self, model: str, value: object) -> object:
        """A value of this parameter, validated.

        Parameters
        ----------
        model : str
            The wind model's name (unused: the messages name the parameter as
            ``wind.<name>``).
        value : object
            The value; None passes when the default is None.

        Returns
        -------
        object
            The value: a float, an int, a string or (kind ``"series"``) a tuple of floats
            after its kind, or None.

        Raises
        ------
        ParameterTypeError, ParameterError
            For the wrong type or a value outside the range (an
            :class:`~turbine_sym.errors.UnknownNameError` outside the choices).
        """
        field = f"wind.{self.name}"
        if value is None and self.default is None:
            return None
        if self.kind == "series":
            return _series_value(field, value, self.low, self.high, self.unit)
        if self.kind == "str":
            if not isinstance(value, str) or not value:
                raise ParameterTypeError(field, "a non-empty string", value)
            if self.choices and value not in self.choices:
                raise UnknownNameError(field, value, self.choices)
            return value
        if self.kind == "int":
            whole = isinstance(value, float) and value.is_integer()
            if (isinstance(value, bool) or not isinstance(value, int | np.integer)) and not whole:
                raise ParameterTypeError(field, "an integer", value)
            number = int(value)
            if not self.low <= number <= self.high:
                raise ParameterError(field, f"an integer in [{self.low:g}, {self.high:g}]", value)
            return number
        unit = "" if self.unit == "-" else self.unit
        return bounded(field, value, self.low, self.high, unit, closed=True)


#: Most points of a wind series given as values (a year at 6 s).
MAX_SERIES_POINTS = 5_000_000


def _series_value(field: str, value: object, low: float, high: float, unit: str) -> tuple:
    """A sequence of finite numbers in ``[low, high]``, as a tuple of floats."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterTypeError(field, "a sequence of numbers", value) from None
    if array.ndim != 1 or array.size < 2 or array.size > MAX_SERIES_POINTS:
        raise ParameterError(
            field, f"a 1-D sequence of 2 to {MAX_SERIES_POINTS:.0e} numbers", f"shape {array.shape}"
        )
    bad = ~np.isfinite(array) | (array < low) | (array > high)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise ParameterError(
            f"{field}[{j}]",
            f"a finite number in [{low:g}, {high:g}] {unit}".rstrip(),
            float(array[j]),
        )
    return tuple(array.tolist())


@dataclass(frozen=True)
class WindContext:
    """What a wind model's series depends on besides its parameters.

    Parameters
    ----------
    V : float
        The run's mean wind speed (m/s).
    horizon : float
        The run's end time (s); the series covers ``[0, horizon]``.
    radius : float
        Rotor radius (m).
    hub_height : float or None
        The turbine's hub height (m), None if its file gives none.
    """

    V: float
    horizon: float
    radius: float
    hub_height: float | None


@dataclass(frozen=True)
class WindModel:
    """One wind model (see the module docstring for the registered ones).

    Parameters
    ----------
    name : str
        Registry key.
    description : str
        What the model is.
    parameters : tuple of WindParameter
        Its parameters.
    source : str
        Where the model comes from.
    series : callable
        ``(values, context) -> (t [s], V [m/s])``: breakpoints of the piecewise-linear series
        (non-decreasing, a time given twice a jump) covering ``[0, context.horizon]``.
    complete : callable or None
        ``(values) -> values``: checks the combination of values (raising for an invalid
        one) and fills in what is derived from them (a file's digest).
    """

    name: str
    description: str
    parameters: tuple[WindParameter, ...]
    source: str
    series: Callable[[Mapping[str, Any], WindContext], tuple[np.ndarray, np.ndarray]]
    complete: Callable[[dict[str, Any]], dict[str, Any]] | None = None

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The parameters' names, in order."""
        return tuple(p.name for p in self.parameters)

    def parameter(self, name: str) -> WindParameter:
        """One parameter of the model.

        Parameters
        ----------
        name : str
            The parameter's name.

        Returns
        -------
        WindParameter
            Its record.

        Raises
        ------
        UnknownNameError
            If the model has no such parameter (with the nearest name).
        """
        for p in self.parameters:
            if p.name == name:
                return p
        raise UnknownNameError(f"wind model {self.name!r} parameter", name, self.parameter_names)


#: Wind models by name.
WIND_MODELS: Registry[WindModel] = Registry("wind.model", WindModel)


def register_wind_model(model: WindModel, *, replace: bool = False) -> WindModel:
    """Add ``model`` to :data:`WIND_MODELS`.

    Parameters
    ----------
    model : WindModel
        The record to register under its name.
    replace : bool
        Replace a model already registered under that name.

    Returns
    -------
    WindModel
        ``model``.

    Raises
    ------
    ParameterTypeError
        If ``model`` is not a :class:`WindModel`.
    ParameterError
        If its name is not an identifier or is taken (and not ``replace``).
    """
    return WIND_MODELS.register(model, replace=replace)


def get_wind_model(name: object) -> WindModel:
    """The registered wind model ``name``.

    Parameters
    ----------
    name : object
        A wind model name (``"constant"``, ``"step"``, ``"ramp"``, ``"turbulent"``,
        ``"file"``, ...).

    Returns
    -------
    WindModel
        The registry's record.

    Raises
    ------
    ParameterTypeError
        If ``name`` is not a string.
    UnknownNameError
        If no model of that name is registered (with the nearest name).
    """
    return WIND_MODELS.lookup(name)


@dataclass(frozen=True)
class Wind:
    """A wind model with its parameter values: the wind of a run.

    Parameters
    ----------
    model : str
        A registered wind model.
    values : mapping, optional
        Its parameters; those left out take their defaults.

    Raises
    ------
    UnknownNameError, ParameterError, ParameterTypeError
        For an unknown model or parameter, or an invalid value or combination.
    WindFileError
        For an unusable series file (model ``file``).
    """

    model: str
    values: tuple[tuple[str, object], ...]

    def __init__(self, model: str, values: Mapping[str, object] | None = None) -> None:
        record = get_wind_model(model)
        given = dict(values or {})
        if not isinstance(values, Mapping | None):
            raise ParameterTypeError("wind", "a mapping of parameter values", values)
        for name in given:
            record.parameter(name)
        checked = {
            p.name: p.checked(record.name, given.get(p.name, p.default)) for p in record.parameters
        }
        if record.complete is not None:
            checked = record.complete(checked)
        object.__setattr__(self, "model", record.name)
        object.__setattr__(self, "values", tuple(checked.items()))

    @classmethod
    def from_series(cls, t: object, V: object = None) -> Wind:
        """A recorded wind given as values (the ``series`` model), used as given.

        Parameters
        ----------
        t : array_like or pandas.Series
            Breakpoint times (s), non-decreasing (a time given twice is a jump); or, with
            ``V`` None, a pandas Series of wind speeds indexed by time (numbers in s, or
            timestamps or time deltas, counted from the first).
        V : array_like, optional
            Wind speeds at the times (m/s).

        Returns
        -------
        Wind
            ``Wind("series", {"t": ..., "V": ...})``.

        Raises
        ------
        ParameterTypeError, ParameterError
            For values that are not a series of finite times and speeds in (0, 100] m/s.
        """
        if V is None:
            index = getattr(t, "index", None)
            if index is None:
                raise ParameterTypeError(
                    "wind", "times and speeds, or a pandas Series of speeds indexed by time", t
                )
            if hasattr(index, "total_seconds") or hasattr(index, "tz"):
                offsets = index - index[0]
                times = np.asarray(offsets.total_seconds(), dtype=float)
            else:
                times = np.asarray(index, dtype=float)
            t, V = times, np.asarray(t, dtype=float)
        return cls("series", {"t": t, "V": V})

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, object]) -> Wind:
        """A wind from its JSON form.

        Parameters
        ----------
        mapping : mapping
            ``{"model": name, <parameter>: value, ...}``.

        Returns
        -------
        Wind
            The validated wind.

        Raises
        ------
        ParameterTypeError, ParameterError
            If ``mapping`` is not a mapping or lacks ``model`` (and as the constructor).
        """
        if not isinstance(mapping, Mapping):
            raise ParameterTypeError("wind", "a mapping with 'model' and its parameters", mapping)
        if "model" not in mapping:
            raise ParameterError("wind", f"a 'model' key (one of {', '.join(WIND_MODELS)})", {})
        return cls(mapping["model"], {k: v for k, v in mapping.items() if k != "model"})

    @classmethod
    def turbulent(cls, intensity: float, seed: int = 0, **values: object) -> Wind:
        """IEC Kaimal turbulence of a given intensity.

        Parameters
        ----------
        intensity : float
            Turbulence intensity at a point, sigma / V (-).
        seed : int
            Seed of the random field.
        **values : object
            The ``turbulent`` model's other parameters (``dt``, ``rings``, ``hub_height``,
            ...).

        Returns
        -------
        Wind
            The ``turbulent`` wind.
        """
        return cls("turbulent", {"intensity": intensity, "seed": seed, **values})

    @property
    def record(self) -> WindModel:
        """The registry record."""
        return get_wind_model(self.model)

    def value(self, name: str) -> object:
        """The value of one parameter.

        Parameters
        ----------
        name : str
            The parameter's name.

        Returns
        -------
        object
            Its value (in its unit), or None.

        Raises
        ------
        UnknownNameError
            If the model has no such parameter.
        """
        return dict(self.values)[self.record.parameter(name).name]

    def as_dict(self) -> dict[str, object]:
        """The JSON form, which :meth:`from_mapping` reads back.

        Returns
        -------
        dict
            ``{"model": name, <parameter>: value, ...}``, every parameter included (a file's
            digest too).
        """
        return {"model": self.model, **dict(self.values)}

    @property
    def label(self) -> str:
        """``model(name=value, ...)``, for titles and logs (None values left out)."""
        shown = ", ".join(f"{k}={v!r}" for k, v in self.values if v is not None)
        return f"{self.model}({shown})"

    def series(
        self, V: float, horizon: float, radius: float, hub_height: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The piecewise-linear wind speed over ``[0, horizon]``: ``(t [s], V [m/s])``.

        Parameters
        ----------
        V : float
            Mean wind speed (m/s).
        horizon : float
            End time (s).
        radius : float
            Rotor radius (m).
        hub_height : float, optional
            The turbine's hub height (m); the ``turbulent`` model needs one (its own
            ``hub_height`` parameter or this).

        Returns
        -------
        t : numpy.ndarray
            Breakpoint times (s), non-decreasing (a time given twice is a jump).
        V : numpy.ndarray
            Wind speed at each breakpoint (m/s).

        Raises
        ------
        ParameterError
            If the series leaves (0, 100] m/s, or does not cover the horizon.
        """
        context = WindContext(float(V), float(horizon), float(radius), hub_height)
        t, speed = _cached_series(self, context)
        if speed.size and (speed.min() <= SPEED_RANGE[0] or speed.max() > SPEED_RANGE[1]):
            raise ParameterError(
                "wind",
                f"a series inside ({SPEED_RANGE[0]:g}, {SPEED_RANGE[1]:g}] m/s ({self.label} at "
                f"V = {V:g} m/s)",
                f"{speed.min():.4g} to {speed.max():.4g} m/s",
            )
        return t.copy(), speed.copy()


@lru_cache(maxsize=16)
def _cached_series(wind: Wind, context: WindContext) -> tuple[np.ndarray, np.ndarray]:
    """One series per wind and context in a process (a turbulent one costs about a second
    for 40,000 s; the studies run several strategies in the same wind)."""
    t, speed = wind.record.series(dict(wind.values), context)
    return np.asarray(t, dtype=float), np.asarray(speed, dtype=float)
