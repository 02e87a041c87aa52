"""Shared fixtures: the paper's turbine, its model and K*, built once per session."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

from turbine_sym import build_model, find_optimum, nrel5mw
from turbine_sym.turbine import embedded_nrel5mw_table

DATA = Path(__file__).parent / "data"
ROSCO_FILES = {
    "NREL5MW": Path(embedded_nrel5mw_table().source),
    "IEA15MW": DATA / "Cp_Ct_Cq.IEA15MW.txt",
    "BAR_10": DATA / "Cp_Ct_Cq.BAR_10.txt",
}


@pytest.fixture(scope="session")
def turbine():
    return nrel5mw()


@pytest.fixture(scope="session")
def model(turbine):
    return build_model(turbine)


@pytest.fixture(scope="session")
def optimum(model):
    return find_optimum(model, 8.0)


@pytest.fixture(scope="session")
def K_star(optimum):
    return optimum.K_star
