"""No-fly zones from GeoJSON (the project's own format, `shared.maps.airspace`), with what a
hand-drawn or exported file has: MultiPolygons (one zone per part), holes (cut into hole-free
parts here, with shapely / GEOS) and non-polygon features (skipped with a warning).

`split_holes(rings, where)`: a polygon (exterior + holes, ``[lon, lat]`` rings) is cut along the
meridian through a point inside each hole (`representative_point`, inside even for a concave
hole), which opens every hole; the parts are the polygon's pieces between the cuts, their union
is the polygon (the cuts are shared edges, inside the closed zones). Cut points are placed in
longitude / latitude, where the original edges are straight; in the map frame they stay within
millimetres of the edges for edges of a few kilometres.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from shared.maps.airspace import Airspace, NoFlyZone
from shared.maps.errors import MapError

__all__ = ["read_geojson", "split_holes"]


def split_holes(rings: list[Any], where: str) -> list[Any]:
    """Hole-free exterior rings (``[[lon, lat], ...]``) covering the polygon ``rings``."""
    from shapely.geometry import LineString, MultiLineString, Polygon
    from shapely.ops import split

    try:
        poly = Polygon(rings[0], rings[1:])
    except (ValueError, TypeError, IndexError) as exc:
        raise MapError(f"{where}: polygon with holes is not readable: {exc}") from None
    if not poly.is_valid:
        from shapely.validation import explain_validity
        raise MapError(f"{where}: polygon with holes is invalid ({explain_validity(poly)})")
    _, y0, _, y1 = poly.bounds
    pieces = [poly]
    for _ in range(len(poly.interiors) + 1):            # one pass opens every hole
        holed = [p for p in pieces if len(p.interiors)]
        if not holed:
            break
        cuts = [LineString([(p.x, y0 - 1.0), (p.x, y1 + 1.0)])
                for q in holed for p in (Polygon(h).representative_point() for h in q.interiors)]
        out = []
        for q in pieces:
            out.extend(split(q, MultiLineString(cuts)).geoms if len(q.interiors) else [q])
        pieces = [g for g in out if g.area > 0.0]
    if any(len(p.interiors) for p in pieces):
        raise MapError(f"{where}: could not cut the polygon's holes open")
    return [[list(c) for c in p.exterior.coords] for p in pieces]


def read_geojson(path: str | Path, frame: Any, terrain: Any = None, reach_m: float = 0.0,
                 warnings: list[str] | None = None) -> list[NoFlyZone]:
    """The zones of a GeoJSON file (format in `shared.maps.airspace`), holes cut open."""
    air = Airspace.from_geojson(path, frame, terrain=terrain, reach_m=reach_m,
                                split_holes=split_holes, warnings=warnings)
    return list(air.zones)
