"""Wind that varies in time: documented models of the rotor-effective wind speed, in one registry.

Each model is one :class:`WindModel` record in :data:`WIND_MODELS`: its parameters (names,
units, valid ranges, defaults), its source, and a function that turns the run's mean wind
speed ``V`` (the operating point's, ``ESCSettings.V``), its horizon and the turbine into a
piecewise-linear series ``V(t)``. A
:class:`Wind` is a model with its parameter values; it is a setting of a run
(``ESCSettings.wind``), so it is part of the run's result and of its cache key, and the
simulation feeds ``V(t)`` to the loop as its first exogenous input
(:func:`~turbine_sym.simulation.inputs.run_inputs`): the integrators never step across a
breakpoint, and the run starts in steady state at ``V(0)``.

The registered models, one module per kind (:mod:`~turbine_sym.plant.wind.records` holds
the records and the registry):

``constant``
    ``V`` throughout (the paper's case, and the default when ``ESCSettings.wind`` is None;
    :mod:`~turbine_sym.plant.wind.deterministic`, as ``step`` and ``ramp``).
``step``
    ``V`` until ``time``, then ``V + delta``; with ``rise_time = 0`` a true jump, else a
    linear rise over ``rise_time``.
``ramp``
    ``V`` until ``start``, linear to ``V + delta`` at ``end``, then held.
``turbulent``
    Rotor-effective turbulence of IEC 61400-1 (Ed. 3, 2005; Ed. 4, 2019 keeps it), generated
    by ``pyconturb``: its Kaimal spectrum and exponential coherence at points over the rotor
    disk, averaged over them (:mod:`~turbine_sym.plant.wind.turbulent` says what is taken
    from the standard and what the rotor averaging does).
``file``
    A recorded series ``t, V`` read from a CSV file (see :func:`read_wind_file`), used as
    given (:mod:`~turbine_sym.plant.wind.recorded`): the run's ``V`` is not applied to it (it
    remains the operating point of the linear and averaged analyses). The file's SHA-256 is
    part of the wind's record, so an edited file is a different run.
"""

from . import deterministic, recorded, turbulent
from .recorded import FILE_MEAN_TOLERANCE, WindFileError, read_wind_file
from .records import (
    WIND_MODELS,
    Wind,
    WindContext,
    WindModel,
    WindParameter,
    get_wind_model,
    register_wind_model,
)
from .turbulent import disk_points, iec_length_scale

__all__ = [
    "FILE_MEAN_TOLERANCE",
    "WIND_MODELS",
    "Wind",
    "WindContext",
    "WindFileError",
    "WindModel",
    "WindParameter",
    "disk_points",
    "get_wind_model",
    "iec_length_scale",
    "read_wind_file",
    "register_wind_model",
]

# In this order (constant, step, ramp, turbulent, file): the registry's iteration order, which
# its messages show.
for _model in (*deterministic.MODELS, *turbulent.MODELS, *recorded.MODELS):
    register_wind_model(_model)
del _model
