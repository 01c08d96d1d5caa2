"""Post-processing of a raw tree path: Algorithm 6 smoothing, vertex refinement, the Dubins airplane
path through the remaining vertices, and the exact verification (sections 4.5.3, 5.6.2). (The
altitude profile fitted over a route is `onboard.lpp.profile`.)

Everything here uses our own exact Dubins airplane paths (`shared.flight`, Owen et al. with the
asymmetric Twin Stratos envelope) sampled every ``verify_step_m`` against the exact obstacle map:
OMPL's lengths and interpolation are never trusted (ompl.md). Pure numpy, no OMPL.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.flight import Envelope, FlightError
from shared.flight.dubins import dubins_airplane_lengths, dubins_airplane_path, dubins_airplane_sample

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


def segments_free(a: FloatArray, b: FloatArray, env: Envelope, is_free: FreeFn,
                  step_m: float) -> NDArray[np.bool_]:
    """`segment_free` for N legs ``a[i] -> b[i]`` ((N, 4) each) with one Dubins sampling and one
    ``is_free`` call; a leg that cannot be built is not free."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            pts, off = dubins_airplane_sample(a, b, env, step_m)
    except FlightError:
        return np.array([segment_free(x, y, env, is_free, step_m) for x, y in zip(a, b)], dtype=bool)
    bad = ~(np.asarray(is_free(pts[:, :3]), dtype=bool) & np.all(np.isfinite(pts), axis=1))
    return np.add.reduceat(bad, off[:-1]) == 0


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
                for p in xy:                                           # at 2 deg, a metre of
                    c = np.empty((len(heads), 4))                      # extra climb costs 29 m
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


@dataclass(frozen=True)
class VerifiedPath:
    """A path that passed the exact check: vertices (K,4), dense samples (M,4), length (m);
    ``buffered``: it also keeps the caller's follower buffer (`LocalPathPlanner`), set by it."""

    vertices: FloatArray
    samples: FloatArray
    length_m: float
    buffered: bool = True

    def beats(self, other: VerifiedPath | None) -> bool:
        """Better than ``other``: a path that keeps the buffer beats one that does not, then the
        shorter one wins."""
        return other is None or (not self.buffered, self.length_m) < (not other.buffered,
                                                                       other.length_m)


def verify_through(vertices: FloatArray, env: Envelope, is_free: FreeFn,
                   step_m: float) -> tuple[VerifiedPath | None, str]:
    """Dubins airplane path through ``vertices`` sampled every ``step_m``; None + reason if any
    sample is not free (or a leg cannot be built)."""
    return verify_many([vertices], env, is_free, step_m)[0]


def verify_many(chains: list[FloatArray], env: Envelope, is_free: FreeFn,
                step_m: float) -> list[tuple[VerifiedPath | None, str]]:
    """`verify_through` for several vertex chains with one Dubins sampling and one ``is_free``
    call for all their legs (the per-call cost dominates for the few legs of a chain)."""
    out: list[tuple[VerifiedPath | None, str]] = [(None, "")] * len(chains)
    ps = [np.asarray(c, dtype=np.float64) for c in chains]
    ok = [i for i, p in enumerate(ps) if p.ndim == 2 and p.shape[0] >= 2 and p.shape[1] == 4]
    for i in set(range(len(ps))) - set(ok):
        out[i] = (None, f"chain {i}: expected (K >= 2, 4) vertices, got {ps[i].shape}")
    if not ok:
        return out
    a = np.concatenate([ps[i][:-1] for i in ok])
    b = np.concatenate([ps[i][1:] for i in ok])
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            pts, off = dubins_airplane_sample(a, b, env, step_m)
    except FlightError as exc:
        if len(ok) == 1:
            out[ok[0]] = (None, f"Dubins path through {len(ps[ok[0]])} vertices failed: {exc}")
            return out
        for i in ok:                  # one bad leg: find its chain by checking them one by one
            out[i] = verify_many([ps[i]], env, is_free, step_m)[0]
        return out
    free = np.asarray(is_free(pts[:, :3]), dtype=bool)
    finite = np.all(np.isfinite(pts), axis=1)
    leg0 = 0
    for i in ok:
        n_legs = len(ps[i]) - 1
        lo, hi = int(off[leg0]), int(off[leg0 + n_legs])
        keep = np.ones(hi - lo, dtype=bool)
        keep[(off[leg0 + 1:leg0 + n_legs] - lo)] = False     # each joint once
        samples = pts[lo:hi][keep]
        good = free[lo:hi][keep] & finite[lo:hi][keep]
        leg0 += n_legs
        if samples.shape[0] < 2:
            out[i] = (None, "Dubins path through the vertices produced no finite samples")
        elif not np.all(good):
            k = int(np.argmin(good))
            x, y, z = samples[k, :3]
            out[i] = (None, f"sample {k} at ({x:.0f}, {y:.0f}, {z:.0f}) m collides")
        else:
            length = float(np.sum(np.linalg.norm(np.diff(samples[:, :3], axis=0), axis=1)))
            out[i] = (VerifiedPath(ps[i], samples, length), "")
    return out
