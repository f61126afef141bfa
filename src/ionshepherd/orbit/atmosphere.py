"""Atmosphere models and the velocity of a body relative to the rotating air.

Every model has one method, ``density_kg_m3(altitude_m)``, vectorised over altitude (metres above the
reference surface, any array shape; the result has the same shape).  Models:

:class:`ExponentialAtmosphere`
    The piecewise-exponential table of Vallado, *Fundamentals of Astrodynamics and Applications*,
    4th ed. (2013), Table 8-4, 0-1000 km and above.  Seed 000 says only that it used "the exponential
    decaying model [15]" (Markley & Crassidis 2014); every number the seed prints reproduces with
    Vallado's table unscaled (see ``docs/budget.md``).
:class:`MsisAtmosphere`
    NRLMSIS 2.1 through ``pymsis`` (the optional ``msis`` extra), with the solar and geomagnetic indices
    always given explicitly, so that it never downloads a space-weather file.
:class:`ConstantAtmosphere`
    The same density at every altitude (0 for a vacuum): a limit for tests and what-if studies.

:func:`density_function` turns any model into a fast scalar ``density(altitude_m) -> float`` for the
integrators' right-hand sides.  The velocity of a body relative to the co-rotating air (seed 000's
V_a^s and V_a^d) is :func:`ionshepherd.orbit.relative.air_velocity`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import InputError

__all__ = [
    "Atmosphere",
    "ExponentialAtmosphere",
    "MsisAtmosphere",
    "ConstantAtmosphere",
    "VALLADO_TABLE_8_4",
    "density_function",
]


@runtime_checkable
class Atmosphere(Protocol):
    """What every atmosphere model provides."""

    def density_kg_m3(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """Mass density (kg m^-3) at ``altitude_m`` (m, any shape); same shape as the input."""
        ...


def _altitudes(altitude_m, name: str = "altitude_m") -> np.ndarray:
    h = np.asarray(altitude_m, dtype=float)
    if not np.all(np.isfinite(h)):
        raise InputError(name, "contains NaN or infinity", "finite altitudes in metres")
    if np.any(h < 0):
        raise InputError(name, f"contains a negative altitude ({float(np.min(h)):g} m)",
                         "altitudes >= 0 m above the reference surface")
    return h


#: Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed., Microcosm Press 2013,
#: Table 8-4 "Exponential Atmospheric Model" (the same table is in the 2nd and 3rd editions).
#: Rows: (base altitude h0 in km, nominal density rho0 in kg m^-3, scale height H in km); a row
#: applies from its h0 up to the next row's h0, and the last row to every altitude above 1000 km.
VALLADO_TABLE_8_4: tuple[tuple[float, float, float], ...] = (
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
)


@dataclass(frozen=True)
class ExponentialAtmosphere:
    """Piecewise-exponential density, rho = rho0 exp(-(h - h0)/H) in the layer containing h.

    Parameters
    ----------
    table : sequence of (h0_km, rho0_kg_m3, H_km)
        Layers sorted by base altitude, the first at 0 km.  Default: Vallado 4th ed., Table 8-4
        (:data:`VALLADO_TABLE_8_4`), the model that reproduces seed 000's numbers.

    Notes
    -----
    The table is continuous at its layer boundaries to the four digits printed (the top of each layer
    meets the next layer's rho0 within 0.01%, except 0.14% at 25 km); its slope jumps there.  A layer
    applies from its own base altitude, inclusive.  The altitude is the height above whatever reference
    surface the caller chose (seed 000 uses r - 6371 km; Vallado means the height above the ellipsoid).

    Examples
    --------
    >>> float(ExponentialAtmosphere().density_kg_m3(350e3))
    9.518e-12
    """

    table: tuple[tuple[float, float, float], ...] = field(default=VALLADO_TABLE_8_4, repr=False)
    _h0_m: np.ndarray = field(init=False, repr=False, compare=False)
    _rho0: np.ndarray = field(init=False, repr=False, compare=False)
    _scale_m: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        arr = np.asarray(self.table, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
            raise InputError("table", f"got an array of shape {arr.shape}", "rows of (h0_km, rho0_kg_m3, H_km)")
        if not np.all(np.isfinite(arr)):
            raise InputError("table", "contains NaN or infinity", "finite numbers")
        if arr[0, 0] != 0.0:
            raise InputError("table", f"first layer starts at {arr[0, 0]:g} km", "a first layer at 0 km")
        if np.any(np.diff(arr[:, 0]) <= 0):
            raise InputError("table", "base altitudes are not strictly increasing", "layers sorted by h0")
        if np.any(arr[:, 1] < 0) or np.any(arr[:, 2] <= 0):
            raise InputError("table", "a density is negative or a scale height is not positive",
                             "rho0 >= 0 and H > 0")
        object.__setattr__(self, "table", tuple(tuple(map(float, row)) for row in arr))
        object.__setattr__(self, "_h0_m", arr[:, 0] * 1e3)
        object.__setattr__(self, "_rho0", arr[:, 1].copy())
        object.__setattr__(self, "_scale_m", arr[:, 2] * 1e3)

    @property
    def layer_boundaries_m(self) -> np.ndarray:
        """Base altitudes of the layers (m): where the density's slope jumps (useful to integrators)."""
        return self._h0_m.copy()

    def density_kg_m3(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """Mass density (kg m^-3) at ``altitude_m`` (m, any shape, >= 0).

        Vallado 4th ed., eq. (8-33) with Table 8-4: rho = rho0 exp(-(h_ellp - h0)/H).
        """
        h = _altitudes(altitude_m)
        k = np.searchsorted(self._h0_m, h, side="right") - 1
        return self._rho0[k] * np.exp(-(h - self._h0_m[k]) / self._scale_m[k])


@dataclass(frozen=True)
class ConstantAtmosphere:
    """The same density at every altitude; ``ConstantAtmosphere(0.0)`` is a vacuum.

    Parameters
    ----------
    density : float
        Mass density, kg m^-3 (>= 0).
    """

    density: float = 0.0

    def __post_init__(self):
        if not math.isfinite(self.density) or self.density < 0:
            raise InputError("density", f"got {self.density!r}", "a finite density >= 0 in kg/m^3")

    def density_kg_m3(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """``density`` (kg m^-3) broadcast to the shape of ``altitude_m`` (m)."""
        h = _altitudes(altitude_m)
        return np.full(h.shape, float(self.density))


@dataclass(frozen=True)
class MsisAtmosphere:
    """NRLMSIS 2.1 (Emmert et al. 2022) mass density through ``pymsis``, at given space weather.

    The solar and geomagnetic indices are always passed to pymsis, so it never looks for (or
    downloads) a space-weather file.  pymsis is imported when the first density is asked for; without
    it an :class:`~ionshepherd.errors.InputError` says how to install it.

    Parameters
    ----------
    f107 : float
        Daily F10.7 solar radio flux of the previous day, solar flux units (1e-22 W m^-2 Hz^-1).
    f107a : float
        81-day centred average of F10.7, sfu.
    ap : float
        Daily geomagnetic Ap index (also used for the seven 3-hour slots pymsis takes).
    latitude_deg, longitude_deg : float
        Geodetic latitude and longitude of the point, deg (default 0, 0: the equator at Greenwich).
    date : str
        UTC date and time, ISO 8601 (default ``"2020-03-20T12:00"``, an equinox noon).  With the indices
        fixed, the date only sets the season and the local solar time.
    version : float
        NRLMSIS version passed to pymsis (default 2.1; 2.0 and 0 for NRLMSISE-00 also work).

    Notes
    -----
    Altitudes are geodetic (above the WGS 84 ellipsoid), as pymsis takes them.
    """

    f107: float = 150.0
    f107a: float = 150.0
    ap: float = 4.0
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    date: str = "2020-03-20T12:00"
    version: float = 2.1

    def __post_init__(self):
        for name in ("f107", "f107a"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(name, f"got {v!r}", "a positive solar flux in sfu (typically 65-300)")
        if not (isinstance(self.ap, (int, float)) and math.isfinite(self.ap) and 0 <= self.ap <= 400):
            raise InputError("ap", f"got {self.ap!r}", "a daily Ap index between 0 and 400")
        if not (math.isfinite(self.latitude_deg) and -90 <= self.latitude_deg <= 90):
            raise InputError("latitude_deg", f"got {self.latitude_deg!r}", "a latitude between -90 and 90 deg")
        if not math.isfinite(self.longitude_deg):
            raise InputError("longitude_deg", f"got {self.longitude_deg!r}", "a finite longitude in deg")
        try:
            np.datetime64(self.date, "s")
        except (TypeError, ValueError):
            raise InputError("date", f"got {self.date!r}", "an ISO 8601 UTC date such as '2020-03-20T12:00'") from None

    def density_kg_m3(self, altitude_m: np.ndarray | float) -> np.ndarray:
        """NRLMSIS total mass density (kg m^-3) at ``altitude_m`` (m, any shape, >= 0)."""
        try:
            import pymsis
        except ImportError:  # pragma: no cover - depends on the install
            raise InputError("atmosphere", "the msis model needs pymsis, which is not installed",
                             "pip install 'ionshepherd[msis]', or use the exponential model") from None
        h = _altitudes(altitude_m)
        flat = h.ravel() / 1e3
        n = flat.size
        if n == 0:
            return np.zeros(h.shape)
        dates = np.full(n, np.datetime64(self.date, "s"))
        out = pymsis.calculate(
            dates,
            np.full(n, float(self.longitude_deg)),
            np.full(n, float(self.latitude_deg)),
            flat,
            np.full(n, float(self.f107)),
            np.full(n, float(self.f107a)),
            np.full((n, 7), float(self.ap)),
            version=self.version,
        )
        rho = np.asarray(out, dtype=float).reshape(n, -1)[:, 0]
        return rho.reshape(h.shape)


def density_function(model):
    """A fast scalar ``density(altitude_m) -> float`` for an atmosphere model or callable.

    For an :class:`ExponentialAtmosphere` the table is evaluated with ``math.exp`` and ``bisect``
    (about 20 times faster than the array method on one altitude, same formula); any other model's
    ``density_kg_m3`` (or a plain callable) is called and its result converted to float.
    """
    import bisect

    if isinstance(model, ExponentialAtmosphere):
        table = model.table
        h0 = [row[0] * 1e3 for row in table]
        rho0 = [row[1] for row in table]
        H = [row[2] * 1e3 for row in table]
        exp = math.exp

        def density(altitude_m: float) -> float:
            if not altitude_m >= 0.0:
                raise InputError("altitude_m", f"got {altitude_m!r}", "an altitude >= 0 m (the body re-entered?)")
            i = bisect.bisect_right(h0, altitude_m) - 1
            return rho0[i] * exp(-(altitude_m - h0[i]) / H[i])

        return density
    fn = getattr(model, "density_kg_m3", None) or model
    if not callable(fn):
        raise InputError("atmosphere", f"got {type(model).__name__}",
                         "an object with density_kg_m3(altitude_m) or a callable altitude_m -> kg/m^3")
    return lambda altitude_m: float(fn(altitude_m))
