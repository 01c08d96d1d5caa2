"""Post-processing of a raw tree path: Algorithm 6 smoothing, the Dubins airplane path through the
remaining vertices, and the exact verification (sections 4.5.3, 5.6.2).

Everything here uses our own exact Dubins airplane paths (`shared.flight`, Owen et al. with the
asymmetric Twin Stratos envelope) sampled every ``verify_step_m`` against the exact obstacle map:
OMPL's lengths and interpolation are never trusted (ompl.md). Pure numpy, no OMPL.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.flight import Envelope, FlightError
from shared.flight.dubins import (dubins_airplane_lengths, dubins_airplane_path, dubins_airplane_sample,
                                  dubins_path_through)

FloatArray = NDArray[np.float64]
FreeFn = Callable[[FloatArray], NDArray[np.bool_]]


def segment_free(a: FloatArray, b: FloatArray, env: Envelope, is_free: FreeFn, step_m: float) -> bool:
    """PATHFEASIBLE of Algorithms 5-7: the shortest admissible Dubins airplane path a -> b sampled
    every ``step_m`` lies entirely in free space."""
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            pts = dubins_airplane_path(a, b, env).sample(step_m)
    except FlightError:
        return False
    return bool(np.all(is_free(pts[:, :3])))


def smooth_algorithm6(poses: FloatArray, feasible: Callable[[FloatArray, FloatArray], bool],
                      stop: Callable[[], bool] | None = None) -> FloatArray:
    """Algorithm 6 (RRT smoothing, Beard & McLain [20]): keep w_start; from the current kept node
    try to reach node j+1 directly; when that is infeasible keep node j and continue from it.

    ``feasible(a, b)`` is the exact PATHFEASIBLE. If ``stop()`` fires, the remaining nodes are kept
    unchanged (the result is then less smooth, never less safe).
    """
    n = len(poses)
    if n <= 2:
        return poses.copy()
    kept = [poses[0]]
    j = 1                                   # index of the last node known reachable from kept[-1]
    while j < n - 1:
        if stop is not None and stop():
            kept.extend(poses[j:n - 1])
            break
        if not feasible(kept[-1], poses[j + 1]):
            kept.append(poses[j])
        j += 1
    kept.append(poses[-1])
    return np.asarray(kept, dtype=np.float64)


def refine_headings(poses: FloatArray, env: Envelope,
                    feasible: Callable[[FloatArray, FloatArray], bool],
                    stop: Callable[[], bool] | None = None, n_headings: int = 16,
                    passes: int = 2, tries: int = 3) -> FloatArray:
    """Re-choose the heading of every intermediate vertex to shorten the Dubins chain.

    The tree's vertices carry the random headings they were sampled with, which makes the joined
    Dubins paths wind (Algorithm 6 removes vertices but does not move them, 5.6.2). For vertex k we
    evaluate ``n_headings`` uniform headings plus the bisector of its neighbours (vectorised
    lengths of the two adjacent legs) and take the shortest whose two legs pass the exact check
    (at most ``tries`` checks per vertex). Positions, start and goal never change, so the result is
    never longer and every changed leg has been verified. Our addition, not in the thesis.
    """
    out = np.array(poses, dtype=np.float64)
    k_max = len(out) - 1
    if k_max < 2:
        return out
    grid = np.linspace(0.0, 2.0 * np.pi, n_headings, endpoint=False)
    for _ in range(passes):
        improved = False
        for k in range(1, k_max):
            if stop is not None and stop():
                return out
            a, v, b = out[k - 1], out[k], out[k + 1]
            d = b[:2] - a[:2]
            bis = float(np.arctan2(d[0], d[1]))          # heading clockwise from north
            heads = np.concatenate([[v[3], bis], grid])
            cand = np.repeat(v[None, :], len(heads), axis=0)
            cand[:, 3] = heads
            try:
                with np.errstate(invalid="ignore", divide="ignore"):
                    cost = (dubins_airplane_lengths(np.repeat(a[None], len(heads), 0), cand, env)
                            + dubins_airplane_lengths(cand, np.repeat(b[None], len(heads), 0), env))
            except FlightError:
                continue
            current = cost[0]
            for j in np.argsort(cost)[:tries]:
                if cost[j] >= current - 1.0:
                    break
                if feasible(a, cand[j]) and feasible(cand[j], b):
                    out[k] = cand[j]
                    improved = True
                    break
        if not improved:
            break
    return out


def refine_positions(poses: FloatArray, env: Envelope,
                     feasible: Callable[[FloatArray, FloatArray], bool],
                     stop: Callable[[], bool], steps_m: tuple[float, ...] = (800.0, 400.0, 200.0, 100.0),
                     n_headings: int = 8, tries: int = 2) -> FloatArray:
    """Local descent on the positions (and headings) of the intermediate vertices.

    For each step size and vertex k: the 8 compass moves of ``step`` metres (and none), at the
    current altitude and ``step / 4`` below and above it, each with the current
    heading, the bisector of the neighbours and ``n_headings`` uniform headings; the lengths of the
    two adjacent legs are evaluated at once (vectorised) and the best improving move whose two legs
    pass the exact check is taken (at most ``tries`` checks). Start and goal never change; the chain never gets longer; every changed leg is verified. Runs until ``stop()``.
    Our addition (the thesis's Algorithm 6 removes vertices but never moves them).
    """
    out = np.array(poses, dtype=np.float64)
    if len(out) < 3:
        return out
    ang = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    moves = np.column_stack([np.sin(ang), np.cos(ang)])
    grid = np.linspace(0.0, 2.0 * np.pi, n_headings, endpoint=False)
    for step in steps_m:
        for k in range(1, len(out) - 1):
            if stop():
                return out
            a, v, b = out[k - 1], out[k], out[k + 1]
            xy = np.vstack([v[:2][None], v[:2] + step * moves])                 # (9, 2)
            d = b[:2] - a[:2]
            heads = np.concatenate([[v[3], float(np.arctan2(d[0], d[1]))], grid])
            cands = []
            for z in (v[2], v[2] - 0.25 * step, v[2] + 0.25 * step):   # altitude moves too:
                for p in xy:                                           # at -2 deg, lost height
                    c = np.empty((len(heads), 4))                      # costs 29 m of path per m
                    c[:, 0], c[:, 1], c[:, 2], c[:, 3] = p[0], p[1], z, heads
                    cands.append(c)
            cand = np.vstack(cands)
            n = len(cand)
            try:
                with np.errstate(invalid="ignore", divide="ignore"):
                    cost = (dubins_airplane_lengths(np.repeat(a[None], n, 0), cand, env)
                            + dubins_airplane_lengths(cand, np.repeat(b[None], n, 0), env))
            except FlightError:
                continue
            current = cost[0]
            for j in np.argsort(cost)[:tries]:
                if not cost[j] < current - 1.0:
                    break
                if stop():
                    return out
                if feasible(a, cand[j]) and feasible(cand[j], b):
                    out[k] = cand[j]
                    break
    return out


FloorFn = Callable[[FloatArray, FloatArray], FloatArray]


def _lowest_profile(s: FloatArray, req: FloatArray, up: float, down: float) -> FloatArray:
    """Lowest altitude over arc length ``s`` that is >= ``req`` at every sample and rises at most
    ``up``, falls at most ``down`` per metre: the upper envelope of one cone per sample (two
    running maxima)."""
    fwd = np.maximum.accumulate(req + down * s) - down * s                      # after a sample
    bwd = (np.maximum.accumulate((req - up * s)[::-1]) + up * s[::-1])[::-1]    # before it
    return np.maximum(fwd, bwd)


def _knots_on(s: FloatArray, env_z: FloatArray, fixed: dict[int, float], lo_i: int, hi_i: int,
              tol_m: float, max_knots: int) -> dict[int, float]:
    """Douglas-Peucker knots on ``env_z`` between samples lo_i and hi_i: insert the sample of the
    largest deficit of each segment until the piecewise-linear profile is within ``tol_m`` of
    the envelope (segments outside [lo_i, hi_i] are left free)."""
    kz = dict(fixed)
    for _ in range(max_knots):
        ks = np.asarray(sorted(kz))
        prof = np.interp(s, s[ks], np.asarray([kz[i] for i in ks]))
        deficit = env_z - prof
        deficit[:lo_i + 1] = -np.inf
        deficit[hi_i:] = -np.inf
        added = False
        for i0, i1 in zip(ks[:-1], ks[1:]):
            if i1 - i0 >= 2:
                k = int(i0 + 1 + np.argmax(deficit[i0 + 1:i1]))
                if deficit[k] > tol_m:
                    kz[k] = float(env_z[k])
                    added = True
        if not added:
            break
    return kz


def fit_altitudes(poses: FloatArray, env: Envelope, floor_m: FloorFn, step_m: float = 15.0,
                  clearance_m: float = 10.0, slope_factor: float = 0.98, tol_m: float = 1.0,
                  max_knots: int = 64, n_alternatives: int = 2,
                  n_tail_samples: int = 9) -> list[FloatArray]:
    """Re-profile the altitudes of a vertex chain over its fixed horizontal route.

    Why: tree vertices carry the random altitudes they were sampled with. A vertex higher than
    the terrain needs must lose that height later at the -2 deg descent limit, and a leg whose
    descent is too steep for its horizontal length becomes a medium/high-altitude Dubins path
    (extra arcs or helices): measured on Tatra pair 4, 1.8-2.2 km of a 14.3-14.9 km path.

    How: the horizontal route is the chain of planar Dubins car paths through the vertices' (x, y,
    heading), sampled every ``step_m``; ``floor_m(x, y)`` (the lowest free altitude, e.g. terrain +
    vertical margin) plus ``clearance_m`` is required along it (at least 1 m, and the buffer gives
    way where a reachable start or goal needs it). The lowest admissible profile over horizontal
    arc length is the upper envelope of one cone per sample, rising at most at ``gamma_max`` and
    falling at most at ``|gamma_min|`` (both times ``slope_factor``). Knots are put on it by
    Douglas-Peucker insertion until the piecewise-linear profile is within ``tol_m`` of it; chords
    between envelope points respect both slope limits, so every leg of the new chain is a
    low-altitude Dubins path whose horizontal geometry is the car path it was sampled on (a
    sub-path of a shortest path is shortest). The original vertices keep their (x, y, heading)
    and get the profile's altitude; the knots are new vertices (poses on the route).

    When the goal is lower than the descent limit allows after some floor point of the route, the
    profile runs up to a sample i and one free Dubins leg i -> goal loses the rest (medium/high
    case, its own geometry): i is chosen among ``n_tail_samples`` samples of the route's last leg
    (up to the binding sample) by the estimated chain length, and the ``n_alternatives`` best
    (100 m apart at least) are returned, best first. A climb too steep right after the start
    gets one free leg start -> the binding sample.

    Returns candidate vertex arrays ``(K', 4)``, best first; empty when nothing can be fitted (a
    leg cannot be built). They are not verified: the caller verifies them against the exact
    obstacle map and keeps the shortest that passes. Our addition (the thesis's smoothing never
    changes altitudes).
    """
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 2:
        return []
    a = p[:-1]
    b_flat = p[1:].copy()
    b_flat[:, 2] = a[:, 2]
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            l2 = dubins_airplane_lengths(a, b_flat, env)
            pts, off = dubins_airplane_sample(a, b_flat, env, step_m)
    except FlightError:
        return []
    if not np.all(np.isfinite(l2)):
        return []
    counts = np.diff(off)
    leg = np.repeat(np.arange(len(counts)), counts)
    j = np.arange(len(pts)) - off[:-1][leg]
    leg_start = np.concatenate([[0.0], np.cumsum(l2)[:-1]])
    s_all = leg_start[leg] + j / np.maximum(counts[leg] - 1, 1) * l2[leg]
    keep = np.ones(len(pts), dtype=bool)
    keep[off[1:-1]] = False                      # a joint appears once (the next leg's start)
    s, xyh, legs = s_all[keep], pts[keep], leg[keep]
    n = len(s)
    vidx = np.concatenate([[0], np.flatnonzero(np.diff(legs)), [n - 1]])   # the joints (vertices)
    z0, zk, s_end = float(p[0, 2]), float(p[-1, 2]), float(s[-1])
    up = math.tan(env.gamma_max_rad) * slope_factor
    down = math.tan(-env.gamma_min_rad) * slope_factor
    raw = np.asarray(floor_m(xyh[:, 0], xyh[:, 1]), dtype=np.float64)
    if not np.all(np.isfinite(raw)):
        return []
    strict = raw + 1.0                           # is_free is strict: never plan on the floor itself
    strict[0], strict[-1] = z0, zk
    env_z = _lowest_profile(s, strict, up, down)
    start_ok, end_ok = bool(env_z[0] <= z0 + 1e-6), bool(env_z[-1] <= zk + 1e-6)
    reach = np.minimum(z0 + up * s if start_ok else np.inf,
                       zk + down * (s_end - s) if end_ok else np.inf)
    req = np.maximum(strict, np.minimum(raw + clearance_m, reach))
    req[0], req[-1] = z0, zk
    env_z = _lowest_profile(s, req, up, down)
    lo_i = 0 if start_ok else 1 + int(np.argmax((req - up * s)[1:]))   # the binding sample
    if end_ok:
        ends = [n - 1]
    else:
        # free last leg from sample i: estimated length = profile up to i + Dubins i -> goal
        # (only on the route's last leg up to the binding sample: a free leg across the earlier
        # route would ignore the terrain the route was found to avoid)
        bind = int(np.argmax((req + down * s)[:-1]))
        first = max(lo_i + 1, int(vidx[-2]))
        cand = np.unique(np.linspace(first, bind, n_tail_samples).round().astype(np.intp))
        cand = cand[(cand > lo_i) & (cand <= bind)]
        if cand.size == 0:
            return []
        starts = xyh[cand].copy()
        starts[:, 2] = env_z[cand]
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                tail = dubins_airplane_lengths(starts, np.repeat(p[-1][None], len(cand), 0), env)
        except FlightError:
            return []
        est = s[cand] + tail
        # a tail as short as the route's rest flies the route itself, which the envelope showed
        # too steep: only lengthened (medium / high) tails are candidates
        est[tail <= np.hypot(s_end - s[cand], env_z[cand] - zk) + 1.0] = np.inf
        ends = []
        for k in np.argsort(est):
            if len(ends) == n_alternatives:
                break
            if np.isfinite(est[k]) and all(abs(s[cand[k]] - s[e]) >= 100.0 for e in ends):
                ends.append(int(cand[k]))
    out_list = []
    for hi_i in ends:
        fixed = {0: z0, n - 1: zk, lo_i: z0 if lo_i == 0 else float(env_z[lo_i]),
                 hi_i: zk if hi_i == n - 1 else float(env_z[hi_i])}
        kz = _knots_on(s, env_z, fixed, lo_i, hi_i, tol_m, max_knots)
        ks = np.asarray(sorted(kz))
        zs = np.asarray([kz[i] for i in ks])
        out_idx = np.union1d(ks, vidx)
        # vertices inside a free leg are dropped (its Dubins path replaces their route)
        inside = ((out_idx > 0) & (out_idx < lo_i)) | ((out_idx > hi_i) & (out_idx < n - 1))
        out_idx = out_idx[~inside]
        out = xyh[out_idx].copy()
        out[:, 2] = np.interp(s[out_idx], s[ks], zs)
        isv = np.isin(out_idx, vidx)
        vsel = np.searchsorted(vidx, out_idx[isv])
        out[isv, 0], out[isv, 1], out[isv, 3] = p[vsel, 0], p[vsel, 1], p[vsel, 3]
        out[0, 2], out[-1, 2] = z0, zk
        # a knot within a metre of a neighbour adds nothing but a degenerate leg
        gap = np.hypot(*np.diff(out[:, :2], axis=0).T)
        close = np.zeros(len(out), dtype=bool)
        close[1:] |= gap < 1.0
        close[:-1] |= gap < 1.0
        out_list.append(out[~(close & ~isv)])
    return out_list


@dataclass(frozen=True)
class VerifiedPath:
    """A path that passed the exact check: vertices (K,4), dense samples (M,4), length (m)."""

    vertices: FloatArray
    samples: FloatArray
    length_m: float


def verify_through(vertices: FloatArray, env: Envelope, is_free: FreeFn,
                   step_m: float) -> tuple[VerifiedPath | None, str]:
    """Dubins airplane path through ``vertices`` sampled every ``step_m``; None + reason if any
    sample is not free (or a leg cannot be built)."""
    try:
        samples = dubins_path_through(vertices, env, step_m)
    except FlightError as exc:
        return None, f"Dubins path through {len(vertices)} vertices failed: {exc}"
    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim != 2 or samples.shape[0] < 2 or not np.all(np.isfinite(samples)):
        return None, "Dubins path through the vertices produced no finite samples"
    free = is_free(samples[:, :3])
    if not np.all(free):
        k = int(np.argmin(free))
        x, y, z = samples[k, :3]
        return None, f"sample {k} at ({x:.0f}, {y:.0f}, {z:.0f}) m collides"
    length = float(np.sum(np.linalg.norm(np.diff(samples[:, :3], axis=0), axis=1)))
    return VerifiedPath(np.asarray(vertices, dtype=np.float64), samples, length), ""
