"""Start-up: importing the package and asking the command line for help load none of the heavy
third-party packages, which load when a function that needs them first runs.

Checked in fresh processes (this one has imported everything already). How long start-up takes
is measured by ``python -m analysis.benchmark`` (as ratios against ``import casadi``), not here.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: Packages (and modules) no start-up may load: each takes from tenths of a second to seconds.
HEAVY = (
    "control",
    "matplotlib",
    "matplotlib.pyplot",
    "pandas",
    "pyconturb",
    "scipy",
    "scipy.integrate",
    "scipy.interpolate",
    "scipy.optimize",
    "scipy.signal",
    "sympy",
    "tqdm",
    "xarray",
    "zarr",
)

#: Run ``code``, then print which of :data:`HEAVY` are loaded, as the last line (JSON).
REPORT = """
import json, sys
try:
    {code}
except SystemExit:
    pass
print(json.dumps(sorted(set(sys.modules) & {heavy!r})))
"""


def loaded_after(code: str) -> list[str]:
    """The heavy modules that a fresh Python process holds after running ``code``."""
    run = subprocess.run(
        [sys.executable, "-c", REPORT.format(code=code, heavy=set(HEAVY))],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads(run.stdout.splitlines()[-1])


def test_importing_the_package_loads_no_heavy_module():
    assert loaded_after("import turbine_sym") == []


@pytest.mark.parametrize(
    "argv", [["--help"], ["--version"], ["simulate", "--help"], ["sweep", "--help"]]
)
def test_command_line_help_loads_no_heavy_module(argv):
    code = (
        f"sys.argv = ['turbine-sym', *{argv!r}]; import runpy; "
        "runpy.run_module('turbine_sym', run_name='__main__')"
    )
    assert loaded_after(code) == []


def test_every_exported_name_loads_on_first_use():
    """Each name of ``__all__`` resolves in a fresh process, the registries with their
    built-in entries (the default controller registers itself from another module)."""
    code = (
        "from turbine_sym import *; import turbine_sym; "
        "assert all(getattr(turbine_sym, name) is not None for name in turbine_sym.__all__); "
        "assert 'esc' in CONTROLLERS and 'Pg' in OBJECTIVES and 'constant' in WIND_MODELS"
    )
    assert "sympy" in loaded_after(code)  # the symbolic names, resolved
