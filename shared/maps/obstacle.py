"""Obstacle map M_o = M_t u M_a (dissertation 4.5.1) with safety margins, and NCOL (eq. 5.4).

`ObstacleMap(terrain, airspace, margin_h_m, margin_v_m, box_m)` answers "may the aircraft be
here?" for map-frame points (x east, y north m; z AMSL m). A point is **free** when all hold:

* it is finite and inside the planning box `box_m` = (x_min, x_max, y_min, y_max) (closed),
  which defaults to, and is always clipped to, the terrain grid's extent;
* terrain, eq. (3.8) with both margins (Tab. 5.5 #4, "minimal distance to terrain and NFZ"):
  `z > H(x, y) + margin_v_m`, where `H` is the *terrain envelope*, the highest terrain within
  `margin_h_m` horizontally (`shared.maps.dilation`: the elevation grid max-filtered over the
  margin disc once per map, bilinear between nodes). So a point 150 m beside a cliff face is
  not free with a 200 m horizontal margin however high it is above the ground under it, unless
  it also clears the cliff top by `margin_v_m`. `terrain_envelope` is that surface and
  `terrain_floor_m(x, y)` the lowest free altitude over terrain (`H + margin_v_m`);
* airspace, eq. (3.13) with both margins: outside every no-fly prism grown horizontally by
  `margin_h_m` (a disc around the polygon) and vertically by `margin_v_m` at floor and ceiling
  (`Airspace.contains`).

NaN coordinates, points outside the box and points outside the terrain grid are NOT free.

Thread safety: immutable; queries may run concurrently (the airspace's lazily built acceleration
grid is at worst built twice). Construction computes the terrain envelope (a few tens of ms for
10^6 nodes, bench/maps.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.maps.airspace import Airspace
from shared.maps.dilation import dilated_terrain
from shared.maps.errors import MapError
from shared.maps.grid import as_points, checked_margin

__all__ = ["ObstacleMap", "Collision", "CollisionCounts", "TerrainLike"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_CHUNK = 65536


class TerrainLike(Protocol):
    """The part of `shared.maps.Terrain` the obstacle map uses."""

    x_m: FloatArray
    y_m: FloatArray
    elev_m: NDArray[Any]

    def elevation_m(self, x_m: ArrayLike, y_m: ArrayLike) -> FloatArray: ...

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

    `outside`: NaN, outside the box or the terrain grid; `terrain`: inside but not above the
    terrain envelope + vertical margin; `airspace`: inside the box and in a grown no-fly prism (may also be a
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
    """Terrain + airspace with safety margins (module docstring). Margins in metres, >= 0.

    ``terrain`` is the map's terrain as given; every free / clearance / collision query uses
    `terrain_envelope` (the same when ``margin_h_m`` is 0)."""

    terrain: TerrainLike
    airspace: Airspace | None = None
    margin_h_m: float = 100.0
    margin_v_m: float = 100.0
    box_m: tuple[float, float, float, float] | None = None
    _box: tuple[float, float, float, float] = field(init=False, repr=False)
    _envelope: TerrainLike = field(init=False, repr=False)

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
        object.__setattr__(self, "_envelope", dilated_terrain(self.terrain, self.margin_h_m))

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """The effective box (x_min, x_max, y_min, y_max): `box_m` clipped to the terrain grid."""
        return self._box

    @property
    def terrain_envelope(self) -> TerrainLike:
        """The highest terrain within ``margin_h_m`` horizontally, on the terrain's grid (a
        `shared.maps.Terrain`: ``x_m``, ``y_m``, ``elev_m``, ``elevation_m(x, y)``; bilinear
        between nodes; `shared.maps.dilation`). ``terrain`` itself when ``margin_h_m`` is 0."""
        return self._envelope

    def terrain_floor_m(self, x_m: ArrayLike, y_m: ArrayLike) -> FloatArray:
        """``(N,)`` lowest free altitude over terrain, AMSL [m]: `terrain_envelope` + the vertical
        margin, so both margins are in it (a point is terrain-free iff z is above it). NaN
        outside the terrain grid. No-fly zones are not in it (`is_free` has them)."""
        x = np.asarray(x_m, dtype=np.float64).reshape(-1)
        y = np.asarray(y_m, dtype=np.float64).reshape(-1)
        return np.asarray(self._envelope.elevation_m(x, y), dtype=np.float64) + self.margin_v_m

    # -- point queries --------------------------------------------------------------------------

    def _in_box(self, p: FloatArray) -> BoolArray:
        x0, x1, y0, y1 = self._box
        x, y = p[:, 0], p[:, 1]
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        inside &= ~np.isnan(p[:, 2])
        return inside

    def is_free(self, points: ArrayLike) -> BoolArray:
        """bool `(N,)`: free w.r.t. terrain (3.8, the terrain envelope) and airspace (3.13) with
        margins, in the box."""
        p = as_points(points)
        free = self._in_box(p)
        free &= self._envelope.is_free(p, self.margin_v_m)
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
        clearance = self._envelope.clearance_m(p)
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
        """`(N,)` height above the terrain envelope, z - H(x, y) [m]: above the highest terrain
        within ``margin_h_m`` (no vertical margin subtracted; NaN outside the terrain grid or
        for NaN input). With ``margin_h_m = 0``, the height above the ground."""
        return np.asarray(self._envelope.clearance_m(as_points(points)), dtype=np.float64)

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
