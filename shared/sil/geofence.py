"""The geofence PX4 checks: the uploaded fence list plus the distance limits from home.

Follows `Geofence` (src/modules/navigator/geofence.cpp): a fence list holds polygons (runs of
NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION items, param1 = vertex count) and circles
(NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION, param1 = radius m). A position breaches the fence when
inclusion areas exist and it is inside none of them, or when it is inside any exclusion area
(`isInsidePolygonOrCircle`); with GF_MAX_HOR_DIST / GF_MAX_VER_DIST > 0, also when it is farther
than that from home horizontally, or higher than that above home (`isCloserThanMaxDistToHome`,
`isBelowMaxAltitude`). Areas are 2D (no altitude limits on polygons, as in PX4).

Geometry in the map frame (x east, y north metres), vertices converted once when the fence is
installed. Pure; not thread safe.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from shared.sil.items import FENCE_CIRCLE_COMMANDS, FENCE_POLYGON_COMMANDS, MissionItem
from shared.sil.mavlink import mavlink2 as M


@dataclass(frozen=True)
class FenceArea:
    """One polygon (`vertices_m` (K, 2)) or circle (`center_m` (2,), `radius_m`)."""

    inclusion: bool
    vertices_m: np.ndarray | None = None
    center_m: np.ndarray | None = None
    radius_m: float = 0.0

    def contains(self, xy: np.ndarray) -> bool:
        if self.vertices_m is None:
            assert self.center_m is not None
            return bool(np.hypot(*(xy - self.center_m)) <= self.radius_m)
        return _inside_polygon(self.vertices_m, xy)


def _inside_polygon(v: np.ndarray, p: np.ndarray) -> bool:
    """Even-odd ray casting (the crossing test of geofence.cpp's insidePolygon)."""
    x, y = float(p[0]), float(p[1])
    xi, yi = v[:, 0], v[:, 1]
    xj, yj = np.roll(xi, 1), np.roll(yi, 1)
    spans = (yi > y) != (yj > y)                 # edges that straddle the ray's height
    x_cross = xi[spans] + (xj[spans] - xi[spans]) * (y - yi[spans]) / (yj[spans] - yi[spans])
    return bool(np.count_nonzero(x < x_cross) % 2)


@dataclass(frozen=True)
class Geofence:
    """Fence areas plus the home-distance limits (0 = off)."""

    areas: tuple[FenceArea, ...] = ()

    @classmethod
    def from_items(cls, items: Sequence[MissionItem],
                   to_map: Callable[[float, float, float], np.ndarray]) -> Geofence:
        """Areas from a stored fence list (vertices to the map frame with `to_map(lat, lon, 0)`)."""
        areas: list[FenceArea] = []
        i = 0
        while i < len(items):
            it = items[i]
            if it.command in FENCE_POLYGON_COMMANDS:
                n = max(int(it.param1 + 0.5), 1)
                run = items[i:i + n]
                xy = np.array([to_map(v.lat_deg, v.lon_deg, 0.0)[:2] for v in run], dtype=float)
                areas.append(FenceArea(
                    it.command == M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, vertices_m=xy))
                i += n
                continue
            if it.command in FENCE_CIRCLE_COMMANDS:
                c = np.asarray(to_map(it.lat_deg, it.lon_deg, 0.0), dtype=float)[:2]
                areas.append(FenceArea(it.command == M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                       center_m=c, radius_m=float(it.param1)))
            i += 1
        return cls(tuple(areas))

    def breach(self, pos_m: np.ndarray, home_m: np.ndarray, max_hor_dist_m: float,
               max_ver_dist_m: float) -> str | None:
        """What the position breaches ("fence", "max distance", "max altitude") or None."""
        p = np.asarray(pos_m, dtype=float)
        xy = p[:2]
        inclusions = [a for a in self.areas if a.inclusion]
        if inclusions and not any(a.contains(xy) for a in inclusions):
            return "fence"
        if any(a.contains(xy) for a in self.areas if not a.inclusion):
            return "fence"
        if max_hor_dist_m > 0.0 and np.hypot(*(xy - home_m[:2])) > max_hor_dist_m:
            return "max distance"
        if max_ver_dist_m > 0.0 and p[2] - home_m[2] > max_ver_dist_m:
            return "max altitude"
        return None
