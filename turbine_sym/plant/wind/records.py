"""Wind that varies in time: documented models of the rotor-effective wind speed, in one registry.

Each model is one :class:`WindModel` record in :data:`WIND_MODELS`: its parameters (names,
units, valid ranges, defaults), its source, and a function that turns the run's mean wind
speed ``V`` (the operating point's, ``ESCSettings.V``), its horizon and the turbine into a
piecewise-linear series ``V(t)``. A
:class:`Wind` is a model with its parameter values; it is a setting of a run
(``ESCSettings.wind``), so it is part of the run's result and of its cache key, and the
simulation feeds ``V(t)`` to the loop as its first exogenous input
(:func:`~turbine_sym.simulation.inputs.run_inputs`): the integrators never step across a
breakpoint, and the run starts in steady state at ``V(0)``.

The registered models:

``constant``
    ``V`` throughout (the paper's case, and the default when ``ESCSettings.wind`` is None).
``step``
    ``V`` until ``time``, then ``V + delta``; with ``rise_time = 0`` a true jump, else a
    linear rise over ``rise_time``.
``ramp``
    ``V`` until ``start``, linear to ``V + delta`` at ``end``, then held.
``turbulent``
    Rotor-effective turbulence of IEC 61400-1 (Ed. 3, 2005; Ed. 4, 2019 keeps it), generated
    by ``pyconturb`` (Rinker 2018, DTU Wind Energy) with its own implementation of the
    standard's spectrum and coherence: the longitudinal component at ``rings x spokes``
    points spread over the rotor disk at equal area (ring ``i`` at radius ``R sqrt((i + 1/2)
    / rings)``), averaged over them with equal weights (the area average). What is taken from
    the standard:

    - the Kaimal spectrum of the longitudinal component, ``f S(f) / sigma^2 = 4 f L_u / V /
      (1 + 6 f L_u / V)^(5/3)``, ``L_u = 8.1 Lambda_1`` (Ed. 3 Annex B, Table B.1;
      ``pyconturb.spectral_models.kaimal_spectrum``);
    - the longitudinal turbulence scale parameter ``Lambda_1 = 0.7 z_hub`` for
      ``z_hub <= 60 m``, else 42 m (Ed. 3 clause 6.3, eq. 5): the hub height's, at every
      point (``pyconturb`` would take each point's own height; the points are handed to its
      spectrum at the height that gives the standard's ``Lambda_1``);
    - the exponential coherence ``Coh(r, f) = exp(-12 sqrt((f r / V)^2 + (0.12 r /
      L_c)^2))``, ``L_c = 8.1 Lambda_1`` (Ed. 3 Annex B, eq. B.4;
      ``pyconturb.coherence.get_iec_cor_mat``);
    - the standard deviation either given as an intensity (``intensity`` = sigma / V) or the
      normal turbulence model of a turbulence class: ``sigma_1 = I_ref (0.75 V + 5.6 m/s)``
      with ``I_ref`` 0.16 (A), 0.14 (B), 0.12 (C) (Ed. 3 clause 6.3.1.3, eq. 11, Table 1;
      ``pyconturb.sig_models.iec_sig``);
    - the mean profile ``V (z / z_hub)^alpha`` (clause 6.3.1.2, eq. 7, with ``alpha = 0.2``
      for the normal wind profile); ``shear_exponent = 0`` by default, so the rotor-effective
      mean is exactly ``V``.

    The rotor averaging: points a distance ``r`` apart are coherent only below ``f ~ V / (12
    r)``, so the disk average keeps the point spectrum at low frequency and removes its
    fluctuations above about ``V / D`` (0.06 Hz for the NREL 5-MW at 8 m/s): a low-pass
    filter whose shape the coherence sets (no separate filter is applied). The rotor-effective
    standard deviation is therefore below the point one (about 70 % of it for the NREL 5-MW
    at 8 m/s); the area average is linear in the point speeds, while a rotor's torque weights
    them with radius and nonlinearly, a second-order difference neglected here. The series
    is periodic over its length (an inverse FFT); its length is the run's horizon, so the
    same seed with another horizon gives another series. The IEC model describes 10-minute
    stationary turbulence; a series of hours holds no mesoscale or diurnal change of the mean.
``file``
    A recorded series ``t, V`` read from a CSV file (see :func:`read_wind_file`), used as
    given: the run's ``V`` is not applied to it (it remains the operating point of the
    linear and averaged analyses). The file's SHA-256 is part of the wind's record, so an
    edited file is a different run.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputFileError, ParameterError, ParameterTypeError, UnknownNameError
from ..io import decode_text, described_line, read_regular_file
from ..registry import Registry
from ..validation import bounded

__all__ = [
    "FILE_MEAN_TOLERANCE",
    "WIND_MODELS",
    "Wind",
    "WindContext",
    "WindFileError",
    "WindModel",
    "WindParameter",
    "disk_points",
    "get_wind_model",
    "iec_length_scale",
    "read_wind_file",
    "register_wind_model",
]

#: Largest wind file read (bytes): 50 MB holds a year at 1 s.
MAX_WIND_FILE_BYTES = 50_000_000

#: Longest turbulent series (time steps): 1e7 steps of 18 points are 1.4 GB of field.
MAX_TURBULENT_STEPS = 10_000_000

#: The wind speeds a series may hold (m/s).
SPEED_RANGE = (0.0, 100.0)


class WindFileError(InputFileError):
    """A wind series file cannot be used (names the file and the line).

    Parameters
    ----------
    path : str or Path
        The file.
    line : int or None
        1-based line number of the problem, ``None`` when it concerns the whole file.
    message : str
        What was expected and what arrived.
    """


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
            The value: a float, an int or a string after its kind, or None.

        Raises
        ------
        ParameterTypeError, ParameterError
            For the wrong type or a value outside the range (an
            :class:`~turbine_sym.errors.UnknownNameError` outside the choices).
        """
        field = f"wind.{self.name}"
        if value is None and self.default is None:
            return None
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


