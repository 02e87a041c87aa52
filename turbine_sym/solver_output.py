"""Capture what native solvers (CVODES, Ipopt) print, and send it to the log instead."""

from __future__ import annotations

import logging
import os
import signal
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

from .interrupts import SIGNALS
from .native import NATIVE_LOCK

__all__ = ["MAX_LOGGED_LINES", "captured_solver_output"]

#: Lines of solver output logged per captured block; the rest are only counted (a failing
#: CVODES run can repeat one warning hundreds of thousands of times).
MAX_LOGGED_LINES = 40


@contextmanager
def captured_solver_output(logger: logging.Logger) -> Iterator[None]:
    """Redirect the process's stdout and stderr file descriptors while the block runs.

    Native libraries write to the C-level descriptors, bypassing ``sys.stdout``; whatever they
    print is logged at WARNING level on ``logger`` instead of reaching the terminal: the first
    :data:`MAX_LOGGED_LINES` lines and the number of the others. The descriptors are restored
    with SIGINT and SIGTERM held back, so an interrupt never leaves them redirected; after an
    interrupt nothing is logged.

    The descriptors are the process's: the block holds :data:`~turbine_sym.native.NATIVE_LOCK`,
    so no other thread's native call or capture runs meanwhile (what another thread prints
    through them while the block runs is captured with the solver's output).

    Parameters
    ----------
    logger : logging.Logger
        Where the captured output is logged.

    Yields
    ------
    None
        Control to the block, with descriptors 1 and 2 sent to a temporary file.
    """
    with NATIVE_LOCK, tempfile.TemporaryFile(mode="w+b") as sink:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
        interrupted = False
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield
        except KeyboardInterrupt:
            interrupted = True  # what the solver said about the interrupt is noise
            raise
        finally:
            held = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
            try:
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                for fd in saved:
                    os.close(fd)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, held)
            if not interrupted:
                _log_captured(logger, sink)


def _log_captured(logger: logging.Logger, sink) -> None:
    sink.seek(0)
    head, more = [], 0
    for raw in sink:
        line = raw.decode("utf-8", errors="replace").rstrip()
        if not line:
            continue
        if len(head) < MAX_LOGGED_LINES:
            head.append(line)
        else:
            more += 1
    if more:
        head.append(f"... and {more} more lines")
    if head:
        logger.warning("solver output:\n%s", "\n".join(head))
