"""Planar polygon helpers for the airspace map (eqs. 3.11-3.13) and the obstacle map.

Pure numpy, vectorised over points and edges. Polygons are `(K, 2)` float64 arrays of map-frame
vertices (x east, y north, metres), listed once (no repeated closing vertex), either orientation.

Containment is the crossing-number (even-odd) rule; "within a margin" means inside the polygon or
at a distance of at most the margin from one of its edges, i.e. inside the Minkowski sum of the
polygon and a disc of that radius. Points on an edge count as inside: the closed test accepts
distances up to `margin + BOUNDARY_TOL_M` (1 micrometre) so that rounding of coordinates computed
on an edge (midpoints, vertices converted from GeoJSON) does not flip them outside.
"""

from __future__ import annotations

import numpy as np

from shared.maps.errors import MapError

__all__ = [
    "clean_polygon",
    "points_in_polygon",
    "edge_distance_sq",
    "signed_distance_m",
    "points_within_margin",
    "BOUNDARY_TOL_M",
]

BOUNDARY_TOL_M = 1e-6

# Relative tolerance of the collinearity / duplicate tests, scaled by the polygon's extent.
_REL_EPS = 1e-12


def clean_polygon(vertices: np.ndarray, where: str) -> np.ndarray:
    """Validate a polygon ring and return it as a read-only `(K, 2)` float64 array, K >= 3.

    Drops a repeated closing vertex and consecutive duplicates. Raises `MapError` (the message
    starts with `where`, e.g. "airspace.geojson feature 3 (id 'EPR1')") when the ring has fewer
    than 3 distinct vertices, is degenerate (zero area), contains non-finite coordinates, or is
    not simple (two edges intersect anywhere except at the vertex shared by neighbours).
    """
    try:
        v = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MapError(f"{where}: polygon coordinates are not numeric: {exc}") from exc
    if v.ndim != 2 or v.shape[1] != 2:
        raise MapError(f"{where}: polygon must have shape (K, 2), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise MapError(f"{where}: polygon has non-finite coordinates")
    # Drop consecutive duplicates including the closing vertex.
    if len(v) > 1:
        nxt = np.roll(v, -1, axis=0)
        keep = np.any(v != nxt, axis=1)
        v = v[keep]
    n_distinct = len(np.unique(v, axis=0)) if len(v) else 0
    if n_distinct < 3:
        raise MapError(f"{where}: polygon has {n_distinct} distinct vertices, need at least 3 "
                       "(eq. 3.11)")
    scale = float(np.max(np.abs(v - v.mean(axis=0)))) or 1.0
    bad = _first_self_intersection(v, _REL_EPS * scale * scale)
    if bad is not None:
        i, j = bad
        raise MapError(f"{where}: polygon is self-intersecting (edge {i} "
                       f"{v[i].tolist()}->{v[(i + 1) % len(v)].tolist()} meets edge {j} "
                       f"{v[j].tolist()}->{v[(j + 1) % len(v)].tolist()})")
    if abs(_area2(v)) <= _REL_EPS * scale * scale:  # a simple ring with zero area: collinear
        raise MapError(f"{where}: polygon is degenerate (zero area, all vertices collinear)")
    v = np.ascontiguousarray(v)
    v.setflags(write=False)
    return v


def _area2(v: np.ndarray) -> float:
    """Twice the signed area (shoelace), positive for counter-clockwise rings."""
    x, y = v[:, 0], v[:, 1]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _first_self_intersection(v: np.ndarray, eps: float) -> tuple[int, int] | None:
    """The first pair (i, j), i < j (lexicographic), of edges that intersect improperly, or None.

    Only pairs whose bounding boxes overlap can intersect: a sweep over the edges sorted by
    x_min finds the x-overlapping pairs (searchsorted), a y test keeps the box-overlapping ones,
    and the exact orientation tests run on those (in blocks, vectorised)."""
    k = len(v)
    a = v
    b = np.roll(v, -1, axis=0)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.argsort(lo[:, 0], kind="stable")
    xs = lo[order, 0]
    end = np.searchsorted(xs, hi[order, 0], side="right")   # sorted edges with x_min <= x_max
    cnt = np.maximum(end - np.arange(k) - 1, 0)
    first = np.cumsum(cnt) - cnt
    cand_i, cand_j = [], []
    block = 1 << 18
    total = int(cnt.sum())
    for s0 in range(0, total, block):
        idx = np.arange(s0, min(s0 + block, total))
        row = np.searchsorted(first, idx, side="right") - 1
        col = row + 1 + (idx - first[row])
        ei, ej = order[row], order[col]
        keep = (lo[ei, 1] <= hi[ej, 1]) & (lo[ej, 1] <= hi[ei, 1])
        cand_i.append(np.minimum(ei, ej)[keep])
        cand_j.append(np.maximum(ei, ej)[keep])
    if not cand_i:
        return None
    ci, cj = np.concatenate(cand_i), np.concatenate(cand_j)
    srt = np.lexsort((cj, ci))
    ci, cj = ci[srt], cj[srt]
    best: tuple[int, int] | None = None
    for s0 in range(0, len(ci), block):
        hit = _pairs_hit(a, b, ci[s0:s0 + block], cj[s0:s0 + block], k, eps)
        if hit is not None:
            best = hit
            break
    return best


def _pairs_hit(a: np.ndarray, b: np.ndarray, i: np.ndarray, j: np.ndarray, k: int,
               eps: float) -> tuple[int, int] | None:
    """The first (i, j) of the given edge pairs that intersect improperly (see above)."""
    adjacent = (j == i + 1) | ((i == 0) & (j == k - 1))

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        val = (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) \
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        return np.where(np.abs(val) <= eps, 0.0, np.sign(val))

    def on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        """r collinear with p-q lies within its bounding box."""
        inside: np.ndarray = ((np.minimum(p[..., 0], q[..., 0]) <= r[..., 0])
                & (r[..., 0] <= np.maximum(p[..., 0], q[..., 0]))
                & (np.minimum(p[..., 1], q[..., 1]) <= r[..., 1])
                               & (r[..., 1] <= np.maximum(p[..., 1], q[..., 1])))
        return inside

    p1, q1, p2, q2 = a[i], b[i], a[j], b[j]
    o1, o2 = orient(p1, q1, p2), orient(p1, q1, q2)
    o3, o4 = orient(p2, q2, p1), orient(p2, q2, q1)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    touch = (((o1 == 0) & on_segment(p1, q1, p2)) | ((o2 == 0) & on_segment(p1, q1, q2))
             | ((o3 == 0) & on_segment(p2, q2, p1)) | ((o4 == 0) & on_segment(p2, q2, q1)))
    hit = ~adjacent & (proper | touch)
    # Neighbouring edges share one vertex; they may only overlap if they fold back (a spike).
    d1, d2 = q1 - p1, q2 - p2
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    dot = np.sum(d1 * d2, axis=1)
    fold = adjacent & (np.abs(cross) <= eps) & (dot < 0)
    hit |= fold
    idx = np.flatnonzero(hit)
    if len(idx) == 0:
        return None
    return int(i[idx[0]]), int(j[idx[0]])


# (points x edges) temporaries are kept near this many elements (8 MB of float64 each).
_BLOCK_ELEMENTS = 1 << 20


def points_in_polygon(x_m: np.ndarray, y_m: np.ndarray, polygon_m: np.ndarray) -> np.ndarray:
    """Crossing-number test of `(N,)` coordinates against one `(K, 2)` polygon -> bool `(N,)`.

    Vectorised over (points x edges) in blocks of about 1e6 elements. Points exactly on an edge
    may fall either way; use `points_within_margin` for a closed test.
    """
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    x1, y1 = polygon_m[:, 0], polygon_m[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    dy = np.where(y2 == y1, 1.0, y2 - y1)
    slope = (x2 - x1) / dy
    out = np.empty(len(x), dtype=bool)
    step = max(256, _BLOCK_ELEMENTS // max(len(x1), 1))
    for s in range(0, len(x), step):
        xb, yb = x[s:s + step, None], y[s:s + step, None]
        straddle = (y1 > yb) != (y2 > yb)
        x_cross = x1 + (yb - y1) * slope
        crossings = straddle & (xb < x_cross)
        out[s:s + step] = (np.count_nonzero(crossings, axis=1) & 1).astype(bool)
    return out


def edge_distance_sq(x_m: np.ndarray, y_m: np.ndarray, polygon_m: np.ndarray) -> np.ndarray:
    """Squared distance (m^2) from each of `(N,)` points to the nearest edge of the polygon."""
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    ax, ay = polygon_m[:, 0], polygon_m[:, 1]
    ex, ey = np.roll(ax, -1) - ax, np.roll(ay, -1) - ay
    inv_len_sq = 1.0 / (ex * ex + ey * ey)  # > 0: clean_polygon removed duplicate neighbours
    out = np.empty(len(x))
    step = max(256, _BLOCK_ELEMENTS // max(len(ax), 1))
    for s in range(0, len(x), step):
        px, py = x[s:s + step, None] - ax, y[s:s + step, None] - ay
        t = np.clip((px * ex + py * ey) * inv_len_sq, 0.0, 1.0)
        dx, dy = px - t * ex, py - t * ey
        out[s:s + step] = np.min(dx * dx + dy * dy, axis=1)
    return out


def signed_distance_m(x_m: np.ndarray, y_m: np.ndarray, polygon_m: np.ndarray) -> np.ndarray:
    """Signed distance (m) to the polygon boundary: negative inside, positive outside.

    1-Lipschitz in (x, y), which the airspace acceleration grid relies on to classify cells.
    """
    d = np.sqrt(edge_distance_sq(x_m, y_m, polygon_m))
    out: np.ndarray = np.where(points_in_polygon(x_m, y_m, polygon_m), -d, d)
    return out


def points_within_margin(x_m: np.ndarray, y_m: np.ndarray, polygon_m: np.ndarray,
                         margin_m: float) -> np.ndarray:
    """Closed test: inside the polygon or within `margin_m` (>= 0) of an edge -> bool `(N,)`."""
    r = margin_m + BOUNDARY_TOL_M
    near = edge_distance_sq(x_m, y_m, polygon_m) <= r * r
    out: np.ndarray = near | points_in_polygon(x_m, y_m, polygon_m)
    return out