#: Largest relative difference between a wind file's mean over the run and the run's V.
FILE_MEAN_TOLERANCE = 0.1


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


# --- the registered models -------------------------------------------------------------------


def _constant(values: Mapping[str, Any], c: WindContext):
    return np.array([0.0]), np.array([c.V])


def _step(values: Mapping[str, Any], c: WindContext):
    start, rise = values["time"], values["rise_time"]
    return np.array([start, start + rise]), np.array([c.V, c.V + values["delta"]])


def _ramp(values: Mapping[str, Any], c: WindContext):
    return np.array([values["start"], values["end"]]), np.array([c.V, c.V + values["delta"]])


def _check_ramp(values: dict[str, Any]) -> dict[str, Any]:
    if not values["start"] < values["end"]:
        raise ParameterError(
            "wind.end", f"a time after start = {values['start']:g} s", values["end"]
        )
    return values


#: IEC 61400-1 reference turbulence intensities of the turbulence classes (Ed. 3, Table 1).
TURBULENCE_CLASSES = {"A": 0.16, "B": 0.14, "C": 0.12}


def iec_length_scale(hub_height: float) -> float:
    """IEC 61400-1's longitudinal turbulence scale parameter Lambda_1 (Ed. 3 clause 6.3, eq. 5).

    Parameters
    ----------
    hub_height : float
        Hub height z_hub (m).

    Returns
    -------
    float
        Lambda_1 (m): ``0.7 z_hub`` up to 60 m, 42 m above.
    """
    return 0.7 * hub_height if hub_height <= 60.0 else 42.0


def _check_turbulent(values: dict[str, Any]) -> dict[str, Any]:
    if (values["intensity"] is None) == (values["turbulence_class"] is None):
        raise ParameterError(
            "wind",
            "exactly one of 'intensity' (sigma / V) and 'turbulence_class' (A, B, C: the IEC "
            "normal turbulence model)",
            {k: values[k] for k in ("intensity", "turbulence_class")},
        )
    return values


