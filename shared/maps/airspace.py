"""Airspace map: no-fly zones as vertical prisms (dissertation 3.4, eqs. 3.11-3.13).

A `NoFlyZone` is a simple polygon in the map frame (x east, y north, metres; eq. 3.11) extruded
between `floor_m` and `ceiling_m` AMSL (eq. 3.12). `Airspace.contains` is the negation of the
`free(w, M_a)` operator of eq. (3.13), widened by safety margins:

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
cells. Measured CPU for 1e6 points: ~0.055 s against 50 zones of 6-12 vertices, ~0.035 s
against one 100-gon, ~0.045 s against a 360-gon, ~0.13 s against a 3000-gon (grid build
0.003 / 0.016 / 0.09 / 0.7 s). Validating a ring (simple, >= 3 distinct vertices) sweeps the
edges' bounding boxes: ~4 ms at K = 3000.

The grid cache is filled on first use; concurrent first queries from several threads at worst
build the same grid twice (no locks, no shared mutable results).

Maps are immutable: `with_zone` / `without` return new `Airspace` objects.

GeoJSON input (`Airspace.from_geojson`): a FeatureCollection of Polygon features, coordinates
`[lon, lat]` (a third element is ignored) in WGS84 degrees, exterior ring only (holes are
rejected), `properties`: `floor_m`, `ceiling_m` (AMSL metres, numbers, floor < ceiling), optional
`id` (else the feature's `id`, else `nfz-<index>`) and `name` (defaults to the id).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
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

__all__ = ["NoFlyZone", "Airspace", "MapFrame"]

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
    read-only without a closing repeat. `floor_m` < `ceiling_m`: AMSL metres.
    """

    id: str
    name: str
    polygon_m: np.ndarray
    floor_m: float
    ceiling_m: float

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
        object.__setattr__(self, "name", str(self.name))

    @property
    def bbox_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the polygon, map metres (as `Terrain.bounds_m`)."""
        lo = self.polygon_m.min(axis=0)
        hi = self.polygon_m.max(axis=0)
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])

    def contains(self, points: np.ndarray, margin_h_m: float = 0.0,
                 margin_v_m: float = 0.0) -> np.ndarray:
        """bool `(N,)`: inside this prism grown by the margins (closed; exact, unaccelerated)."""
        p = as_points(points)
        mh = checked_margin("margin_h_m", margin_h_m)
        mv = checked_margin("margin_v_m", margin_v_m)
        out = (p[:, 2] >= self.floor_m - mv) & (p[:, 2] <= self.ceiling_m + mv)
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
                and np.array_equal(self.polygon_m, other.polygon_m))

    def __hash__(self) -> int:
        return hash((self.id, self.name, self.floor_m, self.ceiling_m,
                     self.polygon_m.tobytes()))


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
    def from_geojson(cls, path: str | Path, frame: MapFrame) -> Airspace:
        """Read a GeoJSON FeatureCollection file (format in the module docstring)."""
        p = Path(path)
        try:        # bounded: size, depth, numbers, duplicate keys (shared.bounded)
            doc = load_json(read_limited(p, GEOJSON_LIMITS.max_bytes), GEOJSON_LIMITS, str(p))
        except OSError as exc:
            raise MapError(f"{p}: cannot read airspace file: {exc}") from exc
        except BoundedInputError as exc:
            raise MapError(f"not valid JSON: {exc}") from None
        return cls.from_geojson_dict(doc, frame, source=str(p))

    @classmethod
    def from_geojson_dict(cls, doc: Any, frame: MapFrame, source: str = "<geojson>") -> Airspace:
        """Parse an already loaded GeoJSON FeatureCollection; errors name `source` and feature."""
        if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
            got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
            raise MapError(f"{source}: type must be 'FeatureCollection', got {got!r}")
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise MapError(f"{source}: 'features' must be a list, got {type(feats).__name__}")
        zones = []
        for idx, feat in enumerate(feats):
            zones.append(_zone_from_feature(feat, idx, frame, source))
        ids = [z.id for z in zones]
        for i, zid in enumerate(ids):
            if zid in ids[:i]:
                raise MapError(f"{source} feature {i}: duplicate id {zid!r}")
        return cls(tuple(zones))

    def to_geojson_dict(self, frame: MapFrame) -> dict[str, Any]:
        """The inverse of `from_geojson_dict` (closed rings, [lon, lat] degrees)."""
        feats = []
        for z in self.zones:
            pos = np.column_stack([z.polygon_m, np.full(len(z.polygon_m), z.floor_m)])
            lat, lon, _ = frame.lla_from_map(pos)
            ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
            ring.append(ring[0])
            feats.append({"type": "Feature", "id": z.id,
                          "properties": {"id": z.id, "name": z.name, "floor_m": z.floor_m,
                                         "ceiling_m": z.ceiling_m},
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

    def contains(self, points: np.ndarray, margin_h_m: float = 0.0,
                 margin_v_m: float = 0.0) -> np.ndarray:
        """bool `(N,)`: the point lies in some prism grown by the margins, i.e. NOT free (3.13).

        `points`: `(N, 3)` map frame, z AMSL metres. Margins in metres, >= 0.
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
        # First candidate of every point's cell (most cells have at most one).
        zone0 = g.first_zone[cell]
        vert = z >= floor_v[zone0]
        vert &= z <= ceil_v[zone0]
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
            zp = z[point]
            v = (zp >= floor_v[zone]) & (zp <= ceil_v[zone])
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
        }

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
        return cls(tuple(NoFlyZone(str(ids[i]), str(names[i]), verts[off[i]:off[i + 1]],
                                   float(floors[i]), float(ceils[i])) for i in range(n)))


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


