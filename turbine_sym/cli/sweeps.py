"""The ``sweep`` command: a grid of runs from a TOML file into a resumable store (the sweep
machinery, xarray and Zarr load when it runs)."""

from __future__ import annotations

import argparse

from ..io import check_writable
from .output import _print
from .values import _UsageError

# Nothing public: the command line's entry point is :func:`turbine_sym.cli.main`.
__all__: list[str] = []


def _sweep_command(args: argparse.Namespace) -> int:
    from ..sweeps import sweep

    check_writable(args.out / "sweep.json")
    if args.workers is not None and args.scheduler is not None:
        raise _UsageError("--workers and --scheduler exclude each other")
    try:
        summary = sweep(
            args.config,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=False if args.no_progress else None,
        )
    except ImportError as err:
        raise _UsageError(
            f"--scheduler needs dask.distributed ({err}); pip install 'turbine_sym[dask]'"
        ) from None
    _print(summary.as_dict(), args.json)
    return 0 if summary.failed == 0 else 1
