"""The argument parser of the command lines (``turbine-sym`` and ``python -m analysis``).

It takes options only as spelt (no prefix abbreviations: ``--T`` is not ``--Td``, it is an
unknown option) and each option once (a repeated option is an error naming both uses, not
a silent last-one-wins). An option of several values (``--gains 0.96 1 1.04``) takes them
all after one flag.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

__all__ = ["StrictParser"]

#: Namespace attribute holding, per option's destination, how it was first given.
_GIVEN = "_options_given"


def _given_as(option_string: str | None, values: object) -> str:
    """An option as given: its flag and its values (floats to ``%g``, records as JSON)."""
    items = values if isinstance(values, list) else [] if values is None else [values]
    shown = [
        f"{v:g}" if isinstance(v, float) else json.dumps(v) if isinstance(v, dict) else str(v)
        for v in items
    ]
    return " ".join([str(option_string), *shown])


class _Once(argparse.Action):
    """Mixin for an argparse action: the second use of its option is an error."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: Any,
        option_string: str | None = None,
    ) -> None:
        given = vars(namespace).setdefault(_GIVEN, {})
        this = _given_as(option_string, values)
        if self.dest in given:
            raise argparse.ArgumentError(
                None, f"{option_string} given twice ({given[self.dest]}, then {this}): give it once"
            )
        given[self.dest] = this
        super().__call__(parser, namespace, values, option_string)


class _StoreOnce(_Once, argparse._StoreAction):
    """``action="store"`` (the default), given once."""


class _StoreTrueOnce(_Once, argparse._StoreTrueAction):
    """``action="store_true"``, given once."""


class StrictParser(argparse.ArgumentParser):
    """An ``argparse.ArgumentParser`` without abbreviations and with each option given once.

    Its subparsers (``add_subparsers(parser_class=...)``) should be of the same class, so
    that the rules hold for every subcommand.

    Parameters
    ----------
    *args : object
        Positional arguments of ``argparse.ArgumentParser``.
    **kwargs : object
        Keyword arguments of ``argparse.ArgumentParser``; ``allow_abbrev`` is always False.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **{**kwargs, "allow_abbrev": False})
        for name in (None, "store"):
            self.register("action", name, _StoreOnce)
        self.register("action", "store_true", _StoreTrueOnce)

    def parse_known_args(
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        """Parse ``args`` as ``argparse.ArgumentParser.parse_known_args`` does.

        Parameters
        ----------
        args : sequence of str or None
            The arguments; None: ``sys.argv[1:]``.
        namespace : argparse.Namespace or None
            The namespace to fill; None: a new one.

        Returns
        -------
        tuple
            The namespace (without the record of which options were given) and the
            arguments not recognised.
        """
        parsed, extras = super().parse_known_args(args, namespace)
        vars(parsed).pop(_GIVEN, None)
        return parsed, extras
