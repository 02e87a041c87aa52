"""``python -m analysis``: run the studies, write figures and ``summary.json`` as it goes."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path

from turbine_sym.errors import UnknownNameError
from turbine_sym.io import atomic_write_json

from . import convergence_studies, esc_studies, linear_studies, report
from .context import Context

#: Every study, in the order they run: name -> function(ctx) returning summary entries.
STUDIES: dict[str, Callable[[Context], dict]] = {
    "linearization": linear_studies.linearization,
    "bode_pr_pg": linear_studies.bode_pr_pg,
    "zero_map_pg": linear_studies.zero_map_pg,
    "bode_prhat": linear_studies.bode_prhat,
    "esc_problem": esc_studies.esc_problem,
    "esc_phase_fast": esc_studies.esc_phase_fast,
    "esc_phase_slow": esc_studies.esc_phase_slow,
    "esc_solution": esc_studies.esc_solution,
    "k_inf": convergence_studies.k_inf,
    "convergence_maps": convergence_studies.convergence_maps,
    "validation": convergence_studies.validation,
    "report": report.write_report,
}


def _merge(summary: dict, entries: dict) -> None:
    for key, value in entries.items():
        if isinstance(value, dict) and isinstance(summary.get(key), dict):
            summary[key].update(value)
        elif isinstance(value, list) and key == "esc":
            summary[key] = [e for e in summary.get(key, []) if e["study"] != value[0]["study"]]
            summary[key] += value
        else:
            summary[key] = value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analysis",
        description="Reproduce the paper's studies on the embedded NREL 5-MW turbine.",
    )
    parser.add_argument("--list", action="store_true", help="name the studies and exit")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these studies")
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    args = parser.parse_args(argv)
    if args.list:
        for name, study in STUDIES.items():
            print(f"{name:24s} {(study.__doc__ or '').strip().splitlines()[0]}")
        return 0
    names = args.only or list(STUDIES)
    for name in names:
        if name not in STUDIES:
            print(f"error: {UnknownNameError('--only', name, STUDIES)}", file=sys.stderr)
            return 2
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    ctx = Context(out=args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in names:
        start = time.perf_counter()
        _merge(ctx.summary, STUDIES[name](ctx))
        atomic_write_json(args.out / "summary.json", ctx.summary)
        print(f"{name}: done in {time.perf_counter() - start:.1f} s", flush=True)
    print(f"wrote {args.out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
