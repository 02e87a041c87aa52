"""Parameter sweeps: a grid of ESC settings run in parallel into a labelled, resumable store.

:func:`sweep` runs a configuration (:mod:`~turbine_sym.sweeps.config`) into a folder,
:func:`open_sweep` reads it back as an ``xarray.Dataset``; the command line is
``turbine-sym sweep CONFIG.toml --out DIR``.
"""

from .config import SweepConfig, read_sweep_config
from .runner import SweepSummary, sweep
from .store import open_sweep
from .variables import SWEEP_STATUSES

__all__ = [
    "SWEEP_STATUSES",
    "SweepConfig",
    "SweepSummary",
    "open_sweep",
    "read_sweep_config",
    "sweep",
]
