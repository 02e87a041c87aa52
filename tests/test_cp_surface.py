"""The ROSCO reader on every real table, and the CasADi spline surface over it."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROSCO_FILES

from turbine_sym import CpSurface, read_rosco_cp, write_rosco_cp


@pytest.mark.parametrize("name", sorted(ROSCO_FILES))
def test_reads_every_real_table(name):
    table = read_rosco_cp(ROSCO_FILES[name])
    # Shapes announced in each file's headers: 36 pitch angles, 26 TSR values.
    assert table.pitch_deg.shape == (36,) and table.tsr.shape == (26,)
    assert table.cp.shape == table.ct.shape == table.cq.shape == (26, 36)
    assert table.tsr[0] == 2.0 and table.tsr[-1] == 14.5  # first/last TSR of the files
    assert np.all(np.diff(table.pitch_deg) > 0)


def test_nrel5mw_values_match_the_file():
    table = read_rosco_cp(ROSCO_FILES["NREL5MW"])
    # Literal values read off Cp_Ct_Cq.NREL5MW.txt: first Cp row, first column, and the row of
    # TSR 4.0 (row 5) at pitch 0 deg (column 6).
    assert table.cp[0, 0] == 0.006673
    assert table.cp[4, 5] == 0.212709
    assert table.pitch_deg[5] == 0.0


@pytest.mark.parametrize("name", sorted(ROSCO_FILES))
def test_spline_interpolates_the_table_at_grid_points(name):
    """casadi.interpolant takes values column-major; a row-major mix-up fails here."""
    table = read_rosco_cp(ROSCO_FILES[name])
    surface = CpSurface(table)
    rng = np.random.default_rng(0)
    for i, j in zip(rng.integers(0, 26, 12), rng.integers(0, 36, 12), strict=True):
        value = float(surface.cp(table.tsr[i], np.radians(table.pitch_deg[j])))
        # An interpolating cubic B-spline reproduces its data up to the linear solve's rounding.
        assert value == pytest.approx(table.cp[i, j], abs=1e-10)


def test_torque_coefficient_matches_the_tables_cq():
    """Independent route: ROSCO's Cq table is the rotor's torque coefficient.

    ROSCO computes Cq from the rotor torque of its own aerodynamic solution, not as Cp / TSR
    of the rounded Cp table; over the whole NREL 5-MW file the two agree to 1e-3 relative
    (largest difference measured: 9.9e-4 where |Cq| > 0.01), hence the tolerance.
    """
    table = read_rosco_cp(ROSCO_FILES["NREL5MW"])
    surface = CpSurface(table)
    for i in range(0, 26, 5):
        j = 5  # pitch 0 deg
        ctau = float(surface.ctau(table.tsr[i], 0.0))
        assert ctau == pytest.approx(table.cq[i, j], rel=1.5e-3)


def test_derivative_matches_central_differences():
    surface = CpSurface(read_rosco_cp(ROSCO_FILES["NREL5MW"]))
    h = 1e-6
    for lam in (3.3, 7.6, 11.2):
        fd = (float(surface.cp(lam + h, 0.0)) - float(surface.cp(lam - h, 0.0))) / (2 * h)
        # Central difference truncation ~h^2 |Cp'''| plus rounding ~1e-16/h: both < 1e-8.
        assert float(surface.dcp_dtsr(lam, 0.0)) == pytest.approx(fd, abs=1e-8)


@pytest.mark.parametrize("name", sorted(ROSCO_FILES))
def test_write_read_round_trip_is_exact(name, tmp_path):
    table = read_rosco_cp(ROSCO_FILES[name])
    write_rosco_cp(table, tmp_path / "copy.txt")
    assert read_rosco_cp(tmp_path / "copy.txt") == table
