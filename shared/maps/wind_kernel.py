"""Compiled kernel of `WindMap`'s per-point-time query (eq. 3.9, 4D linear, clamped).

One pass per point: locate the point on the four axes, take its row of the cell-major pair table
(`WindMap._pair_stack`: the 16 corner vectors of its cell at the two bracketing times, 384
contiguous bytes) and contract it with the 16 quadrilinear weights, where the numpy formulation
of the same arithmetic needs ~30 array passes per chunk (figures: `bench/maps.py`,
`bench/RESULTS.md`).

Numba compiles on first use and caches the machine code next to this file (`cache=True`), so only
the first process after an install pays the compilation (~3 s). Importing numba costs ~60 MB of
resident memory and ~0.3 s, which is why `shared.maps.wind` imports this module only when a
per-point-time batch query runs (the ground station's cost function and the benchmark); the
onboard daemon's scalar-time queries never load it.

Semantics are exactly `WindMap`'s: every coordinate clamped to its axis (+-inf clamp too), a
single-node axis is constant, NaN in any coordinate gives NaN wind.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["interp_pairs"]


@njit(cache=True, nogil=True, inline="always")
def _locate(v: float, nodes: NDArray[np.float64], uniform: bool,
            inv_step: float) -> tuple[int, float]:
    """Cell index and fraction of `v` on one axis, as `_AxisIndex.locate` (v is not NaN)."""
    n = nodes.size
    if n < 2:
        return 0, 0.0
    if uniform:
        u = (v - nodes[0]) * inv_step
        u = min(max(u, 0.0), n - 1.0)
        i = min(int(u), n - 2)
        return i, u - i
    i = min(max(np.searchsorted(nodes, v, side="right") - 1, 0), n - 2)
    lo = nodes[i]
    f = (v - lo) / (nodes[i + 1] - lo)
    return i, min(max(f, 0.0), 1.0)


@njit(cache=True, nogil=True)
def interp_pairs(table: NDArray[np.float64], x_nodes: NDArray[np.float64],
                 y_nodes: NDArray[np.float64], z_nodes: NDArray[np.float64],
                 t_nodes: NDArray[np.float64], uniform: NDArray[np.bool_],
                 inv_step: NDArray[np.float64], points: NDArray[np.float64],
                 t_s: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """Wind `out (N, 3)` at `points (N, 3)` and per-point times `t_s (N,)`.

    `table` is `(pairs * cells, 48)`, column `16 * component + 8 * dt + corner` with corner
    `(dx, dy, dz)` row-major, row `pair * cells + (ix * cy + iy) * cz + iz` (cells per axis
    `c = max(n - 1, 1)`). `uniform` and `inv_step` are per axis (x, y, z, t)."""
    cy = max(y_nodes.size - 1, 1)
    cz = max(z_nodes.size - 1, 1)
    m = max(x_nodes.size - 1, 1) * cy * cz
    last_row = table.shape[0] - 1
    w = np.empty(16)
    for n in range(points.shape[0]):
        x, y, z, t = points[n, 0], points[n, 1], points[n, 2], t_s[n]
        if np.isnan(x + y + z + t):
            out[n, 0] = out[n, 1] = out[n, 2] = np.nan
            continue
        ix, fx = _locate(x, x_nodes, uniform[0], inv_step[0])
        iy, fy = _locate(y, y_nodes, uniform[1], inv_step[1])
        iz, fz = _locate(z, z_nodes, uniform[2], inv_step[2])
        it, ft = _locate(t, t_nodes, uniform[3], inv_step[3])
        row = min(it * m + (ix * cy + iy) * cz + iz, last_row)
        # Quadrilinear weights in the table's column order: time, then (dx, dy, dz) row-major.
        k = 0
        for wt in (1.0 - ft, ft):
            for wx in (1.0 - fx, fx):
                wtx = wt * wx
                for wy in (1.0 - fy, fy):
                    wtxy = wtx * wy
                    w[k] = wtxy * (1.0 - fz)
                    w[k + 1] = wtxy * fz
                    k += 2
        for c in range(3):
            s = 0.0
            base = 16 * c
            for j in range(16):
                s += table[row, base + j] * w[j]
            out[n, c] = s
