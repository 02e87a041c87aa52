"""Issue 9's adversarial corpus: misuse as a new user tries it, each case a clear answer.

Every case ends in one of: a typed error naming the field (and the file and line), one line
and exit code 2 on the command line; a run that ends with a status and its last valid state;
or a correct result. Never a traceback, a hang, a flood of solver lines, or a wrong number
with exit code 0.
"""

from __future__ import annotations

import json
import logging
import os

import numpy as np
import pytest

from turbine_sym.cli import main


def _one_line_error(capsys, argv: list[str], *words: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for word in words:
        assert word in err, err
    return err


# --- Class 7: diverging runs end with a status, absurd settings are refused up front --------


@pytest.mark.parametrize(
    ("flag", "value", "field"),
    [
        ("--kappa", "1e14", "kappa"),
        ("--kappa", "1e16", "kappa"),
        ("--kappa", "1e18", "kappa"),
        ("--rtol", "1e-300", "rtol"),
        ("--atol", "1e-300", "atol"),
        ("--rtol", "1", "rtol"),
        ("--atol", "0.5", "atol"),
        ("--objective-scale", "1e-300", "objective_scale"),
        ("--Td", "1e-300", "Td"),
        ("--amplitude", "1e300", "amplitude"),
        ("--omega-d", "1e300", "omega_d"),
        ("--horizon", "1e300", "horizon"),
        ("--output-step", "1e-7", "output_step"),
    ],
)
def test_absurd_settings_refused_with_the_valid_range(capsys, flag, value, field):
    horizon = [] if flag == "--horizon" else ["--horizon", "1500"]  # each option once
    err = _one_line_error(capsys, ["simulate", *horizon, flag, value], field)
    assert "expected a value in" in err or "expected a step" in err


@pytest.mark.parametrize(
    ("argv", "status"),
    [
        # The first step after switch-on fails: used to crash in a map over zero points.
        (["--objective-scale", "1e-6", "--kappa", "1e13"], "integrator_failed"),
        (["--kappa", "1e13", "--omega-d", "100"], "left_cp_table"),
    ],
)
def test_diverging_runs_end_with_a_status(capsys, argv, status):
    assert main(["simulate", *argv, "--horizon", "1500", "--json"]) == 1
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["status"] == status and data["message"]
    assert 1000.0 <= data["t_stop"] < 1500.0  # the last valid state, after switch-on
    assert "Traceback" not in captured.err
    assert len(captured.err.splitlines()) < 60  # CVODES's warnings are capped in the log


def test_solver_output_is_capped(caplog, capfd):
    from turbine_sym.solver_output import MAX_LOGGED_LINES, captured_solver_output

    logger = logging.getLogger("turbine_sym.test")
    with caplog.at_level(logging.WARNING), captured_solver_output(logger):
        os.write(2, b"".join(b"warning %d\n" % i for i in range(100_000)))
    assert capfd.readouterr().err == ""
    (record,) = caplog.records
    lines = record.getMessage().splitlines()
    assert len(lines) == MAX_LOGGED_LINES + 2  # a header, the first lines, the count
    assert lines[-1] == f"... and {100_000 - MAX_LOGGED_LINES} more lines"


# --- Class 4: undefined optima are typed errors naming the table, never a number ----------


def _table_file(tmp_path, name: str, cp_of, pitch_deg=None):
    """A ROSCO file on the NREL 5-MW axes with Cp = cp_of(TSR grid, pitch grid in deg)."""
    from conftest import ROSCO_FILES

    from turbine_sym import CpTable, read_rosco_cp, write_rosco_cp

    ref = read_rosco_cp(ROSCO_FILES["NREL5MW"])
    pitch = ref.pitch_deg if pitch_deg is None else np.asarray(pitch_deg, dtype=float)
    tsr, p = np.meshgrid(ref.tsr, pitch, indexing="ij")
    cp = np.broadcast_to(cp_of(tsr, p), tsr.shape)
    path = tmp_path / f"{name}.txt"
    write_rosco_cp(CpTable(pitch, ref.tsr, cp, cp, cp), path)
    return path


#: (case, Cp(lambda, beta), words of the message). The issue's cases: all-zero gave K* = 0,
#: all-negative K* = -104043, constant Cp an arbitrary lambda* (routes 57% apart), an edge
#: maximum a "K*" with Cp* above the table's largest value.
NO_OPTIMUM = [
    ("all zero", lambda t, p: 0.0 * t, "expected a positive maximum"),
    ("all negative", lambda t, p: -0.1 + 0.0 * t, "is at most -0.1"),
    ("constant", lambda t, p: 0.3 + 0.0 * t, "is constant (0.3)"),
    ("rising to the top edge", lambda t, p: 0.03 * t, "on the table's edge, lambda = 14.5"),
    ("falling from the bottom edge", lambda t, p: 0.5 - 0.03 * t, "edge, lambda = 2 "),
    ("peak just outside", lambda t, p: 0.5 - 0.002 * (t - 15) ** 2, "edge, lambda = 14.5"),
    (
        "two equal peaks",
        lambda t, p: 0.45 - 0.01 * np.minimum((t - 5) ** 2, (t - 11) ** 2),
        "two maxima of equal height",
    ),
    (
        "flat top",
        lambda t, p: 0.45 - 0.01 * np.clip(np.abs(t - 8) - 2, 0, None) ** 2,
        "flat top: its largest value 0.45 holds at 9 table TSR values in a row",
    ),
    (
        "lopsided flat top",
        lambda t, p: (
            0.45 - 0.01 * np.clip(6 - t, 0, None) ** 2 - 0.03 * np.clip(t - 10, 0, None) ** 2
        ),
        "(lambda = 6 to 10)",
    ),
]


@pytest.mark.parametrize(("case", "cp_of", "words"), NO_OPTIMUM, ids=[c[0] for c in NO_OPTIMUM])
def test_no_optimum_is_an_error_naming_the_table(capsys, tmp_path, case, cp_of, words):
    from turbine_sym import NoOptimumError, Turbine, build_model, find_optimum

    path = _table_file(tmp_path, "table", cp_of)
    _one_line_error(capsys, ["cp-info", str(path), "--radius", "63"], str(path), words)
    turbine = Turbine.from_cp_file(path, radius=63.0, rotor_inertia=1e7)
    with pytest.raises(NoOptimumError) as info:
        find_optimum(build_model(turbine))
    assert isinstance(info.value, ValueError) and info.value.path == str(path)


def test_routes_that_disagree_are_an_error(model, monkeypatch):
    """The two routes agree to ~1e-14 on the NREL 5-MW; a tolerance below that shows the
    check and its message."""
    from turbine_sym import NoOptimumError, find_optimum
    from turbine_sym.plant import optimum

    monkeypatch.setattr(optimum, "ROUTES_TOLERANCE", 1e-16)
    with pytest.raises(NoOptimumError, match=r"Cp_Ct_Cq\.NREL5MW\.txt: the two routes to K"):
        find_optimum(model)


def test_ipopt_failures_name_the_table(model, monkeypatch):
    from turbine_sym import SolverError, find_optimum
    from turbine_sym.plant import optimum

    monkeypatch.setitem(optimum._IPOPT, "ipopt.max_iter", 1)
    with pytest.raises(SolverError, match=r"Cp_Ct_Cq\.NREL5MW\.txt: cp_max: Ipopt ended"):
        find_optimum(model)


def test_two_dimensional_maximum_on_the_pitch_edge_is_flagged(tmp_path):
    """K* at the fine pitch is defined; the (lambda, beta) maximum lies on the table's pitch
    edge, so it is reported as None with the reason, never as a number."""
    from turbine_sym import Turbine, build_model, find_optimum

    path = _table_file(
        tmp_path,
        "pitch_edge",
        lambda t, p: 0.45 - 0.01 * (t - 8) ** 2 - 0.002 * (p + 5),
        pitch_deg=np.linspace(-5.0, 30.0, 8),
    )
    opt = find_optimum(build_model(Turbine.from_cp_file(path, radius=63.0, rotor_inertia=1e7)))
    assert opt.tsr_star == pytest.approx(8.0, abs=1e-6) and opt.cp_star == pytest.approx(0.44)
    assert opt.tsr_2d is None and opt.pitch_2d is None and opt.cp_2d is None
    assert "on the table's edge (pitch = -5 deg)" in opt.note_2d


# --- Class 5: saved runs are checked, corrupt or foreign ones set aside and recomputed -------


def _edit_saved(path, meta=None, arrays=None):
    """Rewrite a saved run with its metadata and arrays changed (the checksum kept)."""
    with np.load(path) as data:
        saved_meta = json.loads(str(data["meta"]))
        saved_arrays = {k: np.array(data[k]) for k in data.files if k != "meta"}
    saved_meta = meta(saved_meta) if meta else saved_meta
    if arrays:
        arrays(saved_arrays)
    with open(path, "wb") as stream:
        np.savez_compressed(stream, meta=np.array(json.dumps(saved_meta)), **saved_arrays)


def _scale_k_tilde(arrays):
    arrays["states"][:, -1] *= 1.1


def _nan_in_k(arrays):
    arrays["K"][3] = np.nan


def _truncate_arrays(arrays):
    arrays["K"] = arrays["K"][:-5]


def _replace_with_directory(path):
    path.unlink()
    (path / "inside").mkdir(parents=True)


SAVED_RUN_CORRUPTIONS = {
    "status banana": lambda p: _edit_saved(p, meta=lambda m: {**m, "status": "banana"}),
    "K_tilde scaled by 1.1": lambda p: _edit_saved(p, arrays=_scale_k_tilde),
    "unknown settings key": lambda p: _edit_saved(
        p, meta=lambda m: {**m, "settings": {**m["settings"], "bogus": 1}}
    ),
    "missing K_star": lambda p: _edit_saved(
        p, meta=lambda m: {k: v for k, v in m.items() if k != "K_star"}
    ),
    "metadata is a list": lambda p: _edit_saved(p, meta=lambda m: [m]),
    "NaN in an array": lambda p: _edit_saved(p, arrays=_nan_in_k),
    "truncated array": lambda p: _edit_saved(p, arrays=_truncate_arrays),
    "truncated file": lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
    "empty file": lambda p: p.write_bytes(b""),
    "a directory in its place": _replace_with_directory,
    "a symlink to /dev/zero": lambda p: (p.unlink(), p.symlink_to("/dev/zero")),
    "another setting claimed": lambda p: _edit_saved(
        p, meta=lambda m: {**m, "settings": {**m["settings"], "psi_deg": 10.0}}
    ),
    "another turbine claimed": lambda p: _edit_saved(
        p, meta=lambda m: {**m, "turbine_fingerprint": "0" * 64}
    ),
}


@pytest.fixture(scope="module")
def short_run(model, K_star, tmp_path_factory):
    """One saved short run: (cache, settings, path, the run's bytes)."""
    from turbine_sym import ESCSettings
    from turbine_sym.simulation.cache import RunCache, run_key

    settings = ESCSettings(horizon=1200.0, t_on=100.0)
    cache = RunCache(tmp_path_factory.mktemp("runs"))
    cache.get_or_run(model, settings, K_star, "short")
    path = cache.path("short", run_key(model, settings, K_star))
    return cache, settings, path, path.read_bytes()


@pytest.mark.parametrize("case", sorted(SAVED_RUN_CORRUPTIONS))
def test_corrupt_saved_runs_are_set_aside_and_recomputed(model, K_star, short_run, caplog, case):
    import shutil

    cache, settings, path, good = short_run
    for stale in path.parent.iterdir():
        if stale.is_dir() and not stale.is_symlink():
            shutil.rmtree(stale)
        else:
            stale.unlink()
    path.write_bytes(good)
    reference = cache.load(model, settings, K_star, "short")
    assert reference is not None  # the intact file is reused
    SAVED_RUN_CORRUPTIONS[case](path)
    with caplog.at_level(logging.WARNING):
        assert cache.load(model, settings, K_star, "short") is None
        result = cache.get_or_run(model, settings, K_star, "short")
    assert "set aside" in caplog.text and "computing the run again" in caplog.text
    assert result.status == "ok" and result.K_final_over_Kstar == reference.K_final_over_Kstar
    assert any(p.name.startswith(path.name + ".corrupt") for p in path.parent.iterdir())
    assert cache.load(model, settings, K_star, "short") is not None  # saved again, reusable


def test_a_foreign_run_under_this_name_is_not_believed(model, K_star, short_run, caplog):
    """A complete, consistent file (valid checksum) of another run copied over this one."""
    from turbine_sym.simulation.cache import run_key

    cache, settings, path, _ = short_run
    other = settings.replace(psi_deg=40.0)
    cache.get_or_run(model, other, K_star, "short")
    path.write_bytes(cache.path("short", run_key(model, other, K_star)).read_bytes())
    with caplog.at_level(logging.WARNING):
        assert cache.load(model, settings, K_star, "short") is None
    assert "saved with other settings (psi_deg)" in caplog.text


# --- Class 6: a huge psi is reduced exactly, the same in simulate and predict --------------


def test_huge_psi_is_the_angle_it_is_congruent_to(capsys):
    """psi = 1e308 deg gave K_final 0.7001 and the equivalent 296 deg 0.7929 (sin of a huge
    argument loses all precision); math.fmod reduces it exactly."""
    import math

    equivalent = math.fmod(1e308, 360.0)
    outputs = {}
    for psi in ("1e308", repr(equivalent)):
        for command in ("simulate", "predict"):
            argv = [command, "--psi-deg", psi, "--horizon", "3000", "--json"]
            assert main(argv) == 0
            outputs[command, psi] = json.loads(capsys.readouterr().out)
    for command, key in (
        ("simulate", "K_final_over_Kstar"),
        ("predict", "K_at_horizon_over_Kstar"),
    ):
        assert outputs[command, "1e308"][key] == outputs[command, repr(equivalent)][key]


# --- Class 9: the output grid is checked up front, saying what would fit -------------------


@pytest.mark.parametrize(
    ("horizon", "step"), [(1e9, 1.0), (40_000.0, 1e-4), (5e6 + 1, 1.0)], ids=str
)
def test_output_grid_too_large_is_refused_with_what_fits(horizon, step):
    from turbine_sym import ESCSettings, ParameterError

    with pytest.raises(ParameterError, match=r"output_step: expected a step >= horizon / 5e\+06"):
        ESCSettings(horizon=horizon, output_step=step)


def test_output_grid_at_the_limit_is_accepted():
    from turbine_sym import ESCSettings
    from turbine_sym.control.settings import MAX_OUTPUT_POINTS

    assert ESCSettings(horizon=float(MAX_OUTPUT_POINTS), output_step=1.0).horizon == 5e6


# --- Class 11: a settings file and the flags are merged, then validated once ---------------


def test_settings_file_merged_with_flags_before_validation(tmp_path, capsys):
    """{"horizon": 500} with --t-on 10 failed on the file's default t_on = 1000."""
    settings = tmp_path / "run.json"
    settings.write_text('{"horizon": 500}')
    assert main(["simulate", "--settings", str(settings), "--t-on", "10", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["t_stop"] == 500.0
    settings.write_text('{"t_on": 10}')
    assert main(["simulate", "--settings", str(settings), "--horizon", "500", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["t_stop"] == 500.0


@pytest.mark.parametrize(
    ("content", "flags", "words"),
    [
        ('{"horizon": -5}', [], ("run.json: horizon", "expected a value in")),
        ('{"rtol": 1}', [], ("run.json: rtol", "[1e-15, 0.1]")),
        ('{"t_on": 600}', ["--horizon", "500"], ("run.json: t_on", "horizon = 500")),
        ('{"objective": "Pgg"}', [], ("run.json: objective", "did you mean 'Pg'")),
        ('{"psi_deg": "10"}', [], ("run.json: psi_deg", "a real number")),
        ("{}", ["--horizon", "-5"], ("error: horizon: expected",)),  # the flag's, not the file's
    ],
)
def test_settings_errors_name_their_source(tmp_path, capsys, content, flags, words):
    settings = tmp_path / "run.json"
    settings.write_text(content)
    err = _one_line_error(capsys, ["simulate", "--settings", str(settings), *flags], *words)
    if not content.strip("{}"):
        assert "run.json" not in err


# --- Class 13: huge numbers and deep JSON are one line, exit 2 -----------------------------


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ('{"horizon": 1' + "0" * 400 + "}", ("horizon", "an integer of ~401 digits")),
        ('{\n"horizon": 1' + "0" * 5001 + "}", ("line 2", "at most 4300 digits", "5002")),
        ("[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
        ('{"horizon": 1e400}', ("horizon", "finite")),
        # A byte-order mark (spreadsheet programs write one) is skipped: the content is read.
        ('\ufeff{"horizon": -1}', ("horizon",)),
    ],
    ids=["10^400", "5001 digits", "100000 deep", "1e400", "byte-order mark"],
)
def test_huge_numbers_and_deep_json(tmp_path, capsys, content, words):
    settings = tmp_path / "big.json"
    settings.write_text(content)
    _one_line_error(capsys, ["simulate", "--settings", str(settings)], "big.json", *words)


def test_huge_numbers_in_parameters_and_turbine_files(tmp_path, capsys):
    from conftest import BUNDLED, ROSCO_FILES

    cp = str(ROSCO_FILES["NREL5MW"])
    for radius, words in (("1e70", "(0, 1000] m"), ("1e400", "finite")):
        argv = ["simulate", "--cp-file", cp, "--radius", radius, "--rotor-inertia", "1e7"]
        _one_line_error(capsys, argv, "radius", words)
    text = (BUNDLED / "nrel5mw.toml").read_text().replace("Cp_Ct_Cq", f"{BUNDLED}/Cp_Ct_Cq")
    for value, words in (("1e70", "rotor_radius_m"), ("1" + "0" * 5001, "at most 4300 digits")):
        turbine = tmp_path / "huge.toml"
        turbine.write_text(text.replace("value = 63.0", f"value = {value}"))
        _one_line_error(capsys, ["optimum", "--turbine", str(turbine)], "huge.toml, line", words)


# --- The pipeline: concurrent runs, corrupt summaries, unwritable outputs, stray files -----


def _pipeline_argv(out, *only: str) -> list[str]:
    return ["--out", str(out), "--only", *only]


def _pipeline(argv: list[str]) -> int:
    from analysis.__main__ import main as pipeline

    return pipeline(argv)


def test_concurrent_pipelines_keep_both_studies(tmp_path):
    """Two real processes into one folder at once (class 2: one of them used to be lost)."""
    import subprocess
    import sys

    processes = [
        subprocess.Popen(
            [sys.executable, "-m", "analysis", *_pipeline_argv(tmp_path, study)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for study in ("linearization", "bode_prhat")
    ]
    for process in processes:
        _, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
    studies = json.loads((tmp_path / "summary.json").read_text())["studies"]
    assert {"linearization", "bode_prhat"} <= set(studies)


@pytest.fixture(scope="module")
def summary_text(tmp_path_factory):
    """A real summary.json (of the linearization study)."""
    out = tmp_path_factory.mktemp("pipeline")
    assert _pipeline(_pipeline_argv(out, "linearization")) == 0
    return (out / "summary.json").read_text()


def _write_latin1(text: str):
    return lambda path: path.write_text(text, encoding="latin-1")


SUMMARY_CORRUPTIONS = {
    "truncated": lambda text: _write_latin1(text[: len(text) // 2]),
    "empty": lambda text: _write_latin1(""),
    "binary": lambda text: _write_latin1("\x00\xff garbage"),
    "a list": lambda text: _write_latin1("[1, 2]"),
    "another format": lambda text: _write_latin1(text.replace("turbine_sym.summary/1", "x/9")),
    "another wind speed": lambda text: _write_latin1(text.replace('"V": 8.0', '"V": 9.0', 1)),
    "a directory": lambda text: lambda path: path.mkdir(),
    "a FIFO": lambda text: os.mkfifo,
}


@pytest.mark.parametrize("case", sorted(SUMMARY_CORRUPTIONS))
def test_corrupt_summary_is_an_error_naming_it_never_replaced(tmp_path, capsys, summary_text, case):
    """Truncated, `--only report` used to exit 0 with every earlier result gone (class 3)."""
    summary = tmp_path / "summary.json"
    SUMMARY_CORRUPTIONS[case](summary_text)(summary)
    before = summary.read_bytes() if summary.is_file() else None
    assert _pipeline(_pipeline_argv(tmp_path, "report")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(summary) in err, err
    if before is not None:
        assert summary.read_bytes() == before  # kept as it was, for the user to look at
    assert not (tmp_path / "REPORT.md").exists()


def _fail_if_called(*args, **kwargs):
    raise AssertionError("computed before the output path was checked")


def _unwritable_paths(tmp_path):
    """(case, path) pairs; a read-only folder is writable for root, a sysfs folder never."""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cases = [("a file as the folder", a_file), ("below a file", a_file / "deeper" / "out")]
    if os.path.isdir("/sys/kernel"):  # Linux sysfs: no new folders, not even for root
        cases.append(("a folder /sys will not create", "/sys/turbine_sym_out"))
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o555)
        cases.append(("a read-only folder", locked / "out"))
    return cases


def test_unwritable_out_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    import analysis.__main__

    monkeypatch.setattr(analysis.__main__, "Context", _fail_if_called)
    for case, path in _unwritable_paths(tmp_path):
        assert _pipeline(_pipeline_argv(path, "linearization")) == 2, case
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(path) in err, (case, err)


def test_unwritable_save_and_plot_are_refused_before_computing(tmp_path, capsys, monkeypatch):
    import turbine_sym.simulation.simulate

    monkeypatch.setattr(turbine_sym.simulation.simulate, "simulate_esc", _fail_if_called)
    targets = [("a directory", tmp_path), *_unwritable_paths(tmp_path)]
    for flag, name in (("--save", "run.npz"), ("--plot", "run.png")):
        for case, path in targets:
            target = path if case == "a directory" else f"{path}/{name}"
            _one_line_error(capsys, ["simulate", flag, str(target)], str(target))
    assert main(["simulate", "--save", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    # A figure format Matplotlib would not be asked for: refused, not written as PNG.
    _one_line_error(capsys, ["simulate", "--plot", str(tmp_path / "run.jpg")], ".png, .pdf, .svg")
    _one_line_error(capsys, ["simulate", "--save", str(tmp_path / "run.json")], "ending in .npz")


def test_missing_out_folders_are_checked_but_left_to_the_write(tmp_path):
    from turbine_sym.io import atomic_write_text, check_writable

    target = tmp_path / "new" / "deeper" / "summary.json"
    check_writable(target)
    assert list(tmp_path.iterdir()) == []  # the probe left nothing, not even the folders
    atomic_write_text(target, "{}")
    assert target.read_text() == "{}"


def test_stray_temporary_files_of_killed_writes_are_removed(tmp_path, summary_text, capsys):
    """A write killed outright (SIGKILL) leaves its temporary file; the next pipeline removes
    it, but never a live writer's, nor a file the atomic writer did not name."""
    import subprocess
    import sys

    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    dead_pid = int(dead.stdout)
    (tmp_path / "runs").mkdir()
    (tmp_path / "summary.json").write_text(summary_text)
    stray = [
        tmp_path / f".summary.json.{dead_pid}.k3j_x9a2.tmp",
        tmp_path / "runs" / f".run-abc.npz.{dead_pid}.zz1q0f8w.tmp",
    ]
    kept = [
        tmp_path / f".summary.json.{os.getpid()}.abcdefgh.tmp",  # a live writer
        tmp_path / "notes.tmp",
        tmp_path / ".mine.tmp",
    ]
    for path in stray + kept:
        path.write_text("partial")
    assert _pipeline(_pipeline_argv(tmp_path, "report")) == 0
    assert [p.exists() for p in stray] == [False, False]
    assert all(p.exists() for p in kept)
    assert capsys.readouterr().out.count("left by a write that was killed") == 2


def test_atomic_writes_get_ordinary_permissions(tmp_path):
    """mkstemp creates 0600 files; a saved result or summary must be readable as any new
    file under the user's umask."""
    from turbine_sym.io import atomic_write_text

    previous = os.umask(0o022)
    try:
        path = atomic_write_text(tmp_path / "summary.json", "{}")
    finally:
        os.umask(previous)
    assert path.stat().st_mode & 0o777 == 0o644


# --- The command lines take options as spelt, each once ----------------------------------


def _pipeline_exit(argv: list[str]) -> int:
    """The pipeline's exit code; argparse's errors end it with SystemExit."""
    try:
        return _pipeline(argv)
    except SystemExit as stop:
        return stop.code


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["simulate", "--T", "3000"], ["unrecognized arguments: --T 3000"]),
        (["simulate", "--psi", "0"], ["unrecognized arguments: --psi 0"]),
        (["simulate", "--amp", "0.1"], ["unrecognized arguments: --amp 0.1"]),
        (["predict", "--k", "1"], ["unrecognized arguments: --k 1"]),
        (["simulate", "--sa", "run.npz"], ["unrecognized arguments: --sa run.npz"]),
        (["optimum", "--tur", "bar10"], ["unrecognized arguments: --tur bar10"]),
        (
            ["optimum", "--degraded", "cp_scale", "c=0.9", "--degraded", "cp_scale", "c=0.5"],
            ["--degraded given twice", "--degraded cp_scale c=0.9", "--degraded cp_scale c=0.5"],
        ),
        (["optimum", "--V", "8", "--V=9"], ["--V given twice", "--V 8", "--V 9"]),
        (
            ["linearize", "--gains", "0.98", "1.02", "--gains", "1"],
            ["--gains given twice (--gains 0.98 1.02, then --gains 1)"],
        ),
        (["simulate", "--json", "--json"], ["--json given twice"]),
        (["sweep", "x.toml", "--out", "a", "--out=b"], ["--out given twice", "--out a", "--out b"]),
    ],
)
def test_cli_refuses_abbreviations_and_repeated_options(capsys, monkeypatch, argv, words):
    import turbine_sym.cli
    import turbine_sym.sweeps

    monkeypatch.setattr(turbine_sym.cli, "build_model", _fail_if_called)
    monkeypatch.setattr(turbine_sym.sweeps, "sweep", _fail_if_called)
    _one_line_error(capsys, argv, *words)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--tur", "bar10"], ["unrecognized arguments: --tur bar10"]),
        (["--ful"], ["unrecognized arguments: --ful"]),
        (["--V", "8", "--V=9"], ["--V given twice", "--V 8", "--V 9"]),
        (["--only", "linearization", "--only", "report"], ["--only given twice"]),
    ],
)
def test_pipeline_refuses_abbreviations_and_repeated_options(
    tmp_path, capsys, monkeypatch, argv, words
):
    import analysis.__main__

    monkeypatch.setattr(analysis.__main__, "Context", _fail_if_called)
    assert _pipeline_exit(["--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    for word in words:
        assert word in err, err


# --- A file names other files relative to itself, not to the current folder ---------------


@pytest.fixture
def files_beside(tmp_path, monkeypatch):
    """A folder with a wind file (and a copy), a settings file and a sweep file naming them
    by their names alone, and the current folder elsewhere."""
    from pathlib import Path

    folder = tmp_path / "inputs"
    folder.mkdir()
    wind = Path(__file__).parent.parent / "examples" / "wind.csv"
    for name in ("wind.csv", "copy.csv"):
        (folder / name).write_bytes(wind.read_bytes())
    record = {"model": "file", "path": "wind.csv"}
    (folder / "run.json").write_text(json.dumps({"wind": record, "horizon": 2000.0}))
    (folder / "sweep.toml").write_text(
        'turbine = "nrel5mw"\n'
        "[grid]\n"
        'wind.path = ["wind.csv", "copy.csv"]\n'
        "[settings]\n"
        "horizon = 2000.0\n"
        'wind = {model = "file", path = "wind.csv"}\n'
    )
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    return folder


def test_settings_file_names_its_wind_file_relative_to_itself(files_beside, capsys):
    from turbine_sym import ESCSettings
    from turbine_sym.simulation.cache import run_key

    argv = ["simulate", "--settings", str(files_beside / "run.json"), "--method", "fast"]
    assert main([*argv, "--json"]) == 0, capsys.readouterr().err
    settings = ESCSettings.from_file(files_beside / "run.json")
    assert settings.wind.as_dict()["path"] == str(files_beside / "wind.csv")
    os.chdir(files_beside)  # the same file named from its own folder: the same run
    assert ESCSettings.from_file("run.json") == settings
    assert run_key(_nrel5mw(), ESCSettings.from_file("run.json"), 1.0) == run_key(
        _nrel5mw(), settings, 1.0
    )


def _nrel5mw():
    from turbine_sym import build_model, load_turbine

    return build_model(load_turbine("nrel5mw"))


def test_sweep_file_names_its_wind_file_relative_to_itself(files_beside, tmp_path, capsys):
    from turbine_sym.sweeps import read_sweep_config

    config = read_sweep_config(files_beside / "sweep.toml")
    assert config.settings["wind"]["path"] == str(files_beside / "wind.csv")
    assert list(dict(config.grid)["wind.path"]) == [
        str(files_beside / "wind.csv"),
        str(files_beside / "copy.csv"),
    ]
    argv = ["sweep", str(files_beside / "sweep.toml"), "--out", str(tmp_path / "store")]
    assert main([*argv, "--workers", "1", "--no-progress", "--json"]) == 0, capsys.readouterr()
    assert json.loads(capsys.readouterr().out)["statuses"] == {"ok": 2}


# --- Region 2 is flagged by every command, in the same words -----------------------------


def _flags_and_warnings(capsys, argv: list[str]) -> tuple[dict, list[str]]:
    assert main([*argv, "--json"]) == 0
    captured = capsys.readouterr()
    warnings = [line.removeprefix("warning: ") for line in captured.err.splitlines()]
    return json.loads(captured.out), warnings


@pytest.mark.parametrize(
    ("V", "words"),
    [
        ("40", ["rpm is above the rated", "MW is above the rated 5 MW"]),  # above cut-out
        ("3.5", ["rpm is below the minimum 6.9 rpm"]),
    ],
)
def test_predict_flags_region_2_as_optimum_does(capsys, V, words):
    data, warnings = _flags_and_warnings(capsys, ["predict", "--V", V])
    optimum, _ = _flags_and_warnings(capsys, ["optimum", "--V", V])
    assert warnings == data["flags"] and len(warnings) == len(words)
    for flag, word in zip(warnings, words, strict=True):
        assert word in flag
    assert {f.split(" is ")[1] for f in optimum["flags"]} <= {f.split(" is ")[1] for f in warnings}


@pytest.mark.parametrize(
    ("V", "gain", "word"),
    [("11", "0.5", "rpm is above the rated 12.1 rpm"), ("3.5", "1", "is below the minimum")],
)
def test_linearize_flags_region_2_per_gain_as_optimum_does(capsys, V, gain, word):
    data, warnings = _flags_and_warnings(capsys, ["linearize", "--V", V, "--gains", gain])
    (row,) = data["linearizations"]
    assert len(row["flags"]) == 1 and word in row["flags"][0]
    assert warnings == [f"K = {float(gain):.4f} K*: {row['flags'][0]}"]
    if gain == "1":  # at K* itself, the very sentence optimum prints
        assert row["flags"] == _flags_and_warnings(capsys, ["optimum", "--V", V])[0]["flags"]


def test_linearizations_carry_their_region_2_flags(model, K_star):
    from turbine_sym import OperatingPoint
    from turbine_sym.linear.linearization import linearize

    (above,) = linearize(model, 0.5 * K_star, OperatingPoint(V=11.0))
    assert above.flags and "above the rated" in above.flags[0]
    assert above.output("P_g").flags == above.flags
    assert linearize(model, K_star, OperatingPoint(V=8.0))[0].flags == ()


# --- A message names what kind of line arrived, never what a foreign file holds -----------

SECRET = "root:x:0:0:hunter2:/root:/bin/bash"


@pytest.mark.parametrize("opening", ["", "#!/bin/sh\n", "t, V\n"])
@pytest.mark.parametrize(
    "argv",
    [
        ["cp-info", "{file}", "--radius", "63"],
        ["optimum", "--cp-file", "{file}", "--radius", "63", "--rotor-inertia", "3.5e7"],
        ["simulate", "--wind", "file,path={file}"],
    ],
    ids=["cp-info", "optimum", "wind"],
)
def test_errors_on_a_foreign_file_never_quote_it(tmp_path, capsys, opening, argv):
    foreign = tmp_path / "passwd"
    foreign.write_text(opening + SECRET + "\n" + SECRET + "\n")
    argv = [a.replace("{file}", str(foreign)) for a in argv]
    err = _one_line_error(capsys, argv, "expected", " characters")
    assert "hunter2" not in err and "/bin/bash" not in err


@pytest.mark.parametrize("command", ["optimum", "linearize", "predict"])
def test_an_ill_defined_maximum_names_the_wind_speed(capsys, command):
    _one_line_error(capsys, [command, "--V", "1e-9"], "disagree at V = 1e-09 m/s", "not well")
