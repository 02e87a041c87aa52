"""The deterministic wind models: ``constant``, ``step`` and ``ramp``.

``constant``
    ``V`` throughout (the paper's case, and the default when ``ESCSettings.wind`` is None).
``step``
    ``V`` until ``time``, then ``V + delta``; with ``rise_time = 0`` a true jump, else a
    linear rise over ``rise_time``.
``ramp``
    ``V`` until ``start``, linear to ``V + delta`` at ``end``, then held.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...errors import ParameterError
from .records import WindContext, WindModel, WindParameter

__all__: list[str] = []


def _constant(values: Mapping[str, Any], c: WindContext):
    return np.array([0.0]), np.array([c.V])


def _step(values: Mapping[str, Any], c: WindContext):
    start, rise = values["time"], values["rise_time"]
    return np.array([start, start + rise]), np.array([c.V, c.V + values["delta"]])


def _ramp(values: Mapping[str, Any], c: WindContext):
    return np.array([values["start"], values["end"]]), np.array([c.V, c.V + values["delta"]])


def _check_ramp(values: dict[str, Any]) -> dict[str, Any]:
    if not values["start"] < values["end"]:
        raise ParameterError(
            "wind.end", f"a time after start = {values['start']:g} s", values["end"]
        )
    return values


#: The models of this module (constant, step, ramp), which the package registers.
MODELS = (
    WindModel(
        name="constant",
        description="the mean wind speed V throughout (the paper's case)",
        parameters=(),
        source="the paper, Assumption 3",
        series=_constant,
    ),
    WindModel(
        name="step",
        description="V until time, then V + delta (a jump, or a linear rise over rise_time)",
        parameters=(
            WindParameter("time", "s", "float", 2000.0, "when the step starts", 0.0, 1e9),
            WindParameter("delta", "m/s", "float", 1.0, "size of the step", -100.0, 100.0),
            WindParameter(
                "rise_time", "s", "float", 0.0, "duration of the rise (0: a true jump)", 0.0, 1e9
            ),
        ),
        source="a test input (IEC 61400-1 clause 6.3.2 defines gust and direction-change "
        "transients of this kind for loads)",
        series=_step,
    ),
    WindModel(
        name="ramp",
        description="V until start, linear to V + delta at end, then held",
        parameters=(
            WindParameter("start", "s", "float", 2000.0, "start of the ramp", 0.0, 1e9),
            WindParameter("end", "s", "float", 12000.0, "end of the ramp", 0.0, 1e9),
            WindParameter("delta", "m/s", "float", 1.0, "change over the ramp", -100.0, 100.0),
        ),
        source="a test input (a slow change of the mean wind speed)",
        series=_ramp,
        complete=_check_ramp,
    ),
)
