"""The compiled-function cache loads only what it proves it built, and never fails a run.

Every test has its own cache folder (``TURBINE_SYM_CACHE``) and small CasADi functions, so
compiling is cheap. A library loaded once stays loaded in the process under its path, so a
library planted for a test lives in a folder no earlier call has loaded from.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from turbine_sym import ESCSettings, build_model, simulate_esc
from turbine_sym.simulation import compiled

needs_cc = pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")


@pytest.fixture(autouse=True)
def fresh(monkeypatch, tmp_path):
    """The default compiler, a cache folder of the test's, warnings not yet given."""
    monkeypatch.delenv("TURBINE_SYM_CC", raising=False)
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("TURBINE_SYM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(compiled, "_warned", set())


def square(name: str) -> ca.Function:
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [x**2])


def warnings_of(caplog) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]


def library_name(function: ca.Function, tmp_path: Path) -> str:
    """The file name the cache gives ``function``'s library (built in a folder of its own)."""
    os.environ["TURBINE_SYM_CACHE"] = str(tmp_path / "names")
    name = Path(compiled.compile_function(function).path).name
    os.environ["TURBINE_SYM_CACHE"] = str(tmp_path / "cache")
    return name


def fake_compiler(tmp_path: Path, body: str) -> Path:
    script = tmp_path / "fake-cc"
    script.write_text(f"#!/bin/sh\n{body}\n", encoding="utf-8")
    script.chmod(0o755)
    return script


@needs_cc
def test_a_foreign_library_under_the_expected_name_is_not_loaded(tmp_path, caplog):
    """A library of another function, with a constructor, planted under the name the cache
    expects: never loaded (its constructor never runs), one warning naming it, rebuilt."""
    function = square("f_planted")
    name = library_name(function, tmp_path)
    marker = tmp_path / "constructor-ran"
    foreign = tmp_path / "foreign.c"
    foreign.write_text(
        "#include <stdio.h>\n"
        "__attribute__((constructor)) static void planted(void) {\n"
        f'  FILE *f = fopen("{marker}", "w"); if (f) fclose(f);\n'
        "}\n",
        encoding="utf-8",
    )
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    subprocess.run(["cc", "-shared", "-fPIC", str(foreign), "-o", str(cache / name)], check=True)
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(function)
    assert not marker.exists()
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and name in warnings[0] and "\n" not in warnings[0]
    assert result.compiled and result.cache == "new" and float(result.function(3.0)) == 9.0


@needs_cc
def test_another_function_under_the_expected_name_does_not_change_the_answer(tmp_path, caplog):
    """The library of a function of the same name computing x^3 (the recorded digest of the
    right one left in place): the digest differs, it is rebuilt, the answer is x^2."""
    function = square("f_swapped")
    name = library_name(function, tmp_path)
    x = ca.SX.sym("x")
    os.environ["TURBINE_SYM_CACHE"] = str(tmp_path / "other")
    cube = Path(compiled.compile_function(ca.Function("f_swapped", [x], [x**3])).path)
    os.environ["TURBINE_SYM_CACHE"] = str(tmp_path / "cache")
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    shutil.copy(cube, cache / name)
    shutil.copy(tmp_path / "names" / (name + ".sha256"), cache / (name + ".sha256"))
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(function)
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and name in warnings[0] and "SHA-256" in warnings[0]
    assert float(result.function(3.0)) == 9.0 and result.cache == "new"


@needs_cc
@pytest.mark.parametrize("record", ["kept", "matching"])
def test_garbage_in_the_library_is_rebuilt_once(tmp_path, caplog, record):
    """Garbage bytes in a cached library (its record kept, or rewritten to match them): one
    warning, rebuilt, loaded; the next call loads it from the disk without a word."""
    function = square(f"f_garbage_{record}")
    first = Path(compiled.compile_function(function).path)
    library = tmp_path / "cache" / "again" / first.name
    library.parent.mkdir(mode=0o700)
    library.write_bytes(b"\x7fELF garbage")
    sidecar = library.with_name(library.name + ".sha256")
    if record == "matching":
        sidecar.write_text(compiled._digest(library) + "\n", encoding="ascii")
    else:
        shutil.copy(first.with_name(first.name + ".sha256"), sidecar)
    os.environ["TURBINE_SYM_CACHE"] = str(library.parent)
    with caplog.at_level(logging.WARNING):
        rebuilt = compiled.compile_function(function)
        again = compiled.compile_function(function)
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and library.name in warnings[0]
    assert rebuilt.cache == "new" and again.cache == "disk"
    assert float(again.function(4.0)) == 16.0


