"""turbine_sym: symbolic analysis and simulation of extremum seeking control of a wind
turbine's K w^2 torque gain, on CasADi.

Start with :func:`load_turbine` (or :func:`turbines` for the bundled ones) and
:func:`build_model`, then :func:`find_optimum`, :func:`linearize`, :func:`simulate_esc` and
:func:`predict_convergence`; :func:`sweep` and :func:`open_sweep` for parameter sweeps. The
exact SymPy linearizations and their proofs are :func:`plant_linearization`,
:func:`prhat_linearization`, :func:`objective_linearization` and :func:`verify`
(``turbine_sym.linear.symbolic`` holds the rest).

Importing the package is quick: the errors and the version load with it, every other name
loads its module (and the packages that module needs: SciPy, python-control, xarray, zarr,
SymPy, ...) the first time it is used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .code_digest import code_digest
from .errors import (
    CpFileError,
    InputFileError,
    NoAveragedMapError,
    NoOptimumError,
    NoSteadyStateError,
    ParameterError,
    ParameterTypeError,
    SettingsError,
    SettingsFileError,
    SolverError,
    SweepStoreError,
    TurbineFileError,
    TurbineSymError,
    UnknownNameError,
)
from .version import __version__

if TYPE_CHECKING:
    from .plant.turbine import Turbine

#: Exported names whose modules load on first use, and the module each is defined in.
_LAZY = {
    "AveragedMap": "turbine_sym.control.controller",
    "Controller": "turbine_sym.control.controller",
    "ControllerParameter": "turbine_sym.control.controller",
    "CONTROLLERS": "turbine_sym.control.controller",
    "ControllerState": "turbine_sym.control.controller",
    "get_controller": "turbine_sym.control.controller",
    "LawSymbols": "turbine_sym.control.controller",
    "register_controller": "turbine_sym.control.controller",
    "esc_loop": "turbine_sym.control.esc",
    "ESCLoop": "turbine_sym.control.esc",
    "objective_system": "turbine_sym.control.objective_system",
    "ObjectiveSystem": "turbine_sym.control.objective_system",
    "FilterState": "turbine_sym.control.objectives",
    "get_objective": "turbine_sym.control.objectives",
    "Objective": "turbine_sym.control.objectives",
    "OBJECTIVES": "turbine_sym.control.objectives",
    "register_objective": "turbine_sym.control.objectives",
    "register_sensor_model": "turbine_sym.control.sensors",
    "SENSOR_MODELS": "turbine_sym.control.sensors",
    "SensorModel": "turbine_sym.control.sensors",
    "Sensors": "turbine_sym.control.sensors",
    "ESCSettings": "turbine_sym.control.settings",
    "best_phase": "turbine_sym.linear.averaging",
    "convergence_map": "turbine_sym.linear.averaging",
    "ConvergencePrediction": "turbine_sym.linear.averaging",
    "predict_convergence": "turbine_sym.linear.averaging",
    "closed_form": "turbine_sym.linear.closed_form",
    "ClosedForm": "turbine_sym.linear.closed_form",
    "max_relative_difference": "turbine_sym.linear.closed_form",
    "design_esc": "turbine_sym.linear.design",
    "ESCDesign": "turbine_sym.linear.design",
    "resolve_settings": "turbine_sym.linear.design",
    "dither_loss": "turbine_sym.linear.dither",
    "DitherLoss": "turbine_sym.linear.dither",
    "BodeData": "turbine_sym.linear.linearization",
    "bode_data": "turbine_sym.linear.linearization",
    "dither_response": "turbine_sym.linear.linearization",
    "Linearization": "turbine_sym.linear.linearization",
    "linearize": "turbine_sym.linear.linearization",
    "objective_matrices": "turbine_sym.linear.linearization",
    "pg_zero": "turbine_sym.linear.linearization",
    "pg_zero_crossing_gain": "turbine_sym.linear.linearization",
    "phase_compensation": "turbine_sym.linear.linearization",
    "CpSurface": "turbine_sym.plant.cp_surface",
    "CpTable": "turbine_sym.plant.cp_surface",
    "read_rosco_cp": "turbine_sym.plant.cp_surface",
    "write_rosco_cp": "turbine_sym.plant.cp_surface",
    "Degradation": "turbine_sym.plant.degradation",
    "DEGRADATION_MODELS": "turbine_sym.plant.degradation",
    "DegradationModel": "turbine_sym.plant.degradation",
    "DegradationSchedule": "turbine_sym.plant.degradation",
    "register_degradation": "turbine_sym.plant.degradation",
    "optimum_drift": "turbine_sym.plant.drift",
    "OptimumDrift": "turbine_sym.plant.drift",
    "build_model": "turbine_sym.plant.model",
    "TurbineModel": "turbine_sym.plant.model",
    "OperatingPoint": "turbine_sym.plant.operating_point",
    "find_optimum": "turbine_sym.plant.optimum",
    "Optimum": "turbine_sym.plant.optimum",
    "gain_of_tsr": "turbine_sym.plant.steady_state",
    "steady_rotor_speed": "turbine_sym.plant.steady_state",
    "RegionLimits": "turbine_sym.plant.turbine",
    "Turbine": "turbine_sym.plant.turbine",
    "load_turbine": "turbine_sym.plant.turbine_file",
    "read_turbine_file": "turbine_sym.plant.turbine_file",
    "turbines": "turbine_sym.plant.turbine_file",
    "register_wind_model": "turbine_sym.plant.wind",
    "Wind": "turbine_sym.plant.wind",
    "WIND_MODELS": "turbine_sym.plant.wind",
    "WindFileError": "turbine_sym.plant.wind",
    "WindModel": "turbine_sym.plant.wind",
    "WindParameter": "turbine_sym.plant.wind",
    "ESCResult": "turbine_sym.simulation.result",
    "ResultFileError": "turbine_sym.simulation.result",
    "STATUSES": "turbine_sym.simulation.result",
    "INTEGRATORS": "turbine_sym.simulation.simulate",
    "simulate_esc": "turbine_sym.simulation.simulate",
    "open_sweep": "turbine_sym.sweeps",
    "read_sweep_config": "turbine_sym.sweeps",
    "sweep": "turbine_sym.sweeps",
    "SweepConfig": "turbine_sym.sweeps",
    "SweepSummary": "turbine_sym.sweeps",
    "objective_linearization": "turbine_sym.linear.symbolic",
    "ObjectiveLinearization": "turbine_sym.linear.symbolic",
    "plant_linearization": "turbine_sym.linear.symbolic",
    "PlantLinearization": "turbine_sym.linear.symbolic",
    "prhat_linearization": "turbine_sym.linear.symbolic",
    "Verification": "turbine_sym.linear.symbolic_proofs",
    "verify": "turbine_sym.linear.symbolic_proofs",
}


def __getattr__(name: str):
    """Import the module of a lazily exported name the first time the name is used."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'turbine_sym' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def nrel5mw() -> Turbine:
    """The paper's direct-drive NREL 5-MW, the default turbine.

    Returns
    -------
    Turbine
        ``load_turbine("nrel5mw")``.
    """
    from .plant.turbine_file import load_turbine

    return load_turbine("nrel5mw")


