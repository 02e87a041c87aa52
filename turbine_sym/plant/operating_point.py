"""The operating point: wind speed, pitch and the acceleration estimator, in one object.

Every computation that depends on where the turbine runs (steady state, linearization, closed
forms, averaging, ESC) takes an :class:`OperatingPoint`; its defaults are the paper's and live
here only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..validation import bounded, finite
from .turbine import Turbine

__all__ = ["OperatingPoint"]


@dataclass(frozen=True)
class OperatingPoint:
    """Wind speed, pitch and filtered-derivative settings (the paper's values by default).

    Parameters
    ----------
    V : float
        Rotor-effective wind speed (m/s), in (0, 100].
    pitch_deg : float or None
        Blade pitch (deg); None means the turbine's fine pitch.
    Td : float
        Time constant of the filtered derivative (s), in [1e-6, 1e4].
    Kd : float
        Gain of the filtered derivative (-), in (0, 1e3].
    """

    V: float = 8.0
    pitch_deg: float | None = None
    Td: float = 0.01
    Kd: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "V", bounded("V", self.V, 0.0, 100.0, "m/s"))
        object.__setattr__(self, "Td", bounded("Td", self.Td, 1e-6, 1e4, "s", closed=True))
        object.__setattr__(self, "Kd", bounded("Kd", self.Kd, 0.0, 1e3))
        if self.pitch_deg is not None:
            object.__setattr__(self, "pitch_deg", finite("pitch_deg", self.pitch_deg))

    def pitch(self, turbine: Turbine) -> float:
        """The pitch angle (rad): ``pitch_deg``, or the turbine's fine pitch when it is None.

        Parameters
        ----------
        turbine : Turbine
            The turbine whose fine pitch and Cp table apply.

        Returns
        -------
        float
            The pitch angle (rad).

        Raises
        ------
        ParameterError
            If the angle lies outside the turbine's Cp table.
        """
        if self.pitch_deg is None:
            return turbine.fine_pitch
        return turbine.surface.checked_pitch(
            "pitch_deg", math.radians(self.pitch_deg), self.pitch_deg
        )

    def as_dict(self) -> dict[str, float | None]:
        """The fields as a plain dictionary.

        Returns
        -------
        dict
            ``V`` (m/s), ``pitch_deg`` (deg or None), ``Td`` (s), ``Kd`` (-); JSON-ready.
        """
        return asdict(self)