def disk_points(radius: float, rings: int, spokes: int) -> tuple[np.ndarray, np.ndarray]:
    """Points at equal area over a rotor disk.

    Ring ``i`` lies at ``radius sqrt((i + 1/2) / rings)``, the spokes evenly spaced, so each
    point stands for the same area.

    Parameters
    ----------
    radius : float
        Disk radius (m).
    rings : int
        Number of rings.
    spokes : int
        Points per ring.

    Returns
    -------
    y, z : numpy.ndarray
        Lateral and vertical offsets from the centre (m), ``rings * spokes`` each, ring by
        ring.
    """
    r = radius * np.sqrt((np.arange(rings) + 0.5) / rings)
    angle = 2 * np.pi * np.arange(spokes) / spokes
    return (r[:, None] * np.cos(angle)).ravel(), (r[:, None] * np.sin(angle)).ravel()


def _turbulent(values: Mapping[str, Any], c: WindContext):
    import pandas as pd  # pyconturb's own dependency
    from pyconturb import gen_turb
    from pyconturb.sig_models import constant_sig, iec_sig
    from pyconturb.spectral_models import kaimal_spectrum
    from pyconturb.wind_profiles import power_profile

    hub = values["hub_height"] if values["hub_height"] is not None else c.hub_height
    if hub is None:
        raise ParameterError(
            "wind.hub_height",
            "a hub height (m): the turbine file gives none (add hub_height_m to it, or give "
            "the wind's hub_height)",
            None,
        )
    if hub <= c.radius:
        raise ParameterError("wind.hub_height", f"a height above the radius {c.radius:g} m", hub)
    scale = values["length_scale"] if values["length_scale"] is not None else iec_length_scale(hub)
    y, z = disk_points(c.radius, values["rings"], values["spokes"])
    points = pd.DataFrame(
        np.vstack([np.zeros_like(y), np.zeros_like(y), y, hub + z]),
        index=["k", "x", "y", "z"],
        columns=[f"u_p{i}" for i in range(y.size)],
    )
    # pyconturb's Kaimal spectrum takes Lambda_1 from each point's height (0.7 z below 60 m,
    # 42 m above); the standard's Lambda_1 is the hub height's, so the spectrum is handed the
    # points at the height that gives it.
    spectrum_height = 60.0 + hub if scale == 42.0 else scale / 0.7

    def spectrum(f, spat_df, **kwargs):
        """pyconturb's Kaimal spectrum at the run's Lambda_1 for every point."""
        at = spat_df.copy()
        at.loc["z"] = spectrum_height
        return kaimal_spectrum(f, at, **kwargs)

    if values["intensity"] is not None:
        sigma = {"sig_func": constant_sig, "sig_vals": [values["intensity"] * c.V], "comps": [0]}
    else:
        sigma = {"sig_func": iec_sig, "turb_class": values["turbulence_class"]}
    dt = values["dt"]
    nt = math.ceil(c.horizon / dt) + 1
    if nt > MAX_TURBULENT_STEPS:
        raise ParameterError(
            "wind.dt",
            f"a time step giving at most {MAX_TURBULENT_STEPS:.0e} steps over the horizon "
            f"{c.horizon:g} s",
            dt,
        )
    # pyconturb seeds NumPy's global generator; the caller's state is put back afterwards.
    # Its use of pandas' deprecated ``inplace`` keyword warns on every call; not ours to fix.
    state = np.random.get_state()
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*inplace keyword.*")
            field = gen_turb(
                points,
                T=nt * dt,
                nt=nt,
                seed=values["seed"],
                spec_func=spectrum,
                wsp_func=power_profile,
                u_ref=c.V,
                z_ref=hub,
                alpha=values["shear_exponent"],
                l_c=8.1 * scale,
                nf_chunk=2000,
                **sigma,
            )
    finally:
        np.random.set_state(state)
    return np.arange(nt) * dt, field.to_numpy().mean(axis=1)


