"""turbine_sym: symbolic analysis and simulation of extremum seeking control of a wind
turbine's K w^2 torque gain, on CasADi.

Start with :func:`load_turbine` (or :func:`turbines` for the bundled ones) and
:func:`build_model`, then :func:`find_optimum`, :func:`linearize`, :func:`simulate_esc` and
:func:`predict_convergence`; :func:`sweep` and :func:`open_sweep` for parameter sweeps. The
exact SymPy linearizations and their proofs, :func:`plant_linearization`,
:func:`prhat_linearization`, :func:`objective_linearization` and :func:`verify`, load on
first use (``turbine_sym.linear.symbolic`` holds the rest).
"""

from .code_digest import code_digest
from .control.controller import (
    CONTROLLERS,
    AveragedMap,
    Controller,
    ControllerParameter,
    ControllerState,
    LawSymbols,
    get_controller,
    register_controller,
)
from .control.esc import ESCLoop, esc_loop
from .control.objective_system import ObjectiveSystem, objective_system
from .control.objectives import (
    OBJECTIVES,
    FilterState,
    Objective,
    get_objective,
    register_objective,
)
from .control.sensors import SENSOR_MODELS, SensorModel, Sensors, register_sensor_model
from .control.settings import ESCSettings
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
from .linear.averaging import (
    ConvergencePrediction,
    best_phase,
    convergence_map,
    predict_convergence,
)
from .linear.closed_form import ClosedForm, closed_form, max_relative_difference
from .linear.design import ESCDesign, design_esc, resolve_settings
from .linear.dither import DitherLoss, dither_loss
from .linear.linearization import (
    BodeData,
    Linearization,
    bode_data,
    dither_response,
    linearize,
    objective_matrices,
    pg_zero,
    pg_zero_crossing_gain,
    phase_compensation,
)
from .plant.cp_surface import CpSurface, CpTable, read_rosco_cp, write_rosco_cp
from .plant.degradation import (
    DEGRADATION_MODELS,
    Degradation,
    DegradationModel,
    DegradationSchedule,
    register_degradation,
)
from .plant.drift import OptimumDrift, optimum_drift
from .plant.model import TurbineModel, build_model
from .plant.operating_point import OperatingPoint
from .plant.optimum import Optimum, find_optimum
from .plant.steady_state import gain_of_tsr, steady_rotor_speed
from .plant.turbine import RegionLimits, Turbine
from .plant.turbine_file import load_turbine, read_turbine_file, turbines
from .plant.wind import (
    WIND_MODELS,
    Wind,
    WindFileError,
    WindModel,
    WindParameter,
    register_wind_model,
)
from .simulation.result import STATUSES, ESCResult, ResultFileError
from .simulation.simulate import INTEGRATORS, simulate_esc
from .sweeps import SweepConfig, SweepSummary, open_sweep, read_sweep_config, sweep
from .version import __version__

#: Exported names whose modules load on first use (they import SymPy).
_LAZY = {
    "ObjectiveLinearization": "turbine_sym.linear.symbolic",
    "PlantLinearization": "turbine_sym.linear.symbolic",
    "objective_linearization": "turbine_sym.linear.symbolic",
    "plant_linearization": "turbine_sym.linear.symbolic",
    "prhat_linearization": "turbine_sym.linear.symbolic",
    "Verification": "turbine_sym.linear.symbolic_proofs",
    "verify": "turbine_sym.linear.symbolic_proofs",
}


def __getattr__(name: str):
    """Import the symbolic API (and SymPy) only when one of its names is used."""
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
