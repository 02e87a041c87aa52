"""What the commands print: one JSON object, or aligned ``key value [unit]`` lines;
matrices and complex numbers to a few digits; warnings on stderr."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator, Mapping, Sequence

import numpy as np

from ..interrupts import raise_if_interrupted

# Nothing public: the command line's entry point is :func:`turbine_sym.cli.main`.
__all__: list[str] = []


def _print(data: dict, as_json: bool, units: Mapping[str, str] | None = None) -> None:
    """Print ``data`` as one JSON object, or as aligned ``key value [unit]`` lines (never
    after an interrupt: a solver may have swallowed it and returned a wrong number)."""
    raise_if_interrupted()
    if as_json:
        print(json.dumps(data, allow_nan=False))
        return
    units = units or {}
    lines = dict(_text_lines(data))
    width = max(map(len, lines)) + 2
    for key, shown in lines.items():
        unit = f"  {units[key]}" if key in units else ""
        print(f"{key:{width}s}{shown}{unit}".rstrip())


def _text_lines(data: Mapping, prefix: str = "") -> Iterator[tuple[str, str]]:
    """``(key, shown value)`` per leaf of ``data``: nested mappings as ``key.name``, lists
    joined with semicolons, floats to six digits, None as ``-``."""
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            yield from _text_lines(value, f"{name}.")
        elif isinstance(value, (list, tuple)):
            yield name, "; ".join(_shown(v) for v in value) or "-"
        else:
            yield name, _shown(value)


def _shown(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None or value == {} or value == "":
        return "-"
    return str(value)


def _warn(flags: Sequence[str]) -> None:
    for flag in flags:
        print(f"warning: {flag}", file=sys.stderr)


def _matrix(values: Sequence) -> str:
    """A matrix or vector to six digits, rows separated by ``;``: ``[a, b; c, d]``."""
    rows = np.atleast_2d(np.asarray(values, dtype=float))
    if rows.shape[1] == 1:
        rows = rows.T
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in rows) + "]"


def _complex(real: float, imag: float) -> str:
    return f"{real:.4g}" if imag == 0 else f"{real:.4g}{imag:+.4g}j"
