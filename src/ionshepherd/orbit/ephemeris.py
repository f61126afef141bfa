"""The Sun's direction and the Earth's shadow (what switches the ion thrusters off in eclipse).

:func:`sun_direction_eci` is the Astronomical Almanac's low-precision solar position (Vallado, 4th ed.,
Algorithm 29; about 0.01 deg); :func:`in_cylindrical_shadow` the cylindrical Earth shadow (Vallado,
4th ed., section 5.3, "Shadow", the cylindrical model): a point is dark when it is behind the Earth
(r . s < 0) and within one Earth radius of the Sun-Earth line (|r x s| < R).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["J2000_JD", "julian_date", "sun_direction_eci", "in_cylindrical_shadow", "is_shadowed"]

#: Julian date of the J2000 epoch (2000-01-01 12:00 TT), days.
J2000_JD = 2451545.0


def julian_date(iso_utc: str) -> float:
    """Julian date of an ISO 8601 UTC date ('2026-03-20T12:00'); UTC is taken for TT/UT1 (< 70 s)."""
    try:
        t = np.datetime64(iso_utc, "ms")
    except (TypeError, ValueError):
        raise InputError("start_date", f"got {iso_utc!r}", "an ISO 8601 UTC date such as '2026-03-20T12:00'") from None
    j2000 = np.datetime64("2000-01-01T12:00:00", "ms")
    return J2000_JD + float((t - j2000) / np.timedelta64(1, "ms")) / 86400e3


def sun_direction_eci(jd) -> np.ndarray:
    """Unit vector(s) to the Sun in the mean-equator inertial frame (Vallado, 4th ed., Algorithm 29).

    lambda_M = 280.460 + 36000.771 T, M = 357.5291092 + 35999.05034 T (deg),
    lambda_ecl = lambda_M + 1.914666471 sin M + 0.019994643 sin 2M, eps = 23.439291 - 0.0130042 T,
    s = [cos l, cos eps sin l, sin eps sin l], T in Julian centuries from J2000.
    """
    T = (np.asarray(jd, dtype=float) - J2000_JD) / 36525.0
    lm = np.radians(280.460 + 36000.771 * T)
    M = np.radians(357.5291092 + 35999.05034 * T)
    lam = lm + np.radians(1.914666471 * np.sin(M) + 0.019994643 * np.sin(2 * M))
    eps = np.radians(23.439291 - 0.0130042 * T)
    return np.stack([np.cos(lam), np.cos(eps) * np.sin(lam), np.sin(eps) * np.sin(lam)], -1)


def is_shadowed(rx, ry, rz, sx, sy, sz, earth_radius_m):
    """The cylindrical-shadow test on components (floats or arrays): r . s < 0 and |r|^2 - (r . s)^2 < R^2.

    The one kernel of the shadow: :func:`in_cylindrical_shadow` (arrays of vectors) and the resolved
    campaign's right-hand side (floats) both call it.
    """
    dot = rx * sx + ry * sy + rz * sz
    return (dot < 0) & (rx * rx + ry * ry + rz * rz - dot * dot < earth_radius_m * earth_radius_m)


def in_cylindrical_shadow(r_eci_m, sun_unit, earth_radius_m: float) -> np.ndarray:
    """True where the point(s) r (..., 3), m, are in the Earth's cylindrical shadow for the Sun direction s."""
    r = np.asarray(r_eci_m, dtype=float)
    s = np.asarray(sun_unit, dtype=float)
    return is_shadowed(r[..., 0], r[..., 1], r[..., 2], s[..., 0], s[..., 1], s[..., 2], earth_radius_m)
