"""Shortest horizontal routes that a 2 deg climb can follow: a geodesic wavefront on a coarse grid.

A route is worth fitting (`onboard.lpp.profile.fit_altitudes`) when the terrain along it stays
below what the aircraft can have climbed by then. On a coarse grid (blocks of the `FloorGrid`,
about ``cell_m`` square) the wavefront from the start computes the route distance D(c) of every
cell, expanding only into cells whose floor is below the altitude reachable there:

    floor(c) < z_start + tan(gamma_max) * D(c) + allowance,        floor(c) < ceiling,

where the allowance is the extra height loiters may add (0: routes that need none, round the
terrain and up the valleys; larger: routes over terrain a loiter makes reachable). A cell with a
no-fly band counts with the band's top (routes pass over a zone or round it, never under it).
D is the fixed point of ``D = min(D, min over the 8 neighbours (D_n + step))`` restricted to the
cells whose floor the shortest way in has climbed above, computed by vectorised relaxation
sweeps. (A heuristic, on purpose: a longer, winding way in could climb above more cells, but it
wanders to climb, which a loiter does more compactly; the allowance is that loiter.) the route backtracks from the goal
along decreasing D and is pulled taut (line of sight over reachable cells). Its vertices get the
bisector headings; the altitudes are the fit's job, the exact verification the judge's.

Pure numpy, built once per map and floor grid; a route costs a few ms (tens of sweeps over a
few thousand cells). Not thread safe (read-only after construction, so concurrent reads are fine).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.floor_grid import FloorGrid

FloatArray = NDArray[np.float64]
_STEPS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))


def bisector_headings(poses: FloatArray, only: tuple[int, ...] | None = None) -> FloatArray:
    """``poses`` (K, 4) with every intermediate vertex's heading (or those of the indices
    ``only``) set to the bisector of its legs in and out (clockwise from north); the first and
    last poses unchanged. In place; returned."""
    inner = range(1, len(poses) - 1)
    for k in inner if only is None else [i for i in only if i in inner]:
        a, b = poses[k] - poses[k - 1], poses[k + 1] - poses[k]
        ua = a[:2] / max(float(np.hypot(*a[:2])), 1e-9)
        ub = b[:2] / max(float(np.hypot(*b[:2])), 1e-9)
        t = ua + ub
        poses[k, 3] = math.atan2(t[0], t[1]) % (2.0 * math.pi)
    return poses


class GeodesicRoutes:
    """The coarse floor of one map (``floor_m`` (ny, nx): blocks of ``FloorGrid`` cells, the
    highest cell floor or no-fly band top in each) and its routes (module docstring)."""

    def __init__(self, grid: FloorGrid, cell_m: float = 300.0) -> None:
        fine = np.where(np.isfinite(grid.nfz_hi_m), np.maximum(grid.floor_m, grid.nfz_hi_m),
                        grid.floor_m)
        fx, fy = grid.centres_m()
        k = max(1, int(round(cell_m / float(fx[1] - fx[0]))))
        ny, nx = -(-fine.shape[0] // k), -(-fine.shape[1] // k)
        pad = np.pad(fine, ((0, ny * k - fine.shape[0]), (0, nx * k - fine.shape[1])), mode="edge")
        self.floor_m = pad.reshape(ny, k, nx, k).max(axis=(1, 3))
        self.step_x_m = float(fx[1] - fx[0]) * k
        self.step_y_m = float(fy[1] - fy[0]) * k
        self.x0_m = float(fx[0]) - 0.5 * float(fx[1] - fx[0]) + 0.5 * self.step_x_m
        self.y0_m = float(fy[0]) - 0.5 * float(fy[1] - fy[0]) + 0.5 * self.step_y_m
        self.bounds_m = grid.bounds_m

    def _cell(self, x: float, y: float) -> tuple[int, int] | None:
        j = int(round((x - self.x0_m) / self.step_x_m))
        i = int(round((y - self.y0_m) / self.step_y_m))
        ny, nx = self.floor_m.shape
        return (i, j) if 0 <= i < ny and 0 <= j < nx else None

    def distances_m(self, start: FloatArray, tan_climb: float, allowances_m: tuple[float, ...],
                    ceiling_m: float, goal: FloatArray | None = None,
                    max_sweeps: int = 400) -> NDArray[np.float64]:
        """D (A, ny, nx): per allowance, the route distance from ``start`` of every reachable cell
        (inf where the terrain stays out of reach); see the module docstring. The allowances
        share each sweep (one numpy call for all). With ``goal``, the sweeps stop once every
        allowance that reaches the goal's cell (or a neighbour) has done so and a third as many
        sweeps again have run (sweep k settles every route of k cells; later ones rarely shorten
        the goal's)."""
        ny, nx = self.floor_m.shape
        na = len(allowances_m)
        d = np.full((na, ny, nx), np.inf)
        c = self._cell(float(start[0]), float(start[1]))
        if c is None:
            return d
        d[:, c[0], c[1]] = 0.0
        sx, sy = self.step_x_m, self.step_y_m
        reach0 = float(start[2]) + np.asarray(allowances_m, dtype=np.float64)[:, None, None]
        floor = self.floor_m[None]
        below_ceiling = floor < ceiling_m
        pad = np.full((na, ny + 2, nx + 2), np.inf)
        cg = None if goal is None else self._cell(float(goal[0]), float(goal[1]))
        near = None if cg is None else (slice(None), slice(max(cg[0] - 1, 0), cg[0] + 2),
                                        slice(max(cg[1] - 1, 0), cg[1] + 2))
        reached_at = np.full(na, -1)
        for sweep in range(max_sweeps):
            pad[:, 1:-1, 1:-1] = d
            best = d.copy()
            for di, dj in _STEPS:
                step = math.hypot(di * sy, dj * sx)
                np.minimum(best, pad[:, 1 + di:1 + di + ny, 1 + dj:1 + dj + nx] + step, out=best)
            best = np.where(below_ceiling & (floor < reach0 + tan_climb * best), best, np.inf)
            best[:, c[0], c[1]] = 0.0
            settled = np.all(best == d, axis=(1, 2))         # a layer that no longer changes
            d = best
            if near is not None:
                hit = np.isfinite(d[near]).any(axis=(1, 2))
                reached_at = np.where((reached_at < 0) & hit, sweep, reached_at)
                settled |= (reached_at >= 0) & (sweep >= reached_at + 1 + reached_at // 3)
            if settled.all():
                break
        return d

    def routes(self, start: FloatArray, goal: FloatArray, tan_climb: float,
               allowances_m: tuple[float, ...], ceiling_m: float) -> list[FloatArray | None]:
        """Per allowance, the taut route ``[start, v_1, ..., goal]`` (K, 4) through reachable
        cells, vertex altitudes a placeholder (the start's), headings the bisectors; None where
        the goal's cell is out of reach."""
        dist = self.distances_m(start, tan_climb, allowances_m, ceiling_m, goal)
        return [self._route(start, goal, d) for d in dist]

    def route(self, start: FloatArray, goal: FloatArray, tan_climb: float, allowance_m: float,
              ceiling_m: float) -> FloatArray | None:
        """`routes` for one allowance."""
        return self.routes(start, goal, tan_climb, (allowance_m,), ceiling_m)[0]

    def _route(self, start: FloatArray, goal: FloatArray, d: NDArray[np.float64]) -> FloatArray | None:
        """Backtrack from the goal to the neighbour of least D until the start, pull taut."""
        cg = self._cell(float(goal[0]), float(goal[1]))
        cs = self._cell(float(start[0]), float(start[1]))
        if cg is None or cs is None:
            return None
        # the goal cell itself may be high (the goal is verified exactly): enter from a neighbour
        ny, nx = d.shape
        if not math.isfinite(d[cg]):
            nb = [(cg[0] + di, cg[1] + dj) for di, dj in _STEPS
                  if 0 <= cg[0] + di < ny and 0 <= cg[1] + dj < nx]
            nb = [n for n in nb if math.isfinite(d[n])]
            if not nb:
                return None
            cells = [cg, min(nb, key=lambda n: d[n])]
        else:
            cells = [cg]
        while cells[-1] != cs:
            i, j = cells[-1]
            nxt = min(((i + di, j + dj) for di, dj in _STEPS
                       if 0 <= i + di < ny and 0 <= j + dj < nx), key=lambda n: d[n])
            if not d[nxt] < d[i, j] or len(cells) > ny * nx:
                return None
            cells.append(nxt)
        pts = [(float(goal[0]), float(goal[1]))]
        pts += [(self.x0_m + j * self.step_x_m, self.y0_m + i * self.step_y_m) for i, j in cells[1:-1]]
        pts.append((float(start[0]), float(start[1])))
        taut = self._pull(pts[::-1], np.isfinite(d))
        out = np.empty((len(taut), 4))
        out[:, :2] = taut
        out[:, 2] = float(start[2])
        out[0], out[-1] = start, goal
        return bisector_headings(out)

    def _pull(self, pts: list[tuple[float, float]], ok: NDArray[np.bool_]) -> FloatArray:
        """Greedy string pulling: from each kept point, the farthest later point in sight (the
        straight segment stays on reachable cells, sampled about every half cell; all the
        segments from one point are sampled at once)."""
        p = np.asarray(pts, dtype=np.float64)
        keep = [0]
        half = 0.5 * min(self.step_x_m, self.step_y_m)
        ny, nx = ok.shape
        while keep[-1] < len(p) - 1:
            a = p[keep[-1]]
            later = p[keep[-1] + 1:]
            m = max(2, int(float(np.max(np.hypot(*(later - a).T))) / half) + 1)
            t = np.linspace(0.0, 1.0, m)[None, :, None]
            seg = a + t * (later[:, None, :] - a)                       # (n_later, m, 2)
            j = np.rint((seg[..., 0] - self.x0_m) / self.step_x_m).astype(int)
            i = np.rint((seg[..., 1] - self.y0_m) / self.step_y_m).astype(int)
            inside = (i >= 0) & (i < ny) & (j >= 0) & (j < nx)
            seen = np.all(inside & ok[np.clip(i, 0, ny - 1), np.clip(j, 0, nx - 1)], axis=1)
            seen[0] = True                     # the next point of the backtracked route
            keep.append(keep[-1] + 1 + int(np.flatnonzero(seen)[-1]))
        return p[keep]
