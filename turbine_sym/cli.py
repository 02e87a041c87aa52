"""The ``turbine-sym`` command line (also ``python -m turbine_sym``).

Subcommands: ``turbines`` (the bundled turbines), ``degradation`` (the rotor degradation
models), ``optimum`` (lambda*, Cp*, K* of a turbine), ``cp-info`` (the optimum of a bare ROSCO
table), ``linearize`` (A, B, C, D, poles, zeros and DC gains at a list of gains), ``design``
(ESC amplitude and gain fitted to a turbine), ``simulate`` (one time-domain ESC run),
``predict`` (averaged prediction of where the ESC goes) and ``sweep`` (a grid of runs from a
TOML file into a resumable store). Every ESC setting is a flag named after its
:class:`~turbine_sym.ESCSettings` field, ``--`` + the field name with ``_`` written ``-``
(``psi_deg`` is ``--psi-deg``; ``--degradation`` takes the JSON form of a schedule;
``--wind`` and ``--sensors`` a JSON object or ``MODEL,NAME=VALUE,...``, e.g. ``--wind
turbulent,intensity=0.1,seed=2`` and ``--sensors lowpass,w_std=1e-3,sample_period=0.01``). A
degraded rotor is ``--degraded MODEL NAME=VALUE ...`` with any turbine.

Exit codes: 0 success; 1 a run stopped early (its status is printed; for ``sweep``, a
scenario of the sweep has no result, status ``integrator_failed`` or ``error``: the summary's
``failed`` counts them, while runs the ESC stopped early, ``left_cp_table`` ..., are results
a sweep maps, counted in its ``statuses``); 2 bad input (one line on stderr; ``--debug``,
anywhere on the line, shows the traceback); 130 interrupted by SIGINT (Ctrl-C), 143 by
SIGTERM (one line on stderr; nothing half-done is saved).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import sys
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from .arguments import StrictParser
from .control.controller import CONTROLLERS, ControllerParameter
from .control.objectives import OBJECTIVES
from .control.settings import ESCSettings
from .errors import NoSteadyStateError, TurbineSymError
from .interrupts import raise_if_interrupted, watching_signals
from .io import DuplicateKeyError, check_writable, unique_keys
from .plant.degradation import DEGRADATION_MODELS
from .plant.model import TurbineModel, build_model
from .plant.operating_point import OperatingPoint
from .plant.optimum import find_optimum
from .plant.turbine import PARAMETER_BOUNDS, Turbine
from .plant.turbine_file import (
    BUNDLED_TURBINES,
    DEFAULT_TURBINE,
    implausible,
    load_turbine,
    turbines,
)
from .validation import bounded
from .version import __version__

__all__ = ["main"]

DESCRIPTION = (
    "turbine-sym: analysis and simulation of extremum seeking control (ESC) of a wind "
    "turbine's K w^2 torque gain (Mulders, Gallo, Rotea). Optimum, exact linearization, "
    "ESC design, time-domain runs and averaged predictions for any bundled or user turbine."
)

#: The paper's five operating points, as multiples of K*.
PAPER_GAINS = (0.96, 0.98, 1.0, 1.02, 1.04)


class _UsageError(TurbineSymError, ValueError):
    """A command-line argument is malformed."""


class _Parser(StrictParser):
    def error(self, message: str):  # one line, exit code 2, no usage dump
        raise _UsageError(f"{self.prog}: {message}")


def field_help(cls: type) -> dict[str, str]:
    """One-line help per field, read from the ``Parameters`` section of ``cls``'s docstring
    (so the command line and the API describe each setting with the same words), with the
    docstring's markup (double backquotes, roles) turned into plain text."""
    doc = cls.__doc__ or ""
    section = doc.split("Parameters\n    ----------\n", 1)[-1].split("\n\n    ", 1)[0]
    found: dict[str, str] = {}
    names: list[str] = []
    for line in section.splitlines():
        head = re.match(r"^    (\w+(?:, \w+)*) : ", line)
        if head:
            names = head.group(1).split(", ")
            for name in names:
                found[name] = ""
        elif names and line.startswith("        "):
            for name in names:
                found[name] = (found[name] + " " + line.strip()).strip()
    return {name: _plain(text) for name, text in found.items()}


