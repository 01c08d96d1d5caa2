"""Obstacle map M_o = M_t u M_a (dissertation 4.5.1) with safety margins, and NCOL (eq. 5.4).

`ObstacleMap(terrain, airspace, margin_h_m, margin_v_m, box_m)` answers "may the aircraft be
here?" for map-frame points (x east, y north m; z AMSL m). A point is **free** when all hold:

* it is finite and inside the planning box `box_m` = (x_min, x_max, y_min, y_max) (closed),
  which defaults to, and is always clipped to, the terrain grid's extent;
* terrain, eq. (3.8) with a vertical margin: `z > elevation(x, y) + margin_v_m` (bilinear
  terrain). The 2.5D terrain gets only the vertical margin: a point 10 m beside a cliff but
  more than `margin_v_m` above the ground under it is free. Plan with a horizontal buffer
  through the airspace margin, or a larger vertical margin, where cliffs matter;
* airspace, eq. (3.13) with both margins: outside every no-fly prism grown horizontally by
  `margin_h_m` (a disc around the polygon) and vertically by `margin_v_m` at floor and ceiling
  (`Airspace.contains`).

NaN coordinates, points outside the box and points outside the terrain grid are NOT free.

Thread safety: immutable; queries may run concurrently (the airspace's lazily built acceleration
grid is at worst built twice). `floor_grid_m` returns a `FloorGrid` for quick conservative scalar
lookups in the local planner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.maps.airspace import Airspace
from shared.maps.errors import MapError
from shared.maps.grid import as_points, checked_margin
from shared.maps.geometry import BOUNDARY_TOL_M, signed_distance_m

__all__ = ["ObstacleMap", "Collision", "CollisionCounts", "FloorGrid", "TerrainLike"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_CHUNK = 65536


class TerrainLike(Protocol):
    """The part of `shared.maps.Terrain` the obstacle map uses."""

    x_m: FloatArray
    y_m: FloatArray
    elev_m: NDArray[Any]

    def is_free(self, points: ArrayLike, margin_m: float = 0.0) -> BoolArray: ...

    def clearance_m(self, points: ArrayLike) -> FloatArray: ...


@dataclass(frozen=True)
class Collision:
    """The first colliding sample along a polyline (`ObstacleMap.first_collision`).

    `segment_index` i: the sample lies on the segment from vertex i to vertex i + 1 (0 for a
    single-vertex polyline); `fraction` in [0, 1] along it; `point_m` (3,) the sample itself.
    """

    segment_index: int
    fraction: float
    point_m: FloatArray


@dataclass(frozen=True)
class CollisionCounts:
    """Per-layer collision counts of a point set (`ObstacleMap.collision_counts`).

    `outside`: NaN, outside the box or the terrain grid; `terrain`: inside but not above
    terrain + margin; `airspace`: inside the box and in a grown no-fly prism (may also be a
    terrain collision); `colliding`: points that are not free (each counted once) = NCOL.
    """

    total: int
    outside: int
    terrain: int
    airspace: int
    colliding: int

    @property
    def literal_eq_5_4(self) -> int:
        """Eq. (5.4) read literally: terrain term + airspace term (a point in both counts twice)."""
        return self.terrain + self.airspace


@dataclass(frozen=True, eq=False)
class ObstacleMap:
    """Terrain + airspace with safety margins (module docstring). Margins in metres, >= 0."""

    terrain: TerrainLike
    airspace: Airspace | None = None
    margin_h_m: float = 100.0
    margin_v_m: float = 100.0
    box_m: tuple[float, float, float, float] | None = None
    _box: tuple[float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin_h_m", checked_margin("margin_h_m", self.margin_h_m))
        object.__setattr__(self, "margin_v_m", checked_margin("margin_v_m", self.margin_v_m))
        if self.airspace is None:
            object.__setattr__(self, "airspace", Airspace())
        elif not isinstance(self.airspace, Airspace):
            raise MapError(f"ObstacleMap airspace must be an Airspace, got "
                           f"{type(self.airspace).__name__}")
        tx, ty = np.asarray(self.terrain.x_m), np.asarray(self.terrain.y_m)
        grid = (float(tx[0]), float(tx[-1]), float(ty[0]), float(ty[-1]))
        if self.box_m is None:
            box = grid
        else:
            b = tuple(float(v) for v in self.box_m)
            if len(b) != 4 or not all(math.isfinite(v) for v in b) or b[0] >= b[1] or b[2] >= b[3]:
                raise MapError(f"ObstacleMap box_m must be (x_min, x_max, y_min, y_max) with "
                               f"min < max, got {self.box_m!r}")
            box = (max(b[0], grid[0]), min(b[1], grid[1]), max(b[2], grid[2]), min(b[3], grid[3]))
            if box[0] >= box[1] or box[2] >= box[3]:
                raise MapError(f"ObstacleMap box_m {self.box_m!r} does not overlap the terrain "
                               f"grid {grid}")
            object.__setattr__(self, "box_m", b)
        object.__setattr__(self, "_box", box)

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """The effective box (x_min, x_max, y_min, y_max): `box_m` clipped to the terrain grid."""
        return self._box

    # -- point queries --------------------------------------------------------------------------

    def _in_box(self, p: FloatArray) -> BoolArray:
        x0, x1, y0, y1 = self._box
        x, y = p[:, 0], p[:, 1]
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        inside &= ~np.isnan(p[:, 2])
        return inside

    def is_free(self, points: ArrayLike) -> BoolArray:
        """bool `(N,)`: free w.r.t. terrain (3.8) and airspace (3.13) with margins, in the box."""
        p = as_points(points)
        free = self._in_box(p)
        free &= self.terrain.is_free(p, self.margin_v_m)
        idx = np.flatnonzero(free)
        if len(idx) and len(self.airspace):  # type: ignore[arg-type]
            sub = p[idx] if len(idx) < len(p) else p
            free[idx] = ~self.airspace.contains(sub, self.margin_h_m,  # type: ignore[union-attr]
                                                self.margin_v_m, terrain=self.terrain)
        return free

    def count_collisions(self, points: ArrayLike) -> int:
        """NCOL of eq. (5.4): the number of points that are not free (each counted once).

        Eq. (5.4) sums a terrain and an airspace term; a point in both would count twice there.
        We count colliding waypoints, as the metric's name says; `collision_counts` gives the
        per-layer terms (and `literal_eq_5_4`)."""
        return int(np.count_nonzero(~self.is_free(points)))

    def collision_counts(self, points: ArrayLike) -> CollisionCounts:
        """Per-layer counts (see `CollisionCounts`)."""
        p = as_points(points)
        inside = self._in_box(p)
        clearance = self.terrain.clearance_m(p)
        inside &= ~np.isnan(clearance)
        terrain_hit = inside & ~(clearance > self.margin_v_m)
        air_hit = np.zeros(len(p), dtype=bool)
        if len(self.airspace):  # type: ignore[arg-type]
            air_hit[inside] = self.airspace.contains(p[inside], self.margin_h_m,  # type: ignore
                                                     self.margin_v_m, terrain=self.terrain)
        colliding = ~inside | terrain_hit | air_hit
        return CollisionCounts(total=len(p), outside=int(np.count_nonzero(~inside)),
                               terrain=int(np.count_nonzero(terrain_hit)),
                               airspace=int(np.count_nonzero(air_hit)),
                               colliding=int(np.count_nonzero(colliding)))

    def clearance_m(self, points: ArrayLike) -> FloatArray:
        """`(N,)` height above the terrain, z - elevation(x, y) [m] (no margin subtracted; NaN
        outside the terrain grid or for NaN input)."""
        return np.asarray(self.terrain.clearance_m(as_points(points)), dtype=np.float64)

    # -- polylines ------------------------------------------------------------------------------

    def first_collision(self, polyline: ArrayLike, step_m: float = 10.0) -> Collision | None:
        """The first non-free sample along a polyline `(N, 3)`, or None if it is all free.

        Every segment is sampled at its start and at equal steps of at most `step_m` metres (3D
        length); the polyline's last vertex is sampled too. Samples are tested in order and the
        search stops at the first chunk containing a collision.
        """
        p = as_points(polyline)
        step = float(step_m)
        if not (math.isfinite(step) and step > 0):
            raise MapError(f"first_collision step_m must be finite and > 0, got {step_m!r}")
        if len(p) == 0:
            raise MapError("first_collision polyline must have at least 1 vertex, got 0")
        if len(p) == 1:
            return None if self.is_free(p)[0] else Collision(0, 0.0, p[0].copy())
        d = np.diff(p, axis=0)
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        with np.errstate(invalid="ignore"):
            n = np.where(np.isfinite(length), np.ceil(length / step), 1).astype(np.int64)
        np.maximum(n, 1, out=n)
        seg = np.repeat(np.arange(len(d)), n)
        k = np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)
        frac = k / n[seg]
        seg = np.append(seg, len(d) - 1)
        frac = np.append(frac, 1.0)
        for s in range(0, len(seg), _CHUNK):
            sg, fr = seg[s:s + _CHUNK], frac[s:s + _CHUNK]
            q = p[sg] + fr[:, None] * d[sg]
            at_start, at_end = fr == 0.0, fr == 1.0   # exact vertices (and no 0 * NaN)
            q[at_start] = p[sg[at_start]]
            q[at_end] = p[sg[at_end] + 1]
            bad = np.flatnonzero(~self.is_free(q))
            if len(bad):
                i = int(bad[0])
                return Collision(int(sg[i]), float(fr[i]), q[i].copy())
        return None

    # -- quick lookups for the local planner ----------------------------------------------------

    def floor_grid_m(self, cell_m: float) -> FloorGrid:
        """A conservative 2D summary on square cells of `cell_m` metres over the box.

        `FloorGrid.floor_amsl_m[iy, ix]`: the lowest free altitude AMSL over the cell's terrain,
        max of the terrain nodes of every terrain cell overlapping the grid cell (an upper bound
        of the bilinear surface there) + `margin_v_m`. NFZ prisms have floors and ceilings, so
        they are not folded into that number: `nfz_mask[k, iy, ix]` marks the cells that may
        touch zone k grown by `margin_h_m`, with the vertical band
        `[nfz_floor_m[k], nfz_ceiling_m[k]]` (already widened by `margin_v_m`).
        `FloorGrid.is_free(points)` True implies `ObstacleMap.is_free(points)` True.
        """
        c = float(cell_m)
        if not (math.isfinite(c) and c > 0):
            raise MapError(f"floor_grid_m cell_m must be finite and > 0, got {cell_m!r}")
        x0, x1, y0, y1 = self._box
        nx = max(int(math.ceil((x1 - x0) / c)), 1)
        ny = max(int(math.ceil((y1 - y0) / c)), 1)
        tx, ty = np.asarray(self.terrain.x_m, float), np.asarray(self.terrain.y_m, float)
        elev = np.asarray(self.terrain.elev_m, dtype=np.float64)
        ky = np.arange(ny, dtype=np.float64)
        kx = np.arange(nx, dtype=np.float64)
        rows = _range_max(elev, ty, y0 + c * ky, y0 + c * (ky + 1.0), axis=0)
        cellmax = _range_max(rows, tx, x0 + c * kx, x0 + c * (kx + 1.0), axis=1)
        floor = cellmax + self.margin_v_m
        zones = self.airspace.zones  # type: ignore[union-attr]
        mask = np.zeros((len(zones), ny, nx), dtype=bool)
        half_diag = c * math.sqrt(0.5)
        cx = x0 + c * (np.arange(nx) + 0.5)
        cy = y0 + c * (np.arange(ny) + 0.5)
        for k, z in enumerate(zones):
            bx0, bx1, by0, by1 = z.bbox_m
            r = self.margin_h_m + half_diag
            ix = np.flatnonzero((cx >= bx0 - r) & (cx <= bx1 + r))
            iy = np.flatnonzero((cy >= by0 - r) & (cy <= by1 + r))
            if not len(ix) or not len(iy):
                continue
            gx, gy = np.meshgrid(cx[ix], cy[iy])
            sd = np.empty(gx.size)
            fx, fy = gx.ravel(), gy.ravel()
            for s in range(0, len(fx), _CHUNK):
                sd[s:s + _CHUNK] = signed_distance_m(fx[s:s + _CHUNK], fy[s:s + _CHUNK],
                                                     z.polygon_m)
            touch = (sd - half_diag <= self.margin_h_m + BOUNDARY_TOL_M).reshape(gx.shape)
            mask[k][np.ix_(iy, ix)] = touch
        fl = np.array([z.floor_m - self.margin_v_m for z in zones], dtype=np.float64)
        ce = np.array([z.ceiling_m + self.margin_v_m for z in zones], dtype=np.float64)
        for a in (floor, mask, fl, ce):
            a.setflags(write=False)
        return FloorGrid(x0, y0, c, self._box, floor, mask, fl, ce)


def _range_max(a: FloatArray, nodes: FloatArray, lo: FloatArray, hi: FloatArray,
               axis: int) -> FloatArray:
    """Max of `a` along `axis` over the nodes of every grid cell overlapping [lo_i, hi_i]."""
    n = len(nodes)
    step = (nodes[-1] - nodes[0]) / (n - 1)
    i0 = np.clip(np.floor((lo - nodes[0]) / step), 0, n - 1).astype(np.int64)
    i1 = np.clip(np.ceil((hi - nodes[0]) / step), 0, n - 1).astype(np.int64)
    width = int(np.max(i1 - i0)) + 1
    idx = np.minimum(i0[:, None] + np.arange(width)[None, :], i1[:, None])  # (m, width)
    g = np.take(a, idx.ravel(), axis=axis)
    shape = list(a.shape)
    shape[axis:axis + 1] = [len(lo), width]
    out: FloatArray = np.max(g.reshape(shape), axis=axis + 1)
    return out


@dataclass(frozen=True, eq=False)
class FloorGrid:
    """Conservative cell summary of an obstacle map (see `ObstacleMap.floor_grid_m`).

    Cell (iy, ix) spans x in [x0_m + ix*cell_m, x0_m + (ix+1)*cell_m), likewise y; the last
    row/column may reach beyond the box, whose bounds `box_m` (x_min, x_max, y_min, y_max) still
    apply. Arrays are read-only.
    """

    x0_m: float
    y0_m: float
    cell_m: float
    box_m: tuple[float, float, float, float]
    floor_amsl_m: FloatArray          # (ny, nx)
    nfz_mask: BoolArray               # (zones, ny, nx)
    nfz_floor_m: FloatArray           # (zones,) floor - margin_v_m
    nfz_ceiling_m: FloatArray         # (zones,) ceiling + margin_v_m
    _offsets: NDArray[np.int64] = field(init=False, repr=False)
    _zone: NDArray[np.int64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # Per-cell zone lists (CSR, cell = iy * nx + ix) so `is_free` touches only the zones of
        # each point's cell.
        k, cells = np.nonzero(self.nfz_mask.reshape(len(self.nfz_mask), -1))
        order = np.argsort(cells, kind="stable")
        counts = np.bincount(cells, minlength=self.floor_amsl_m.size)
        offsets = np.zeros(self.floor_amsl_m.size + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        object.__setattr__(self, "_offsets", offsets)
        object.__setattr__(self, "_zone", k[order].astype(np.int64))

    @property
    def shape(self) -> tuple[int, int]:
        ny, nx = self.floor_amsl_m.shape
        return int(ny), int(nx)

    def cell_index(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[NDArray[np.intp],
                                                                  NDArray[np.intp], BoolArray]:
        """(iy, ix, valid) of map-frame coordinates; invalid (outside the box, NaN) -> 0, 0."""
        x, y = np.asarray(x_m, float), np.asarray(y_m, float)
        bx0, bx1, by0, by1 = self.box_m
        valid = (x >= bx0) & (x <= bx1) & (y >= by0) & (y <= by1)
        ny, nx = self.shape
        ix = np.where(valid, np.minimum((x - self.x0_m) // self.cell_m, nx - 1), 0).astype(np.intp)
        iy = np.where(valid, np.minimum((y - self.y0_m) // self.cell_m, ny - 1), 0).astype(np.intp)
        return iy, ix, valid

    def floor_at_m(self, x_m: ArrayLike, y_m: ArrayLike) -> FloatArray:
        """Terrain floor (cell max + vertical margin) AMSL [m]; +inf outside the box."""
        iy, ix, valid = self.cell_index(x_m, y_m)
        return np.where(valid, self.floor_amsl_m[iy, ix], np.inf)

    def is_free(self, points: ArrayLike) -> BoolArray:
        """Conservative free test: True implies the obstacle map says free."""
        p = as_points(points)
        iy, ix, valid = self.cell_index(p[:, 0], p[:, 1])
        free = valid & (p[:, 2] > self.floor_amsl_m[iy, ix])
        sel = np.flatnonzero(free)
        cell = iy[sel] * self.shape[1] + ix[sel]
        cnt = self._offsets[cell + 1] - self._offsets[cell]
        if not cnt.any():
            return free
        point = np.repeat(sel, cnt)
        pair = np.arange(int(cnt.sum())) + np.repeat(self._offsets[cell] - (np.cumsum(cnt) - cnt),
                                                     cnt)
        zone = self._zone[pair]
        z = p[point, 2]
        inside = (z >= self.nfz_floor_m[zone]) & (z <= self.nfz_ceiling_m[zone])
        free[point[inside]] = False
        return free
