"""Horizontal terrain margin: the elevation grid max-filtered over the margin disc (Tab. 5.5 #4).

Tab. 5.5's "minimal distance to terrain and NFZ" and the 200 m / 500 m horizontal margins of
Żywiec and Kongsvegen (Tabs. 5.24, 5.27) apply to terrain as they do to no-fly zones: a point
150 m beside a cliff face is not safe because the ground under it is low. The obstacle map
(`shared.maps.obstacle`) therefore tests a point against the *terrain envelope*

    H(x, y) = max { elevation(x', y') : |(x', y') - (x, y)| <= margin_h_m },

on the terrain's own grid: node (j, i) of the envelope holds the highest node of the elevation
grid within ``margin_h_m`` of it (`disc_max_filter`), and between nodes the envelope is bilinear
like the terrain (eq. 3.3). With ``margin_h_m = 0`` it is the terrain itself. On the nodes the
envelope is exact for the sampled terrain; between them it inherits the grid's resolution (as
the bilinear terrain does): a face between two nodes is seen up to one cell early or late, and a
margin below the grid spacing reaches no other node (on a 200 m grid a 150 m margin leaves the
terrain as it is; such a grid does not resolve the terrain finer than that). Computed once per
map (an `ObstacleMap`, a `GppProblem`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.maps.errors import MapError
from shared.maps.grid import checked_margin

__all__ = ["disc_max_filter", "dilated_terrain"]

#: Nodes at exactly the margin radius belong to the disc (relative slack for rounding).
_RADIUS_SLACK = 1e-9


def disc_row_spans(dx_m: float, dy_m: float, radius_m: float) -> tuple[NDArray[np.int64],
                                                                       NDArray[np.int64]]:
    """The disc of ``radius_m`` on a grid of spacing (dx, dy) as row spans: row offsets
    ``k = -K..K`` (K = floor(r / dy)) and their half-widths in columns
    ``w_k = floor(sqrt(r^2 - (k dy)^2) / dx)``: the nodes (k, l) with |l| <= w_k are the nodes
    within r of the centre node."""
    r = radius_m * (1.0 + _RADIUS_SLACK)
    kmax = int(math.floor(r / dy_m))
    k = np.arange(-kmax, kmax + 1, dtype=np.int64)
    w = np.floor(np.sqrt(np.maximum(r * r - (k * dy_m) ** 2, 0.0)) / dx_m).astype(np.int64)
    return k, w


def disc_max_filter(elev_m: NDArray[Any], dx_m: float, dy_m: float,
                    radius_m: float) -> NDArray[Any]:
    """``out[j, i]`` = the maximum of ``elev_m[j', i']`` over the grid nodes within ``radius_m``
    metres of node (j, i) (nodes outside the grid are not part of the disc). Same dtype and shape
    as ``elev_m (ny, nx)``; NaN propagates (a void spreads over its disc).

    Vectorised over the whole grid: the disc is a union of row spans (`disc_row_spans`); a
    running maximum along x of half-width w is grown one column at a time
    (h_w = max(h_{w-1}, e shifted by -w and +w)) and each row offset k of the disc takes h_{w_k}
    shifted by k rows, so the filter costs 2 W + 2 K + 1 array maxima (W = floor(r / dx),
    K = floor(r / dy)) whatever the grid size.
    """
    e = np.asarray(elev_m)
    if e.ndim != 2 or e.shape[0] < 1 or e.shape[1] < 1:
        raise MapError(f"disc_max_filter elev_m must be a non-empty (ny, nx) grid, got shape "
                       f"{e.shape}")
    for name, v in (("dx_m", dx_m), ("dy_m", dy_m)):
        if not (math.isfinite(v) and v > 0):
            raise MapError(f"disc_max_filter {name} must be finite and > 0, got {v!r}")
    r = checked_margin("radius_m", radius_m)
    out = e.copy()
    if r == 0.0:
        return out
    ny, nx = e.shape
    rows, widths = disc_row_spans(dx_m, dy_m, r)
    h = e.copy()                                  # running max along x, half-width w
    w = 0
    for wk in sorted(set(int(v) for v in widths)):
        while w < min(wk, nx - 1):
            w += 1
            np.maximum(h[:, w:], e[:, :-w], out=h[:, w:])
            np.maximum(h[:, :-w], e[:, w:], out=h[:, :-w])
        for k in rows[widths == wk]:
            k = int(k)
            if k == 0:
                np.maximum(out, h, out=out)
            elif 0 < k < ny:                       # out[j] takes h[j + k]
                np.maximum(out[:-k], h[k:], out=out[:-k])
            elif -ny < k < 0:
                np.maximum(out[-k:], h[:k], out=out[-k:])
    return out


def dilated_terrain(terrain: Any, radius_m: float) -> Any:
    """The terrain envelope of ``terrain`` (a `shared.maps.Terrain`) for a horizontal margin of
    ``radius_m``: a `Terrain` on the same grid whose nodes are `disc_max_filter` of its nodes
    (the terrain itself when ``radius_m`` is 0)."""
    from shared.maps.terrain import Terrain

    r = checked_margin("radius_m", radius_m)
    if r == 0.0:
        return terrain
    x, y = np.asarray(terrain.x_m, dtype=np.float64), np.asarray(terrain.y_m, dtype=np.float64)
    dx = float(x[-1] - x[0]) / max(x.size - 1, 1) or 1.0     # regular axes (Terrain)
    dy = float(y[-1] - y[0]) / max(y.size - 1, 1) or 1.0
    src = getattr(terrain, "source", "terrain")
    return Terrain(x_m=x, y_m=y, elev_m=disc_max_filter(terrain.elev_m, dx, dy, r),
                   source=f"{src}, max within {r:g} m")