def _plain(text: str) -> str:
    """reStructuredText inline markup as plain text: ``x`` -> 'x', :func:`~a.b` -> b."""
    text = re.sub(r":\w+:`~?(?:[\w.]*\.)?([^`]+)`", r"\1", text)
    return re.sub(r"``([^`]+)``", r"'\1'", text)


def _flag(field: str) -> str:
    return "--" + field.replace("_", "-")


def _add_turbine_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("turbine")
    group.add_argument(
        "--turbine",
        metavar="NAME|FILE",
        help=f"bundled turbine ({', '.join(BUNDLED_TURBINES)}) or a turbine file (.toml); "
        f"default {DEFAULT_TURBINE}, the paper's direct-drive NREL 5-MW",
    )
    group.add_argument(
        "--cp-file",
        type=Path,
        metavar="FILE",
        help="a bare ROSCO Cp_Ct_Cq table instead of --turbine; needs --radius and --rotor-inertia",
    )
    for flag, unit, text in (
        ("--radius", "m", "rotor radius, with --cp-file"),
        ("--rotor-inertia", "kg m^2", "rotor inertia, with --cp-file"),
        (
            "--generator-inertia",
            "kg m^2",
            "generator inertia on the high-speed shaft (default 0), with --cp-file",
        ),
        ("--gearbox-ratio", "-", "gearbox ratio (default 1), with --cp-file"),
        ("--rho", "kg/m^3", "air density (default 1.225), with --cp-file"),
        ("--fine-pitch-deg", "deg", "fine pitch (default 0), with --cp-file"),
    ):
        group.add_argument(
            flag, type=float, metavar=unit.upper() if unit != "-" else "N", help=f"{text} ({unit})"
        )
    group.add_argument(
        "--degraded",
        nargs="+",
        metavar=("MODEL", "NAME=VALUE"),
        help=f"degrade the rotor's Cp by a model ({', '.join(DEGRADATION_MODELS)}; see "
        "'turbine-sym degradation'), e.g. --degraded cp_scale c=0.95",
    )


def _degradation(tokens: Sequence[str]) -> tuple[str, dict[str, float]]:
    """``MODEL NAME=VALUE ...`` of ``--degraded`` as a model name and its values."""
    model, *pairs = tokens
    values: dict[str, float] = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        try:
            value = float(text)
        except ValueError:
            sep = ""
        if not sep or not name:
            raise _UsageError(f"--degraded {model}: expected NAME=VALUE, got {pair!r}")
        if name in values:
            raise _UsageError(f"--degraded {model}: {name} given twice")
        values[name] = value
    return model, values


def _turbine(args: argparse.Namespace) -> Turbine:
    """The turbine of ``--turbine`` or ``--cp-file``, degraded as ``--degraded`` says."""
    turbine = _clean_turbine(args)
    if args.degraded:
        model, values = _degradation(args.degraded)
        return turbine.degraded(model, **values)
    return turbine


def _clean_turbine(args: argparse.Namespace) -> Turbine:
    """The turbine of ``--turbine``, or of ``--cp-file`` and its parameters."""
    extra = (
        "radius",
        "rotor_inertia",
        "generator_inertia",
        "gearbox_ratio",
        "rho",
        "fine_pitch_deg",
    )
    given = {k: getattr(args, k) for k in extra if getattr(args, k) is not None}
    if args.cp_file is None:
        if given:
            raise _UsageError(
                f"{', '.join(_flag(k) for k in given)} apply only with --cp-file; a turbine "
                "file carries its own parameters"
            )
        return load_turbine(args.turbine or DEFAULT_TURBINE)
    if args.turbine is not None:
        raise _UsageError(
            f"--turbine {args.turbine} and --cp-file {args.cp_file} exclude each other: give "
            "a turbine, or a bare table with its rotor's parameters"
        )
    missing = [_flag(k) for k in ("radius", "rotor_inertia") if k not in given]
    if missing:
        hint = (
            f"; for lambda*, Cp* and K* of a bare table: turbine-sym cp-info {args.cp_file} "
            "--radius R"
            if args.command == "optimum"
            else ""
        )
        raise _UsageError(
            f"{args.command} --cp-file {args.cp_file} needs {' and '.join(missing)}: a Cp "
            f"table does not say the rotor's size or inertia (or use --turbine with a turbine "
            f"file){hint}"
        )
    turbine = Turbine.from_cp_file(args.cp_file, **given)
    problem = implausible(turbine.rho, turbine.radius, turbine.inertia)
    if problem is not None:
        _, expected, got = problem
        raise _UsageError(f"--rotor-inertia {args.rotor_inertia:g}: expected {expected}, got {got}")
    return turbine


