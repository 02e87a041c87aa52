"""What every study shares: the turbine, its model, K*, the output folder and the summary."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from turbine_sym import Optimum, Turbine, TurbineModel, build_model, find_optimum, nrel5mw
from turbine_sym.io import atomic_write

#: The paper's wind speed (m/s) and the operating points of its linear studies (K / K*).
WIND_SPEED = 8.0
GAIN_RATIOS = (0.96, 0.98, 1.0, 1.02, 1.04)


@dataclass
class Context:
    """Shared state of one pipeline run.

    Attributes
    ----------
    out : Path
        Output folder (figures, ``summary.json``, saved runs).
    turbine : Turbine
        The turbine studied (the embedded NREL 5-MW by default).
    summary : dict
        Collected results, written to ``summary.json`` after every study.
    """

    out: Path
    turbine: Turbine = field(default_factory=nrel5mw)
    summary: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        """Start from the folder's summary.json, so ``--only`` adds to earlier results."""
        previous = self.out / "summary.json"
        if not self.summary and previous.exists():
            try:
                self.summary = json.loads(previous.read_text())
            except (OSError, ValueError):
                self.summary = {}

    @cached_property
    def model(self) -> TurbineModel:
        return build_model(self.turbine)

    @cached_property
    def optimum(self) -> Optimum:
        return find_optimum(self.model, WIND_SPEED)

    @property
    def K_star(self) -> float:
        return self.optimum.K_star

    def save_figure(self, figure, name: str) -> Path:
        """Write ``figure`` as ``<out>/<name>.png`` atomically and close it."""
        path = atomic_write(
            self.out / f"{name}.png", lambda s: figure.savefig(s, format="png", dpi=130)
        )
        plt.close(figure)
        return path
