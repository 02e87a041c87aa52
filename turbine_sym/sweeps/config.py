"""A sweep's configuration: a turbine, a grid of ESC settings (their product is swept) and
fixed settings, from a TOML file or a mapping, every value validated before anything runs.

File format (``turbine-sym sweep CONFIG.toml --out DIR``)::

    turbine = "nrel5mw"        # bundled name, or a turbine file (relative to this file)
    trajectory_step = 100.0    # s, spacing of the stored K_tilde and power trajectories

    [grid]                     # one dimension per key, named as the ESCSettings field
    objective = ["Pr", "Pg"]
    psi_deg = [-30.0, 0.0, 30.0]

    [settings]                 # fixed values of any other ESCSettings field
    omega_d = 0.1

The wind and the sensors are records (``ESCSettings.wind``, ``ESCSettings.sensors``): give
them whole under ``[settings]`` (``wind = {model = "turbulent", intensity = 0.1}``) and sweep
their parameters by dotted keys under ``[grid]`` (``wind.seed = [0, 1, 2]``; a TOML dotted
key); the dimension is named by the dotted key (``"wind.seed"``)::

    [grid]
    wind.intensity = [0.05, 0.10]
    wind.seed = [0, 1]

    [settings]
    wind = {model = "turbulent"}

A file the configuration names (the turbine, a wind file's ``path``) is relative to the
configuration's folder, as in a settings file.

Runs use the fast path (``method = "fast"``) unless the settings or the grid say otherwise.
Every value is checked with :class:`~turbine_sym.ESCSettings`' own validation, alone and in
every combination; an error names the file, the line and the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..code_digest import code_digest
from ..control.controller import CONTROLLERS, get_controller
from ..control.sensors import COMMON as SENSOR_PARAMETERS
from ..control.settings import SETTING_BOUNDS, ESCSettings
from ..errors import (
    ParameterError,
    ParameterTypeError,
    SettingsError,
    SettingsFileError,
    TurbineSymError,
)
from ..io import beside, read_toml_file, toml_line
from ..plant.turbine import Turbine
from ..plant.turbine_file import BUNDLED_TURBINES, load_turbine
from ..plant.wind import read_wind_file
from ..simulation.simulate import check_method
from ..validation import bounded, check_keys
from ..version import __version__
from .variables import SCALARS, STORE_VARIABLES, TRAJECTORIES

__all__ = [
    "DEFAULT_TRAJECTORY_STEP",
    "MAX_SCENARIOS",
    "MAX_STORE_BYTES",
    "MAX_TIME_POINTS",
    "SweepConfig",
    "read_sweep_config",
]

#: Spacing of the stored trajectories when the configuration does not give one (s).
DEFAULT_TRAJECTORY_STEP = 100.0

#: Most scenarios one sweep may hold.
MAX_SCENARIOS = 1_000_000

#: Most points of the stored trajectories' time grid (``sweep.json`` lists them).
MAX_TIME_POINTS = 100_000

#: Largest store one sweep may allocate (bytes, before compression: 8 per value).
MAX_STORE_BYTES = 16 * 2**30

#: Longest configuration file (bytes).
MAX_CONFIG_BYTES = 1_000_000

_TOP_KEYS = ("turbine", "trajectory_step", "grid", "settings")
_FIELDS = tuple(f.name for f in fields(ESCSettings))

#: Settings that are records whose parameters a grid sweeps by dotted keys (a controller's
#: own parameters: ``controller_parameters.NAME``).
RECORD_FIELDS = ("wind", "sensors", "controller_parameters")

#: Units of the numeric settings that :data:`~turbine_sym.control.settings.SETTING_BOUNDS`
#: leaves out (the operating point's and the phase); other settings are not quantities.
OTHER_UNITS = {"V": "m/s", "pitch_deg": "deg", "Td": "s", "Kd": "-", "psi_deg": "deg"}


def expand(mapping: Mapping[str, object]) -> dict[str, object]:
    """``mapping`` with every dotted key ``record.name`` merged into the record's mapping
    (``{"wind": {...}, "wind.seed": 2}`` -> ``{"wind": {..., "seed": 2}}``)."""
    out = {k: v for k, v in mapping.items() if "." not in k}
    for key, value in mapping.items():
        if "." in key:
            head, tail = key.split(".", 1)
            record = out.get(head)
            out[head] = {**(dict(record) if isinstance(record, Mapping) else {}), tail: value}
    return out


def _swept_value(settings: ESCSettings, key: str) -> object:
    """The value of swept ``key`` (a field, or ``record.name``) as the settings hold it."""
    if "." not in key:
        return getattr(settings, key)
    head, tail = key.split(".", 1)
    if head == "controller_parameters":
        return dict(settings.controller_parameters or ())[tail]
    return getattr(settings, head).value(tail)


@dataclass(frozen=True, eq=False)
class SweepConfig:
    """A validated sweep configuration.

    Build it with :meth:`from_mapping` or :func:`read_sweep_config`, which validate; the
    constructor does not.

    Parameters
    ----------
    turbine : str
        Bundled turbine name or turbine file path (resolved).
    grid : tuple of tuple
        Swept fields in order, each ``(name, values)`` with its values as validated
        settings hold them; a record's parameter is named by its dotted key
        (``"wind.seed"``).
    settings : mapping
        Fixed settings (``method`` defaults to ``"fast"``).
    trajectory_step : float
        Spacing of the stored trajectories (s).
    source : str
        The configuration file, or ``"<memory>"``.
    """

    turbine: str
    grid: tuple[tuple[str, tuple], ...]
    settings: Mapping[str, object] = field(default_factory=dict)
    trajectory_step: float = DEFAULT_TRAJECTORY_STEP
    source: str = "<memory>"

    def __post_init__(self) -> None:
        object.__setattr__(self, "settings", MappingProxyType(dict(self.settings)))

    def __reduce__(self):
        """Pickled with plain containers (sweep workers receive the configuration)."""
        return (
            SweepConfig,
            (self.turbine, self.grid, dict(self.settings), self.trajectory_step, self.source),
        )

    @property
    def dims(self) -> tuple[str, ...]:
        """The swept fields, one dimension each."""
        return tuple(name for name, _ in self.grid)

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of values of each swept field, in the order of :attr:`dims`."""
        return tuple(len(values) for _, values in self.grid)

    @property
    def size(self) -> int:
        """Number of scenarios."""
        return math.prod(self.shape)

    def values(self, index: int) -> dict[str, object]:
        """The swept values of one scenario.

        Parameters
        ----------
        index : int
            The scenario, in C order over the grid (the last field varies fastest).

        Returns
        -------
        dict
            Swept field (or dotted key) -> value.
        """
        position = np.unravel_index(index, self.shape)
        return {name: values[i] for (name, values), i in zip(self.grid, position, strict=True)}

    def settings_at(self, index: int) -> ESCSettings:
        """The settings of one scenario.

        Parameters
        ----------
        index : int
            The scenario, in C order over the grid.

        Returns
        -------
        ESCSettings
            The fixed settings with the scenario's swept values.
        """
        return ESCSettings.from_mapping(expand({**self.settings, **self.values(index)}))

    @property
    def end(self) -> float:
        """The longest horizon of the scenarios (s): the end of the trajectories' grid."""
        if "horizon" in self.dims:
            return max(dict(self.grid)["horizon"])
        return self.settings_at(0).horizon

    def time_points(self) -> int:
        """Number of points of :meth:`time_grid`, counted without building it.

        Returns
        -------
        int
            ``ceil(end / trajectory_step) + 1`` (at most one more than the grid holds).
        """
        return math.ceil(self.end / self.trajectory_step) + 1

    def time_grid(self) -> np.ndarray:
        """Times of the stored trajectories (s).

        Returns
        -------
        numpy.ndarray
            ``0, trajectory_step, 2 trajectory_step, ...`` below :attr:`end`, then
            :attr:`end`.
        """
        times = self.trajectory_step * np.arange(self.time_points() - 1)
        return np.append(times[times < self.end], self.end)

    def store_bytes(self) -> int:
        """Size of the arrays the store allocates, before compression.

        Returns
        -------
        int
            Bytes: 8 per value of every per-scenario variable (and ``done``) and of every
            trajectory at every :meth:`time_grid` point.
        """
        per_scenario = len(SCALARS) + 1 + len(TRAJECTORIES) * self.time_points()
        return 8 * self.size * per_scenario

    def units(self) -> dict[str, str]:
        """The unit of each swept field (the ``units`` of its coordinate).

        Returns
        -------
        dict
            Dimension -> unit (``"s"``, ``"deg"``, ``"-"`` for a pure number, ``""`` for what
            is no quantity: a name, a flag, a seed, a path).
        """
        first = self.settings_at(0)
        units = {}
        for key in self.dims:
            if "." not in key:
                units[key] = SETTING_BOUNDS.get(key, (None, None, OTHER_UNITS.get(key, "")))[2]
                continue
            head, tail = key.split(".", 1)
            record = getattr(first, head)
            if head == "controller_parameters":
                units[key] = get_controller(first.controller).parameter(tail).unit
            elif head == "wind":
                units[key] = record.record.parameter(tail).unit
            else:
                known = {**SENSOR_PARAMETERS, **record.record.parameters}
                units[key] = known[tail][0] if tail in known else ""
        return units

    def load_turbine(self) -> Turbine:
        """The configuration's turbine.

        Returns
        -------
        Turbine
            :func:`~turbine_sym.plant.turbine_file.load_turbine` of ``turbine``.
        """
        return load_turbine(self.turbine)

    def as_dict(self) -> dict[str, object]:
        """The configuration in JSON-ready form (what the store records).

        Returns
        -------
        dict
            ``turbine``, ``grid`` (field -> list of values), ``settings`` and
            ``trajectory_step`` (s).
        """
        return {
            "turbine": self.turbine,
            "grid": {name: list(values) for name, values in self.grid},
            "settings": dict(self.settings),
            "trajectory_step": self.trajectory_step,
        }

    def input_files(self) -> tuple[str, ...]:
        """The files the scenarios read besides the turbine's: the wind series files.

        Returns
        -------
        tuple of str
            The ``path`` of a fixed ``wind`` and every value of a swept ``wind.path``, sorted,
            as given (a relative path is read from the working folder).
        """
        fixed = self.settings.get("wind")
        paths = {fixed.get("path")} if isinstance(fixed, Mapping) else set()
        paths.update(dict(self.grid).get("wind.path", ()))
        return tuple(sorted(path for path in paths if isinstance(path, str)))

    def input_digests(self) -> dict[str, str]:
        """The SHA-256 of each of :meth:`input_files`' bytes, read now.

        Returns
        -------
        dict
            Path -> hex SHA-256 of the file's bytes.

        Raises
        ------
        WindFileError
            If a wind file is missing or no longer a valid series (naming it).
        """
        return {path: read_wind_file(path)[2] for path in self.input_files()}

    def fingerprint(self, turbine: Turbine) -> str:
        """A digest of what the results depend on.

        Parameters
        ----------
        turbine : Turbine
            The configuration's turbine, loaded (its content enters the digest).

        Returns
        -------
        str
            Hex SHA-256 of the turbine's fingerprint, the grid, the settings, the trajectory
            spacing, the bytes of every input file (:meth:`input_digests`), the package's
            version and its code (:func:`~turbine_sym.code_digest`); not the
            configuration file's path or layout.
        """
        payload = {
            "turbine": turbine.fingerprint(),
            "grid": [[name, list(values)] for name, values in self.grid],
            "settings": dict(sorted(self.settings.items())),
            "trajectory_step": self.trajectory_step,
            "inputs": self.input_digests(),
            "version": __version__,
            "code": code_digest(),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()

    @classmethod
    def from_mapping(
        cls,
        mapping: Mapping[str, object],
        *,
        source: str | Path = "<memory>",
        text: str | None = None,
    ) -> SweepConfig:
        """Validate a configuration mapping (the parsed TOML file, or built in code).

        Parameters
        ----------
        mapping : mapping
            ``turbine``, ``trajectory_step``, ``grid`` (required) and ``settings``, as in
            the file format of the module docstring.
        source : str or Path
            Where the mapping came from, for the messages.
        text : str, optional
            The file's text, so that messages name the line of a key.

        Returns
        -------
        SweepConfig
            The validated configuration (``method`` ``"fast"`` unless given).

        Raises
        ------
        SettingsFileError
            For unknown keys, an unknown or unreadable turbine, empty or repeated grid
            values, a field both swept and fixed, a swept field named as a store variable
            (``step``, ``scheme``: :data:`~turbine_sym.sweeps.variables.STORE_VARIABLES`),
            more than :data:`MAX_SCENARIOS` scenarios, more than :data:`MAX_TIME_POINTS`
            trajectory points or a store larger than :data:`MAX_STORE_BYTES`, or any value
            (alone or in a combination) that ESCSettings refuses; naming the source and,
            with ``text``, the line.
        """
        where = _Where(str(source), text)
        if not isinstance(mapping, Mapping):
            raise where.error(None, "expected a table of sweep keys")
        try:
            check_keys("sweep configuration", mapping, _TOP_KEYS, required=("grid",))
        except SettingsError as err:
            unknown = next((key for key in mapping if key not in _TOP_KEYS), None)
            raise where.error(unknown, str(err)) from None
        turbine = _turbine_spec(mapping.get("turbine", "nrel5mw"), where)
        try:
            step = bounded(
                "trajectory_step",
                mapping.get("trajectory_step", DEFAULT_TRAJECTORY_STEP),
                0.0,
                1e9,
                "s",
            )
        except (ParameterError, ParameterTypeError) as err:
            raise where.error("trajectory_step", str(err)) from None
        settings = _table(mapping.get("settings", {}), "settings", where)
        grid = _flatten(_table(mapping["grid"], "grid", where), where)
        if not grid:
            raise where.error("grid", "expected at least one swept field")
        for key in grid:
            if key in STORE_VARIABLES:
                raise where.error(
                    f"grid.{key}",
                    f"{key}: the sweep store has a variable of this name, so it cannot also be "
                    f"a dimension (the store's names: {', '.join(STORE_VARIABLES)}); fix {key} "
                    "under [settings] and run one sweep per value",
                )
        for key in (*settings, *grid):
            if key.split(".", 1)[0] in RECORD_FIELDS and "." in key:
                continue
            if key not in _FIELDS:
                table = "settings" if key in settings else "grid"
                controller = CONTROLLERS.get(settings.get("controller", ESCSettings.controller))
                if controller is not None and key in controller.parameter_names:
                    raise where.error(
                        f"{table}.{key}",
                        f"{key}: a parameter of controller {controller.name!r}; name it "
                        f"controller_parameters.{key}",
                    )
                try:
                    check_keys("ESC settings", {key: None}, _FIELDS)
                except SettingsError as err:
                    raise where.error(f"{table}.{key}", str(err)) from None
        both = sorted(set(settings) & set(grid))
        if both:
            raise where.error(f"grid.{both[0]}", f"{both[0]}: swept and fixed at once")
        fixed = {"method": "fast", **settings}
        for key, values in grid.items():
            if not isinstance(values, list) or not values:
                raise where.error(f"grid.{key}", f"{key}: expected a non-empty list of values")
        # A record's parameters are checked together: each swept one with the first value of
        # the others (a turbulent wind needs its intensity to be a wind at all).
        first = {key: values[0] for key, values in grid.items() if "." in key}
        _valid({**fixed, **first}, where, "settings")
        validated = []
        for key, values in grid.items():
            normalized = []
            for value in values:
                checked = _valid({**fixed, **first, key: value}, where, f"grid.{key}", key)
                normalized.append(_swept_value(checked, key))
            if len(set(normalized)) != len(normalized):
                raise where.error(f"grid.{key}", f"{key}: a value is repeated in {values}")
            validated.append((key, tuple(normalized)))
        config = cls(
            turbine=turbine,
            grid=tuple(validated),
            settings=fixed,
            trajectory_step=step,
            source=str(source),
        )
        if config.size > MAX_SCENARIOS:
            raise where.error("grid", f"{config.size} scenarios; at most {MAX_SCENARIOS}")
        _check_store_size(config, where)
        for combination in itertools.product(*(values for _, values in validated)):
            chosen = dict(zip(config.dims, combination, strict=True))
            _valid({**fixed, **chosen}, where, f"grid.{config.dims[0]}", combination=chosen)
        return config


def read_sweep_config(path: str | Path) -> SweepConfig:
    """Read and validate a sweep configuration file (TOML; see the module docstring).

    Parameters
    ----------
    path : str or Path
        The TOML file (at most 1 MB); a turbine file or a wind file (``wind.path``) it
        names is relative to its folder.

    Returns
    -------
    SweepConfig
        The validated configuration.

    Raises
    ------
    SettingsFileError
        Naming the file and, where it applies, the line and the key.
    """
    path = Path(path)
    text, mapping = read_toml_file(path, MAX_CONFIG_BYTES, SettingsFileError)
    turbine = mapping.get("turbine")
    if isinstance(turbine, str) and turbine not in BUNDLED_TURBINES:
        mapping["turbine"] = str(beside(path, turbine))
    for table in ("grid", "settings"):
        if isinstance(mapping.get(table), Mapping):
            mapping[table] = ESCSettings.paths_beside(path, mapping[table])
    return SweepConfig.from_mapping(mapping, source=path, text=text)


@dataclass(frozen=True)
class _Where:
    """Where a configuration came from, to name the file and line in errors."""

    source: str
    text: str | None

    def error(self, key: str | None, message: str) -> SettingsFileError:
        line = toml_line(self.text, key) if self.text is not None and key else None
        return SettingsFileError(self.source, line, message)


def _bytes(count: float) -> str:
    """A size in bytes in binary units (``291 TiB``)."""
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB")
    power = 0
    while power < len(units) - 1 and count >= 1024 ** (power + 1):
        power += 1
    return f"{count / 1024**power:.3g} {units[power]}"


def _check_store_size(config: SweepConfig, where: _Where) -> None:
    """Refuse a configuration whose store would exceed :data:`MAX_TIME_POINTS` or
    :data:`MAX_STORE_BYTES`, saying what it would need."""
    points, need = config.time_points(), config.store_bytes()
    if points > MAX_TIME_POINTS:
        raise where.error(
            "trajectory_step",
            f"trajectory_step = {config.trajectory_step:g} s over the {config.end:g}-s horizon "
            f"needs {points:.4g} time points ({_bytes(need)} of store); at most "
            f"{MAX_TIME_POINTS}: a trajectory_step of at least "
            f"{config.end / (MAX_TIME_POINTS - 1):.3g} s",
        )
    if need > MAX_STORE_BYTES:
        raise where.error(
            "grid",
            f"{config.size} scenarios of {points} time points need a store of {_bytes(need)}; "
            f"at most {_bytes(MAX_STORE_BYTES)}: fewer scenarios or a longer trajectory_step",
        )


def _turbine_spec(value: object, where: _Where) -> str:
    if not isinstance(value, str) or not value:
        raise where.error("turbine", f"turbine: expected a bundled name or a file, got {value!r}")
    try:
        load_turbine(value)
    except TurbineSymError as err:  # a turbine file's own errors name that file
        raise where.error("turbine", f"turbine: {err}") from None
    return value


def _flatten(grid: dict[str, object], where: _Where) -> dict[str, object]:
    """The grid with a record's table of lists (TOML's ``wind.seed = [...]``) as dotted keys."""
    flat: dict[str, object] = {}
    for key, values in grid.items():
        if key in RECORD_FIELDS:
            if not isinstance(values, Mapping):
                raise where.error(
                    f"grid.{key}",
                    f"{key}: sweep its parameters by dotted keys ({key}.NAME = [...]), not "
                    "whole records",
                )
            flat.update({f"{key}.{name}": v for name, v in values.items()})
        else:
            flat[key] = values
    return flat


def _table(value: object, name: str, where: _Where) -> dict[str, object]:
    if not isinstance(value, Mapping):
        raise where.error(name, f"[{name}]: expected a table, got {type(value).__name__}")
    return dict(value)


def _valid(
    mapping: dict[str, object],
    where: _Where,
    key: str,
    field_name: str | None = None,
    combination: dict[str, object] | None = None,
) -> ESCSettings:
    """ESCSettings of ``mapping``, or an error naming ``key``'s line and what was refused."""
    try:
        settings = ESCSettings.from_mapping(expand(mapping))
        check_method(settings)
    except (ParameterError, ParameterTypeError, SettingsError) as err:
        if combination is not None:
            shown = ", ".join(f"{k} = {v!r}" for k, v in combination.items())
            raise where.error(key, f"the combination {shown}: {err}") from None
        if field_name is not None:
            raise where.error(key, f"{field_name} = {mapping[field_name]!r}: {err}") from None
        named = getattr(err, "field", None)
        raise where.error(f"{key}.{named}" if named in mapping else key, str(err)) from None
    return settings
