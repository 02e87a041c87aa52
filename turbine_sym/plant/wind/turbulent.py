"""The ``turbulent`` wind model: rotor-effective IEC 61400-1 Kaimal turbulence by pyconturb.

Rotor-effective turbulence of IEC 61400-1 (Ed. 3, 2005; Ed. 4, 2019 keeps it), generated
by ``pyconturb`` (Rinker 2018, DTU Wind Energy) with its own implementation of the
standard's spectrum and coherence: the longitudinal component at ``rings x spokes``
points spread over the rotor disk at equal area (ring ``i`` at radius ``R sqrt((i + 1/2)
/ rings)``), averaged over them with equal weights (the area average). What is taken from
the standard:

- the Kaimal spectrum of the longitudinal component, ``f S(f) / sigma^2 = 4 f L_u / V /
  (1 + 6 f L_u / V)^(5/3)``, ``L_u = 8.1 Lambda_1`` (Ed. 3 Annex B, Table B.1;
  ``pyconturb.spectral_models.kaimal_spectrum``);
- the longitudinal turbulence scale parameter ``Lambda_1 = 0.7 z_hub`` for
  ``z_hub <= 60 m``, else 42 m (Ed. 3 clause 6.3, eq. 5): the hub height's, at every
  point (``pyconturb`` would take each point's own height; the points are handed to its
  spectrum at the height that gives the standard's ``Lambda_1``);
- the exponential coherence ``Coh(r, f) = exp(-12 sqrt((f r / V)^2 + (0.12 r /
  L_c)^2))``, ``L_c = 8.1 Lambda_1`` (Ed. 3 Annex B, eq. B.4;
  ``pyconturb.coherence.get_iec_cor_mat``);
- the standard deviation either given as an intensity (``intensity`` = sigma / V) or the
  normal turbulence model of a turbulence class: ``sigma_1 = I_ref (0.75 V + 5.6 m/s)``
  with ``I_ref`` 0.16 (A), 0.14 (B), 0.12 (C) (Ed. 3 clause 6.3.1.3, eq. 11, Table 1;
  ``pyconturb.sig_models.iec_sig``);
- the mean profile ``V (z / z_hub)^alpha`` (clause 6.3.1.2, eq. 7, with ``alpha = 0.2``
  for the normal wind profile); ``shear_exponent = 0`` by default, so the rotor-effective
  mean is exactly ``V``.

The rotor averaging: points a distance ``r`` apart are coherent only below ``f ~ V / (12
r)``, so the disk average keeps the point spectrum at low frequency and removes its
fluctuations above about ``V / D`` (0.06 Hz for the NREL 5-MW at 8 m/s): a low-pass
filter whose shape the coherence sets (no separate filter is applied). The rotor-effective
standard deviation is therefore below the point one (about 70 % of it for the NREL 5-MW
at 8 m/s); the area average is linear in the point speeds, while a rotor's torque weights
them with radius and nonlinearly, a second-order difference neglected here. The series
is periodic over its length (an inverse FFT); its length is the run's horizon, so the
same seed with another horizon gives another series. The IEC model describes 10-minute
stationary turbulence; a series of hours holds no mesoscale or diurnal change of the mean.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from ...errors import ParameterError
from .records import WindContext, WindModel, WindParameter

__all__ = ["disk_points", "iec_length_scale"]

#: Longest turbulent series (time steps): 1e7 steps of 18 points are 1.4 GB of field.
MAX_TURBULENT_STEPS = 10_000_000


#: IEC 61400-1 reference turbulence intensities of the turbulence classes (Ed. 3, Table 1).
TURBULENCE_CLASSES = {"A": 0.16, "B": 0.14, "C": 0.12}


def iec_length_scale(hub_height: float) -> float:
    """IEC 61400-1's longitudinal turbulence scale parameter Lambda_1 (Ed. 3 clause 6.3, eq. 5).

    Parameters
    ----------
    hub_height : float
        Hub height z_hub (m).

    Returns
    -------
    float
        Lambda_1 (m): ``0.7 z_hub`` up to 60 m, 42 m above.
    """
    return 0.7 * hub_height if hub_height <= 60.0 else 42.0


def _check_turbulent(values: dict[str, Any]) -> dict[str, Any]:
    if (values["intensity"] is None) == (values["turbulence_class"] is None):
        raise ParameterError(
            "wind",
            "exactly one of 'intensity' (sigma / V) and 'turbulence_class' (A, B, C: the IEC "
            "normal turbulence model)",
            {k: values[k] for k in ("intensity", "turbulence_class")},
        )
    return values


def disk_points(radius: float, rings: int, spokes: int) -> tuple[np.ndarray, np.ndarray]:
    """Points at equal area over a rotor disk.

    Ring ``i`` lies at ``radius sqrt((i + 1/2) / rings)``, the spokes evenly spaced, so each
    point stands for the same area.

    Parameters
    ----------
    radius : float
        Disk radius (m).
    rings : int
        Number of rings.
    spokes : int
        Points per ring.

    Returns
    -------
    y, z : numpy.ndarray
        Lateral and vertical offsets from the centre (m), ``rings * spokes`` each, ring by
        ring.
    """
    r = radius * np.sqrt((np.arange(rings) + 0.5) / rings)
    angle = 2 * np.pi * np.arange(spokes) / spokes
    return (r[:, None] * np.cos(angle)).ravel(), (r[:, None] * np.sin(angle)).ravel()


def _turbulent(values: Mapping[str, Any], c: WindContext):
    import pandas as pd  # pyconturb's own dependency
    from pyconturb import gen_turb
    from pyconturb.sig_models import constant_sig, iec_sig
    from pyconturb.spectral_models import kaimal_spectrum
    from pyconturb.wind_profiles import power_profile

    hub = values["hub_height"] if values["hub_height"] is not None else c.hub_height
    if hub is None:
        raise ParameterError(
            "wind.hub_height",
            "a hub height (m): the turbine file gives none (add hub_height_m to it, or give "
            "the wind's hub_height)",
            None,
        )
    if hub <= c.radius:
        raise ParameterError("wind.hub_height", f"a height above the radius {c.radius:g} m", hub)
    scale = values["length_scale"] if values["length_scale"] is not None else iec_length_scale(hub)
    y, z = disk_points(c.radius, values["rings"], values["spokes"])
    points = pd.DataFrame(
        np.vstack([np.zeros_like(y), np.zeros_like(y), y, hub + z]),
        index=["k", "x", "y", "z"],
        columns=[f"u_p{i}" for i in range(y.size)],
    )
    # pyconturb's Kaimal spectrum takes Lambda_1 from each point's height (0.7 z below 60 m,
    # 42 m above); the standard's Lambda_1 is the hub height's, so the spectrum is handed the
    # points at the height that gives it.
    spectrum_height = 60.0 + hub if scale == 42.0 else scale / 0.7

    def spectrum(f, spat_df, **kwargs):
        """pyconturb's Kaimal spectrum at the run's Lambda_1 for every point."""
        at = spat_df.copy()
        at.loc["z"] = spectrum_height
        return kaimal_spectrum(f, at, **kwargs)

    if values["intensity"] is not None:
        sigma = {"sig_func": constant_sig, "sig_vals": [values["intensity"] * c.V], "comps": [0]}
    else:
        sigma = {"sig_func": iec_sig, "turb_class": values["turbulence_class"]}
    dt = values["dt"]
    nt = math.ceil(c.horizon / dt) + 1
    if nt > MAX_TURBULENT_STEPS:
        raise ParameterError(
            "wind.dt",
            f"a time step giving at most {MAX_TURBULENT_STEPS:.0e} steps over the horizon "
            f"{c.horizon:g} s",
            dt,
        )
    # pyconturb seeds NumPy's global generator; the caller's state is put back afterwards.
    # Its use of pandas' deprecated ``inplace`` keyword warns on every call; not ours to fix.
    state = np.random.get_state()
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*inplace keyword.*")
            field = gen_turb(
                points,
                T=nt * dt,
                nt=nt,
                seed=values["seed"],
                spec_func=spectrum,
                wsp_func=power_profile,
                u_ref=c.V,
                z_ref=hub,
                alpha=values["shear_exponent"],
                l_c=8.1 * scale,
                nf_chunk=2000,
                **sigma,
            )
    finally:
        np.random.set_state(state)
    return np.arange(nt) * dt, field.to_numpy().mean(axis=1)


#: The models of this module (turbulent), which the package registers.
MODELS = (
    WindModel(
        name="turbulent",
        description="rotor-effective IEC 61400-1 Kaimal turbulence with IEC coherence "
        "(pyconturb), the area average over points on the rotor disk",
        parameters=(
            WindParameter(
                "intensity",
                "-",
                "float",
                None,
                "turbulence intensity sigma / V at a point (None: from turbulence_class)",
                0.0,
                1.0,
            ),
            WindParameter(
                "turbulence_class",
                "",
                "str",
                None,
                "IEC turbulence class A, B or C (normal turbulence model; None: intensity)",
                choices=tuple(TURBULENCE_CLASSES),
            ),
            WindParameter("seed", "", "int", 0, "random seed (reproducible series)", 0, 2**32 - 1),
            WindParameter(
                "length_scale",
                "m",
                "float",
                None,
                "longitudinal scale parameter Lambda_1 (None: IEC, from the hub height)",
                1.0,
                42.0,
            ),
            WindParameter(
                "hub_height",
                "m",
                "float",
                None,
                "hub height (None: the turbine file's hub_height_m)",
                1.0,
                1000.0,
            ),
            WindParameter(
                "shear_exponent",
                "-",
                "float",
                0.0,
                "power-law shear exponent of the mean (IEC normal wind profile: 0.2)",
                0.0,
                1.0,
            ),
            WindParameter("dt", "s", "float", 1.0, "time step of the series", 0.01, 10.0),
            WindParameter("rings", "", "int", 3, "rings of points on the disk", 1, 10),
            WindParameter("spokes", "", "int", 6, "points per ring", 1, 36),
        ),
        source="IEC 61400-1 Ed. 3 (2005) clause 6.3 (eq. 5, 7, 11; Table 1) and Annex B "
        "(Table B.1, eq. B.4), as implemented by pyconturb (Rinker, J. M. (2018), PyConTurb: "
        "an open-source constrained turbulence generator, J. Phys.: Conf. Ser. 1037, 062032)",
        series=_turbulent,
        complete=_check_turbulent,
    ),
)
