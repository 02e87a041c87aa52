"""Wind that varies: the model registry, IEC turbulence averaged over the rotor, recorded
series, and runs in it (fast path against CVODES, the seed in the result and the cache key)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROSCO_FILES

from turbine_sym import (
    ESCResult,
    ESCSettings,
    ParameterError,
    Turbine,
    UnknownNameError,
    Wind,
    WindFileError,
    simulate_esc,
)
from turbine_sym.plant.wind import disk_points, iec_length_scale
from turbine_sym.simulation.cache import run_key
from turbine_sym.simulation.inputs import InputSignal, run_inputs

#: A short turbulent run of the paper's ESC on P_r (10 % intensity, seed 4).
SHORT = ESCSettings(
    objective="Pr",
    psi_deg=-23.0,
    K_tilde0_over_Kstar=0.9,
    t_on=100.0,
    horizon=2000.0,
    wind={"model": "turbulent", "intensity": 0.1, "seed": 4},
)


def test_unknown_models_and_parameters_are_typed_errors_with_a_suggestion():
    with pytest.raises(UnknownNameError, match="did you mean 'turbulent'"):
        Wind("turbulence")
    with pytest.raises(UnknownNameError, match="did you mean 'intensity'"):
        Wind("turbulent", {"intensty": 0.1})
    with pytest.raises(ParameterError, match="exactly one of 'intensity'"):
        Wind("turbulent", {"intensity": 0.1, "turbulence_class": "A"})
    with pytest.raises(ParameterError, match=r"wind\.intensity"):
        Wind("turbulent", {"intensity": -0.1})
    with pytest.raises(ParameterError, match="a time after start"):
        Wind("ramp", {"start": 10.0, "end": 5.0})


def test_a_step_without_rise_time_is_a_jump_and_a_ramp_is_linear(turbine):
    jump = run_inputs(ESCSettings(wind={"model": "step", "time": 50.0, "delta": 2.0}), turbine)
    assert jump.at(50.0, left=True)[0, 0] == 8.0 and jump.at(50.0)[0, 0] == 10.0
    rise = Wind("step", {"time": 50.0, "delta": 2.0, "rise_time": 10.0}).series(8.0, 100, 63)
    assert np.interp(55.0, *rise) == pytest.approx(9.0)
    ramp = Wind("ramp", {"start": 0.0, "end": 100.0, "delta": -4.0}).series(8.0, 200, 63)
    assert np.interp(25.0, *ramp) == pytest.approx(7.0)


def test_wind_and_schedule_breakpoints_merge_exactly(turbine):
    """Both channels keep their own values at every time, jumps on both sides."""
    settings = ESCSettings(
        wind={"model": "ramp", "start": 0.0, "end": 1000.0, "delta": 1.0},
        degradation={"model": "cp_scale", "t": [400.0, 400.0], "c": [1.0, 0.9]},
    )
    inputs = run_inputs(settings, turbine)
    assert inputs.names == ("V", "c")
    times = np.array([0.0, 200.0, 400.0, 700.0, 1000.0])
    np.testing.assert_allclose(inputs.at(times)[0], 8.0 + times / 1000.0, rtol=1e-15)
    assert inputs.at(400.0, left=True)[:, 0].tolist() == [8.4, 1.0]
    assert inputs.at(400.0)[:, 0].tolist() == [8.4, 0.9]
    single = InputSignal.stack(InputSignal.constant(("V",), [8.0]))
    assert single.names == ("V",)


def test_turbulence_is_reproducible_and_the_seed_matters():
    wind = Wind.turbulent(0.1, seed=1)
    t, a = wind.series(8.0, 3000.0, 63.0, 90.0)
    _, b = Wind.turbulent(0.1, seed=1).series(8.0, 3000.0, 63.0, 90.0)
    _, c = Wind.turbulent(0.1, seed=2).series(8.0, 3000.0, 63.0, 90.0)
    assert t[0] == 0.0 and t[-1] >= 3000.0 and np.all(np.diff(t) == 1.0)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert a.mean() == pytest.approx(8.0, abs=1e-12)  # no shear: the disk mean is V
    state = np.random.get_state()[1].copy()
    Wind.turbulent(0.1, seed=3).series(8.0, 600.0, 63.0, 90.0)
    assert np.array_equal(np.random.get_state()[1], state)  # pyconturb's reseeding undone


def test_disk_points_stand_for_equal_areas():
    y, z = disk_points(63.0, 3, 6)
    r = np.hypot(y, z)
    rings = np.unique(np.round(r, 9))
    # ring i at R sqrt((i + 1/2) / 3): the annuli [R sqrt(i/3), R sqrt((i+1)/3)] have equal area
    np.testing.assert_allclose(rings, 63.0 * np.sqrt((np.arange(3) + 0.5) / 3), rtol=1e-10)
    assert iec_length_scale(90.0) == 42.0 and iec_length_scale(50.0) == pytest.approx(35.0)


def test_rotor_averaging_matches_the_iec_spectrum_and_coherence():
    """Independent route: the variance of the disk average is the Kaimal spectrum times the
    mean IEC coherence over point pairs, integrated over frequency (IEC 61400-1 Ed. 3,
    Table B.1 and eq. B.4, written out here from the standard). A long series (20,000 s at
    10 %, 8 m/s) has a sampling error of its variance of a few percent (its integral time
    scale L_u / V = 43 s gives ~230 independent samples): tolerance 8 %."""
    V, sigma, R, hub = 8.0, 0.8, 63.0, 90.0
    horizon = 20_000.0
    wind = Wind("turbulent", {"intensity": sigma / V, "seed": 11})
    _, series = wind.series(V, horizon, R, hub)
    y, z = disk_points(R, 3, 6)
    r = np.hypot(y[:, None] - y[None, :], z[:, None] - z[None, :])
    L = 8.1 * 42.0
    f = np.arange(1, series.size // 2 + 1) / (series.size * 1.0)
    kaimal = 4 * L / V / (1 + 6 * f * L / V) ** (5 / 3)
    kaimal *= sigma**2 / np.trapezoid(kaimal, f)  # pyconturb scales the discrete spectrum so
    coherence = np.exp(-12 * np.sqrt((f[:, None, None] * r / V) ** 2 + (0.12 * r / L) ** 2))
    expected = np.trapezoid(kaimal * coherence.mean(axis=(1, 2)), f)
    assert series.var() == pytest.approx(expected, rel=0.08)
    assert np.sqrt(expected) / sigma == pytest.approx(0.70, abs=0.03)  # the documented ~70 %


def test_the_intensity_or_the_iec_class_sets_the_point_level():
    """Class B's normal turbulence model at 8 m/s: sigma = 0.14 (0.75 * 8 + 5.6) = 1.624 m/s
    (IEC 61400-1 Ed. 3 eq. 11), 20.3 % of V; the disk average scales with it exactly (same
    seed, same phases)."""
    by_class = Wind("turbulent", {"turbulence_class": "B", "seed": 5}).series(8.0, 2000, 63, 90)
    given = Wind("turbulent", {"intensity": 1.624 / 8.0, "seed": 5}).series(8.0, 2000, 63, 90)
    np.testing.assert_allclose(by_class[1], given[1], rtol=1e-12)


def test_a_turbine_without_hub_height_needs_one_from_the_wind():
    bare = Turbine.from_cp_file(ROSCO_FILES["NREL5MW"], radius=63.0, rotor_inertia=3.8759e7)
    settings = ESCSettings(t_on=0.0, horizon=100.0, wind={"model": "turbulent", "intensity": 0.1})
    with pytest.raises(ParameterError, match="hub_height_m"):
        run_inputs(settings, bare)
    given = settings.replace(wind={"model": "turbulent", "intensity": 0.1, "hub_height": 90.0})
    assert run_inputs(given, bare).t.size > 100


def test_turbulent_runs_fast_path_against_cvodes(model, K_star):
    """The fast path's 1-s steps align with the series' 1-s breakpoints: measured 5e-7 K*
    from CVODES (rtol 1e-8) over this run (1.4e-6 over 10,000 s); the tolerance is the fast
    path's 1e-4 K*."""
    fast = simulate_esc(model, SHORT.replace(method="fast"), K_star=K_star)
    exact = simulate_esc(model, SHORT, K_star=K_star)
    assert fast.status == exact.status == "ok"
    assert np.max(np.abs(fast.K_tilde - exact.K_tilde)) / K_star < 1e-4
    assert fast.summary()["wind"]["seed"] == 4


