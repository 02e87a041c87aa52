"""One lock for CasADi's native code: runs on one model are serialised.

A model's CasADi functions, the functions built from it on demand (``model.cache``), the
integrators' memory and the capture of what native solvers print
(:func:`~turbine_sym.solver_output.captured_solver_output`, which redirects the process's
file descriptors 1 and 2) are shared by every thread of the process, and CasADi does not make
their concurrent use safe: four threads running one model crashed the process or returned
wrong values. So every public entry point that evaluates, builds or caches CasADi functions of
a model holds :data:`NATIVE_LOCK` while it works (:func:`serialised`): threads may call them,
and each call gives the answer it gives alone, but they run one at a time. For parallel runs
use processes (the sweep runner does).
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import ParamSpec, TypeVar

__all__ = ["NATIVE_LOCK", "serialised"]

#: The process-wide lock of CasADi's native code (re-entrant: entry points call each other).
NATIVE_LOCK = threading.RLock()

_P = ParamSpec("_P")
_R = TypeVar("_R")


def serialised(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """``function``, holding :data:`NATIVE_LOCK` while it runs.

    Parameters
    ----------
    function : callable
        An entry point that calls into CasADi.

    Returns
    -------
    callable
        The same function (name, signature and docstring kept), serialised.
    """

    @functools.wraps(function)
    def locked(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with NATIVE_LOCK:
            return function(*args, **kwargs)

    return locked