def _zone_from_feature(feat: Any, idx: int, frame: MapFrame, source: str) -> NoFlyZone:
    where = f"{source} feature {idx}"
    if not isinstance(feat, dict) or feat.get("type") != "Feature":
        raise MapError(f"{where}: type must be 'Feature', got "
                       f"{feat.get('type') if isinstance(feat, dict) else type(feat).__name__!r}")
    props = feat.get("properties") or {}
    if not isinstance(props, dict):
        raise MapError(f"{where}: properties must be an object, got {props!r}")
    zid = props.get("id", feat.get("id", f"nfz-{idx}"))
    zid = str(zid)
    where = f"{source} feature {idx} (id {zid!r})"
    geom = feat.get("geometry")
    gtype = geom.get("type") if isinstance(geom, dict) else None
    if gtype != "Polygon" or not isinstance(geom, dict):
        raise MapError(f"{where}: geometry type must be 'Polygon', got {gtype!r}")
    rings = geom.get("coordinates")
    if not isinstance(rings, list) or not rings:
        raise MapError(f"{where}: Polygon coordinates must be a non-empty list of rings, "
                       f"got {rings!r}")
    if len(rings) > 1:
        raise MapError(f"{where}: Polygon has {len(rings) - 1} holes; holes are not supported "
                       "(split the zone into hole-free polygons)")
    for name in ("floor_m", "ceiling_m"):
        if name not in props:
            raise MapError(f"{where}: missing property {name!r}")
    floor = _number(props["floor_m"], where, "floor_m")
    ceiling = _number(props["ceiling_m"], where, "ceiling_m")
    if not floor < ceiling:
        raise MapError(f"{where}: floor_m ({floor}) must be below ceiling_m ({ceiling})")
    ring = rings[0]
    try:
        ll = np.array([[float(c[0]), float(c[1])] for c in ring], dtype=np.float64)
    except (TypeError, ValueError, IndexError, KeyError) as exc:
        raise MapError(f"{where}: coordinates must be [lon, lat] number pairs: {exc}") from exc
    if ll.ndim != 2 or len(ll) == 0:
        raise MapError(f"{where}: empty exterior ring")
    if np.any(np.abs(ll[:, 1]) > 90) or np.any(np.abs(ll[:, 0]) > 180):
        raise MapError(f"{where}: coordinates out of range (lon in [-180, 180], lat in [-90, 90])")
    xyz = np.asarray(frame.map_from_lla(ll[:, 1], ll[:, 0], np.full(len(ll), floor)))
    poly = clean_polygon(xyz[:, :2], where)
    name = str(props.get("name", zid))
    return NoFlyZone(zid, name, poly, floor, ceiling)