def _operating_arguments(parser: argparse.ArgumentParser, fields: Sequence[str]) -> None:
    """Flags for ``fields`` of ESCSettings, with their help, unit and default."""
    defaults = ESCSettings().as_dict()
    text = field_help(ESCSettings)
    kinds = {f.name: f.type for f in dataclasses.fields(ESCSettings)}
    group = parser.add_argument_group("ESC settings (defaults: the paper's)")
    for field in fields:
        default = defaults[field]
        help_text = text.get(field, "")
        if default is not None:
            help_text += (
                f" Default {default:g}."
                if isinstance(default, float)
                else (f" Default {default}." if not isinstance(default, bool) else "")
            )
        if "bool" in str(kinds[field]):
            group.add_argument(
                _flag(field),
                dest=field,
                action="store_true",
                default=argparse.SUPPRESS,
                help=help_text,
            )
            continue
        if field == "objective":
            help_text += f" Registered: {', '.join(OBJECTIVES)}."
        if field == "controller":
            help_text += f" Registered: {', '.join(CONTROLLERS)}."
        parse = {
            "controller": str,
            "controller_parameters": _json_object,
            "objective": str,
            "method": str,
            "scheme": str,
            "degradation": _json_object,
            "wind": _record_argument,
            "sensors": _record_argument,
        }
        kind = parse.get(field, float)
        group.add_argument(
            _flag(field),
            dest=field,
            type=kind,
            default=argparse.SUPPRESS,
            metavar="VALUE",
            help=help_text,
        )


#: ESC settings fields used by each run subcommand.
_RUN_FIELDS = [f.name for f in dataclasses.fields(ESCSettings)]
_POINT_FIELDS = ["V", "pitch_deg", "Td", "Kd"]
#: Fields of a time-domain run that the averaged prediction does not see: the solver's, the
#: low-pass corner (the averaged loop passes DC through it) and the run's inputs.
_RUN_ONLY_FIELDS = ("output_step", "method", "rtol", "atol", "omega_min", "step", "scheme")
_RUN_INPUT_FIELDS = ("degradation", "wind", "sensors")
_PREDICT_FIELDS = [
    field
    for field in _RUN_FIELDS
    if field not in (*_RUN_ONLY_FIELDS, *_RUN_INPUT_FIELDS, "omega_l")
]


def _settings(args: argparse.Namespace, fields: Sequence[str]) -> ESCSettings:
    """The settings file (if any) merged with the flags given, validated once."""
    flags = {field: getattr(args, field) for field in fields if hasattr(args, field)}
    path = getattr(args, "settings", None)
    if path is None:
        return ESCSettings.from_mapping(flags)
    return ESCSettings.from_mapping_of(path, ESCSettings.read_mapping(path), flags)


def _record_argument(text: str) -> dict:
    """A record setting (``--wind``, ``--sensors``): its JSON object, or the short form
    ``MODEL,NAME=VALUE,...`` (values read as JSON where they parse, else as strings), e.g.
    ``turbulent,intensity=0.1,seed=2``."""
    if text.lstrip().startswith("{"):
        return _json_object(text)
    model, *pairs = (part.strip() for part in text.split(","))
    record: dict[str, object] = {"model": model}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise argparse.ArgumentTypeError(f"expected NAME=VALUE after the model, got {pair!r}")
        if name.strip() in record:
            raise argparse.ArgumentTypeError(f"{name.strip()} given twice")
        try:
            record[name.strip()] = json.loads(value)
        except json.JSONDecodeError:
            record[name.strip()] = value.strip()
    return record


