"""The reference documentation (``docs/``) builds with Sphinx, warnings as errors, and the
code on its pages runs.

The build is nitpicky (a reference to a name that is not documented is a warning) and runs in
a separate process on a copy of ``docs/`` in a temporary folder, so the generated pages never
land in the repository and objectives that other tests register do not appear in the API
reference. It reads the pages in parallel (``-j auto``): about 15 s on 2 cores. The Python
blocks of the pages that teach (the tutorial, wind/sensors/degradation, sweeps) run as
written, each page in a fresh namespace of one separate process, so a page that stops being
true fails here.
"""

from __future__ import annotations

import os
import pkgutil
import re
import shutil
import subprocess
import sys
from pathlib import Path

import turbine_sym

DOCS = Path(__file__).parents[1] / "docs"

#: The pages whose ``.. code-block:: python`` blocks are run, in order, one namespace each.
RUNNABLE_PAGES = ("tutorial", "inputs", "sweeps", "model")

RUNNER = """
import sys, traceback
import matplotlib
matplotlib.use("Agg")
for path in sys.argv[1:]:
    try:
        exec(compile(open(path).read(), path, "exec"), {"__name__": "__main__"})
    except Exception:
        traceback.print_exc()
        sys.exit(f"the code of {path} fails")
"""


def python_blocks(page: Path) -> str:
    """The Python code blocks of an RST page, dedented and joined."""
    blocks = re.findall(r"\.\. code-block:: python\n\n((?:   .*\n|\n)+)", page.read_text())
    return "\n".join(re.sub(r"(?m)^   ", "", block) for block in blocks)


def test_the_docs_build_without_warnings(tmp_path):
    source = tmp_path / "docs"
    shutil.copytree(DOCS, source, ignore=shutil.ignore_patterns("_build", "generated"))
    html = tmp_path / "html"
    command = ["-W", "--keep-going", "-q", "-j", "auto", "-b", "html", str(source), str(html)]
    run = subprocess.run([sys.executable, "-m", "sphinx", *command], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-6000:]
    for page in ("index", "model", "tutorial", "cli", "sweeps", "inputs", "api"):
        assert (html / f"{page}.html").is_file(), page
    # The API reference covers every module (a template that stops the recursion would not
    # warn), and each object is described once, where it is defined.
    modules = ["turbine_sym"] + [
        m.name
        for m in pkgutil.walk_packages(turbine_sym.__path__, "turbine_sym.")
        if not m.name.endswith(".__main__")
    ]
    missing = [m for m in modules if not (html / "generated" / f"{m}.html").is_file()]
    assert not missing, f"modules without an API page: {missing}"
    top = (html / "generated" / "turbine_sym.html").read_text(encoding="utf-8")
    settings = (html / "generated" / "turbine_sym.control.settings.html").read_text("utf-8")
    assert 'id="turbine_sym.ESCSettings"' not in top  # re-exported: linked, not repeated
    assert (
        'href="turbine_sym.control.settings.html#turbine_sym.control.settings.ESCSettings"' in top
    )
    assert 'id="turbine_sym.control.settings.ESCSettings"' in settings


def test_the_code_on_the_pages_runs(tmp_path):
    scripts = []
    for page in RUNNABLE_PAGES:
        code = python_blocks(DOCS / f"{page}.rst")
        assert code.strip(), f"{page}.rst has no Python blocks"
        scripts.append(tmp_path / f"{page}.py")
        scripts[-1].write_text(code)
    run = subprocess.run(
        [sys.executable, "-c", RUNNER, *map(str, scripts)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert run.returncode == 0, run.stderr[-6000:]