__all__ = [
    "CONTROLLERS",
    "DEGRADATION_MODELS",
    "INTEGRATORS",
    "OBJECTIVES",
    "SENSOR_MODELS",
    "STATUSES",
    "WIND_MODELS",
    "AveragedMap",
    "BodeData",
    "ClosedForm",
    "Controller",
    "ControllerParameter",
    "ControllerState",
    "ConvergencePrediction",
    "CpFileError",
    "CpSurface",
    "CpTable",
    "Degradation",
    "DegradationModel",
    "DegradationSchedule",
    "DitherLoss",
    "ESCDesign",
    "ESCLoop",
    "ESCResult",
    "ESCSettings",
    "FilterState",
    "InputFileError",
    "LawSymbols",
    "Linearization",
    "NoAveragedMapError",
    "NoOptimumError",
    "NoSteadyStateError",
    "Objective",
    "ObjectiveLinearization",
    "ObjectiveSystem",
    "OperatingPoint",
    "Optimum",
    "OptimumDrift",
    "ParameterError",
    "ParameterTypeError",
    "PlantLinearization",
    "RegionLimits",
    "ResultFileError",
    "SensorModel",
    "Sensors",
    "SettingsError",
    "SettingsFileError",
    "SolverError",
    "SweepConfig",
    "SweepStoreError",
    "SweepSummary",
    "Turbine",
    "TurbineFileError",
    "TurbineModel",
    "TurbineSymError",
    "UnknownNameError",
    "Verification",
    "Wind",
    "WindFileError",
    "WindModel",
    "WindParameter",
    "__version__",
    "best_phase",
    "bode_data",
    "build_model",
    "closed_form",
    "code_digest",
    "convergence_map",
    "design_esc",
    "dither_loss",
    "dither_response",
    "esc_loop",
    "find_optimum",
    "gain_of_tsr",
    "get_controller",
    "get_objective",
    "linearize",
    "load_turbine",
    "max_relative_difference",
    "nrel5mw",
    "objective_linearization",
    "objective_matrices",
    "objective_system",
    "open_sweep",
    "optimum_drift",
    "pg_zero",
    "pg_zero_crossing_gain",
    "phase_compensation",
    "plant_linearization",
    "predict_convergence",
    "prhat_linearization",
    "read_rosco_cp",
    "read_sweep_config",
    "read_turbine_file",
    "register_controller",
    "register_degradation",
    "register_objective",
    "register_sensor_model",
    "register_wind_model",
    "resolve_settings",
    "simulate_esc",
    "steady_rotor_speed",
    "sweep",
    "turbines",
    "verify",
    "write_rosco_cp",
]
