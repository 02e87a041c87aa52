"""Capture what native solvers (CVODES, Ipopt) print, and send it to the log instead."""

from __future__ import annotations

import logging
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["captured_solver_output"]


@contextmanager
def captured_solver_output(logger: logging.Logger) -> Iterator[None]:
    """Redirect the process's stdout and stderr file descriptors while the block runs.

    Native libraries write to the C-level descriptors, bypassing ``sys.stdout``; whatever they
    print is logged at WARNING level on ``logger`` instead of reaching the terminal.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            text = sink.read().decode("utf-8", errors="replace").strip()
            if text:
                logger.warning("solver output:\n%s", text)
