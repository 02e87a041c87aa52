"""A saved run is reused only by the code that produced it (issue 17 point 6, issue 20).

A copy of the package is run in a child process twice into one run folder: unchanged, the
second run loads the saved file; after one constant of the ESC law is changed in the copy,
the run is computed again under a new key (and gives another answer), never reused.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import turbine_sym

RUN = """
import json, sys
from turbine_sym import ESCSettings, build_model, find_optimum, nrel5mw
from turbine_sym.simulation.cache import RunCache
model = build_model(nrel5mw())
K_star = find_optimum(model).K_star
settings = ESCSettings(method="fast", horizon=3000.0, output_step=5.0, kappa=4e5, amplitude=1e5)
cache = RunCache(sys.argv[1])
reused = cache.load(model, settings, K_star, "run") is not None
result = cache.get_or_run(model, settings, K_star, "run")
print(json.dumps({"reused": reused, "K_final": result.K_final_over_Kstar}))
"""


def _run(package_parent: Path, runs: Path) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", RUN, str(runs)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(package_parent)},
        cwd=package_parent,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_run_saved_by_other_code_is_computed_again(tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(
        Path(turbine_sym.__file__).parent,
        copy / "turbine_sym",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    runs = tmp_path / "runs"
    first = _run(copy, runs)
    again = _run(copy, runs)
    assert not first["reused"] and again["reused"] and again["K_final"] == first["K_final"]
    law = copy / "turbine_sym" / "control" / "dither_demodulation.py"
    text = law.read_text()
    changed = text.replace('"K_tilde": law.on * p["kappa"]', '"K_tilde": 1.5 * law.on * p["kappa"]')
    assert changed != text  # the constant was found
    law.write_text(changed)
    edited = _run(copy, runs)
    assert not edited["reused"]  # a new key: the stale run is not reused
    assert abs(edited["K_final"] - first["K_final"]) > 1e-3  # and the new code's answer differs
    assert len(list(runs.glob("*.npz"))) == 2
