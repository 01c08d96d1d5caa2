"""Airspace map: no-fly zones as vertical prisms (dissertation 3.4, eqs. 3.11-3.13).

A `NoFlyZone` is a simple polygon in the map frame (x east, y north, metres; eq. 3.11) extruded
between `floor_m` and `ceiling_m` AMSL (eq. 3.12). A limit published relative to the ground
(GND, AGL, SFC) is kept as such: `floor_agl_m` / `ceiling_agl_m` (metres above the terrain under
the point; `floor_ref` / `ceiling_ref` then read ``"agl"``, else ``"amsl"``), and `floor_m` /
`ceiling_m` are its conservative AMSL envelope over the zone's footprint (the lowest floor, the
highest ceiling the terrain there gives; see `zone_with_limits`), so a reader that knows only
AMSL prisms (an older vehicle, a 2D summary) still keeps out of every part of the zone.
`Airspace.contains(..., terrain=...)` evaluates ground-referenced limits exactly against the
terrain layer; without a terrain, or where it is undefined, the envelope is used.
`NoFlyZone.limits_amsl_m(x, y, terrain)` gives a zone's floor and ceiling AMSL at points (for the
local planner's floor grid). `Airspace.contains` is the negation of the `free(w, M_a)` operator
of eq. (3.13), widened by safety margins:

* a point is inside a zone when its horizontal position is inside the polygon or within
  `margin_h_m` of one of its edges (the polygon grown by a disc), and
  `floor_m - margin_v_m <= z <= ceiling_m + margin_v_m`;
* all boundaries are closed (a point on a face is inside); NaN coordinates are never inside.

Speed: queries over many points use a lazily built acceleration grid per horizontal margin. Every
grid cell lists the zones whose grown polygon may touch it and whether the cell is entirely inside
that grown polygon (classified with the 1-Lipschitz signed distance at the cell centre), so exact
point-in-polygon / edge-distance tests run only for points in boundary cells. Results are exact.
The exact test of a point in a boundary cell, and the classification of the cells when the
grid is built, use only the zone's edges whose y-range meets the cell's row band grown by the
margin and half a cell diagonal (the only edges that can straddle the point's y or lie within
reach), with the same arithmetic as the full test. Zones with many vertices get up to 4x finer
cells. Validating a ring (simple, >= 3 distinct vertices) sweeps the edges' bounding
boxes. Figures: `bench/maps.py`, and the table behind the grid's design in
`bench/RESULTS.md`.

The grid cache is filled on first use; concurrent first queries from several threads at worst
build the same grid twice (no locks, no shared mutable results).

Maps are immutable: `with_zone` / `without` return new `Airspace` objects.

GeoJSON input (`Airspace.from_geojson`): a FeatureCollection of Polygon or MultiPolygon features
(each part of a MultiPolygon becomes a zone ``<id>#<k>``, k from 1; other geometry types are
skipped with a warning), coordinates `[lon, lat]` (a third element is ignored) in WGS84 degrees,
`properties`: `floor_m`, `ceiling_m` (metres, numbers), optional `floor_ref` / `ceiling_ref`
(``"amsl"``, the default, or ``"agl"``: needs the terrain), optional `id` (else the feature's
`id`, else `nfz-<index>`) and `name` (defaults to the id). A polygon with holes needs a
``split_holes`` function (the ground station's importer passes one that cuts it into hole-free
parts, `gcs.importers.geojson`); without one it is refused.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from shared.bounded import BoundedInputError, JsonLimits, load_json, read_limited
from shared.maps.errors import MapError
from shared.maps.grid import as_points, checked_margin
from shared.maps.geometry import BOUNDARY_TOL_M, clean_polygon, points_within_margin

GEOJSON_LIMITS = JsonLimits(max_bytes=64 * 1024 * 1024, max_depth=32, max_nodes=20_000_000,
                            non_finite=True)    # every number is checked below, naming feature and field

__all__ = ["LIMIT_REFS", "NoFlyZone", "Airspace", "MapFrame", "SplitHoles", "VerticalLimit",
           "ring_to_map", "unique_ids", "zone_with_limits"]

_log = logging.getLogger(__name__)

# Point-query work is chunked so (points x edges) temporaries stay around 10 MB.
_CHUNK = 65536
# The acceleration grid has at most this many cells ...
_MAX_CELLS = 1 << 19
# ... and needs no cell finer than the typical zone extent divided by this.
_CELLS_PER_ZONE = 64
# Grids kept (one per distinct horizontal margin queried).
_MAX_GRIDS = 8


class MapFrame(Protocol):
    """What the airspace needs from `shared.geo.LocalFrame`."""

    def map_from_lla(self, lat_deg: Any, lon_deg: Any, alt_amsl_m: Any) -> np.ndarray: ...

    def lla_from_map(self, pos_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True, eq=False)
class NoFlyZone:
    """One prism of the airspace map (eq. 3.12).

    `polygon_m`: `(K, 2)` map-frame vertices (x east, y north, m), K >= 3, simple, stored
    read-only without a closing repeat. `floor_m` < `ceiling_m`: AMSL metres (for a
    ground-referenced limit: its AMSL envelope, module docstring). `floor_agl_m` /
    `ceiling_agl_m`: None, or the limit in metres above the terrain.
    """

    id: str
    name: str
    polygon_m: np.ndarray
    floor_m: float
    ceiling_m: float
    floor_agl_m: float | None = None
    ceiling_agl_m: float | None = None

    def __post_init__(self) -> None:
        where = f"no-fly zone {self.id!r}"
        if not isinstance(self.id, str) or not self.id:
            raise MapError(f"no-fly zone id must be a non-empty string, got {self.id!r}")
        object.__setattr__(self, "polygon_m", clean_polygon(self.polygon_m, where))
        floor = _number(self.floor_m, where, "floor_m")
        ceiling = _number(self.ceiling_m, where, "ceiling_m")
        if not floor < ceiling:
            raise MapError(f"{where}: floor_m ({floor}) must be below ceiling_m ({ceiling})")
        object.__setattr__(self, "floor_m", floor)
        object.__setattr__(self, "ceiling_m", ceiling)
        for name in ("floor_agl_m", "ceiling_agl_m"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, _number(v, where, name))
        fa, ca = self.floor_agl_m, self.ceiling_agl_m
        if fa is not None and ca is not None and not fa < ca:
            raise MapError(f"{where}: floor_agl_m ({fa}) must be below ceiling_agl_m ({ca})")
        object.__setattr__(self, "name", str(self.name))

    @property
    def floor_ref(self) -> str:
        """``"agl"`` when the floor follows the terrain, else ``"amsl"``."""
        return "amsl" if self.floor_agl_m is None else "agl"

    @property
    def ceiling_ref(self) -> str:
        """``"agl"`` when the ceiling follows the terrain, else ``"amsl"``."""
        return "amsl" if self.ceiling_agl_m is None else "agl"

    def limits_amsl_m(self, x_m: Any, y_m: Any, terrain: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """``(floor, ceiling)`` AMSL metres of this zone at map-frame points ``(N,)``.

        A ground-referenced limit is the terrain elevation (``terrain.elevation_m``, bilinear)
        plus the AGL value; where the terrain is undefined (outside its grid, or no terrain
        given) the AMSL envelope is returned. No margins are applied."""
        x = np.asarray(x_m, dtype=np.float64).ravel()
        y = np.asarray(y_m, dtype=np.float64).ravel()
        floor = np.full(x.shape, self.floor_m)
        ceiling = np.full(x.shape, self.ceiling_m)
        if terrain is not None and (self.floor_agl_m is not None or self.ceiling_agl_m is not None):
            ground = np.asarray(terrain.elevation_m(x, y), dtype=np.float64)
            known = np.isfinite(ground)
            if self.floor_agl_m is not None:
                floor = np.where(known, ground + self.floor_agl_m, floor)
            if self.ceiling_agl_m is not None:
                ceiling = np.where(known, ground + self.ceiling_agl_m, ceiling)
        return floor, ceiling

    def summary(self) -> dict[str, Any]:
        """JSON-ready limits: id, name, AMSL envelope, references and AGL values."""
        return {"id": self.id, "name": self.name, "floor_m": self.floor_m,
                "ceiling_m": self.ceiling_m, "floor_ref": self.floor_ref,
                "ceiling_ref": self.ceiling_ref, "floor_agl_m": self.floor_agl_m,
                "ceiling_agl_m": self.ceiling_agl_m}

    def limit_text(self) -> str:
        """``"GND+0..120 m AGL"``-style text of the floor and ceiling for labels and reports."""
        def one(amsl: float, agl: float | None) -> str:
            return f"{amsl:g} m AMSL" if agl is None else f"{agl:g} m AGL"
        return f"{one(self.floor_m, self.floor_agl_m)}..{one(self.ceiling_m, self.ceiling_agl_m)}"

    @property
    def bbox_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the polygon, map metres (as `Terrain.bounds_m`)."""
        lo = self.polygon_m.min(axis=0)
        hi = self.polygon_m.max(axis=0)
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])

    def contains(self, points: np.ndarray, margin_h_m: float = 0.0,
                 margin_v_m: float = 0.0, terrain: Any = None) -> np.ndarray:
        """bool `(N,)`: inside this prism grown by the margins (closed; exact, unaccelerated).
        Ground-referenced limits use ``terrain`` (`limits_amsl_m`)."""
        p = as_points(points)
        mh = checked_margin("margin_h_m", margin_h_m)
        mv = checked_margin("margin_v_m", margin_v_m)
        floor, ceiling = self.limits_amsl_m(p[:, 0], p[:, 1], terrain)
        out = (p[:, 2] >= floor - mv) & (p[:, 2] <= ceiling + mv)
        idx = np.flatnonzero(out)
        for s in range(0, len(idx), _CHUNK):
            sub = idx[s:s + _CHUNK]
            out[sub] = points_within_margin(p[sub, 0], p[sub, 1], self.polygon_m, mh)
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, NoFlyZone):
            return NotImplemented
        return (self.id == other.id and self.name == other.name
                and self.floor_m == other.floor_m and self.ceiling_m == other.ceiling_m
                and self.floor_agl_m == other.floor_agl_m
                and self.ceiling_agl_m == other.ceiling_agl_m
                and np.array_equal(self.polygon_m, other.polygon_m))

    def __hash__(self) -> int:
        return hash((self.id, self.name, self.floor_m, self.ceiling_m, self.floor_agl_m,
                     self.ceiling_agl_m, self.polygon_m.tobytes()))