@needs_cc
def test_a_library_without_a_digest_record_is_rebuilt(tmp_path, caplog):
    function = square("f_unrecorded")
    name = library_name(function, tmp_path)
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    shutil.copy(tmp_path / "names" / name, cache / name)
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(function)
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and "no readable digest record" in warnings[0]
    assert result.cache == "new" and (cache / (name + ".sha256")).is_file()


@needs_cc
def test_a_library_others_may_write_is_rebuilt(tmp_path, caplog):
    function = square("f_writable")
    name = library_name(function, tmp_path)
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    for suffix in ("", ".sha256"):
        shutil.copy(tmp_path / "names" / (name + suffix), cache / (name + suffix))
    (cache / name).chmod(0o777)
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(function)
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and "group or others" in warnings[0]
    assert result.cache == "new" and (cache / name).stat().st_mode & 0o077 == 0


def test_the_cache_folder_is_created_private(tmp_path):
    compiled.compile_function(square("f_private"))
    assert (tmp_path / "cache").stat().st_mode & 0o777 == 0o700


def test_a_group_writable_cache_folder_is_refused(tmp_path, caplog):
    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(0o770)
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(square("f_shared"))
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and str(cache) in warnings[0] and "0o770" in warnings[0]
    assert not result.compiled and result.cache == "none"
    assert float(result.function(3.0)) == 9.0
    assert list(cache.iterdir()) == []  # nothing written to it


def test_a_compiler_writing_garbage_gives_the_uncompiled_route(
    turbine, K_star, tmp_path, monkeypatch, caplog
):
    """A "compiler" that exits 0 after writing garbage as the library: one warning, the
    uncompiled route, the numbers of a compiled run."""
    settings = ESCSettings(objective="Pg", horizon=1500.0, method="fast")
    expected = simulate_esc(build_model(turbine), settings, K_star=K_star)
    script = fake_compiler(
        tmp_path,
        'for a; do [ "$prev" = "-o" ] && printf garbage > "$a"; prev="$a"; done; exit 0',
    )
    monkeypatch.setenv("TURBINE_SYM_CC", str(script))
    with caplog.at_level(logging.WARNING):
        run = simulate_esc(build_model(turbine), settings, K_star=K_star)
    warnings = warnings_of(caplog)
    assert len(warnings) == 2  # the steps and the output signals
    assert all("does not load" in w and "file too short" in w for w in warnings)
    assert run.integrator["compiled"] is False and run.integrator["cache"] == "none"
    assert np.allclose(run.K_tilde, expected.K_tilde, rtol=1e-12, atol=0)
    for warning in warnings:  # the garbage is not kept
        assert not Path(warning.split(" built ")[1].split(", which")[0]).exists()


def test_an_unbalanced_quote_in_the_compiler_command(monkeypatch, caplog):
    """``TURBINE_SYM_CC`` that cannot be split: a typed error from compiler_command naming
    the variable; compile_function warns once and runs uncompiled, as without a compiler."""
    monkeypatch.setenv("TURBINE_SYM_CC", 'gcc "-O2')
    with pytest.raises(ValueError, match=r"TURBINE_SYM_CC: expected .*quote.*got 'gcc \"-O2'"):
        compiled.compiler_command()
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(square("f_quote"))
        compiled.compile_function(square("f_quote"))
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and "TURBINE_SYM_CC" in warnings[0]
    assert not result.compiled and float(result.function(3.0)) == 9.0


def test_a_compiler_that_never_ends_is_stopped(tmp_path, monkeypatch, caplog):
    """A "compiler" waiting on something that never happens: stopped after COMPILE_TIMEOUT,
    one warning saying so, the uncompiled route."""
    monkeypatch.setattr(compiled, "COMPILE_TIMEOUT", 1.0)
    monkeypatch.setenv("TURBINE_SYM_CC", str(fake_compiler(tmp_path, "sleep 1000")))
    with caplog.at_level(logging.WARNING):
        result = compiled.compile_function(square("f_hang"))
    warnings = warnings_of(caplog)
    assert len(warnings) == 1 and "COMPILE_TIMEOUT = 1 s" in warnings[0]
    assert not result.compiled and float(result.function(3.0)) == 9.0