def test_the_seed_is_in_the_cache_key_and_the_saved_result(model, K_star, tmp_path):
    settings = SHORT.replace(method="fast", horizon=500.0)
    other = settings.replace(wind={**settings.wind.as_dict(), "seed": 5})
    assert run_key(model, settings, K_star) != run_key(model, other, K_star)
    run = simulate_esc(model, settings, K_star=K_star)
    back = ESCResult.load(run.save(tmp_path / "run.npz"))
    assert back.settings.wind == settings.wind
    assert np.array_equal(back.P_g, run.P_g)


def test_a_recorded_series_is_read_validated_and_run(model, K_star, tmp_path):
    path = tmp_path / "wind.csv"
    path.write_text("# measured\nt, V\n0, 8.0\n250, 8.5\n250, 9.0\n600, 7.5\n")
    wind = Wind("file", {"path": str(path)})
    t, V = wind.series(8.0, 600.0, 63.0)
    assert t.tolist() == [0.0, 250.0, 250.0, 600.0] and V.tolist() == [8.0, 8.5, 9.0, 7.5]
    settings = ESCSettings(horizon=600.0, t_on=100.0, method="fast", wind=wind)
    run = simulate_esc(model, settings, K_star=K_star)
    assert run.status == "ok"
    with pytest.raises(ParameterError, match="covering the run"):
        wind.series(8.0, 700.0, 63.0)
    path.write_text("t, V\n0, 8.0\n600, 9.0\n")
    with pytest.raises(ParameterError, match="the file changed since"):
        Wind.from_mapping(wind.as_dict())


