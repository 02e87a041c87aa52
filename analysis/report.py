"""``REPORT.md``: each study's section, rendered from ``summary.json`` only.

The sections come from the studies' own ``report`` functions (pure functions of the summary);
a section whose study has not run in this folder says so, and how to run it, instead of a
verdict drawn from missing numbers. A section whose entry rests on states outside region 2
says so first, once (its entry's ``flags``); a flag that several sections share is said once
at the top of the report, with the sections it applies to, and each of them points to it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from turbine_sym.io import atomic_write_text
from turbine_sym.plant.operating_point import OperatingPoint
from turbine_sym.plant.turbine_file import DEFAULT_TURBINE, bundled_turbine_path, turbines

from .context import DEFAULT_OUT, Context
from .store import GROUPS
from .study import Study

__all__ = ["render", "write_report"]


def render(studies: Sequence[Study], summary: Mapping, rerun: str = "") -> str:
    """The Markdown report of ``summary`` (``{"meta", "studies"}``) for ``studies``;
    ``rerun``: the pipeline's arguments that name this folder's turbine, wind speed and
    folder, for the command that runs a missing study."""
    meta = summary["meta"]
    entries = {name: entry for group in GROUPS for name, entry in summary[group].items()}
    out = [
        f"# Report: {meta['turbine']}, V = {meta['V']:g} m/s",
        "",
        f"turbine_sym {meta['version']}; turbine file `{meta['turbine_origin']}`. Every number "
        "below is read from `summary.json`; verdicts are computed from them. "
        + (
            "This is the paper's case (its published ESC tuning applies): 'reproduced' "
            "compares with the paper's claims."
            if meta.get("paper_case")
            else "This is not the paper's case: verdicts say whether the paper's claims hold "
            "here; ESC amplitude and gain are designed for this turbine unless stated."
        ),
        "",
    ]
    sections = [s for s in studies if s.report is not None]
    shared, section_flags = region2_warnings(sections, entries)
    if shared:
        out += [
            "**Outside region 2.** Warnings that apply to several sections, said once here "
            "(each section names those that apply to it):",
            "",
            *(
                f"- W{i}: {flag}. Applies to: {'; '.join(where)}."
                for i, (flag, where) in enumerate(shared.items(), 1)
            ),
            "",
        ]
    numbers = {flag: i for i, flag in enumerate(shared, 1)}
    for study in sections:
        out += [f"## {study.title}", ""]
        if study.name not in entries:
            command = " ".join(["python -m analysis --only", study.name, rerun]).strip()
            out += [f"Not run. Run it with `{command}`.", ""]
            continue
        flags = section_flags[study.name]
        if flags:
            own = [f for f in flags if f not in numbers]
            said = [f"W{numbers[f]}" for f in flags if f in numbers]
            parts = [*own, *([f"{', '.join(said)} above"] if said else [])]
            out += [
                "**Outside region 2:** the numbers below rest on states outside it: "
                + "; ".join(parts)
                + ".",
                "",
            ]
        out += [*study.report(entries, meta), ""]
    return "\n".join(out)


def region2_warnings(
    sections: Sequence[Study], entries: Mapping[str, Mapping]
) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """The region-2 flags of each section (its entry's ``flags``), and those that several
    sections share: flag -> the titles of the sections it applies to, to be said once."""
    section_flags = {s.name: list(entries.get(s.name, {}).get("flags", [])) for s in sections}
    where: dict[str, list[str]] = {}
    for study in sections:
        for flag in section_flags[study.name]:
            where.setdefault(flag, []).append(study.title)
    return {f: titles for f, titles in where.items() if len(titles) > 1}, section_flags


def write_report(ctx: Context, studies: Sequence[Study]) -> dict:
    """Write ``REPORT.md`` from the folder's ``summary.json``."""
    summary = ctx.store.read()
    summary["meta"] = {**summary["meta"], "paper_case": ctx.paper_case}
    path = atomic_write_text(ctx.out / "REPORT.md", render(studies, summary, _rerun(ctx)))
    return {"path": str(path)}


def _rerun(ctx: Context) -> str:
    """The pipeline's arguments for this folder's turbine, wind speed and folder (those
    that differ from the defaults)."""
    origin = Path(ctx.turbine.origin)
    bundled = [name for name in turbines() if bundled_turbine_path(name) == origin]
    turbine = bundled[0] if bundled else str(origin)
    parts = [] if turbine == DEFAULT_TURBINE else ["--turbine", turbine]
    if ctx.op.V != OperatingPoint.V:
        parts += ["--V", f"{ctx.op.V:g}"]
    if ctx.out != DEFAULT_OUT:
        parts += ["--out", str(ctx.out)]
    return " ".join(parts)
