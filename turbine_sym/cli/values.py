"""Value parsers of the command line: ``--wind`` / ``--sensors`` records (JSON or
``MODEL,NAME=VALUE,...``), JSON objects, ``--degraded MODEL NAME=VALUE ...``, negative numbers in
exponent notation, and the ESC settings of the flags given (merged with ``--settings``)."""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Sequence

from ..control.settings import ESCSettings
from ..errors import TurbineSymError
from ..io import DuplicateKeyError, unique_keys

# Nothing public: the command line's entry point is :func:`turbine_sym.cli.main`.
__all__: list[str] = []


class _UsageError(TurbineSymError, ValueError):
    """A command-line argument is malformed."""


def _flag(field: str) -> str:
    return "--" + field.replace("_", "-")


def _degradation(tokens: Sequence[str]) -> tuple[str, dict[str, float]]:
    """``MODEL NAME=VALUE ...`` of ``--degraded`` as a model name and its values."""
    model, *pairs = tokens
    values: dict[str, float] = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        try:
            value = float(text)
        except ValueError:
            sep = ""
        if not sep or not name:
            raise _UsageError(f"--degraded {model}: expected NAME=VALUE, got {pair!r}")
        if name in values:
            raise _UsageError(f"--degraded {model}: {name} given twice")
        values[name] = value
    return model, values


def _settings(args: argparse.Namespace, fields: Sequence[str]) -> ESCSettings:
    """The settings file (if any) merged with the flags given, validated once."""
    flags = {field: getattr(args, field) for field in fields if hasattr(args, field)}
    path = getattr(args, "settings", None)
    if path is None:
        return ESCSettings.from_mapping(flags)
    return ESCSettings.from_mapping_of(path, ESCSettings.read_mapping(path), flags)


def _record_argument(text: str) -> dict:
    """A record setting (``--wind``, ``--sensors``): its JSON object, or the short form
    ``MODEL,NAME=VALUE,...`` (values read as JSON where they parse, else as strings), e.g.
    ``turbulent,intensity=0.1,seed=2``."""
    if text.lstrip().startswith("{"):
        return _json_object(text)
    model, *pairs = (part.strip() for part in text.split(","))
    record: dict[str, object] = {"model": model}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise argparse.ArgumentTypeError(f"expected NAME=VALUE after the model, got {pair!r}")
        if name.strip() in record:
            raise argparse.ArgumentTypeError(f"{name.strip()} given twice")
        try:
            record[name.strip()] = json.loads(value)
        except json.JSONDecodeError:
            record[name.strip()] = value.strip()
    return record


def _json_object(text: str) -> dict:
    """A JSON object given on the command line (``--degradation``)."""
    try:
        value = json.loads(text, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"expected a JSON object, {err.msg}") from None
    except DuplicateKeyError as err:
        raise argparse.ArgumentTypeError(f"expected each key once, {err}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


#: A negative number in exponent notation, which argparse takes for an option (-1e1, -4e4).
_NEGATIVE_EXPONENT = re.compile(r"-(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _negative_values_attached(argv: list[str]) -> list[str]:
    """``--flag -1e1`` as ``--flag=-1e1``, so that argparse reads the value as one."""
    out: list[str] = []
    for token in argv:
        previous = out[-1] if out else ""
        if (
            _NEGATIVE_EXPONENT.fullmatch(token)
            and previous.startswith("--")
            and "=" not in previous
        ):
            out[-1] = f"{previous}={token}"
        else:
            out.append(token)
    return out
