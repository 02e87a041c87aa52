"""The ``turbine-sym`` command line.

Subcommands: ``cp-info`` (optimum of any ROSCO table), ``simulate`` (one ESC run) and
``predict`` (averaged convergence prediction). Bad input ends with exit code 2 and one line on
stderr; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import TurbineSymError
from .esc import ESCSettings
from .model import build_model
from .objectives import OBJECTIVES
from .optimum import find_optimum
from .turbine import NREL5MW_INERTIA, Turbine, nrel5mw

__all__ = ["main"]


class _UsageError(TurbineSymError, ValueError):
    """A command-line argument is malformed."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit code 2, no usage dump
        raise _UsageError(f"{self.prog}: {message}")


def _turbine(args: argparse.Namespace, path: Path | None) -> Turbine:
    """The turbine of a Cp file and the turbine arguments, or the embedded NREL 5-MW."""
    if path is None:
        return nrel5mw()
    return Turbine.from_cp_file(
        path,
        radius=args.radius,
        inertia=args.inertia,
        rho=args.rho,
        fine_pitch=math.radians(args.pitch),
    )


def _cp_info(args: argparse.Namespace) -> int:
    opt = find_optimum(build_model(_turbine(args, args.file)))
    data = {"lambda_star": opt.tsr_star, "cp_star": opt.cp_star, "K_star": opt.K_star}
    if args.json:
        print(json.dumps(data))
    else:
        print(f"file        {args.file}")
        print(f"lambda*     {opt.tsr_star:.6f}")
        print(f"Cp*         {opt.cp_star:.6f}")
        print(f"K*          {opt.K_star:.6e} N m s^2")
        print(
            f"K* (NLP)    {opt.K_star_nlp:.6e} N m s^2 (relative difference "
            f"{opt.relative_difference:.1e})"
        )
    return 0


#: Run flags: (flag, ESCSettings field, type, help). Unset flags keep the settings file's
#: value, or the paper's default.
_RUN_FLAGS = [
    ("--objective", "objective", str, f"one of {', '.join(OBJECTIVES)}"),
    ("--psi", "psi_deg", float, "demodulation phase (deg)"),
    ("--omega-d", "omega_d", float, "dither frequency (rad/s)"),
    ("--amplitude", "amplitude", float, "dither amplitude Ad (N m s^2)"),
    ("--kappa", "kappa", float, "integrator gain"),
    ("--omega-h", "omega_h", float, "high-pass corner (rad/s); wd/5 by default"),
    ("--omega-l", "omega_l", float, "low-pass corner (rad/s); 2 wd by default"),
    ("--K0", "K_tilde0_over_Kstar", float, "K_tilde(0) / K*"),
    ("--t-on", "t_on", float, "switch-on time (s)"),
    ("--T", "horizon", float, "horizon (s)"),
    ("--V", "V", float, "wind speed (m/s)"),
    ("--Td", "Td", float, "filtered-derivative time constant (s)"),
    ("--Kd", "Kd", float, "filtered-derivative gain (-)"),
    ("--output-step", "output_step", float, "output step (s)"),
]


def _settings(args: argparse.Namespace) -> ESCSettings:
    """ESC settings: the settings file (if any), overridden by the flags given."""
    mapping = ESCSettings.from_file(args.settings).as_dict() if args.settings else {}
    for _, field, _, _ in _RUN_FLAGS:
        if hasattr(args, field):
            mapping[field] = getattr(args, field)
    return ESCSettings.from_mapping(mapping)


def _print_result(data: dict, as_json: bool) -> int:
    """Print ``data`` as one JSON object or as aligned ``key value`` lines; exit code 0."""
    if as_json:
        print(json.dumps(data))
    else:
        width = max(map(len, data)) + 2
        for key, value in data.items():
            print(f"{key:{width}s}{value}")
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .simulate import simulate_esc

    settings = _settings(args)
    model = build_model(_turbine(args, args.cp_file))
    result = simulate_esc(model, settings)
    if args.save:
        result.save(args.save)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from .io import atomic_write

        axes, _ = result.plot()
        atomic_write(args.plot, lambda s: axes[0].figure.savefig(s, format="png", dpi=120))
    return _print_result({**result.summary(), "K_star": result.K_star}, args.json)


def _predict(args: argparse.Namespace) -> int:
    from .averaging import predict_convergence

    settings = _settings(args)
    model = build_model(_turbine(args, args.cp_file))
    K_star = find_optimum(model, settings.V).K_star
    prediction = predict_convergence(model, settings, K_star=K_star)
    return _print_result(prediction.summary(), args.json)


def _add_run_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = ESCSettings().as_dict()
    parser.add_argument("--settings", type=Path, help="JSON file of ESC settings")
    for flag, field, kind, text in _RUN_FLAGS:
        default = defaults[field]
        if default is not None:
            text += (
                f"; default {default:g}" if isinstance(default, float) else f"; default {default}"
            )
        parser.add_argument(
            flag, dest=field, type=kind, default=argparse.SUPPRESS, metavar="VALUE", help=text
        )
    parser.add_argument("--cp-file", type=Path, default=None, help="ROSCO Cp table (NREL 5-MW)")
    _add_turbine_arguments(parser, radius_required=False)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _add_turbine_arguments(parser: argparse.ArgumentParser, radius_required: bool) -> None:
    parser.add_argument(
        "--radius",
        type=float,
        required=radius_required,
        default=None if radius_required else 63.0,
        help="rotor radius R (m)",
    )
    parser.add_argument("--rho", type=float, default=1.225, help="air density (kg/m^3)")
    parser.add_argument("--pitch", type=float, default=0.0, help="fine pitch (deg)")
    parser.add_argument(
        "--inertia",
        type=float,
        default=NREL5MW_INERTIA,
        help="rotor + generator inertia (kg m^2); K* does not depend on it",
    )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="turbine-sym", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    info = commands.add_parser("cp-info", help="lambda*, Cp* and K* of a ROSCO Cp table")
    info.add_argument("file", type=Path)
    _add_turbine_arguments(info, radius_required=True)
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(run=_cp_info)
    sim = commands.add_parser("simulate", help="one time-domain ESC run")
    _add_run_arguments(sim)
    sim.add_argument("--save", type=Path, help="save the run (.npz)")
    sim.add_argument("--plot", type=Path, help="save a figure of the run (.png)")
    sim.set_defaults(run=_simulate)
    pred = commands.add_parser("predict", help="averaged prediction of where ESC converges")
    _add_run_arguments(pred)
    pred.set_defaults(run=_predict)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 2 bad input)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        args = _parser().parse_args(argv)
        return args.run(args)
    except TurbineSymError as err:
        if debug:
            raise
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