def test_a_recorded_series_far_from_V_is_refused(tmp_path):
    """Source: the adversarial review. A file is used as given, but K*, the design and the
    published tuning are taken at V: an 11-m/s record run at the default V = 8 got the
    paper's 8-m/s tuning without a word. Its mean (trapezoids over the run) must be V
    within 10 %."""
    path = tmp_path / "v11.csv"
    path.write_text("t, V\n0, 11\n600, 11\n")
    wind = Wind("file", {"path": str(path)})
    with pytest.raises(ParameterError, match=r"^V: .*mean wind speed .* 11 m/s"):
        wind.series(8.0, 600.0, 63.0)
    assert wind.series(11.0, 600.0, 63.0)[1].tolist() == [11.0, 11.0]
    # The mean over the run, not over the file: 8 m/s up to 600 s, then 20 m/s.
    path.write_text("t, V\n0, 8\n600, 8\n600, 20\n1200, 20\n")
    wind = Wind("file", {"path": str(path)})
    assert wind.series(8.0, 600.0, 63.0)[1][0] == 8.0


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("0, 8\n1, 8, 9\n", 2, "two comma-separated"),
        ("0, 8\n1, fast\n", 2, "expected numbers"),
        ("0, 8\n1, -2\n", 2, r"V in \(0, 100\]"),
        ("0, 8\n5, 8\n4, 8\n", 3, "non-decreasing"),
        ("0, 8\n5, 8\n5, 9\n5, 7\n", 4, "three times"),
        ("0, 8\n", None, "at least two rows"),
        ("0, nan\n1, 8\n", 1, "finite"),
    ],
)
def test_bad_wind_files_name_the_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(WindFileError, match=words) as err:
        Wind("file", {"path": str(path)})
    assert err.value.line == line and err.value.path == str(path)


def test_a_wind_file_must_be_a_regular_file(tmp_path):
    with pytest.raises(WindFileError, match="regular file"):
        Wind("file", {"path": str(tmp_path)})


def test_a_wind_file_saved_by_a_spreadsheet_is_read(tmp_path):
    """A UTF-8 byte-order mark (as spreadsheet programs write before the header) is not data."""
    from turbine_sym.plant.wind import read_wind_file

    path = tmp_path / "excel.csv"
    path.write_bytes(b"\xef\xbb\xbft, V\r\n0, 8\r\n100, 9\r\n")
    t, V, _ = read_wind_file(path)
    assert t.tolist() == [0.0, 100.0] and V.tolist() == [8.0, 9.0]


def test_a_wind_given_as_values_is_the_same_run_as_its_file(model, K_star, tmp_path):
    """Arrays, a pandas Series indexed by seconds, by time deltas or by timestamps, and the
    same numbers in a CSV file give one wind and the same run (bit for bit: the same series
    reaches the same integrator); the settings' JSON form carries it and reads it back."""
    import pandas as pd

    t = np.arange(0.0, 3001.0, 10.0)
    V = 8.0 + 0.5 * np.sin(t / 300.0)
    given = Wind.from_series(t, V)
    for series in (
        pd.Series(V, index=t),
        pd.Series(V, index=pd.to_timedelta(t, unit="s")),
        pd.Series(V, index=pd.Timestamp("2026-01-01") + pd.to_timedelta(t, unit="s")),
    ):
        assert Wind.from_series(series) == given
    path = tmp_path / "wind.csv"
    np.savetxt(path, np.column_stack([t, V]), delimiter=",")
    base = ESCSettings(horizon=3000.0, t_on=500.0, method="fast")
    from_values = simulate_esc(model, base.replace(wind=given), K_star=K_star)
    from_file = simulate_esc(
        model, base.replace(wind={"model": "file", "path": str(path)}), K_star=K_star
    )
    assert from_values.status == "ok" and np.ptp(from_values.omega) > 0.1  # the wind moved it
    np.testing.assert_array_equal(from_values.omega, from_file.omega)
    assert ESCSettings.from_mapping(base.replace(wind=given).as_dict()).wind == given


@pytest.mark.parametrize(
    ("t", "V", "match"),
    [
        ([0.0, 10.0, 5.0], [8.0, 8.0, 8.0], r"wind\.t\[2\]: expected a time >= 10 s"),
        ([0.0, 10.0, 10.0, 10.0], [8.0] * 4, r"wind\.t\[3\]: expected a time given at most"),
        ([0.0, 10.0], [8.0, -1.0], r"wind\.V\[1\]: expected a finite number in \[0, 100\]"),
        ([0.0, 10.0], [8.0, 8.0, 8.0], r"wind\.V: expected as many speeds as times"),
        ([0.0], [8.0], r"wind\.t: expected a 1-D sequence of 2"),
    ],
)
def test_a_wind_series_with_bad_values_is_refused(t, V, match):
    with pytest.raises(ParameterError, match=match):
        Wind.from_series(t, V)
