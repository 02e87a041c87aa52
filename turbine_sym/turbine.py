"""Turbine parameters: validated and immutable, with the paper's NREL 5-MW default embedded."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

from .cp_surface import CpSurface, CpTable, read_rosco_cp
from .errors import ParameterError, ParameterTypeError
from .validation import finite, positive

__all__ = ["NREL5MW_INERTIA", "Turbine", "embedded_nrel5mw_table", "nrel5mw"]

#: Rotor inertia of the NREL 5-MW report plus its generator inertia at gearbox ratio 1 (kg m^2).
NREL5MW_INERTIA = 38_759_236.0 + 534.116


@dataclass(frozen=True)
class Turbine:
    """A direct-drive rotor: air density, radius, inertia, Cp surface and fine pitch.

    Parameters
    ----------
    name : str
        Label used in figures and summaries.
    rho : float
        Air density (kg/m^3), > 0.
    radius : float
        Rotor radius R (m), > 0.
    inertia : float
        Rotor plus generator inertia on the shaft I (kg m^2), > 0.
    surface : CpSurface
        The power coefficient surface.
    fine_pitch : float
        Fine (below-rated) pitch angle beta (rad); must lie inside the table's pitch range.
    """

    name: str
    rho: float
    radius: float
    inertia: float
    surface: CpSurface
    fine_pitch: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ParameterTypeError("name", "a string", self.name)
        if not isinstance(self.surface, CpSurface):
            raise ParameterTypeError("surface", "a CpSurface", self.surface)
        for field in ("rho", "radius", "inertia"):
            object.__setattr__(self, field, positive(field, getattr(self, field)))
        pitch = finite("fine_pitch", self.fine_pitch)
        low, high = self.surface.pitch_range
        if not low <= pitch <= high:
            raise ParameterError(
                "fine_pitch", f"an angle inside the table's range [{low:g}, {high:g}] rad", pitch
            )
        object.__setattr__(self, "fine_pitch", pitch)

    @property
    def area(self) -> float:
        """Rotor swept area pi R^2 (m^2)."""
        return math.pi * self.radius**2

    @classmethod
    def from_cp_file(
        cls,
        path: str | Path,
        *,
        radius: float,
        inertia: float,
        rho: float = 1.225,
        fine_pitch: float = 0.0,
        name: str | None = None,
    ) -> Turbine:
        """Build a turbine from a ROSCO ``Cp_Ct_Cq`` file and its parameters (SI units)."""
        table = read_rosco_cp(path)
        return cls(
            name=name if name is not None else Path(path).stem,
            rho=rho,
            radius=radius,
            inertia=inertia,
            surface=CpSurface(table),
            fine_pitch=fine_pitch,
        )


def embedded_nrel5mw_table() -> CpTable:
    """The NREL 5-MW ROSCO Cp table shipped inside the package (Apache-2.0, ROSCO)."""
    source = resources.files("turbine_sym") / "data" / "Cp_Ct_Cq.NREL5MW.txt"
    with resources.as_file(source) as path:
        return read_rosco_cp(path)


@cache
def _nrel5mw_surface() -> CpSurface:
    return CpSurface(embedded_nrel5mw_table())


def nrel5mw() -> Turbine:
    """The paper's direct-drive NREL 5-MW turbine (DESIGN.md section 1).

    rho = 1.225 kg/m^3, R = 63 m, I = 38,759,236 + 534.116 kg m^2, fine pitch 0 deg,
    Cp surface from the embedded ROSCO table.
    """
    return Turbine(
        name="NREL 5-MW (direct drive)",
        rho=1.225,
        radius=63.0,
        inertia=NREL5MW_INERTIA,
        surface=_nrel5mw_surface(),
        fine_pitch=0.0,
    )