def read_wind_file(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """A recorded wind series.

    Format: UTF-8 text (a leading byte-order mark allowed), one ``t, V`` pair per line
    (comma-separated numbers, seconds and m/s), lines starting with ``#`` and blank lines
    ignored, an optional header line ``t, V``. Times non-decreasing, each at most twice (a
    time given twice is a jump); speeds in (0, 100] m/s; at least two rows.

    Parameters
    ----------
    path : str or Path
        The CSV file (at most 50 MB).

    Returns
    -------
    t : numpy.ndarray
        Times (s).
    V : numpy.ndarray
        Wind speeds (m/s).
    digest : str
        Hex SHA-256 of the file's bytes.

    Raises
    ------
    WindFileError
        For an unreadable, too large or malformed file, naming the file and the line.
    """
    data = read_regular_file(path, MAX_WIND_FILE_BYTES, WindFileError)  # bytes for the digest
    text = decode_text(path, data, WindFileError)
    rows: list[tuple[float, float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [c.strip() for c in stripped.split(",")]
        if not rows and [c.lower() for c in cells] == ["t", "v"]:
            continue
        # Quoted once a row has shown the file to be a wind series; before, it may be any file.
        shown = repr(line) if rows else described_line(line)
        if len(cells) != 2:
            raise WindFileError(
                path, number, f"expected two comma-separated numbers t, V; got {shown}"
            )
        try:
            t, speed = (float(c) for c in cells)
        except ValueError:
            raise WindFileError(
                path, number, f"expected numbers t (s), V (m/s); got {shown}"
            ) from None
        if not (math.isfinite(t) and math.isfinite(speed)):
            raise WindFileError(path, number, f"expected finite numbers, got {shown}")
        if not SPEED_RANGE[0] < speed <= SPEED_RANGE[1]:
            raise WindFileError(path, number, f"expected V in (0, 100] m/s, got {speed:g}")
        if rows and t < rows[-1][0]:
            raise WindFileError(
                path, number, f"expected non-decreasing times, got {t:g} after {rows[-1][0]:g}"
            )
        if len(rows) >= 2 and t == rows[-1][0] == rows[-2][0]:
            raise WindFileError(path, number, f"time {t:g} s given three times (twice is a jump)")
        rows.append((t, speed))
    if len(rows) < 2:
        raise WindFileError(path, None, f"expected at least two rows t, V; found {len(rows)}")
    series = np.array(rows)
    return series[:, 0], series[:, 1], hashlib.sha256(data).hexdigest()


def _check_file(values: dict[str, Any]) -> dict[str, Any]:
    """The file read and checked; its digest recorded (or compared with the one recorded)."""
    if values["path"] is None:
        raise ParameterError("wind.path", "the path of a CSV file of t, V", None)
    *_, digest = read_wind_file(values["path"])
    if values["sha256"] is not None and values["sha256"] != digest:
        raise ParameterError(
            "wind.sha256",
            f"the SHA-256 of {values['path']} as recorded ({values['sha256'][:12]}...): the file "
            "changed since",
            digest[:12] + "...",
        )
    return {**values, "sha256": digest}


def _from_file(values: Mapping[str, Any], c: WindContext):
    t, speed, digest = read_wind_file(values["path"])
    if digest != values["sha256"]:
        _check_file(values)  # raises: the file changed since the wind was built
    if t[0] > 0 or t[-1] < c.horizon:
        raise ParameterError(
            "wind.path",
            f"a series covering the run [0, {c.horizon:g}] s ({values['path']})",
            f"{t[0]:g} to {t[-1]:g} s",
        )
    run_t, run_V = t[t <= c.horizon], speed[t <= c.horizon]
    if run_t[-1] < c.horizon:  # the horizon falls inside a segment, not on a point
        run_t, run_V = np.append(run_t, c.horizon), np.append(run_V, np.interp(c.horizon, t, speed))
    mean = float(np.trapezoid(run_V, run_t) / c.horizon)
    if abs(mean - c.V) > FILE_MEAN_TOLERANCE * c.V:
        raise ParameterError(
            "V",
            f"the mean wind speed of {values['path']} over the run, {mean:.4g} m/s, within "
            f"{FILE_MEAN_TOLERANCE:.0%}: V is the operating point of K*, the ESC design and "
            "the published tuning, and a file is used as given (set V to its mean)",
            c.V,
        )
    return t, speed


register_wind_model(
    WindModel(
        name="constant",
        description="the mean wind speed V throughout (the paper's case)",
        parameters=(),
        source="the paper, Assumption 3",
        series=_constant,
    )
)
register_wind_model(
    WindModel(
        name="step",
        description="V until time, then V + delta (a jump, or a linear rise over rise_time)",
        parameters=(
            WindParameter("time", "s", "float", 2000.0, "when the step starts", 0.0, 1e9),
            WindParameter("delta", "m/s", "float", 1.0, "size of the step", -100.0, 100.0),
            WindParameter(
                "rise_time", "s", "float", 0.0, "duration of the rise (0: a true jump)", 0.0, 1e9
            ),
        ),
        source="a test input (IEC 61400-1 clause 6.3.2 defines gust and direction-change "
        "transients of this kind for loads)",
        series=_step,
    )
)
register_wind_model(
    WindModel(
        name="ramp",
        description="V until start, linear to V + delta at end, then held",
        parameters=(
            WindParameter("start", "s", "float", 2000.0, "start of the ramp", 0.0, 1e9),
            WindParameter("end", "s", "float", 12000.0, "end of the ramp", 0.0, 1e9),
            WindParameter("delta", "m/s", "float", 1.0, "change over the ramp", -100.0, 100.0),
        ),
        source="a test input (a slow change of the mean wind speed)",
        series=_ramp,
        complete=_check_ramp,
    )
)
register_wind_model(
    WindModel(
        name="turbulent",
        description="rotor-effective IEC 61400-1 Kaimal turbulence with IEC coherence "
        "(pyconturb), the area average over points on the rotor disk",
        parameters=(
            WindParameter(
                "intensity",
                "-",
                "float",
                None,
                "turbulence intensity sigma / V at a point (None: from turbulence_class)",
                0.0,
                1.0,
            ),
            WindParameter(
                "turbulence_class",
                "",
                "str",
                None,
                "IEC turbulence class A, B or C (normal turbulence model; None: intensity)",
                choices=tuple(TURBULENCE_CLASSES),
            ),
            WindParameter("seed", "", "int", 0, "random seed (reproducible series)", 0, 2**32 - 1),
            WindParameter(
                "length_scale",
                "m",
                "float",
                None,
                "longitudinal scale parameter Lambda_1 (None: IEC, from the hub height)",
                1.0,
                42.0,
            ),
            WindParameter(
                "hub_height",
                "m",
                "float",
                None,
                "hub height (None: the turbine file's hub_height_m)",
                1.0,
                1000.0,
            ),
            WindParameter(
                "shear_exponent",
                "-",
                "float",
                0.0,
                "power-law shear exponent of the mean (IEC normal wind profile: 0.2)",
                0.0,
                1.0,
            ),
            WindParameter("dt", "s", "float", 1.0, "time step of the series", 0.01, 10.0),
            WindParameter("rings", "", "int", 3, "rings of points on the disk", 1, 10),
            WindParameter("spokes", "", "int", 6, "points per ring", 1, 36),
        ),
        source="IEC 61400-1 Ed. 3 (2005) clause 6.3 (eq. 5, 7, 11; Table 1) and Annex B "
        "(Table B.1, eq. B.4), as implemented by pyconturb (Rinker, J. M. (2018), PyConTurb: "
        "an open-source constrained turbulence generator, J. Phys.: Conf. Ser. 1037, 062032)",
        series=_turbulent,
        complete=_check_turbulent,
    )
)
register_wind_model(
    WindModel(
        name="file",
        description="a recorded series t, V from a CSV file, used as given",
        parameters=(
            WindParameter(
                "path",
                "",
                "str",
                None,
                "the CSV file (t in s, V in m/s); in a settings or sweep file, relative to "
                "that file",
            ),
            WindParameter("sha256", "", "str", None, "the file's SHA-256 (filled in when read)"),
        ),
        source="a measurement or another simulation",
        series=_from_file,
        complete=_check_file,
    )
)