def _json_object(text: str) -> dict:
    """A JSON object given on the command line (``--degradation``)."""
    try:
        value = json.loads(text, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as err:
        raise argparse.ArgumentTypeError(f"expected a JSON object, {err.msg}") from None
    except DuplicateKeyError as err:
        raise argparse.ArgumentTypeError(f"expected each key once, {err}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {text!r}")
    return value


def _print(data: dict, as_json: bool, units: Mapping[str, str] | None = None) -> None:
    """Print ``data`` as one JSON object, or as aligned ``key value [unit]`` lines (never
    after an interrupt: a solver may have swallowed it and returned a wrong number)."""
    raise_if_interrupted()
    if as_json:
        print(json.dumps(data, allow_nan=False))
        return
    units = units or {}
    lines = dict(_text_lines(data))
    width = max(map(len, lines)) + 2
    for key, shown in lines.items():
        unit = f"  {units[key]}" if key in units else ""
        print(f"{key:{width}s}{shown}{unit}".rstrip())


def _text_lines(data: Mapping, prefix: str = "") -> Iterator[tuple[str, str]]:
    """``(key, shown value)`` per leaf of ``data``: nested mappings as ``key.name``, lists
    joined with semicolons, floats to six digits, None as ``-``."""
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            yield from _text_lines(value, f"{name}.")
        elif isinstance(value, (list, tuple)):
            yield name, "; ".join(_shown(v) for v in value) or "-"
        else:
            yield name, _shown(value)


def _shown(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None or value == {} or value == "":
        return "-"
    return str(value)


def _warn(flags: Sequence[str]) -> None:
    for flag in flags:
        print(f"warning: {flag}", file=sys.stderr)


def _model(args: argparse.Namespace) -> TurbineModel:
    return build_model(_turbine(args))


def _turbines_command(args: argparse.Namespace) -> int:
    listing = turbines()
    if args.json:
        print(json.dumps(listing))
    else:
        for name, text in listing.items():
            print(f"{name:16s}{text}")
    return 0


def _optimum_data(model: TurbineModel, V: float) -> dict:
    from .plant.steady_state import steady_rotor_speed

    turbine = model.turbine
    opt = find_optimum(model, OperatingPoint(V=V))
    omega = steady_rotor_speed(model, opt.K_star, V)
    power = float(model.power_outputs(omega, opt.K_star, V, turbine.fine_pitch)[1])
    data = {
        "turbine": turbine.name,
        "lambda_star": opt.tsr_star,
        "cp_star": opt.cp_star,
        "K_star": opt.K_star,
        "K_star_hss": turbine.gain_hss(opt.K_star),
        "K_star_nlp": opt.K_star_nlp,
        "routes_relative_difference": opt.relative_difference,
        "V": V,
        "omega_star": omega,
        "power_at_K_star_W": power,
    }
    if "region2_gain_hss_N_m_s2" in turbine.reference:
        data["published_region2_gain_hss"] = turbine.reference["region2_gain_hss_N_m_s2"]
    return data, turbine.limits.flags(omega, power)


def _parameter_source(p: ControllerParameter) -> str:
    """Where a controller parameter's value comes from, for listings."""
    if p.setting is not None:
        designed = ", designed for the turbine when unset" if p.designed else ""
        return f"the setting {p.setting}{designed}"
    return f"controller_parameters, default {p.default:g}"


def _controllers_command(args: argparse.Namespace) -> int:
    listing = {
        name: {
            "description": record.description,
            "source": record.source,
            "drives": list(record.drives),
            "averaged_map": record.averaged is not None,
            "states": {
                s.name: {"unit": s.unit, "description": s.description} for s in record.states
            },
            "parameters": {
                p.name: {
                    "unit": p.unit,
                    "valid": [p.low, p.high],
                    "default": p.default,
                    "designed": p.designed,
                    "setting": p.setting,
                    "from": _parameter_source(p),
                    "description": p.description,
                }
                for p in record.parameters
            },
        }
        for name, record in CONTROLLERS.items()
    }
    if args.json:
        print(json.dumps(listing))
        return 0
    for name, entry in listing.items():
        averaged = "averaged prediction" if entry["averaged_map"] else "no averaged prediction"
        print(f"{name}: {entry['description']} (drives {', '.join(entry['drives'])}; {averaged})")
        for state, s in entry["states"].items():
            print(f"    state {state} ({s['unit']}): {s['description']}")
        for parameter, p in entry["parameters"].items():
            print(
                f"    parameter {parameter} ({p['unit']}): {p['description']}; valid "
                f"{p['valid'][0]:g} to {p['valid'][1]:g}; from {p['from']}"
            )
        print(f"    source: {entry['source']}")
    return 0


def _degradation_command(args: argparse.Namespace) -> int:
    listing = {
        name: {
            "description": record.description,
            "source": record.source,
            "parameters": {
                p.name: {
                    "unit": p.unit,
                    "valid": [p.low, p.high],
                    "clean": p.clean,
                    "literature_range": list(p.realistic),
                    "description": p.description,
                }
                for p in record.parameters
            },
        }
        for name, record in DEGRADATION_MODELS.items()
    }
    if args.json:
        print(json.dumps(listing))
        return 0
    for name, entry in listing.items():
        print(f"{name}: {entry['description']}")
        for parameter, p in entry["parameters"].items():
            print(
                f"    {parameter} ({p['unit']}): {p['description']}; valid {p['valid'][0]:g} to "
                f"{p['valid'][1]:g}, clean {p['clean']:g}, literature {p['literature_range'][0]:g} "
                f"to {p['literature_range'][1]:g}"
            )
        print(f"    source: {entry['source']}")
    return 0


def _optimum_command(args: argparse.Namespace) -> int:
    V = _settings(args, ["V"]).V
    data, flags = _optimum_data(_model(args), V)
    if args.degraded:
        clean = find_optimum(build_model(_clean_turbine(args)), OperatingPoint(V=V))
        data["K_star_over_clean"] = data["K_star"] / clean.K_star
        data["lambda_star_clean"] = clean.tsr_star
    _warn(flags)
    _print({**data, "flags": flags} if args.json else data, args.json)
    return 0


#: I / (rho R^5) of the model cp-info builds: lambda*, Cp* and K* do not depend on the
#: inertia (the steady state does not), so any plausible value gives the same answer; this
#: one is the NREL 5-MW's.
_CP_INFO_INERTIA_RATIO = 0.032


def _cp_info_command(args: argparse.Namespace) -> int:
    low, high, unit, _ = PARAMETER_BOUNDS["radius"]
    radius = bounded("--radius", args.radius, low, high, unit)
    turbine = Turbine.from_cp_file(
        args.file,
        radius=radius,
        rotor_inertia=_CP_INFO_INERTIA_RATIO * args.rho * radius**5,
        rho=args.rho,
        fine_pitch_deg=args.fine_pitch_deg,
    )
    opt = find_optimum(build_model(turbine))
    data = {
        "file": str(args.file),
        "lambda_star": opt.tsr_star,
        "cp_star": opt.cp_star,
        "K_star": opt.K_star,
        "K_star_nlp": opt.K_star_nlp,
    }
    _print(data, args.json)
    return 0


def _gains(args: argparse.Namespace, K_star: float) -> np.ndarray:
    if args.gain_range is not None:
        if args.gains is not None:
            raise _UsageError("--gains and --gain-range exclude each other")
        low, high, count = args.gain_range
        single = count == 1 and low == high
        if not (single or 2 <= count <= 10_000) or count != int(count) or not 0 < low <= high:
            raise _UsageError(
                "--gain-range: expected LOW HIGH COUNT with 0 < LOW <= HIGH and COUNT an "
                f"integer in [2, 10000] (1 only with LOW = HIGH), got {low:g} {high:g} {count:g}"
            )
        ratios = np.linspace(low, high, int(count))
    else:
        ratios = np.array(PAPER_GAINS if args.gains is None else args.gains, dtype=float)
        if ratios.size == 0 or np.any(~np.isfinite(ratios)) or np.any(ratios <= 0):
            raise _UsageError(f"--gains: expected ratios K/K* > 0, got {args.gains}")
    return ratios * K_star


def _linearize_command(args: argparse.Namespace) -> int:
    import control

    from .linear.linearization import linearize

    model = _model(args)
    op = _settings(args, _POINT_FIELDS).operating_point
    K_star = find_optimum(model, op).K_star
    rows = []
    try:
        linearizations = linearize(model, _gains(args, K_star), op, objective=args.objective)
    except NoSteadyStateError as err:
        given = "--gain-range" if args.gain_range is not None else "--gains"
        raise NoSteadyStateError(f"{given}: a gain has no steady state ({err})") from None
    for lin in linearizations:
        outputs = {}
        for name in lin.outputs:
            single = lin.output(name).statespace()
            outputs[name] = {
                "C": lin.output(name).C.tolist(),
                "D": lin.output(name).D.tolist(),
                "zeros": [[z.real, z.imag] for z in np.sort_complex(control.zeros(single))],
                "dc_gain": float(lin.output(name).dc_gain()[0]),
            }
        rows.append(
            {
                "K_over_Kstar": lin.K / K_star,
                "K": lin.K,
                "omega_bar": lin.omega_bar,
                "states": list(lin.states),
                "A": lin.A.tolist(),
                "B": lin.B.tolist(),
                "poles": [[p.real, p.imag] for p in np.linalg.eigvals(lin.A)],
                "outputs": outputs,
                "flags": list(lin.flags),
            }
        )
    _warn([f"K = {row['K_over_Kstar']:.4f} K*: {flag}" for row in rows for flag in row["flags"]])
    if args.json:
        print(
            json.dumps(
                {"turbine": model.turbine.name, "V": op.V, "K_star": K_star, "linearizations": rows}
            )
        )
        return 0
    raise_if_interrupted()
    print(f"{model.turbine.name}, V = {op.V:g} m/s, K* = {K_star:.6e} N m s^2")
    for row in rows:
        print(
            f"K = {row['K_over_Kstar']:.4f} K* = {row['K']:.6g} N m s^2, "
            f"w_bar = {row['omega_bar']:.6f} rad/s, states {', '.join(row['states'])}"
        )
        poles = ", ".join(_complex(*p) for p in row["poles"])
        print(f"    A = {_matrix(row['A'])}  B = {_matrix(row['B'])}  poles (1/s): {poles}")
        for name, out in row["outputs"].items():
            zeros = ", ".join(_complex(*z) for z in out["zeros"]) or "none"
            print(
                f"    {name}: C = {_matrix(out['C'])}  D = {out['D'][0][0]:.6g}  "
                f"DC gain = {out['dc_gain']:.6g}  zeros (1/s): {zeros}"
            )
    return 0


def _matrix(values: Sequence) -> str:
    """A matrix or vector to six digits, rows separated by ``;``: ``[a, b; c, d]``."""
    rows = np.atleast_2d(np.asarray(values, dtype=float))
    if rows.shape[1] == 1:
        rows = rows.T
    return "[" + "; ".join(", ".join(f"{v:.6g}" for v in row) for row in rows) + "]"


def _complex(real: float, imag: float) -> str:
    return f"{real:.4g}" if imag == 0 else f"{real:.4g}{imag:+.4g}j"


def _design_command(args: argparse.Namespace) -> int:
    from .linear.design import ESCDesign, design_esc

    model = _model(args)
    settings = _settings(args, _RUN_FIELDS)
    K_star = find_optimum(model, settings.operating_point).K_star
    design = design_esc(model, settings, K_star=K_star)
    _print(
        {
            "turbine": model.turbine.name,
            "V": settings.V,
            "pitch_deg": math.degrees(settings.operating_point.pitch(model.turbine)),
            "omega_d": settings.omega_d,
            "K_star": K_star,
            "objective": settings.objective,
            **design.as_dict(),
        },
        args.json,
        {
            "V": "m/s",
            "pitch_deg": "deg",
            "omega_d": "rad/s",
            "K_star": "N m s^2",
            **ESCDesign.UNITS,
        },
    )
    return 0


#: Figure formats of ``simulate --plot``: file suffix -> Matplotlib format.
_PLOT_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def _simulate_command(args: argparse.Namespace) -> int:
    from .simulation.simulate import simulate_esc

    for path in (args.save, args.plot):
        if path is not None:
            check_writable(path)
    if args.plot is not None and args.plot.suffix.lower() not in _PLOT_FORMATS:
        raise _UsageError(
            f"--plot {args.plot}: expected a file ending in {', '.join(_PLOT_FORMATS)}"
        )
    if args.save is not None and args.save.suffix.lower() != ".npz":
        raise _UsageError(f"--save {args.save}: expected a file ending in .npz (a saved run)")
    settings = _settings(args, _RUN_FIELDS)
    model = _model(args)
    result = simulate_esc(model, settings)
    if args.save:
        result.save(args.save)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from .io import atomic_write

        axes, _ = result.plot()
        kind = _PLOT_FORMATS[args.plot.suffix.lower()]
        atomic_write(args.plot, lambda s: axes[0].figure.savefig(s, format=kind, dpi=120))
    _warn(result.flags)
    _print(result.summary(), args.json)
    return 0 if result.status == "ok" else 1


def _predict_command(args: argparse.Namespace) -> int:
    from .linear.averaging import predict_convergence

    settings = _settings(args, _PREDICT_FIELDS)
    given = [field for field in _RUN_INPUT_FIELDS if getattr(settings, field) is not None]
    if given:
        raise _UsageError(
            f"predict: settings file {args.settings} sets {', '.join(given)}: the averaged "
            "prediction is for constant wind, clean rotor and ideal sensors; use simulate"
        )
    model = _model(args)
    K_star = find_optimum(model, settings.operating_point).K_star
    prediction = predict_convergence(model, settings, K_star=K_star)
    _warn(prediction.flags)
    _print(
        {"turbine": model.turbine.name, "V": settings.V, "K_star": K_star, **prediction.summary()},
        args.json,
    )
    return 0


def _sweep_command(args: argparse.Namespace) -> int:
    from .sweeps import sweep

    check_writable(args.out / "sweep.json")
    if args.workers is not None and args.scheduler is not None:
        raise _UsageError("--workers and --scheduler exclude each other")
    try:
        summary = sweep(
            args.config,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=False if args.no_progress else None,
        )
    except ImportError as err:
        raise _UsageError(
            f"--scheduler needs dask.distributed ({err}); pip install 'turbine_sym[dask]'"
        ) from None
    _print(summary.as_dict(), args.json)
    return 0 if summary.failed == 0 else 1


def _subcommand(
    commands, name: str, run: Callable, text: str, *, turbine: bool = True, json_flag: bool = True
) -> argparse.ArgumentParser:
    parser = commands.add_parser(name, help=text, description=text)
    if turbine:
        _add_turbine_arguments(parser)
    if json_flag:
        parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)
    return parser


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="turbine-sym", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"turbine-sym {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show tracebacks (anywhere on the line)"
    )
    commands = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, metavar="COMMAND"
    )
    _subcommand(commands, "turbines", _turbines_command, "list the bundled turbines", turbine=False)
    _subcommand(
        commands,
        "controllers",
        _controllers_command,
        "list the registered controllers: states, parameters, units, sources",
        turbine=False,
    )
    _subcommand(
        commands,
        "degradation",
        _degradation_command,
        "list the rotor degradation models: parameters, units, ranges, sources",
        turbine=False,
    )
    optimum = _subcommand(
        commands,
        "optimum",
        _optimum_command,
        "lambda*, Cp*, K* (both shafts) of a turbine, by two Ipopt routes",
    )
    _operating_arguments(optimum, ["V"])
    info = _subcommand(
        commands,
        "cp-info",
        _cp_info_command,
        "lambda*, Cp* and K* of a bare ROSCO Cp table",
        turbine=False,
    )
    info.add_argument("file", type=Path, help="ROSCO Cp_Ct_Cq table")
    info.add_argument(
        "--radius",
        type=float,
        required=True,
        metavar="M",
        help="rotor radius (m); K* scales with R^5",
    )
    info.add_argument(
        "--rho",
        type=float,
        default=1.225,
        metavar="KG/M^3",
        help="air density (kg/m^3), default 1.225",
    )
    info.add_argument(
        "--fine-pitch-deg",
        type=float,
        default=0.0,
        metavar="DEG",
        help="fine pitch (deg), default 0",
    )
    lin = _subcommand(
        commands,
        "linearize",
        _linearize_command,
        "exact A, B, C, D, poles, zeros and DC gains at gains K/K*",
    )
    lin.add_argument(
        "--gains",
        type=float,
        nargs="+",
        metavar="RATIO",
        help="gains over K* (default the paper's five: "
        + ", ".join(f"{g:g}" for g in PAPER_GAINS)
        + ")",
    )
    lin.add_argument(
        "--gain-range",
        type=float,
        nargs=3,
        metavar=("LOW", "HIGH", "COUNT"),
        help="COUNT gains from LOW to HIGH times K*, both included (instead of --gains)",
    )
    lin.add_argument(
        "--objective",
        choices=sorted(OBJECTIVES),
        default=None,
        help="an objective's system (default: the plant, outputs P_r and P_g)",
    )
    _operating_arguments(lin, _POINT_FIELDS)
    design = _subcommand(
        commands,
        "design",
        _design_command,
        "ESC amplitude and gain fitted to the turbine (kappa from ESC on P_r at its phase "
        "compensation, for every objective), with the ripples of --objective",
    )
    _operating_arguments(
        design,
        [
            "objective",
            "log_power",
            "omega_d",
            "omega_h",
            "omega_l",
            "objective_scale",
            *_POINT_FIELDS,
        ],
    )
    for name, run, text in (
        ("simulate", _simulate_command, "one time-domain ESC run"),
        ("predict", _predict_command, "averaged prediction of where the ESC converges"),
    ):
        sub = _subcommand(commands, name, run, text)
        sub.add_argument(
            "--settings",
            type=Path,
            metavar="FILE",
            help="JSON file of ESC settings; flags given override it",
        )
        _operating_arguments(sub, _RUN_FIELDS if name == "simulate" else _PREDICT_FIELDS)
        if name == "simulate":
            sub.add_argument("--save", type=Path, metavar="FILE", help="save the run (a .npz file)")
            sub.add_argument(
                "--plot",
                type=Path,
                metavar="FILE",
                help="save a figure of the run (.png, .pdf or .svg)",
            )
    runs = _subcommand(
        commands,
        "sweep",
        _sweep_command,
        "run a grid of ESC settings (a TOML file) into a resumable, labelled store",
        turbine=False,
    )
    runs.add_argument(
        "config",
        type=Path,
        help="sweep file (TOML): top-level turbine (bundled name or file) and trajectory_step "
        "(s, default 100), [grid] lists of values for any ESC settings field (their product "
        "is swept), [settings] fixed values; runs use method 'fast' unless it says otherwise",
    )
    runs.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="store folder (Zarr): finished runs are kept, a rerun runs only what is missing; "
        "open it with turbine_sym.open_sweep(DIR)",
    )
    runs.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"worker processes on this machine (default one per core: {os.cpu_count()})",
    )
    runs.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on this dask.distributed scheduler (tcp://host:port) instead",
    )
    runs.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str or None
        The arguments after the program's name; None: ``sys.argv[1:]``. ``--debug`` may be
        anywhere among them.

    Returns
    -------
    int
        The exit code: 0 success, 1 a run stopped early (for ``sweep``: a scenario of the
        sweep has no result, status ``integrator_failed`` or ``error``), 2 bad input (one
        line on stderr,
        or the traceback with ``--debug``), 128 + the signal number when interrupted.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = _negative_values_attached([a for a in argv if a != "--debug"])
    try:
        with watching_signals(stop=True):
            args, unknown = _parser().parse_known_args(argv)
            if unknown:
                raise _UsageError(
                    f"turbine-sym {args.command}: unrecognized arguments: {' '.join(unknown)} "
                    f"(see turbine-sym {args.command} --help)"
                )
            return args.run(args)
    except TurbineSymError as err:
        if debug:
            traceback.print_exc()
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        if debug:
            traceback.print_exc()
        print(f"{err or 'interrupted'}: stopped, nothing half-done was saved", file=sys.stderr)
        return getattr(err, "exit_code", 130)


#: A negative number in exponent notation, which argparse takes for an option (-1e1, -4e4).
_NEGATIVE_EXPONENT = re.compile(r"-(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _negative_values_attached(argv: list[str]) -> list[str]:
    """``--flag -1e1`` as ``--flag=-1e1``, so that argparse reads the value as one."""
    out: list[str] = []
    for token in argv:
        previous = out[-1] if out else ""
        if (
            _NEGATIVE_EXPONENT.fullmatch(token)
            and previous.startswith("--")
            and "=" not in previous
        ):
            out[-1] = f"{previous}={token}"
        else:
            out.append(token)
    return out


if __name__ == "__main__":
    sys.exit(main())
