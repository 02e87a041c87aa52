"""The digest of the package's own source code, so that a stored result can name the code
that computed it (a sweep's store, the run cache)."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__all__ = ["code_digest"]

#: The package's folder: every ``.py`` file under it enters the digest.
PACKAGE_ROOT = Path(__file__).resolve().parent


@functools.cache
def code_digest() -> str:
    """The SHA-256 of the package's own Python source, computed once per process.

    Every ``.py`` file under the package's folder, in the order of their paths relative to
    it (POSIX form), each entering as its relative path and its bytes, each preceded by its
    length (so that no two different trees give the same input). Compiled files, data files and
    other packages do not enter it; editing any source file of the package changes it. The
    value is cached: a file edited while the process runs is not seen until the next one.

    Returns
    -------
    str
        Hex SHA-256 (64 characters).
    """
    digest = hashlib.sha256()
    names = sorted(path.relative_to(PACKAGE_ROOT).as_posix() for path in PACKAGE_ROOT.rglob("*.py"))
    for name in names:
        for part in (name.encode(), (PACKAGE_ROOT / name).read_bytes()):
            digest.update(len(part).to_bytes(8, "little"))
            digest.update(part)
    return digest.hexdigest()
