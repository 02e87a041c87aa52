"""The ESC objectives: which measured power the extremum seeking controller maximizes."""

from __future__ import annotations

from .errors import ParameterTypeError, UnknownNameError

__all__ = ["OBJECTIVES", "parse_objective"]

#: Objective names and what they are.
OBJECTIVES: dict[str, str] = {
    "Pr": "aerodynamic power P_r = tau_r w",
    "Pg": "generator power P_g = K w^3",
    "Prhat": "estimated aerodynamic power I w a_hat + P_g, a_hat from the filtered derivative",
    "Prhat_exact": "estimated aerodynamic power with the exact acceleration (equals P_r)",
}


def parse_objective(name: object) -> str:
    """Return ``name`` if it is a valid objective, else raise with the nearest valid name.

    Raises
    ------
    ParameterTypeError
        If ``name`` is not a string.
    UnknownNameError
        If ``name`` is not one of :data:`OBJECTIVES`.
    """
    if not isinstance(name, str):
        raise ParameterTypeError("objective", "a string", name)
    if name not in OBJECTIVES:
        raise UnknownNameError("objective", name, OBJECTIVES)
    return name
