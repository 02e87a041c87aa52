"""Atomic file writing: a temporary file in the destination folder, then a rename.

An interrupted write leaves either the previous file or none, never a truncated file that
later reads as valid. A write killed outright (SIGKILL, power loss) can leave its temporary
file, ``.<name>.<pid>.<random>.tmp``; :func:`remove_stale_temporaries` removes those whose
writing process is gone.
"""

from __future__ import annotations

import json
import os
import re
import stat
import tempfile
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path
from typing import Any, BinaryIO

from .errors import InputFileError, OutputPathError

__all__ = [
    "DuplicateKeyError",
    "atomic_write",
    "atomic_write_json",
    "atomic_write_text",
    "beside",
    "check_writable",
    "decode_text",
    "described_line",
    "read_regular_file",
    "read_text_file",
    "read_toml_file",
    "remove_stale_temporaries",
    "toml_line",
    "unique_keys",
]

#: The temporary files of :func:`atomic_write`: ``.<name>.<pid>.<mkstemp's 8 characters>.tmp``.
_TEMPORARY = re.compile(r"\..+\.([0-9]+)\.[a-z0-9_]{8}\.tmp")


def _umask() -> int:
    """The process's file-creation mask (reading it means setting it, so set it back)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(handle)`` on a temporary file beside ``path``, then rename it to ``path``.

    Parameters
    ----------
    path : str or Path
        Destination; its folder is created if needed.
    write : callable
        Receives a binary file handle and writes the content.

    Returns
    -------
    Path
        The destination.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp"
    )
    try:
        with os.fdopen(handle, "wb") as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        # mkstemp creates the file 0600; give it the permissions of an ordinary new file.
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Destination; its folder is created if needed.
    text : str
        The content.

    Returns
    -------
    Path
        The destination.
    """
    return atomic_write(path, lambda stream: stream.write(text.encode("utf-8")))


def atomic_write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Destination; its folder is created if needed.
    data : object
        Anything ``json.dumps`` takes; NaN and infinities are refused (``ValueError``).

    Returns
    -------
    Path
        The destination.
    """
    return atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _kind(mode: int) -> str:
    """What a non-regular file is, for a message."""
    for test, kind in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe), which could block forever"),
        (stat.S_ISCHR, "a character device, which could be read without end"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return kind
    return "not a regular file"


def read_regular_file(path: str | Path, max_bytes: int, error: type[InputFileError]) -> bytes:
    """The bytes of ``path``, after checking it is a regular file of at most ``max_bytes``.

    A FIFO, a device (``/dev/zero``) or a directory would block or never end; they are
    refused before anything is read, and at most ``max_bytes + 1`` bytes are ever read.

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int
        Largest accepted size (bytes).
    error : type of InputFileError
        The error class to raise (:class:`~turbine_sym.errors.CpFileError`, ...).

    Returns
    -------
    bytes
        The file's content.

    Raises
    ------
    InputFileError
        Of class ``error``, naming the file and what was wrong.
    """
    path = Path(path)
    try:
        info = path.stat()
    except OSError as err:
        raise error(path, None, f"cannot read the file ({err.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise error(path, None, f"expected a regular file, got {_kind(info.st_mode)}")
    try:
        with path.open("rb") as stream:
            data = stream.read(max_bytes + 1)
    except OSError as err:
        raise error(path, None, f"cannot read the file ({err.strerror})") from None
    if len(data) > max_bytes:
        raise error(path, None, f"expected at most {max_bytes / 1e6:g} MB, the file is larger")
    return data


def check_writable(path: str | Path, error: type[Exception] = OutputPathError) -> None:
    """Raise ``error`` (one line) unless a file can be written at ``path``.

    Checked before any computation by doing what the write will do, without leaving
    anything behind: a temporary file is created and removed in the folder, or, when the
    folder is missing (the write creates it), in its nearest existing ancestor. So a
    read-only folder or file system, a parent that is a file, and a ``path`` that is a
    directory are refused up front (permission bits alone would let root through), and a
    run that then fails leaves no empty folder.

    Parameters
    ----------
    path : str or Path
        The file that will be written.
    error : type of Exception
        The error class to raise, called with the one-line message.

    Raises
    ------
    OutputPathError
        (or ``error``) If ``path`` is a directory, a parent is not a folder, or the folder
        cannot be created or written in.
    """
    path = Path(path)
    if path.is_dir():
        raise error(f"{path}: is a directory; expected a file path to write")
    parent = path.parent
    existing = parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise error(f"{path}: {existing} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as err:
        where = parent if existing == parent else f"{existing} (to create {parent})"
        raise error(f"{path}: cannot write in the folder {where} ({err.strerror})") from None


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Remove the temporary files :func:`atomic_write` left in ``folder`` when killed.

    Only files named as it names them, and only those whose writing process no longer
    exists: a concurrent writer's file is never touched.

    Parameters
    ----------
    folder : str or Path
        The folder to clean.

    Returns
    -------
    list of Path
        The files removed.
    """
    removed = []
    for candidate in Path(folder).glob(".*.tmp"):
        match = _TEMPORARY.fullmatch(candidate.name)
        if match is None or not candidate.is_file() or _alive(int(match.group(1))):
            continue
        with suppress(FileNotFoundError):
            candidate.unlink()
            removed.append(candidate)
    return removed


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists, or might (another user's, or a number no process
    can have): only a file of a process known to be gone is removed."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):  # another user's process; an absurd number
        return True
    return True


