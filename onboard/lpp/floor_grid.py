"""A conservative floor grid: the fast state-validity lookup the OMPL checker reads.

Per grid cell (``cell_m`` square) it stores

- ``floor_m``: the highest terrain node of the cell, plus the vertical margin and an extra margin.
  Cells are blocks of k x k terrain cells aligned with the terrain nodes (k = round(cell_m /
  spacing) >= 1); the bilinear terrain (eq. 3.3) never exceeds the corner nodes of its cells, so
  a point above ``floor_m`` is above terrain + margin anywhere in the block.
- ``[nfz_lo_m, nfz_hi_m]``: the altitude band blocked by the no-fly-zone prisms (eq. 3.11-3.13)
  whose polygon, grown by the horizontal margin and half a cell diagonal, covers the cell centre;
  several zones in one cell are merged into one band (conservative).

``is_valid(x, y, z)`` is a scalar lookup on Python lists (faster than numpy for the one state at a
time OMPL asks for, ompl.md); ``is_valid_many`` is the vectorised form used in tests and checks.
Being conservative, grid-valid implies free in the exact obstacle map up to the Dubins geometry
OMPL interpolates; the exact check with our own Dubins sampling comes after (`verify`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.errors import LppError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ZonePrism:
    """A no-fly zone prism: polygon ``(K, 2)`` map metres, floor/ceiling AMSL metres."""

    polygon_m: FloatArray
    floor_m: float
    ceiling_m: float


def _points_in_polygon(px: FloatArray, py: FloatArray, poly: FloatArray) -> NDArray[np.bool_]:
    """Even-odd ray casting, vectorised over points."""
    inside = np.zeros(px.shape, dtype=bool)
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    for a, b, c, d in zip(x1, y1, x2, y2):
        crosses = (b > py) != (d > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = a + (py - b) * (c - a) / (d - b)
        inside ^= crosses & (px < xint)
    return inside


def _distance_to_polygon_edges(px: FloatArray, py: FloatArray, poly: FloatArray) -> FloatArray:
    best = np.full(px.shape, np.inf)
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    for a, b, c, d in zip(x1, y1, x2, y2):
        ex, ey = c - a, d - b
        ll = ex * ex + ey * ey
        t = np.zeros(px.shape) if ll == 0 else np.clip(((px - a) * ex + (py - b) * ey) / ll, 0, 1)
        best = np.minimum(best, np.hypot(px - (a + t * ex), py - (b + t * ey)))
    return best


def _max_filter3(a: FloatArray) -> FloatArray:
    """3x3 maximum filter (edge cells use the cells that exist)."""
    p = np.pad(a, 1, mode="edge")
    out = a.copy()
    ny, nx = a.shape
    for di in (0, 1, 2):
        for dj in (0, 1, 2):
            out = np.maximum(out, p[di:di + ny, dj:dj + nx])
    return out


class FloorGrid:
    """See the module docstring. Immutable after construction."""

    def __init__(self, x_m: FloatArray, y_m: FloatArray, elev_m: NDArray[np.floating],
                 zones: Sequence[ZonePrism], margin_h_m: float, margin_v_m: float,
                 cell_m: float = 100.0, extra_margin_m: float = 0.0,
                 bounds_m: tuple[float, float, float, float] | None = None) -> None:
        x_m = np.asarray(x_m, dtype=np.float64)
        y_m = np.asarray(y_m, dtype=np.float64)
        elev = np.asarray(elev_m, dtype=np.float64)
        if elev.shape != (y_m.size, x_m.size):
            raise LppError(f"elev_m: shape {elev.shape} does not match (ny, nx) = {(y_m.size, x_m.size)}")
        if x_m.size < 2 or y_m.size < 2:
            raise LppError(f"terrain: needs at least 2 x 2 nodes, got {(y_m.size, x_m.size)}")
        if not np.all(np.isfinite(elev)):
            raise LppError("elev_m: terrain contains non-finite elevations")
        for name, v in (("margin_h_m", margin_h_m), ("margin_v_m", margin_v_m),
                        ("extra_margin_m", extra_margin_m)):
            if not math.isfinite(v) or v < 0:
                raise LppError(f"{name}: must be finite and >= 0, got {v!r}")
        dx = float(x_m[1] - x_m[0])
        dy = float(y_m[1] - y_m[0])
        # Grid cells are blocks of k x k terrain cells aligned with the terrain nodes, so the
        # floor of a block is the max of its (k+1) x (k+1) nodes: the exact bound of the bilinear
        # surface over the block (eq. 3.3), no dilation needed.
        k = max(1, int(round(float(cell_m) / max(dx, dy))))
        cell = k * max(dx, dy)
        if bounds_m is None:
            bounds_m = (float(x_m[0]), float(x_m[-1]), float(y_m[0]), float(y_m[-1]))
        x_lo, x_hi, y_lo, y_hi = (float(v) for v in bounds_m)
        if not (x_hi > x_lo and y_hi > y_lo):
            raise LppError(f"bounds_m: empty box {bounds_m!r}")
        x_lo, y_lo = max(x_lo, float(x_m[0])), max(y_lo, float(y_m[0]))
        x_hi, y_hi = min(x_hi, float(x_m[-1])), min(y_hi, float(y_m[-1]))
        tx = x_m.size - 1                     # terrain cells along x / y
        ty = y_m.size - 1
        nbx = -(-tx // k)
        nby = -(-ty // k)
        # pad the node array with its edge so every block has (k+1) x (k+1) nodes
        pad = np.pad(elev, ((0, nby * k + 1 - y_m.size), (0, nbx * k + 1 - x_m.size)), mode="edge")
        node_max = np.full((nby, nbx), -np.inf)
        for di in range(k + 1):
            for dj in range(k + 1):
                node_max = np.maximum(node_max, pad[di:di + nby * k:k, dj:dj + nbx * k:k])
        floor = node_max + margin_v_m + extra_margin_m
        nx, ny = nbx, nby
        self._ox, self._oy = float(x_m[0]), float(y_m[0])       # grid origin = first node
        self._sx, self._sy = k * dx, k * dy
        # No-fly-zone bands at the cell centres.
        cx = self._ox + (np.arange(nx) + 0.5) * self._sx
        cy = self._oy + (np.arange(ny) + 0.5) * self._sy
        gx, gy = np.meshgrid(cx, cy)
        lo = np.full((ny, nx), np.inf)
        hi = np.full((ny, nx), -np.inf)
        grow = margin_h_m + 0.5 * math.hypot(self._sx, self._sy)
        for z in zones:
            poly = np.asarray(z.polygon_m, dtype=np.float64)
            if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
                raise LppError(f"zone polygon_m: expected (K>=3, 2), got {poly.shape}")
            hit = _points_in_polygon(gx, gy, poly) | (_distance_to_polygon_edges(gx, gy, poly) <= grow)
            lo = np.where(hit, np.minimum(lo, z.floor_m - margin_v_m - extra_margin_m), lo)
            hi = np.where(hit, np.maximum(hi, z.ceiling_m + margin_v_m + extra_margin_m), hi)
        self.cell_m = cell
        self.bounds_m = (x_lo, x_hi, y_lo, y_hi)
        self.shape = (ny, nx)
        self.floor_m = floor
        self.nfz_lo_m = lo
        self.nfz_hi_m = hi
        self.terrain_max_m = float(np.max(elev))
        self.terrain_min_m = float(np.min(elev))
        # Flat Python lists for the scalar hot path.
        self._floor = floor.ravel().tolist()
        self._lo = lo.ravel().tolist()
        self._hi = hi.ravel().tolist()
        self._ix = 1.0 / self._sx
        self._iy = 1.0 / self._sy
        self._nx = nx
        self._ny = ny

    def is_valid(self, x: float, y: float, z: float) -> bool:
        """Scalar lookup: inside the box, above the floor and outside every NFZ band."""
        x_lo, x_hi, y_lo, y_hi = self.bounds_m
        if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):   # False for NaN too
            return False
        j = int((x - self._ox) * self._ix)
        i = int((y - self._oy) * self._iy)
        if j >= self._nx:
            j = self._nx - 1
        if i >= self._ny:
            i = self._ny - 1
        k = i * self._nx + j
        if not z >= self._floor[k]:
            return False
        return not (self._lo[k] <= z <= self._hi[k])

    def column(self, x: float, y: float) -> tuple[float, float, float] | None:
        """Scalar lookup of the cell under (x, y): ``(floor_m, nfz_lo_m, nfz_hi_m)`` (the free
        altitudes are ``z >= floor`` outside ``[nfz_lo, nfz_hi]``), None outside the box."""
        x_lo, x_hi, y_lo, y_hi = self.bounds_m
        if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):   # False for NaN too
            return None
        j = min(int((x - self._ox) * self._ix), self._nx - 1)
        i = min(int((y - self._oy) * self._iy), self._ny - 1)
        k = i * self._nx + j
        return self._floor[k], self._lo[k], self._hi[k]

    def centres_m(self) -> tuple[FloatArray, FloatArray]:
        """The cell centres: ``x (nx,)`` and ``y (ny,)`` map metres (rows of the arrays are y)."""
        ny, nx = self.shape
        return (self._ox + (np.arange(nx) + 0.5) * self._sx,
                self._oy + (np.arange(ny) + 0.5) * self._sy)

    def is_valid_many(self, points: NDArray[np.floating]) -> NDArray[np.bool_]:
        """Vectorised `is_valid` over ``(N, 3)`` points."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        x_lo, x_hi, y_lo, y_hi = self.bounds_m
        inside = (x >= x_lo) & (x <= x_hi) & (y >= y_lo) & (y <= y_hi) & np.isfinite(z)
        j = np.clip(np.nan_to_num((x - self._ox) * self._ix).astype(int), 0, self._nx - 1)
        i = np.clip(np.nan_to_num((y - self._oy) * self._iy).astype(int), 0, self._ny - 1)
        above = z >= self.floor_m[i, j]
        in_nfz = (z >= self.nfz_lo_m[i, j]) & (z <= self.nfz_hi_m[i, j])
        return inside & above & ~in_nfz
