"""turbine_sym: symbolic analysis and simulation of extremum seeking control of a wind
turbine's K w^2 torque gain, on CasADi.

Start with :func:`nrel5mw` and :func:`build_model`, then :func:`find_optimum`,
:func:`linearize`, :func:`simulate_esc` and :func:`predict_convergence`.
"""

from .averaging import (
    ConvergencePrediction,
    best_phase,
    convergence_map,
    predict_convergence,
)
from .closed_form import ClosedForm, closed_form, max_relative_difference
from .cp_surface import CpSurface, CpTable, read_rosco_cp, write_rosco_cp
from .errors import (
    CpFileError,
    NoSteadyStateError,
    ParameterError,
    ParameterTypeError,
    SettingsError,
    SolverError,
    TurbineSymError,
    UnknownNameError,
)
from .esc import ESCSettings, build_esc
from .linear import (
    Linearization,
    linearize,
    objective_matrices,
    pg_zero,
    pg_zero_crossing_gain,
    phase_compensation,
)
from .model import TurbineModel, build_model
from .objectives import OBJECTIVES
from .optimum import Optimum, find_optimum
from .simulate import STATUSES, ESCResult, ResultFileError, simulate_esc
from .steady_state import gain_of_tsr, steady_rotor_speed
from .turbine import Turbine, nrel5mw

__all__ = [
    "OBJECTIVES",
    "STATUSES",
    "ClosedForm",
    "ConvergencePrediction",
    "CpFileError",
    "CpSurface",
    "CpTable",
    "ESCResult",
    "ESCSettings",
    "Linearization",
    "NoSteadyStateError",
    "Optimum",
    "ParameterError",
    "ParameterTypeError",
    "ResultFileError",
    "SettingsError",
    "SolverError",
    "Turbine",
    "TurbineModel",
    "TurbineSymError",
    "UnknownNameError",
    "best_phase",
    "build_esc",
    "build_model",
    "closed_form",
    "convergence_map",
    "find_optimum",
    "gain_of_tsr",
    "linearize",
    "max_relative_difference",
    "nrel5mw",
    "objective_matrices",
    "pg_zero",
    "pg_zero_crossing_gain",
    "phase_compensation",
    "predict_convergence",
    "read_rosco_cp",
    "simulate_esc",
    "steady_rotor_speed",
    "write_rosco_cp",
]
