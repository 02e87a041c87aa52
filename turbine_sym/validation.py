"""Checks for values that enter the library from users: typed, with the field named."""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Iterable, Mapping
from numbers import Real

import numpy as np

from .errors import (
    ParameterError,
    ParameterTypeError,
    SettingsError,
    did_you_mean,
)

__all__ = [
    "bounded",
    "check_keys",
    "finite",
    "finite_array",
    "long_integer",
    "positive",
]


def finite(field: str, value: object) -> float:
    """Return ``value`` as a float after checking it is a finite real number.

    Parameters
    ----------
    field : str
        Name of the value, for the message.
    value : object
        The value to check.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ParameterTypeError
        If ``value`` is not a real number (booleans are rejected too).
    ParameterError
        If ``value`` is NaN or infinite, or an integer beyond the float range.
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterTypeError(field, "a real number", value)
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range, e.g. 10**400
        digits = int(value.bit_length() * math.log10(2)) + 1  # str() refuses > 4300 digits
        raise ParameterError(field, "a finite number", f"an integer of ~{digits} digits") from None
    if not math.isfinite(number):
        raise ParameterError(field, "a finite number", value)
    return number


def long_integer(text: str) -> tuple[int | None, str]:
    """Where and what the first integer of ``text`` is that Python will not read.

    JSON and TOML readers refuse integers of more than ``sys.get_int_max_str_digits()``
    digits with a ``ValueError`` that names neither a line nor the input.

    Parameters
    ----------
    text : str
        The text of the file that was refused.

    Returns
    -------
    tuple
        The 1-based line (None if no such integer is found) and a description for the
        message.
    """
    limit = sys.get_int_max_str_digits()
    match = re.search(rf"[0-9_]{{{limit + 1},}}", text)
    if match is None:
        return None, f"expected numbers of at most {limit} digits"
    line = text.count("\n", 0, match.start()) + 1
    digits = len(match.group().replace("_", ""))
    return line, f"expected numbers of at most {limit} digits, got one of {digits} digits"


def finite_array(field: str, value: object, *, complex_ok: bool = False) -> np.ndarray:
    """Return ``value`` as a float (or complex) array after checking it holds finite numbers.

    Parameters
    ----------
    field : str
        Name of the value, for the message.
    value : object
        Anything ``numpy.asarray`` takes.
    complex_ok : bool
        Accept complex numbers too (the array is then complex if any element is).

    Returns
    -------
    numpy.ndarray
        ``value`` as a float array of its shape (complex when ``complex_ok`` and it holds
        complex numbers).

    Raises
    ------
    ParameterTypeError
        If ``value`` is not real numbers (complex ones too when ``complex_ok``): booleans,
        strings and symbols (SymPy, CasADi) are rejected instead of becoming NaN.
    ParameterError
        If an element is NaN or infinite.
    """
    kinds = "iufc" if complex_ok else "iuf"
    what = "real or complex numbers" if complex_ok else "real numbers"
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        raise ParameterTypeError(field, what, value) from None
    if array.dtype.kind == "O" and not complex_ok:
        # Python objects: each must pass finite(), which names a symbol by its type and an
        # integer beyond the float range by its size.
        numbers = [finite(field, item) for item in array.ravel()]
        return np.array(numbers, dtype=float).reshape(array.shape)
    if array.dtype.kind not in kinds:
        raise ParameterTypeError(field, what, value)
    array = array.astype(complex if array.dtype.kind == "c" else float)
    if not np.all(np.isfinite(array)):
        raise ParameterError(field, "finite numbers", value)
    return array


def positive(field: str, value: object) -> float:
    """Return ``value`` as a float after checking it is finite and strictly positive.

    Parameters
    ----------
    field : str
        Name of the value, for the message.
    value : object
        The value to check.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ParameterTypeError
        If ``value`` is not a real number.
    ParameterError
        If ``value`` is not finite or not above zero.
    """
    number = finite(field, value)
    if number <= 0.0:
        raise ParameterError(field, "a finite number > 0", value)
    return number


def bounded(
    field: str, value: object, low: float, high: float, unit: str = "", *, closed: bool = False
) -> float:
    """Return ``value`` as a float after checking ``low < value <= high``.

    The bounds are physical plausibility limits (documented where they are used), so that
    a value in the wrong unit, or an absurd one, is rejected with the valid range named
    instead of overflowing later.

    Parameters
    ----------
    field : str
        Name of the value, for the message.
    value : object
        The value to check.
    low, high : float
        The valid range, in the value's unit.
    unit : str
        The unit, for the message.
    closed : bool
        Accept ``value == low`` too (``low <= value <= high``).

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ParameterTypeError
        If ``value`` is not a real number.
    ParameterError
        If ``value`` is not finite or outside the range (the message names the range).
    """
    number = finite(field, value)
    if not (low <= number if closed else low < number) or number > high:
        suffix = f" {unit}" if unit else ""
        opening = "[" if closed else "("
        raise ParameterError(field, f"a value in {opening}{low:g}, {high:g}]{suffix}", value)
    return number


def check_keys(
    what: str, mapping: Mapping[str, object], known: Iterable[str], required: Iterable[str] = ()
) -> None:
    """Reject unknown keys and list missing required ones of a settings mapping.

    Parameters
    ----------
    what : str
        Name of the settings (for the message), e.g. ``"ESC settings"``.
    mapping : Mapping
        The user's settings.
    known : iterable of str
        Every accepted key.
    required : iterable of str
        Keys that must be present.

    Raises
    ------
    SettingsError
        Naming every unknown key (with the closest valid one) and every missing key.
    """
    known = sorted(known)
    problems = []
    for key in mapping:
        if key not in known:
            close = did_you_mean(key, known, cutoff=0.5)
            hint = f" (did you mean {close!r}?)" if close else ""
            problems.append(f"unknown key {key!r}{hint}")
    missing = [key for key in required if key not in mapping]
    if missing:
        problems.append(f"missing key(s) {', '.join(map(repr, missing))}")
    if problems:
        raise SettingsError(f"{what}: {'; '.join(problems)}; expected keys from {', '.join(known)}")
