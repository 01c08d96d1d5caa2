"""Sanity checks that refuse a wrong map before it is written.

`check_zones_in_box`: every no-fly zone must reach into the map's terrain grid. A zone entirely
outside is an error naming it, with a hint when swapping its latitudes and longitudes would put
it inside (the classic GeoJSON ``[lat, lon]`` mistake lands a zone thousands of kilometres away,
and the map would then say "free" where the operator drew a zone). With ``skip_outside`` (a
national file covering far more than the box) such zones are dropped and counted instead, but a
file with no zone in the box is still an error. (DEM coverage and plausible elevations are
checked by `shared.maps.terrain.resample_to_grid`, wind coverage by `gcs.importers.grib`.)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.maps.airspace import NoFlyZone
from shared.maps.errors import MapError
from shared.maps.geometry import points_in_polygon

__all__ = ["check_zones_in_box", "polygon_meets_rect"]


def polygon_meets_rect(poly: np.ndarray, rect: tuple[float, float, float, float]) -> bool:
    """True when the polygon (K, 2) and the rectangle (x0, x1, y0, y1) share a point."""
    x0, x1, y0, y1 = rect
    px, py = poly[:, 0], poly[:, 1]
    if np.any((px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)):
        return True
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    if points_in_polygon(corners[:, 0], corners[:, 1], poly).any():
        return True
    a, b = poly, np.roll(poly, -1, axis=0)                  # edges crossing the rectangle's
    c, d = corners, np.roll(corners, -1, axis=0)

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    A, B = a[:, None, :], b[:, None, :]
    C, D = c[None, :, :], d[None, :, :]
    cross = (orient(A, B, C) * orient(A, B, D) < 0) & (orient(C, D, A) * orient(C, D, B) < 0)
    return bool(cross.any())


def _swapped(zone: NoFlyZone, frame: Any) -> np.ndarray | None:
    pos = np.column_stack([zone.polygon_m, np.full(len(zone.polygon_m), zone.floor_m)])
    lat, lon, _ = frame.lla_from_map(pos)
    if np.any(np.abs(lon) > 90.0):
        return None
    return np.asarray(frame.map_from_lla(lon, lat, np.zeros(len(lat))))[:, :2]


def check_zones_in_box(zones: list[NoFlyZone], frame: Any,
                       bounds_m: tuple[float, float, float, float], source: str,
                       skip_outside: bool = False,
                       warnings: list[str] | None = None) -> list[NoFlyZone]:
    """The zones that meet the terrain grid ``bounds_m`` (x0, x1, y0, y1); see the module
    docstring for the errors."""
    kept, dropped = [], []
    for z in zones:
        if polygon_meets_rect(z.polygon_m, bounds_m):
            kept.append(z)
            continue
        sw = _swapped(z, frame)
        if sw is not None and polygon_meets_rect(sw, bounds_m):
            raise MapError(f"{source}: no-fly zone {z.id!r} lies outside the map box, but would be "
                           "inside with latitude and longitude swapped: GeoJSON and ED-269 "
                           "positions are [lon, lat]")
        if not skip_outside:
            cx, cy = z.polygon_m.mean(axis=0)
            raise MapError(f"{source}: no-fly zone {z.id!r} does not intersect the map box (its "
                           f"centre is {np.hypot(cx, cy) / 1000.0:.0f} km from the origin); fix "
                           "the file or pass --airspace-skip-outside to drop zones outside the box")
        dropped.append(z.id)
    if dropped:
        if not kept:
            raise MapError(f"{source}: none of its {len(dropped)} no-fly zones intersects the map box")
        if warnings is not None:
            warnings.append(f"{source}: {len(dropped)} no-fly zone(s) outside the map box dropped "
                            f"({', '.join(dropped[:5])}{', ...' if len(dropped) > 5 else ''})")
    return kept