def _number(value: Any, where: str, field_name: str) -> float:
    if isinstance(value, (bool, str, bytes)) or value is None:  # JSON "100" is not a number
        raise MapError(f"{where}: {field_name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise MapError(f"{where}: {field_name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise MapError(f"{where}: {field_name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class _Grid:
    """Acceleration grid for one horizontal margin (see the module docstring).

    Cells are indexed on a grid padded by one empty cell on every side, so that clamped
    coordinates of outside (or NaN) points land in an empty border cell without masking:
    cell = iy * nxp + ix with ix in [0, nx + 1], iy in [0, ny + 1].
    """

    x0_m: float
    y0_m: float
    inv_cell: float
    nx: int
    ny: int
    offsets: np.ndarray     # (cells + 1,) int64 CSR row starts, padded cell order
    counts: np.ndarray      # (cells,) int32 candidates per cell
    zone: np.ndarray        # (pairs,) int32 zone index, per cell "full" candidates first
    full: np.ndarray        # (pairs,) bool: the whole cell is inside the grown polygon
    first_zone: np.ndarray  # (cells,) int32 first candidate, len(zones) (a sentinel) if none
    first_full: np.ndarray  # (cells,) bool
    # Per (zone, padded row) the edges whose y-range meets the row band grown by the margin:
    # the only edges that can straddle a point's y (crossing number) or lie within the margin.
    row_offsets: np.ndarray  # (zones * (ny + 2) + 1,) int64 CSR starts, key = zone * (ny+2) + row
    row_edges: np.ndarray    # (entries,) int64 global edge ids
    edges: np.ndarray        # (E, 7) float64: x1, y1, x2, y2, slope, ex, ey ... see _edge_table
    inv_len_sq: np.ndarray   # (E,) float64


def _build_grid(zones: tuple[NoFlyZone, ...], margin_h_m: float) -> _Grid:
    bb = np.array([z.bbox_m for z in zones], dtype=np.float64)[:, [0, 2, 1, 3]]  # x0 y0 x1 y1
    bb[:, :2] -= margin_h_m
    bb[:, 2:] += margin_h_m
    x0, y0 = float(bb[:, 0].min()), float(bb[:, 1].min())
    w = max(float(bb[:, 2].max()) - x0, 1e-6)
    h = max(float(bb[:, 3].max()) - y0, 1e-6)
    # Boundary cells are a fraction ~1/cells-per-side of a zone and their points are tested
    # against the edges of their row, so zones with many vertices get finer cells (sqrt(K) more
    # per side, at most 4x), within the cell budget.
    ext = np.maximum(bb[:, 2] - bb[:, 0], bb[:, 3] - bb[:, 1])
    nvert = np.array([len(z.polygon_m) for z in zones], dtype=np.float64)
    per_side = _CELLS_PER_ZONE * np.clip(np.sqrt(nvert / 12.0), 1.0, 4.0)
    cell = max(math.sqrt(w * h / _MAX_CELLS), float(np.median(ext / per_side)), 1e-3)
    nx, ny = int(math.ceil(w / cell)) + 1, int(math.ceil(h / cell)) + 1
    nxp, nyp, ncells = nx + 2, ny + 2, (nx + 2) * (ny + 2)
    half_diag = cell * math.sqrt(0.5)

    # Row edge lists: an edge is listed for every padded row whose band, grown by
    # margin + half-diagonal, its y-range meets. That covers the exact test of any point in the
    # row (straddling edges, edges within the margin) and the classification of cell centres
    # (whether the centre's distance is within margin + half-diagonal, and how much).
    edges, inv_len_sq, edge_zone = _edge_table(zones)
    grow = margin_h_m + half_diag + BOUNDARY_TOL_M
    lo_y = np.minimum(edges[:, 1], edges[:, 3]) - grow
    hi_y = np.maximum(edges[:, 1], edges[:, 3]) + grow
    r0 = np.clip(np.floor((lo_y - y0) / cell) + 1, 0, nyp - 1).astype(np.int64)
    r1 = np.clip(np.floor((hi_y - y0) / cell) + 1, 0, nyp - 1).astype(np.int64)
    span = r1 - r0 + 1
    edge_id = np.repeat(np.arange(len(edges)), span)
    row = np.arange(len(edge_id)) - np.repeat(np.cumsum(span) - span, span) + np.repeat(r0, span)
    key = edge_zone[edge_id] * nyp + row
    order = np.argsort(key, kind="stable")
    row_offsets = np.zeros(len(zones) * nyp + 1, dtype=np.int64)
    np.cumsum(np.bincount(key, minlength=len(zones) * nyp), out=row_offsets[1:])
    g = _Grid(x0, y0, 1.0 / cell, nx, ny, np.zeros(1, np.int64), np.zeros(0, np.int32),
              np.zeros(0, np.int32), np.zeros(0, bool), np.zeros(0, np.int32), np.zeros(0, bool),
              row_offsets, edge_id[order], edges, inv_len_sq)

    cells_l, zone_l, full_l = [], [], []
    for k, b in enumerate(bb):
        ix0, iy0 = int((b[0] - x0) // cell), int((b[1] - y0) // cell)
        ix1 = min(int((b[2] - x0) // cell), nx - 1)
        iy1 = min(int((b[3] - y0) // cell), ny - 1)
        mx, my = np.meshgrid(np.arange(ix0, ix1 + 1), np.arange(iy0, iy1 + 1))
        gx, gy = mx.ravel(), my.ravel()
        cx, cy = x0 + (gx + 0.5) * cell, y0 + (gy + 0.5) * cell
        inside = np.empty(len(gx), dtype=bool)
        d2 = np.empty(len(gx))
        for s in range(0, len(gx), _CHUNK):
            sl = slice(s, s + _CHUNK)
            inside[sl], d2[sl] = _row_test(g, cx[sl], cy[sl], np.full(len(cx[sl]), k),
                                           gy[sl] + 1)
        d = np.sqrt(d2)  # exact where <= margin + half-diagonal, else only known to be larger
        sd = np.where(inside, -d, d)
        touch = sd - half_diag <= margin_h_m + BOUNDARY_TOL_M  # part of the cell may be inside
        full = sd + half_diag < margin_h_m    # every point of the cell is
        cells_l.append(((gy + 1) * nxp + gx + 1)[touch])
        zone_l.append(np.full(int(touch.sum()), k, dtype=np.int32))
        full_l.append(full[touch])
    cells = np.concatenate(cells_l)
    zone = np.concatenate(zone_l)
    full = np.concatenate(full_l)
    order = np.lexsort((zone, ~full, cells))  # by cell, then full candidates first
    cells, zone, full = cells[order], zone[order], full[order]
    counts = np.bincount(cells, minlength=ncells).astype(np.int32)
    offsets = np.zeros(ncells + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    first_zone = np.full(ncells, len(zones), dtype=np.int32)
    first_full = np.zeros(ncells, dtype=bool)
    has = counts > 0
    first_zone[has] = zone[offsets[:-1][has]]
    first_full[has] = full[offsets[:-1][has]]
    return _Grid(x0, y0, 1.0 / cell, nx, ny, offsets, counts, zone, full, first_zone, first_full,
                 row_offsets, g.row_edges, edges, inv_len_sq)


def _edge_table(zones: tuple[NoFlyZone, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All polygon edges: (E, 7) [x1, y1, x2, y2, slope, ex, ey], 1/|e|^2, and the zone of each.

    The same quantities, in the same order of operations, as `geometry.points_in_polygon` and
    `geometry.edge_distance_sq`, so the per-row test gives bit-identical answers."""
    rows, inv, zid = [], [], []
    for k, z in enumerate(zones):
        x1, y1 = z.polygon_m[:, 0], z.polygon_m[:, 1]
        x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
        dy = np.where(y2 == y1, 1.0, y2 - y1)
        ex, ey = x2 - x1, y2 - y1
        rows.append(np.column_stack([x1, y1, x2, y2, (x2 - x1) / dy, ex, ey]))
        inv.append(1.0 / (ex * ex + ey * ey))
        zid.append(np.full(len(x1), k, dtype=np.int64))
    return np.vstack(rows), np.concatenate(inv), np.concatenate(zid)


@dataclass(frozen=True, eq=False)
class Airspace:
    """The airspace map M_a: a tuple of no-fly prisms with unique ids (eqs. 3.11-3.13)."""

    zones: tuple[NoFlyZone, ...] = ()
    _floor_m: np.ndarray = field(init=False, repr=False)
    _ceiling_m: np.ndarray = field(init=False, repr=False)
    _floor_agl_m: np.ndarray = field(init=False, repr=False)
    _ceiling_agl_m: np.ndarray = field(init=False, repr=False)
    _grids: dict[float, _Grid] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        zones = tuple(self.zones)
        for i, z in enumerate(zones):
            if not isinstance(z, NoFlyZone):
                raise MapError(f"airspace zone {i} must be a NoFlyZone, got {type(z).__name__}")
        ids = [z.id for z in zones]
        if len(set(ids)) != len(ids):
            dup = next(i for i in ids if ids.count(i) > 1)
            raise MapError(f"airspace: duplicate no-fly zone id {dup!r}")
        object.__setattr__(self, "zones", zones)
        object.__setattr__(self, "_floor_m", np.array([z.floor_m for z in zones], dtype=float))
        object.__setattr__(self, "_ceiling_m", np.array([z.ceiling_m for z in zones], dtype=float))
        object.__setattr__(self, "_floor_agl_m", np.array(
            [np.nan if z.floor_agl_m is None else z.floor_agl_m for z in zones], dtype=float))
        object.__setattr__(self, "_ceiling_agl_m", np.array(
            [np.nan if z.ceiling_agl_m is None else z.ceiling_agl_m for z in zones], dtype=float))

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def from_polygons(cls, polygons_m: Iterable[np.ndarray], floors_m: Iterable[float],
                      ceilings_m: Iterable[float], ids: Iterable[str] | None = None,
                      names: Iterable[str] | None = None) -> Airspace:
        """Build from map-frame polygons `(K_i, 2)` and AMSL floors/ceilings (ids default nfz-i)."""
        polys = list(polygons_m)
        fl, ce = list(floors_m), list(ceilings_m)
        if not len(polys) == len(fl) == len(ce):
            raise MapError(f"airspace: {len(polys)} polygons, {len(fl)} floors and {len(ce)} "
                           "ceilings must match")
        id_l = list(ids) if ids is not None else [f"nfz-{i}" for i in range(len(polys))]
        nm_l = list(names) if names is not None else list(id_l)
        return cls(tuple(NoFlyZone(i, n, p, f, c)
                         for i, n, p, f, c in zip(id_l, nm_l, polys, fl, ce)))

    @classmethod
    def from_geojson(cls, path: str | Path, frame: MapFrame, **options: Any) -> Airspace:
        """Read a GeoJSON FeatureCollection file (format in the module docstring; ``options``
        as `from_geojson_dict`)."""
        p = Path(path)
        try:        # bounded: size, depth, numbers, duplicate keys (shared.bounded)
            doc = load_json(read_limited(p, GEOJSON_LIMITS.max_bytes), GEOJSON_LIMITS, str(p))
        except OSError as exc:
            raise MapError(f"{p}: cannot read airspace file: {exc}") from exc
        except BoundedInputError as exc:
            raise MapError(f"{p}: not valid JSON: {exc}") from None
        return cls.from_geojson_dict(doc, frame, source=str(p), **options)

    @classmethod
    def from_geojson_dict(cls, doc: Any, frame: MapFrame, source: str = "<geojson>", *,
                          terrain: Any = None, reach_m: float = 0.0,
                          split_holes: SplitHoles | None = None,
                          warnings: list[str] | None = None) -> Airspace:
        """Parse an already loaded GeoJSON FeatureCollection; errors name `source` and feature.

        ``terrain`` / ``reach_m``: for ground-referenced limits (`zone_with_limits`);
        ``split_holes``: cuts a polygon with holes into hole-free rings (module docstring);
        ``warnings``: skipped features are reported here (and logged)."""
        if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
            got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
            raise MapError(f"{source}: type must be 'FeatureCollection', got {got!r}")
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise MapError(f"{source}: 'features' must be a list, got {type(feats).__name__}")
        zones: list[NoFlyZone] = []
        for idx, feat in enumerate(feats):
            zones.extend(_zones_from_feature(feat, idx, frame, source, terrain, reach_m,
                                             split_holes, warnings))
        return cls(tuple(unique_ids(zones, source)))

    def to_geojson_dict(self, frame: MapFrame) -> dict[str, Any]:
        """The inverse of `from_geojson_dict` (closed rings, [lon, lat] degrees; a
        ground-referenced limit is written as its AGL value with ``*_ref: "agl"``, and reads
        back with the terrain)."""
        feats = []
        for z in self.zones:
            alt = z.floor_m if z.floor_agl_m is None else getattr(frame, "alt0_m", 0.0)
            pos = np.column_stack([z.polygon_m, np.full(len(z.polygon_m), alt)])
            lat, lon, _ = frame.lla_from_map(pos)
            ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
            ring.append(ring[0])
            props: dict[str, Any] = {"id": z.id, "name": z.name}
            for name, amsl, agl in (("floor", z.floor_m, z.floor_agl_m),
                                    ("ceiling", z.ceiling_m, z.ceiling_agl_m)):
                props[f"{name}_m"] = amsl if agl is None else agl
                if agl is not None:
                    props[f"{name}_ref"] = "agl"
            feats.append({"type": "Feature", "id": z.id, "properties": props,
                          "geometry": {"type": "Polygon", "coordinates": [ring]}})
        return {"type": "FeatureCollection", "features": feats}

    # -- immutable updates ----------------------------------------------------------------------

    def with_zone(self, zone: NoFlyZone) -> Airspace:
        """A new Airspace with `zone` added, replacing an existing zone with the same id."""
        kept = tuple(z for z in self.zones if z.id != zone.id)
        return Airspace(kept + (zone,))

    def without(self, zone_id: str) -> Airspace:
        """A new Airspace without the zone `zone_id` (MapError if there is no such zone)."""
        if zone_id not in self.ids:
            raise MapError(f"airspace: no no-fly zone with id {zone_id!r} (have {list(self.ids)})")
        return Airspace(tuple(z for z in self.zones if z.id != zone_id))

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(z.id for z in self.zones)

    def __len__(self) -> int:
        return len(self.zones)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Airspace):
            return NotImplemented
        return self.zones == other.zones

    __hash__ = None  # type: ignore[assignment]

    # -- queries --------------------------------------------------------------------------------

    @property
    def has_ground_reference(self) -> bool:
        """True when some zone has a floor or ceiling relative to the terrain."""
        return bool(np.isfinite(self._floor_agl_m).any() or np.isfinite(self._ceiling_agl_m).any())

    def contains(self, points: np.ndarray, margin_h_m: float = 0.0,
                 margin_v_m: float = 0.0, terrain: Any = None) -> np.ndarray:
        """bool `(N,)`: the point lies in some prism grown by the margins, i.e. NOT free (3.13).

        `points`: `(N, 3)` map frame, z AMSL metres. Margins in metres, >= 0. ``terrain`` (an
        object with ``elevation_m(x, y)``, e.g. `Terrain`): evaluates ground-referenced limits
        exactly (module docstring); without it their AMSL envelope is used.
        """
        p = as_points(points)
        mh = checked_margin("margin_h_m", margin_h_m)
        mv = checked_margin("margin_v_m", margin_v_m)
        if not self.zones or len(p) == 0:
            return np.zeros(len(p), dtype=bool)
        g = self._grids.get(mh)
        if g is None:
            g = _build_grid(self.zones, mh)
            if len(self._grids) >= _MAX_GRIDS:  # bound memory if callers vary the margin
                self._grids.clear()
            self._grids[mh] = g
        ix = _padded_index(p[:, 0], g.x0_m, g.inv_cell, g.nx)
        iy = _padded_index(p[:, 1], g.y0_m, g.inv_cell, g.ny)
        iy *= g.nx + 2
        iy += ix
        cell = iy
        z = p[:, 2]
        # Sentinel zone len(zones): floor +inf, ceiling -inf, never inside.
        floor_v = np.append(self._floor_m - mv, np.inf)
        ceil_v = np.append(self._ceiling_m + mv, -np.inf)
        band = _Band(floor_v, ceil_v, mv, self, p, terrain)
        # First candidate of every point's cell (most cells have at most one).
        zone0 = g.first_zone[cell]
        vert = band.inside(zone0, z, None)
        full0 = g.first_full[cell]
        out: np.ndarray = vert & full0
        vert &= ~full0
        edge_pt = [np.flatnonzero(vert)]
        edge_zone = [zone0[edge_pt[0]]]
        # Further candidates: CSR expansion only for points in cells with several zones.
        multi = np.flatnonzero(g.counts[cell] > 1)
        if len(multi):
            mcell = cell[multi]
            cnt = g.counts[mcell] - 1
            point = np.repeat(multi, cnt)
            first = np.cumsum(cnt) - cnt
            pair = np.arange(len(point), dtype=np.int64) + np.repeat(g.offsets[mcell] + 1 - first,
                                                                     cnt)
            zone = g.zone[pair]
            v = band.inside(zone, z[point], point)
            f = g.full[pair]
            out[point[v & f]] = True
            v &= ~f
            edge_pt.append(point[v])
            edge_zone.append(zone[v])
        point = np.concatenate(edge_pt)
        zone = np.concatenate(edge_zone)
        keep = ~out[point]
        point, zone = point[keep], zone[keep]
        if len(point) == 0:
            return out
        for s in range(0, len(point), _CHUNK):
            pt, zn = point[s:s + _CHUNK], zone[s:s + _CHUNK]
            hit = _exact_rows(g, p[pt, 0], p[pt, 1], zn, cell[pt] // (g.nx + 2), mh)
            out[pt[hit]] = True
        return out

    # -- bundle serialisation -------------------------------------------------------------------

    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays for `np.savez` (no pickle); `from_npz_arrays` restores an equal map."""
        n = [len(z.polygon_m) for z in self.zones]
        offsets = np.zeros(len(n) + 1, dtype=np.int64)
        np.cumsum(n, out=offsets[1:])
        verts = (np.concatenate([z.polygon_m for z in self.zones]) if self.zones
                 else np.zeros((0, 2)))
        return {
            "zone_id": np.array([z.id for z in self.zones], dtype=np.str_),
            "zone_name": np.array([z.name for z in self.zones], dtype=np.str_),
            "zone_floor_m": self._floor_m.copy(),
            "zone_ceiling_m": self._ceiling_m.copy(),
            "zone_vertex_offsets": offsets,
            "zone_vertices_m": np.asarray(verts, dtype=np.float64),
        } | ({"zone_floor_agl_m": self._floor_agl_m.copy(),
              "zone_ceiling_agl_m": self._ceiling_agl_m.copy()}
             if self.has_ground_reference else {})

    @classmethod
    def from_npz_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Airspace:
        """Inverse of `to_npz_arrays`; MapError names a missing or inconsistent array."""
        keys = ("zone_id", "zone_name", "zone_floor_m", "zone_ceiling_m",
                "zone_vertex_offsets", "zone_vertices_m")
        for k in keys:
            if k not in arrays:
                raise MapError(f"airspace arrays: missing {k!r}")
        ids, names = np.asarray(arrays["zone_id"]), np.asarray(arrays["zone_name"])
        floors = np.asarray(arrays["zone_floor_m"], dtype=float)
        ceils = np.asarray(arrays["zone_ceiling_m"], dtype=float)
        off = np.asarray(arrays["zone_vertex_offsets"], dtype=np.int64)
        verts = np.asarray(arrays["zone_vertices_m"], dtype=float)
        n = len(ids)
        if not (len(names) == len(floors) == len(ceils) == n and len(off) == n + 1):
            raise MapError(f"airspace arrays: inconsistent lengths (ids {n}, names {len(names)}, "
                           f"floors {len(floors)}, ceilings {len(ceils)}, offsets {len(off)})")
        if off[0] != 0 or off[-1] != len(verts) or np.any(np.diff(off) < 0):
            raise MapError(f"airspace arrays: zone_vertex_offsets {off.tolist()} do not index "
                           f"{len(verts)} vertices")
        agl = []
        for key in ("zone_floor_agl_m", "zone_ceiling_agl_m"):
            a = np.asarray(arrays.get(key, np.full(n, np.nan)), dtype=float)   # old: all AMSL
            if a.shape != (n,):
                raise MapError(f"airspace arrays: {key} has shape {a.shape}, expected ({n},)")
            agl.append([None if math.isnan(v) else float(v) for v in a])
        return cls(tuple(NoFlyZone(str(ids[i]), str(names[i]), verts[off[i]:off[i + 1]],
                                   float(floors[i]), float(ceils[i]), agl[0][i], agl[1][i])
                         for i in range(n)))


class _Band:
    """The vertical test of `Airspace.contains` for (point, candidate zone) pairs: AMSL bands,
    with ground-referenced limits evaluated at the points' terrain elevation when a terrain is
    given (sentinel zone index len(zones): never inside)."""

    def __init__(self, floor_v: np.ndarray, ceil_v: np.ndarray, margin_v_m: float,
                 airspace: Airspace, p: np.ndarray, terrain: Any) -> None:
        self.floor_v, self.ceil_v = floor_v, ceil_v
        self.ground: np.ndarray | None = None
        if terrain is not None and airspace.has_ground_reference:
            self.ground = np.asarray(terrain.elevation_m(p[:, 0], p[:, 1]), dtype=np.float64)
            self.floor_agl = np.append(airspace._floor_agl_m - margin_v_m, np.nan)
            self.ceil_agl = np.append(airspace._ceiling_agl_m + margin_v_m, np.nan)

    def inside(self, zone: np.ndarray, z: np.ndarray, point: np.ndarray | None) -> np.ndarray:
        lo, hi = self.floor_v[zone], self.ceil_v[zone]
        if self.ground is not None:
            g = self.ground if point is None else self.ground[point]
            fa, ca = self.floor_agl[zone], self.ceil_agl[zone]
            lo = np.where(np.isfinite(fa) & np.isfinite(g), g + fa, lo)
            hi = np.where(np.isfinite(ca) & np.isfinite(g), g + ca, hi)
        out: np.ndarray = (z >= lo) & (z <= hi)
        return out


def _row_test(g: _Grid, x: np.ndarray, y: np.ndarray, zone: np.ndarray,
              row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(inside, squared distance) of points against their zones using only the row's edges.

    Crossing number over the edges listed for the point's padded row (every edge that can
    straddle its y) and the minimum squared distance to them (+inf if none; exact whenever it
    is within the row lists' growth, i.e. margin + half-diagonal), with the arithmetic of
    `geometry.points_in_polygon` / `geometry.edge_distance_sq`."""
    key = zone.astype(np.int64) * (g.ny + 2) + row
    start = g.row_offsets[key]
    cnt = g.row_offsets[key + 1] - start
    first = np.cumsum(cnt) - cnt
    pair = np.repeat(np.arange(len(x)), cnt)
    e = g.row_edges[np.arange(len(pair)) + np.repeat(start - first, cnt)]
    ed = g.edges[e]
    px, py = x[pair], y[pair]
    x1, y1, x2, y2 = ed[:, 0], ed[:, 1], ed[:, 2], ed[:, 3]
    straddle = (y1 > py) != (y2 > py)
    x_cross = x1 + (py - y1) * ed[:, 4]
    crossings = np.bincount(pair, weights=straddle & (px < x_cross), minlength=len(x))
    ex, ey = ed[:, 5], ed[:, 6]
    qx, qy = px - x1, py - y1
    t = np.clip((qx * ex + qy * ey) * g.inv_len_sq[e], 0.0, 1.0)
    dx, dy = qx - t * ex, qy - t * ey
    d2 = np.full(len(x), np.inf)
    some = cnt > 0
    if len(pair):
        d2[some] = np.minimum.reduceat(dx * dx + dy * dy, first[some])
    return (crossings.astype(np.int64) & 1).astype(bool), d2


def _exact_rows(g: _Grid, x: np.ndarray, y: np.ndarray, zone: np.ndarray, row: np.ndarray,
                margin_h_m: float) -> np.ndarray:
    """Closed within-margin test (as `geometry.points_within_margin`) via `_row_test`."""
    inside, d2 = _row_test(g, x, y, zone, row)
    r = margin_h_m + BOUNDARY_TOL_M
    return inside | (d2 <= r * r)


def _padded_index(v: np.ndarray, v0: float, inv_cell: float, n: int) -> np.ndarray:
    """Padded cell index in [0, n + 1] along one axis; outside, +-inf and NaN -> border cells."""
    u = v - v0
    u *= inv_cell
    np.fmax(u, -1.0, out=u)   # NaN -> -1 (fmax ignores NaN)
    np.fmin(u, float(n), out=u)
    u += 1.0
    return u.astype(np.int64)


#: ``split_holes(rings_lonlat, where) -> [exterior ring, ...]``: hole-free rings (lists of
#: ``[lon, lat]``) whose union is the polygon (exterior ring + holes) given.
SplitHoles = Callable[[list[Any], str], list[Any]]

#: Added to the reach of a ground-referenced zone's AMSL envelope (`zone_with_limits`).
ENVELOPE_EXTRA_REACH_M = 1000.0

#: The references a vertical limit can have once read: metres AMSL or metres above the terrain.
LIMIT_REFS = ("amsl", "agl")


@dataclass(frozen=True)
class VerticalLimit:
    """A zone floor or ceiling as published, converted to metres: ``value_m`` above mean sea
    level (``ref`` "amsl") or above the terrain under the point (``ref`` "agl")."""

    value_m: float
    ref: str = "amsl"

    def __post_init__(self) -> None:
        if self.ref not in LIMIT_REFS:
            raise MapError(f"vertical limit ref must be one of {LIMIT_REFS}, got {self.ref!r}")
        v = float(self.value_m)
        if not math.isfinite(v):
            raise MapError(f"vertical limit value_m must be finite, got {self.value_m!r}")
        object.__setattr__(self, "value_m", v)


def zone_with_limits(zone_id: str, name: str, polygon_m: Any, floor: VerticalLimit,
                     ceiling: VerticalLimit, terrain: Any = None, reach_m: float = 0.0,
                     where: str | None = None) -> NoFlyZone:
    """A `NoFlyZone` from published limits. A ground-referenced limit needs ``terrain`` (a
    `Terrain`): its AMSL envelope is the lowest (floor) / highest (ceiling) terrain node within
    ``reach_m`` + `ENVELOPE_EXTRA_REACH_M` + one cell diagonal of the polygon (every node of
    every cell the polygon grown by that distance touches: pass the horizontal safety margin;
    the extra kilometre keeps the envelope conservative for a larger margin set later) plus the
    AGL value; the whole terrain's range when the zone lies outside the grid. Errors name
    ``where``."""
    where = where or f"no-fly zone {zone_id!r}"
    poly = clean_polygon(polygon_m, where)
    floor_m, ceiling_m = floor.value_m, ceiling.value_m
    if floor.ref == ceiling.ref and not floor_m < ceiling_m:
        raise MapError(f"{where}: floor ({floor_m:g} m {floor.ref.upper()}) must be below the "
                       f"ceiling ({ceiling_m:g} m {ceiling.ref.upper()})")
    if "agl" in (floor.ref, ceiling.ref):
        if terrain is None:
            raise MapError(f"{where}: a ground-referenced limit (AGL/GND/SFC) needs the terrain "
                           "layer to be evaluated")
        lo, hi = _footprint_ground_range(poly, terrain, checked_margin("reach_m", reach_m)
                                         + ENVELOPE_EXTRA_REACH_M)
        if floor.ref == "agl":
            floor_m = lo + floor.value_m
        if ceiling.ref == "agl":
            ceiling_m = hi + ceiling.value_m
        if not floor_m < ceiling_m:
            raise MapError(f"{where}: floor ({floor.value_m:g} m {floor.ref.upper()}) is not below "
                           f"the ceiling ({ceiling.value_m:g} m {ceiling.ref.upper()}) anywhere "
                           f"over the terrain under the zone ({lo:.0f}..{hi:.0f} m AMSL)")
    return NoFlyZone(zone_id, name, poly, floor_m, ceiling_m,
                     floor.value_m if floor.ref == "agl" else None,
                     ceiling.value_m if ceiling.ref == "agl" else None)


def _footprint_ground_range(poly: np.ndarray, terrain: Any, reach_m: float) -> tuple[float, float]:
    tx, ty = np.asarray(terrain.x_m, float), np.asarray(terrain.y_m, float)
    elev = np.asarray(terrain.elev_m, dtype=np.float64)
    dx, dy = float(tx[1] - tx[0]), float(ty[1] - ty[0])
    r = reach_m + math.hypot(dx, dy)
    x0, y0 = poly.min(axis=0) - r
    x1, y1 = poly.max(axis=0) + r
    i = np.flatnonzero((tx >= x0) & (tx <= x1))
    j = np.flatnonzero((ty >= y0) & (ty <= y1))
    if len(i) and len(j):
        gx, gy = np.meshgrid(tx[i], ty[j])
        near = points_within_margin(gx.ravel(), gy.ravel(), poly, r).reshape(gx.shape)
        if near.any():
            sub = elev[np.ix_(j, i)][near]
            return float(sub.min()), float(sub.max())
    return float(elev.min()), float(elev.max())


def unique_ids(zones: Iterable[NoFlyZone], source: str) -> list[NoFlyZone]:
    """The zones, refusing a repeated id (the message names ``source`` and the id)."""
    out, seen = [], set()
    for z in zones:
        if z.id in seen:
            raise MapError(f"{source}: duplicate no-fly zone id {z.id!r}")
        seen.add(z.id)
        out.append(z)
    return out


def _zones_from_feature(feat: Any, idx: int, frame: MapFrame, source: str, terrain: Any,
                        reach_m: float, split_holes: SplitHoles | None,
                        warnings: list[str] | None) -> list[NoFlyZone]:
    where = f"{source} feature {idx}"
    if not isinstance(feat, dict) or feat.get("type") != "Feature":
        raise MapError(f"{where}: type must be 'Feature', got "
                       f"{feat.get('type') if isinstance(feat, dict) else type(feat).__name__!r}")
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise MapError(f"{where}: properties must be an object, got {props!r}")
    zid = str(props.get("id", feat.get("id", f"nfz-{idx}")))
    where = f"{source} feature {idx} (id {zid!r})"
    geom = feat.get("geometry")
    gtype = geom.get("type") if isinstance(geom, dict) else None
    if gtype not in ("Polygon", "MultiPolygon") or not isinstance(geom, dict):
        msg = f"{where}: geometry type {gtype!r} is not a Polygon or MultiPolygon; feature skipped"
        if warnings is not None:
            warnings.append(msg)
        else:
            _log.warning("%s", msg)
        return []
    for name in ("floor_m", "ceiling_m"):
        if name not in props:
            raise MapError(f"{where}: missing property {name!r}")
    limits = []
    for name in ("floor", "ceiling"):
        value = _number(props[f"{name}_m"], where, f"{name}_m")
        ref = props.get(f"{name}_ref", "amsl")
        if ref not in LIMIT_REFS:
            raise MapError(f"{where}: {name}_ref must be one of {list(LIMIT_REFS)}, got {ref!r}")
        limits.append(VerticalLimit(value, ref))
    if limits[0].ref == limits[1].ref and not limits[0].value_m < limits[1].value_m:
        raise MapError(f"{where}: floor_m ({limits[0].value_m}) must be below ceiling_m "
                       f"({limits[1].value_m})")
    coords = geom.get("coordinates")
    polygons = [coords] if gtype == "Polygon" else coords
    if not isinstance(polygons, list) or not polygons:
        raise MapError(f"{where}: {gtype} coordinates must be a non-empty list, got {coords!r}")
    rings: list[Any] = []
    for k, rings_k in enumerate(polygons):
        w = where if gtype == "Polygon" else f"{where} part {k + 1}"
        if not isinstance(rings_k, list) or not rings_k:
            raise MapError(f"{w}: Polygon coordinates must be a non-empty list of rings, "
                           f"got {rings_k!r}")
        if len(rings_k) > 1:
            if split_holes is None:
                raise MapError(f"{w}: Polygon has {len(rings_k) - 1} holes; this reader does not "
                               "split holes (use `stratos-gcs map build --airspace`, or split the "
                               "zone into hole-free polygons)")
            rings.extend(split_holes(rings_k, w))
        else:
            rings.append(rings_k[0])
    name = str(props.get("name", zid))
    out = []
    for k, ring in enumerate(rings):
        sub_id = zid if len(rings) == 1 else f"{zid}#{k + 1}"
        w = where if len(rings) == 1 else f"{where} part {k + 1}"
        alt = limits[0].value_m if limits[0].ref == "amsl" else getattr(frame, "alt0_m", 0.0)
        poly = ring_to_map(ring, frame, w, alt)
        out.append(zone_with_limits(sub_id, name, poly, limits[0], limits[1], terrain, reach_m, w))
    return out


def ring_to_map(ring: Any, frame: MapFrame, where: str, alt_amsl_m: float = 0.0) -> np.ndarray:
    """A GeoJSON ring (``[lon, lat(, alt)]`` positions, WGS84 degrees) -> map-frame `(K, 2)`
    polygon, converted at ``alt_amsl_m`` (a geodetic vertical wall leans by ~3 m per km of
    height at 20 km from the origin in the map frame; zones are converted at their floor),
    validated by `clean_polygon`; errors name ``where``."""
    try:
        ll = np.array([[float(c[0]), float(c[1])] for c in ring], dtype=np.float64)
    except (TypeError, ValueError, IndexError, KeyError) as exc:
        raise MapError(f"{where}: coordinates must be [lon, lat] number pairs: {exc}") from exc
    if ll.ndim != 2 or len(ll) == 0:
        raise MapError(f"{where}: empty exterior ring")
    if not np.all(np.isfinite(ll)):
        raise MapError(f"{where}: coordinates must be finite numbers")
    if np.any(np.abs(ll[:, 1]) > 90) or np.any(np.abs(ll[:, 0]) > 180):
        raise MapError(f"{where}: coordinates out of range (lon in [-180, 180], lat in [-90, 90])")
    xyz = np.asarray(frame.map_from_lla(ll[:, 1], ll[:, 0], np.full(len(ll), alt_amsl_m)))
    return clean_polygon(xyz[:, :2], where)
