"""Recorded winds, used as given: the ``file`` model (a series ``t, V`` read from a CSV file)
and the ``series`` model (the same series given as values: arrays, lists, a pandas Series,
:meth:`~turbine_sym.plant.wind.records.Wind.from_series`).

The run's ``V`` is not applied to it (it remains the operating point of the linear and
averaged analyses), but the series' mean over the run must lie within
:data:`FILE_MEAN_TOLERANCE` of it. The file's SHA-256 is part of the wind's record, so an
edited file is a different run.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import InputFileError, ParameterError
from ...io import decode_text, described_line, read_regular_file
from .records import SPEED_RANGE, WindContext, WindModel, WindParameter

__all__ = ["FILE_MEAN_TOLERANCE", "WindFileError", "read_wind_file"]

#: Largest wind file read (bytes): 50 MB holds a year at 1 s.
MAX_WIND_FILE_BYTES = 50_000_000

#: Largest relative difference between a wind file's mean over the run and the run's V.
FILE_MEAN_TOLERANCE = 0.1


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
    return _used_as_given(t, speed, c, str(values["path"]), "wind.path")


def _check_series(values: dict[str, Any]) -> dict[str, Any]:
    """A series given as values: as long in t as in V, its times non-decreasing, each at most
    twice (twice is a jump)."""
    t, speed = np.array(values["t"]), np.array(values["V"])
    if t.size != speed.size:
        raise ParameterError("wind.V", f"as many speeds as times ({t.size})", speed.size)
    steps = np.diff(t)
    if (steps < 0).any():
        j = int(np.flatnonzero(steps < 0)[0]) + 1
        raise ParameterError(
            f"wind.t[{j}]", f"a time >= {t[j - 1]:g} s (non-decreasing)", float(t[j])
        )
    if t.size > 2 and ((steps[1:] == 0) & (steps[:-1] == 0)).any():
        j = int(np.flatnonzero((steps[1:] == 0) & (steps[:-1] == 0))[0]) + 2
        raise ParameterError(
            f"wind.t[{j}]", "a time given at most twice (twice is a jump)", float(t[j])
        )
    return values


def _from_series(values: Mapping[str, Any], c: WindContext):
    t, speed = np.array(values["t"]), np.array(values["V"])
    return _used_as_given(t, speed, c, "the series", "wind.t")


def _used_as_given(t: np.ndarray, speed: np.ndarray, c: WindContext, what: str, field: str):
    """A recorded series checked against the run: it covers ``[0, horizon]`` and its mean
    over the run is within :data:`FILE_MEAN_TOLERANCE` of V."""
    if t[0] > 0 or t[-1] < c.horizon:
        raise ParameterError(
            field,
            f"a series covering the run [0, {c.horizon:g}] s ({what})",
            f"{t[0]:g} to {t[-1]:g} s",
        )
    run_t, run_V = t[t <= c.horizon], speed[t <= c.horizon]
    if run_t[-1] < c.horizon:  # the horizon falls inside a segment, not on a point
        run_t, run_V = np.append(run_t, c.horizon), np.append(run_V, np.interp(c.horizon, t, speed))
    mean = float(np.trapezoid(run_V, run_t) / c.horizon)
    if abs(mean - c.V) > FILE_MEAN_TOLERANCE * c.V:
        raise ParameterError(
            "V",
            f"the mean wind speed of {what} over the run, {mean:.4g} m/s, within "
            f"{FILE_MEAN_TOLERANCE:.0%}: V is the operating point of K*, the ESC design and "
            "the published tuning, and a recorded series is used as given (set V to its mean)",
            c.V,
        )
    return t, speed


#: The models of this module (file, series), which the package registers.
MODELS = (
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
    ),
    WindModel(
        name="series",
        description="a recorded series t, V given as values (arrays, a pandas Series), as given",
        parameters=(
            WindParameter("t", "s", "series", None, "breakpoint times, non-decreasing", 0.0),
            WindParameter(
                "V",
                "m/s",
                "series",
                None,
                "wind speeds at the times",
                SPEED_RANGE[0],
                SPEED_RANGE[1],
            ),
        ),
        source="a measurement or another simulation, held in memory",
        series=_from_series,
        complete=_check_series,
    ),
)