def toml_line(text: str, key: str) -> int | None:
    """The line where ``key`` is defined in TOML ``text``, for messages that name the line.

    Parameters
    ----------
    text : str
        The TOML text.
    key : str
        ``"table"`` or ``"table.item"`` (a top-level key is found by its assignment).

    Returns
    -------
    int or None
        The 1-based line (of the table's header when its item is not found), or None.
    """
    head, _, item = key.partition(".")
    lines = text.splitlines()
    header = re.compile(rf"^\s*\[\s*{re.escape(head)}\s*\]")
    assign = re.compile(rf"^\s*{re.escape(head)}\s*=")
    for number, line in enumerate(lines, start=1):
        if assign.match(line):
            return number
        if header.match(line):
            if not item:
                return number
            inner = re.compile(rf"^\s*{re.escape(item)}\s*=")
            for offset, rest in enumerate(lines[number:], start=number + 1):
                if rest.lstrip().startswith("["):
                    break
                if inner.match(rest):
                    return offset
            return number
    return None


class DuplicateKeyError(ValueError):
    """A JSON object names a key twice (the ``json`` module would keep the last silently).

    Parameters
    ----------
    key : str
        The repeated key.
    """

    def __init__(self, key: str) -> None:
        super().__init__(f"the key {key!r} is given twice")
        self.key = key

    def line(self, text: str) -> int | None:
        """The line of the key's second occurrence in ``text`` (1-based), if found.

        Parameters
        ----------
        text : str
            The JSON text that was parsed.

        Returns
        -------
        int or None
            The line number.
        """
        quoted = json.dumps(self.key)
        first = text.find(quoted)
        second = text.find(quoted, first + 1) if first >= 0 else -1
        return None if second < 0 else text.count("\n", 0, second) + 1


def unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """``object_pairs_hook`` for ``json.loads`` that refuses a repeated key.

    Parameters
    ----------
    pairs : list of (str, object)
        An object's members in the order read.

    Returns
    -------
    dict
        The object.

    Raises
    ------
    DuplicateKeyError
        If a key appears twice.
    """
    result: dict[str, Any] = {}
    for key, value in pairs:
        if key in result:
            raise DuplicateKeyError(key)
        result[key] = value
    return result


def described_line(line: str) -> str:
    """A line of an input file, for a message, when the file is not known to be what it
    should be: by its length, never its content (the path may name any file, a key or a
    password file; a message must not show it).

    Parameters
    ----------
    line : str
        The line, as read.

    Returns
    -------
    str
        ``"a line of N characters"``.
    """
    return f"a line of {len(line)} characters"


def beside(source: str | Path, name: str) -> Path:
    """A path named inside the file ``source``, resolved against that file's folder.

    Every input file that names another file (a turbine file its Cp table, a settings or
    sweep file a turbine or a wind file) means it relative to itself, not to the folder the
    program runs in.

    Parameters
    ----------
    source : str or Path
        The file the name was read from.
    name : str
        The path as written there; an absolute one is kept as it is.

    Returns
    -------
    Path
        The absolute path (so that a run's key, which holds it, does not depend on the
        current folder).
    """
    return Path(source).absolute().parent / name


def read_text_file(path: str | Path, max_bytes: int, error: type[InputFileError]) -> str:
    """The UTF-8 text of ``path`` (a regular file of at most ``max_bytes``).

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int
        Largest accepted size (bytes).
    error : type of InputFileError
        The error class to raise.

    Returns
    -------
    str
        The decoded text (a leading byte-order mark, as spreadsheet programs write, removed).

    Raises
    ------
    InputFileError
        Of class ``error``: the checks of :func:`read_regular_file`, or bytes that are not
        UTF-8 (with the line of the first one).
    """
    return decode_text(path, read_regular_file(path, max_bytes, error), error)


def decode_text(path: str | Path, data: bytes, error: type[InputFileError]) -> str:
    """The UTF-8 text of the bytes ``data`` read from ``path``.

    Parameters
    ----------
    path : str or Path
        The file the bytes came from (for the message).
    data : bytes
        Its content.
    error : type of InputFileError
        The error class to raise.

    Returns
    -------
    str
        The decoded text (a leading byte-order mark, as spreadsheet programs write, removed).

    Raises
    ------
    InputFileError
        Of class ``error``, for bytes that are not UTF-8 (with the line of the first one).
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise error(
            Path(path), line, f"expected UTF-8 text, got the byte 0x{data[err.start]:02x}"
        ) from None


def read_toml_file(
    path: str | Path, max_bytes: int, error: type[InputFileError]
) -> tuple[str, dict]:
    """The text and the parsed content of the TOML file ``path``.

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int
        Largest accepted size (bytes).
    error : type of InputFileError
        The error class to raise.

    Returns
    -------
    text : str
        The file's text (for messages that name a line, :func:`toml_line`).
    content : dict
        The parsed TOML.

    Raises
    ------
    InputFileError
        Of class ``error``: the checks of :func:`read_text_file`, TOML syntax errors (with
        the line), nesting too deep, and integers beyond Python's digit limit (with the line).
    """
    import tomllib

    from .validation import long_integer

    text = read_text_file(path, max_bytes, error)
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        match = re.search(r"at line (\d+)", str(err))
        line = int(match.group(1)) if match else None
        raise error(Path(path), line, f"expected TOML: {err}") from None
    except RecursionError:
        raise error(Path(path), None, "expected TOML: nested too deeply") from None
    except ValueError:  # an integer beyond Python's digit limit for conversions
        raise error(Path(path), *long_integer(text)) from None
