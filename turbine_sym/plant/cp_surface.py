r"""ROSCO rotor performance tables and the CasADi spline Cp surface over them.

A ROSCO ``Cp_Ct_Cq.*.txt`` file holds the power, thrust and torque coefficients of a rotor
over a grid of blade pitch angles (columns, deg) and tip-speed ratios (rows). This module
reads such files strictly (every problem is a :class:`~turbine_sym.errors.CpFileError` naming
the path and line), writes them back exactly, and builds a cubic B-spline surface
``Cp(lambda, beta)`` as a CasADi ``interpolant`` usable in symbolic expressions.

Strict means: lines end at ``\n`` only (a vertical tab or U+2028 in a comment never shifts
the line numbers), values are separated by spaces or tabs and written with ASCII digits
(Python's ``float`` would also take ``0.009_813`` or Arabic-Indic digits), and a section
starts at a comment line that *is* its title (``# Power coefficient``, ``# Pitch angle vector,
36 entries ...``), not at one that merely mentions it. Only regular files of at most
:data:`MAX_FILE_BYTES` are read, and a table may hold at most :data:`MAX_GRID_POINTS` grid
points (the spline's construction time grows as about (points)^1.6).
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import CpFileError, ParameterError
from ..io import atomic_write_text, decode_text, described_line, read_regular_file

__all__ = [
    "BETZ_LIMIT",
    "MAX_FILE_BYTES",
    "MAX_GRID_POINTS",
    "CpSurface",
    "CpTable",
    "read_rosco_cp",
    "write_rosco_cp",
]

logger = logging.getLogger(__name__)

#: Betz limit 16/27: no rotor can extract a larger fraction of the wind's power.
BETZ_LIMIT = 16.0 / 27.0

#: Largest table (TSR values x pitch angles). Building the spline takes about 1 s at this
#: size on one core (measured: 0.7-0.9 s for 250 x 250, 2500 x 25 and 25 x 2500; 8 s for
#: 500 x 500); the bundled tables have 26 x 36.
MAX_GRID_POINTS = 62_500

#: Largest Cp file read (bytes): a table of MAX_GRID_POINTS values in three sections, at
#: up to ~80 characters per value.
MAX_FILE_BYTES = 16_000_000

#: Spline degree along each axis: cubic, or lower on an axis with fewer than 4 values.
SPLINE_DEGREE = 3

_AXIS_SECTIONS = {"pitch": "pitch angle vector", "tsr": "tsr vector", "wind": "wind speed vector"}
_TABLE_SECTIONS = {
    "cp": "power coefficient",
    "ct": "thrust coefficient",
    "cq": "torque coefficient",
}
_ENTRIES = re.compile(r"(\d+)\s+entries", re.IGNORECASE)  # \d: any digits, checked ASCII
_HEADER = re.compile(
    r"#\s*("
    + "|".join(map(re.escape, {**_AXIS_SECTIONS, **_TABLE_SECTIONS}.values()))
    + r")\s*(?:$|[,(-])",
    re.IGNORECASE,
)
#: A decimal number in ASCII: digits, an optional fraction and exponent (no ``_``).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_SEPARATORS = re.compile(r"[ \t]+")


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class CpTable:
    """Rotor performance coefficients on a (tip-speed ratio, pitch) grid.

    The arrays are stored as read-only float copies.

    Parameters
    ----------
    pitch_deg : numpy.ndarray, shape (m,)
        Blade pitch angles, strictly increasing (deg).
    tsr : numpy.ndarray, shape (n,)
        Tip-speed ratios, strictly increasing (-).
    cp, ct, cq : numpy.ndarray, shape (n, m)
        Power, thrust and torque coefficients (-); row ``i`` belongs to ``tsr[i]``,
        column ``j`` to ``pitch_deg[j]``.
    source : str
        Where the table came from (a path, or a description).
    wind_speed : numpy.ndarray, shape (k,)
        The wind speed vector of the file (m/s), informational only.

    Raises
    ------
    CpFileError
        If a coefficient table's shape is not ``(n, m)``.
    """

    pitch_deg: np.ndarray
    tsr: np.ndarray
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray
    source: str = "<memory>"
    wind_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        for name in ("pitch_deg", "tsr", "cp", "ct", "cq", "wind_speed"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        shape = (self.tsr.size, self.pitch_deg.size)
        for name in ("cp", "ct", "cq"):
            if getattr(self, name).shape != shape:
                raise CpFileError(
                    self.source,
                    None,
                    f"table {name}: expected shape {shape} (TSR x pitch), "
                    f"got {getattr(self, name).shape}",
                )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CpTable):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, n), getattr(other, n))
            for n in ("pitch_deg", "tsr", "cp", "ct", "cq", "wind_speed")
        )

    __hash__ = None  # type: ignore[assignment]


def _located(text: str) -> list[tuple[int, str]]:
    r"""Split ``text`` at ``\n`` into (1-based line number, line without spaces, tabs and
    ``\r`` at its ends) pairs. ``str.splitlines`` would also split at ``\x0b``, ``\x0c``,
    ``\x1c``-``\x1e``, ``\x85``, U+2028 and U+2029 and shift every later line number."""
    return [(number, line.strip(" \t\r")) for number, line in enumerate(text.split("\n"), 1)]


def _parse_numbers(path: Path, number: int, line: str, what: str) -> np.ndarray:
    values = []
    for column, token in enumerate(_SEPARATORS.split(line), start=1):
        if not _NUMBER.fullmatch(token):
            finite = token.lower().lstrip("+-") not in ("nan", "inf", "infinity")
            expected = (
                "a number (ASCII digits, e.g. 0.0098 or 9.8e-3)" if finite else "a finite number"
            )
            raise CpFileError(
                path, number, f"{what}, value {column}: expected {expected}, got {token!r}"
            )
        value = float(token)
        if not math.isfinite(value):
            raise CpFileError(
                path, number, f"{what}, value {column}: expected a finite number, got {token!r}"
            )
        values.append(value)
    return np.array(values)


def _section_of(header: str) -> str | None:
    """The section a comment line is the header of, or None for a mere comment."""
    match = _HEADER.match(header)
    if match is None:
        return None
    title = match.group(1).lower()
    return next(key for key, t in {**_AXIS_SECTIONS, **_TABLE_SECTIONS}.items() if t == title)


def _check_grid_size(source: str | Path, line: int | None, n_tsr: int, n_pitch: int) -> None:
    """Raise :class:`CpFileError` unless the table has at most :data:`MAX_GRID_POINTS` points."""
    if n_tsr * n_pitch > MAX_GRID_POINTS:
        raise CpFileError(
            source,
            line,
            f"expected at most {MAX_GRID_POINTS:,} grid points (TSR values x pitch angles, "
            f"e.g. 250 x 250; building the spline takes ~1 s there and grows as about "
            f"(points)^1.6), got {n_tsr} x {n_pitch} = {n_tsr * n_pitch:,}",
        )


def _decode(path: Path, data: bytes) -> str:
    if not data.strip():
        raise CpFileError(path, None, "expected a ROSCO Cp_Ct_Cq table, got an empty file")
    if b"\x00" in data:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise CpFileError(path, line, "expected a text file, got binary data (a NUL byte)")
    return decode_text(path, data, CpFileError)


def _check_axis(path: Path, number: int, name: str, axis: np.ndarray, count: int | None) -> None:
    if count is not None and axis.size != count:
        raise CpFileError(
            path, number, f"{name}: the header announces {count} entries, got {axis.size} values"
        )
    if axis.size < 2:
        raise CpFileError(path, number, f"{name}: expected at least 2 values, got {axis.size}")
    steps = np.diff(axis)
    if np.any(steps <= 0):
        bad = int(np.argmax(steps <= 0))
        raise CpFileError(
            path,
            number,
            f"{name}: expected strictly increasing values, got {axis[bad]:g} then "
            f"{axis[bad + 1]:g} (values {bad + 1} and {bad + 2})",
        )


def read_rosco_cp(path: str | Path) -> CpTable:
    """Read a ROSCO ``Cp_Ct_Cq`` rotor performance file.

    Parameters
    ----------
    path : str or Path
        The text file. Windows line endings and trailing spaces are accepted.

    Returns
    -------
    CpTable
        The pitch (deg) and tip-speed-ratio axes and the Cp, Ct and Cq tables.

    Raises
    ------
    CpFileError
        For any malformed content, naming the file, the line and what was expected:
        empty or binary files, non-UTF-8 bytes, missing or repeated sections, non-numeric,
        NaN or infinite values, axes that are not strictly increasing, counts that disagree
        with the header or the axes, power coefficients above the Betz limit, files that
        are not regular (a FIFO, a device) or larger than :data:`MAX_FILE_BYTES`, and tables
        of more than :data:`MAX_GRID_POINTS` points.
    """
    path = Path(path)
    lines = _located(_decode(path, read_regular_file(path, MAX_FILE_BYTES, CpFileError)))

    axes: dict[str, tuple[int, np.ndarray, int | None]] = {}
    tables: dict[str, list[tuple[int, np.ndarray]]] = {}
    header_line: dict[str, int] = {}
    current: str | None = None
    pending_count: int | None = None
    for number, line in lines:
        if not line:
            continue
        if line.startswith("#"):
            section = _section_of(line)
            if section is None:
                continue  # a comment
            if section in header_line:
                raise CpFileError(
                    path,
                    number,
                    f"section {section!r} appears twice (first on line {header_line[section]})",
                )
            header_line[section] = number
            current = section
            match = _ENTRIES.search(line)
            if match and not match.group(1).isascii():
                raise CpFileError(
                    path, number, f"entry count: expected ASCII digits, got {match.group(1)!r}"
                )
            pending_count = int(match.group(1)) if match else None
            if section in _TABLE_SECTIONS:
                tables[section] = []
            continue
        if current is None:  # not a Cp table (yet): say what arrived, never quote it
            raise CpFileError(
                path,
                number,
                "expected a '# ...' section header first (a ROSCO Cp_Ct_Cq table opens with "
                f"'# Pitch angle vector, N entries ...'), got {described_line(line)} that is "
                "not one",
            )
        if current in _AXIS_SECTIONS:
            if current in axes:
                raise CpFileError(
                    path, number, f"{_AXIS_SECTIONS[current]}: expected one line of values"
                )
            values = _parse_numbers(path, number, line, _AXIS_SECTIONS[current])
            axes[current] = (number, values, pending_count)
            if "pitch" in axes and "tsr" in axes:  # refuse a huge table before parsing it
                _check_grid_size(path, number, axes["tsr"][1].size, axes["pitch"][1].size)
        else:
            values = _parse_numbers(path, number, line, _TABLE_SECTIONS[current])
            tables[current].append((number, values))

    for key, title in (("pitch", "pitch angle vector"), ("tsr", "TSR vector")):
        if key not in axes:
            where = header_line.get(key)
            reason = "has no values" if where else "is missing"
            raise CpFileError(path, where, f"section '{title}' {reason}")
        _check_axis(path, axes[key][0], title, axes[key][1], axes[key][2])
    pitch, tsr = axes["pitch"][1], axes["tsr"][1]

    arrays = {}
    for key, title in _TABLE_SECTIONS.items():
        if key not in tables:
            raise CpFileError(path, None, f"section '{title}' is missing")
        rows = tables[key]
        if len(rows) != tsr.size:
            line = rows[-1][0] if rows else header_line[key]
            raise CpFileError(
                path,
                line,
                f"{title}: expected {tsr.size} rows (one per TSR value), got {len(rows)}",
            )
        for number, row in rows:
            if row.size != pitch.size:
                raise CpFileError(
                    path,
                    number,
                    f"{title}: expected {pitch.size} columns (one per pitch angle), got {row.size}",
                )
        arrays[key] = np.vstack([row for _, row in rows])

    over = np.argwhere(arrays["cp"] > BETZ_LIMIT)
    if over.size:
        i, j = (int(k) for k in over[0])
        raise CpFileError(
            path,
            tables["cp"][i][0],
            f"power coefficient, value {j + 1}: expected at most the Betz limit 16/27 = "
            f"{BETZ_LIMIT:.4f}, got {arrays['cp'][i, j]:g} "
            f"(TSR {tsr[i]:g}, pitch {pitch[j]:g} deg)",
        )
    wind = axes["wind"][1] if "wind" in axes else np.zeros(0)
    return CpTable(pitch, tsr, arrays["cp"], arrays["ct"], arrays["cq"], str(path), wind)


def _row(values: np.ndarray) -> str:
    return "   ".join(repr(float(v)) for v in values)


def write_rosco_cp(table: CpTable, path: str | Path, title: str = "turbine_sym") -> None:
    """Write ``table`` as a ROSCO ``Cp_Ct_Cq`` file that :func:`read_rosco_cp` reads back exactly.

    Parameters
    ----------
    table : CpTable
        The coefficients to write.
    path : str or Path
        Destination file; written atomically (temporary file, then rename).
    title : str
        Name put in the first comment line.
    """
    parts = [
        f"# ----- Rotor performance tables for the {title} wind turbine -----",
        "# ------------ Written by turbine_sym ------------",
        "",
        f"# Pitch angle vector, {table.pitch_deg.size} entries - x axis (matrix columns) (deg)",
        _row(table.pitch_deg),
        f"# TSR vector, {table.tsr.size} entries - y axis (matrix rows) (-)",
        _row(table.tsr),
        "# Wind speed vector - z axis (m/s)",
        *([_row(table.wind_speed)] if table.wind_speed.size else []),
        "",
    ]
    for key, title_ in (("cp", "Power"), ("ct", "Thrust"), ("cq", "Torque")):
        parts += [f"# {title_} coefficient", ""]
        parts += [_row(row) for row in getattr(table, key)]
        parts.append("")
    atomic_write_text(Path(path), "\n".join(parts) + "\n")


class CpSurface:
    """B-spline surface ``Cp(lambda, beta)`` over a :class:`CpTable`, in CasADi.

    The spline interpolates the table at every grid point. It is cubic along each axis with
    at least 4 values; an axis of 2 or 3 values gets degree 1 or 2 (a cubic needs 4), which
    is logged as a warning and named in ``description``. ``beta`` is in radians here (SI
    inside the library); the table's pitch axis in degrees is converted once.

    Parameters
    ----------
    table : CpTable
        The rotor performance table: at least 2 values per axis, at most
        :data:`MAX_GRID_POINTS` points; kept as ``table``.

    Attributes
    ----------
    function : casadi.Function
        ``cp([lambda; beta]) -> Cp``; accepts numbers, ``SX`` or ``MX``.
    dcp_dtsr : casadi.Function
        ``(lambda, beta) -> dCp/dlambda``, the exact derivative of the spline.
    tsr_range : tuple of float
        The smallest and largest tip-speed ratio of the table (-): outside it the spline
        would extrapolate, which the library never does silently.
    pitch_range : tuple of float
        The smallest and largest pitch angle (rad).
    degree : tuple of int
        The spline's degree along lambda and along beta.
    description : str
        What the surface is (part of a turbine's fingerprint).

    Raises
    ------
    CpFileError
        Naming the table's source, for an axis of fewer than 2 values or too many points.
    """

    def __init__(self, table: CpTable) -> None:
        self.table = table
        sizes = {"TSR": table.tsr.size, "pitch": table.pitch_deg.size}
        for axis, size in sizes.items():
            if size < 2:
                raise CpFileError(
                    table.source, None, f"{axis} axis: expected at least 2 values, got {size}"
                )
        _check_grid_size(table.source, None, *sizes.values())
        self.degree = tuple(min(SPLINE_DEGREE, size - 1) for size in sizes.values())
        cubic = self.degree == (SPLINE_DEGREE, SPLINE_DEGREE)
        kind = (
            "cubic B-spline"
            if cubic
            else f"B-spline of degree {self.degree[0]} in lambda and {self.degree[1]} in beta"
        )
        self.description = f"{kind} (CasADi interpolant) through the table"
        if not cubic:
            short = ", ".join(f"{a} {n}" for a, n in sizes.items() if n <= SPLINE_DEGREE)
            logger.warning(
                "%s: an axis has fewer than %d values (%s): the Cp surface is a %s, not cubic",
                table.source,
                SPLINE_DEGREE + 1,
                short,
                kind,
            )
        pitch = np.deg2rad(table.pitch_deg)
        # casadi.interpolant wants the values flattened column-major: the first grid
        # (lambda) varies fastest, which is numpy's Fortran order of the (tsr, pitch) array.
        self._use(
            ca.interpolant(
                "cp",
                "bspline",
                [table.tsr.tolist(), pitch.tolist()],
                table.cp.ravel(order="F"),
                {"degree": list(self.degree)},
            )
        )

    def _use(self, function: ca.Function) -> None:
        """Make ``function`` (``cp([lambda; beta])``) the surface: it, its exact derivative in
        lambda and the table's ranges (a surface derived from another one calls this too)."""
        self.function = function
        tsr, beta = ca.SX.sym("lambda"), ca.SX.sym("beta")
        self.dcp_dtsr = ca.Function(
            "dcp_dtsr",
            [tsr, beta],
            [ca.jacobian(function(ca.vertcat(tsr, beta)), tsr)],
            ["lambda", "beta"],
            ["dCp_dlambda"],
        )
        pitch = np.deg2rad(self.table.pitch_deg)
        self.tsr_range = (float(self.table.tsr[0]), float(self.table.tsr[-1]))
        self.pitch_range = (float(pitch[0]), float(pitch[-1]))

    def __reduce__(self):
        """Pickled as its table: the spline is rebuilt from it."""
        return (CpSurface, (self.table,))

    def cp(self, tsr: ca.SX | ca.MX | float, pitch: ca.SX | ca.MX | float):
        """The power coefficient of the spline.

        Parameters
        ----------
        tsr : float or casadi.SX or casadi.MX
            Tip-speed ratio (-).
        pitch : float or casadi.SX or casadi.MX
            Pitch (rad).

        Returns
        -------
        casadi.DM or casadi.SX or casadi.MX
            Cp (-), of the arguments' kind (a ``DM`` for numbers).
        """
        return self.function(ca.vertcat(tsr, pitch))

    def ctau(self, tsr: ca.SX | ca.MX | float, pitch: ca.SX | ca.MX | float):
        """The torque coefficient ``Cp / lambda``.

        Parameters
        ----------
        tsr : float or casadi.SX or casadi.MX
            Tip-speed ratio (-).
        pitch : float or casadi.SX or casadi.MX
            Pitch (rad).

        Returns
        -------
        casadi.DM or casadi.SX or casadi.MX
            ``Cp / lambda`` (-), of the arguments' kind.
        """
        return self.cp(tsr, pitch) / tsr

    def checked_pitch(self, field: str, pitch: float, given: object) -> float:
        """``pitch`` (rad) if it lies inside the table's pitch range.

        Parameters
        ----------
        field : str
            The setting the angle came from (named in the error).
        pitch : float
            The angle (rad).
        given : object
            The value as the user gave it (shown in the error).

        Returns
        -------
        float
            ``pitch``.

        Raises
        ------
        ParameterError
            If the angle lies outside the table.
        """
        low, high = self.pitch_range
        if not low <= pitch <= high:
            raise ParameterError(
                field,
                f"an angle inside the Cp table's range [{math.degrees(low):g}, "
                f"{math.degrees(high):g}] deg",
                given,
            )
        return pitch

    def contains_tsr(self, tsr: float | np.ndarray) -> bool | np.ndarray:
        """Whether tip-speed ratios lie inside the table's range (inclusive).

        Parameters
        ----------
        tsr : float or numpy.ndarray
            Tip-speed ratio(s) (-).

        Returns
        -------
        bool or numpy.ndarray
            True where ``tsr`` lies in ``tsr_range`` (a NumPy boolean, of ``tsr``'s shape).
        """
        return (np.asarray(tsr) >= self.tsr_range[0]) & (np.asarray(tsr) <= self.tsr_range[1])
