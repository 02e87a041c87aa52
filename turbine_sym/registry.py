"""One registry mechanism for every kind of named record the package looks up by name.

Objectives, controllers, wind, degradation and sensor models, fast-path schemes and
integration methods are each a :class:`Registry`: a read-only mapping of names to records
(``name in REGISTRY``, ``REGISTRY[name]``, iteration in registration order) with one way in,
:meth:`Registry.register`, and one way out by name, :meth:`Registry.lookup`. Every registry
behaves the same: a record of the wrong type is refused, a name must be an identifier, a name
already taken is refused unless ``replace=True``, the kind's own checks run before the record
is added, and an unknown name is refused naming the choices and the nearest one (a name that
differs only in case first: ``PG`` suggests ``Pg``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Generic, TypeVar

from .errors import ParameterError, ParameterTypeError, UnknownNameError

__all__ = ["Registry"]

T = TypeVar("T")


class Registry(Mapping[str, T], Generic[T]):
    """Records of one kind, by name.

    Parameters
    ----------
    field : str
        What a name in it names, for messages (``"objective"``, ``"wind model"``, ...).
    kind : type
        The record type; a record's name is its ``name`` attribute.
    check : callable, optional
        ``check(record)``, the kind's own validation, run before a record is added; it
        raises a :class:`~turbine_sym.errors.ParameterError` (or a subclass) to refuse it.
    """

    def __init__(self, field: str, kind: type, check: Callable[[T], None] | None = None) -> None:
        self.field = field
        self.kind = kind
        self._check = check
        self._records: dict[str, T] = {}

    def register(self, record: T, *, replace: bool = False) -> T:
        """Add ``record`` under its name.

        Parameters
        ----------
        record : object
            A record of the registry's kind.
        replace : bool
            Replace a record already registered under that name.

        Returns
        -------
        object
            ``record``.

        Raises
        ------
        ParameterTypeError
            If ``record`` is not of the registry's kind.
        ParameterError
            If its name is not an identifier, is taken (and not ``replace``), or the kind's
            own check refuses it.
        """
        if not isinstance(record, self.kind):
            raise ParameterTypeError(self.field, f"a {self.kind.__name__} record", record)
        name = record.name
        if not isinstance(name, str) or not name.isidentifier():
            raise ParameterError(f"{self.field} name", "an identifier", name)
        if name in self._records and not replace:
            raise ParameterError(
                f"{self.field} name", "a name not yet registered (or replace=True)", name
            )
        if self._check is not None:
            self._check(record)
        self._records[name] = record
        return record

    def lookup(self, name: object) -> T:
        """The record registered as ``name``.

        Parameters
        ----------
        name : object
            The name to look up.

        Returns
        -------
        object
            The record.

        Raises
        ------
        ParameterTypeError
            If ``name`` is not a string.
        UnknownNameError
            If nothing is registered as ``name`` (naming the choices and the nearest one).
        """
        if not isinstance(name, str):
            raise ParameterTypeError(self.field, "a string", name)
        if name not in self._records:
            raise UnknownNameError(self.field, name, self._records)
        return self._records[name]

    def unregister(self, name: str) -> T:
        """Remove the record registered as ``name`` (a test's or a session's own record).

        Parameters
        ----------
        name : str
            A registered name.

        Returns
        -------
        object
            The record removed.

        Raises
        ------
        UnknownNameError
            If nothing is registered as ``name``.
        """
        record = self.lookup(name)
        del self._records[name]
        return record

    def pop(self, name: str, *default: T | None) -> T | None:
        """Remove and return the record registered as ``name``, as ``dict.pop`` does.

        Parameters
        ----------
        name : str
            A name.
        *default : object
            At most one value, returned when nothing is registered as ``name``.

        Returns
        -------
        object
            The record removed, or the default.

        Raises
        ------
        UnknownNameError
            If nothing is registered as ``name`` and no default is given.
        """
        if default and name not in self._records:
            return default[0]
        return self.unregister(name)

    def __delitem__(self, name: str) -> None:
        self.unregister(name)

    def __getitem__(self, name: str) -> T:
        return self._records[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._records)

    def __len__(self) -> int:
        return len(self._records)

    def __repr__(self) -> str:
        return f"Registry({self.field!r}: {', '.join(self._records)})"
