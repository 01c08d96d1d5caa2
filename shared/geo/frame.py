"""`LocalFrame`: a map origin and the conversions WGS84 <-> true ENU / NED <-> the map frame.

Frames (docs/interfaces.md):

* **ENU / NED** are the true local tangent-plane Cartesian frames at the origin
  ``(lat0_deg, lon0_deg, alt0_m)``: east, north, up (or north, east, down) metres of the straight
  line from the origin, exact on the WGS84 ellipsoid. "Up" curves away from the ground (a point on
  the ground 20 km away is about 31 m below the tangent plane).
* The **map frame** (``pos_m``, shape ``(N, 3)``) keeps the ENU horizontal coordinates and replaces
  "up" by the altitude AMSL: ``x = e``, ``y = n`` of the point itself, ``z = alt_amsl_m``. Its
  inverse needs a short Newton-like iteration on ``u`` so that the ENU point ``(x, y, u)`` has the
  requested height (``dh/du`` is ``cos`` of the angle between the two verticals, i.e. 1 to within
  1e-5 at 100 km, so the iteration contracts by that factor each step).

Altitudes AMSL are used as ellipsoidal heights (see `shared.geo.wgs84`). All functions are
vectorised: coordinates broadcast against each other, NaN inputs give NaN outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.geo.errors import GeoError
from shared.geo.wgs84 import ecef_from_lla, lla_from_ecef

FloatArray = NDArray[np.float64]
LLA = tuple[FloatArray, FloatArray, FloatArray]

_MAP_ITER_MAX = 8
_MAP_ITER_TOL_M = 1e-7


def _points3(values: ArrayLike, name: str) -> FloatArray:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == 3:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 3:
        raise GeoError(f"{name} must have shape (N, 3), got {a.shape}")
    return a


def _lla_flat(lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike) -> LLA:
    lat, lon, alt = np.broadcast_arrays(np.asarray(lat_deg, dtype=np.float64),
                                        np.asarray(lon_deg, dtype=np.float64),
                                        np.asarray(alt_m, dtype=np.float64))
    return lat.ravel(), lon.ravel(), alt.ravel()


@dataclass(frozen=True)
class LocalFrame:
    """A map origin: geodetic ``lat0_deg``, ``lon0_deg`` [deg] and ``alt0_m`` [m AMSL].

    Immutable and thread safe. ``rot_enu_from_ecef`` is the 3x3 rotation taking ECEF offsets
    from the origin to ENU.
    """

    lat0_deg: float
    lon0_deg: float
    alt0_m: float = 0.0
    _origin_ecef_m: FloatArray = field(init=False, repr=False, compare=False)
    _rot: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, value, lo, hi in (("lat0_deg", self.lat0_deg, -90.0, 90.0),
                                    ("lon0_deg", self.lon0_deg, -180.0, 180.0),
                                    ("alt0_m", self.alt0_m, -1e5, 1e5)):
            v = float(value)
            if not math.isfinite(v) or not lo <= v <= hi:
                raise GeoError(f"LocalFrame {name} must be finite in [{lo}, {hi}], got {value!r}")
            object.__setattr__(self, name, v)
        phi = math.radians(self.lat0_deg)
        lam = math.radians(self.lon0_deg)
        sp, cp, sl, cl = math.sin(phi), math.cos(phi), math.sin(lam), math.cos(lam)
        rot = np.array([[-sl, cl, 0.0],
                        [-sp * cl, -sp * sl, cp],
                        [cp * cl, cp * sl, sp]])
        rot.setflags(write=False)
        origin = ecef_from_lla(self.lat0_deg, self.lon0_deg, self.alt0_m)
        origin.setflags(write=False)
        object.__setattr__(self, "_rot", rot)
        object.__setattr__(self, "_origin_ecef_m", origin)

    @property
    def rot_enu_from_ecef(self) -> FloatArray:
        return self._rot

    # --- true ENU / NED -------------------------------------------------------------------
    def enu_from_lla(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike) -> FloatArray:
        """ENU ``(N, 3)`` [m] of geodetic points (inputs broadcast and are flattened)."""
        lat, lon, alt = _lla_flat(lat_deg, lon_deg, alt_m)
        d = ecef_from_lla(lat, lon, alt) - self._origin_ecef_m
        return d @ self._rot.T

    def lla_from_enu(self, enu_m: ArrayLike) -> LLA:
        """Geodetic ``(lat_deg, lon_deg, alt_m)``, each ``(N,)``, of ENU points ``(N, 3)`` [m]."""
        enu = _points3(enu_m, "enu_m")
        return lla_from_ecef(enu @ self._rot + self._origin_ecef_m)

    def ned_from_lla(self, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike) -> FloatArray:
        """NED ``(N, 3)`` [m] of geodetic points."""
        enu = self.enu_from_lla(lat_deg, lon_deg, alt_m)
        return np.stack([enu[:, 1], enu[:, 0], -enu[:, 2]], axis=1)

    def lla_from_ned(self, ned_m: ArrayLike) -> LLA:
        """Geodetic ``(lat_deg, lon_deg, alt_m)`` of NED points ``(N, 3)`` [m]."""
        ned = _points3(ned_m, "ned_m")
        return self.lla_from_enu(np.stack([ned[:, 1], ned[:, 0], -ned[:, 2]], axis=1))

    # --- the map frame ----------------------------------------------------------------------
    def map_from_lla(self, lat_deg: ArrayLike, lon_deg: ArrayLike,
                     alt_amsl_m: ArrayLike = 0.0) -> FloatArray:
        """Map-frame ``pos_m`` ``(N, 3)``: ENU east/north of the point and its altitude AMSL."""
        lat, lon, alt = _lla_flat(lat_deg, lon_deg, alt_amsl_m)
        enu = self.enu_from_lla(lat, lon, alt)
        enu[:, 2] = alt
        return enu

    def lla_from_map(self, pos_m: ArrayLike) -> LLA:
        """Geodetic ``(lat_deg, lon_deg, alt_amsl_m)``, each ``(N,)``, of map-frame points ``(N, 3)``.

        Iterates on the ENU "up" until the point's height equals ``z`` to 1e-7 m (2-3 steps
        within 100 km of the origin; at most 8).
        """
        pos = _points3(pos_m, "pos_m")
        x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
        # First guess: the tangent plane drops below the ellipsoid by d^2 / (2 R).
        enu = np.empty_like(pos)
        enu[:, 0] = x
        enu[:, 1] = y
        enu[:, 2] = (z - self.alt0_m) - (x * x + y * y) / (2.0 * 6371000.0)
        lat, lon, alt = self.lla_from_enu(enu)
        for _ in range(_MAP_ITER_MAX):
            err = z - alt
            enu[:, 2] += err
            lat, lon, alt = self.lla_from_enu(enu)
            finite = np.isfinite(err)
            if not finite.any() or np.max(np.abs(err[finite])) < _MAP_ITER_TOL_M:
                break
        return lat, lon, z.copy()

    def enu_from_map(self, pos_m: ArrayLike) -> FloatArray:
        """True ENU ``(N, 3)`` of map-frame points (x, y unchanged; z becomes the ENU up)."""
        lat, lon, alt = self.lla_from_map(pos_m)
        return self.enu_from_lla(lat, lon, alt)

    def map_from_enu(self, enu_m: ArrayLike) -> FloatArray:
        """Map-frame ``(N, 3)`` of true ENU points (x, y unchanged; z becomes the altitude AMSL)."""
        enu = _points3(enu_m, "enu_m")
        out = enu.copy()
        out[:, 2] = self.lla_from_enu(enu)[2]
        return out
