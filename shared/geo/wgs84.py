"""WGS84 geodetic <-> Earth-centred Earth-fixed (ECEF) coordinates, vectorised and exact.

Units: degrees for latitude/longitude, metres for heights and ECEF coordinates. Heights are
ellipsoidal; the project feeds altitudes AMSL in their place (docs/interfaces.md: the geoid offset
of about 40 m in Poland moves horizontal positions by far less than a millimetre).

The forward transform is the textbook closed form; the inverse is Heikkinen's exact closed form
(Zhu 1993), accurate to nanometres for any height a UAV can reach, with no iteration. NaN inputs
propagate to NaN outputs (no exception) so that callers can mask them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: WGS84 semi-major axis [m] and flattening.
A_M = 6378137.0
F = 1.0 / 298.257223563
B_M = A_M * (1.0 - F)                     # semi-minor axis [m]
E2 = F * (2.0 - F)                        # first eccentricity squared
EP2 = (A_M**2 - B_M**2) / B_M**2          # second eccentricity squared

FloatArray = NDArray[np.float64]


def _as_f64(*values: ArrayLike) -> list[FloatArray]:
    return [np.asarray(v, dtype=np.float64) for v in np.broadcast_arrays(*values)]


def ecef_from_lla(lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike) -> FloatArray:
    """ECEF position ``(..., 3)`` [m] of geodetic ``lat_deg, lon_deg`` [deg] and height ``alt_m`` [m]."""
    lat, lon, h = _as_f64(lat_deg, lon_deg, alt_m)
    phi = np.radians(lat)
    lam = np.radians(lon)
    sin_phi = np.sin(phi)
    cos_phi = np.cos(phi)
    n_m = A_M / np.sqrt(1.0 - E2 * sin_phi * sin_phi)     # prime vertical radius of curvature
    out = np.empty(lat.shape + (3,), dtype=np.float64)
    out[..., 0] = (n_m + h) * cos_phi * np.cos(lam)
    out[..., 1] = (n_m + h) * cos_phi * np.sin(lam)
    out[..., 2] = (n_m * (1.0 - E2) + h) * sin_phi
    return out


def lla_from_ecef(ecef_m: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic ``(lat_deg, lon_deg, alt_m)`` of ECEF positions ``(..., 3)`` [m] (Heikkinen)."""
    xyz = np.asarray(ecef_m, dtype=np.float64)
    if xyz.shape[-1:] != (3,):
        from shared.geo.errors import GeoError
        raise GeoError(f"ecef_m must have shape (..., 3), got {xyz.shape}")
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    a2 = A_M * A_M
    b2 = B_M * B_M
    p2 = x * x + y * y
    p = np.sqrt(p2)
    z2 = z * z
    f54 = 54.0 * b2 * z2
    g = p2 + (1.0 - E2) * z2 - E2 * (a2 - b2)
    c = E2 * E2 * f54 * p2 / (g * g * g)
    s = np.cbrt(1.0 + c + np.sqrt(c * c + 2.0 * c))
    k = s + 1.0 + 1.0 / s
    pp = f54 / (3.0 * k * k * g * g)
    q = np.sqrt(1.0 + 2.0 * E2 * E2 * pp)
    r0 = (-(pp * E2 * p) / (1.0 + q)
          + np.sqrt(np.maximum(0.5 * a2 * (1.0 + 1.0 / q) - pp * (1.0 - E2) * z2 / (q * (1.0 + q))
                               - 0.5 * pp * p2, 0.0)))
    t = p - E2 * r0
    u = np.sqrt(t * t + z2)
    v = np.sqrt(t * t + (1.0 - E2) * z2)
    z0 = b2 * z / (A_M * v)
    alt = u * (1.0 - b2 / (A_M * v))
    lat = np.degrees(np.arctan2(z + EP2 * z0, p))
    lon = np.degrees(np.arctan2(y, x))
    return lat, lon, alt
