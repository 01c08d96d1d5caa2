"""Dubins airplane paths (dissertation 2.6.2, eq. (2.7); Owen, Beard & McLain 2014).

A Dubins airplane flies at constant airspeed with a bounded turn radius ``R = r_min_m`` and a
bounded flight-path angle. The shortest path between two poses is found from the shortest planar
Dubins car path (:mod:`shared.flight.dubins2d`) of horizontal length ``L`` and the altitude
change ``dz``. Let ``gamma_lim`` be the limit that applies to the sign of ``dz``
(``gamma_max_rad`` for climbs, ``|gamma_min_rad|`` for descents: the envelope is **asymmetric**)
and ``l_req = |dz| / tan(gamma_lim)`` the horizontal length the climb or descent needs.

For the Twin Stratos (climb <= pi/90, descent <= pi/12) helices serve climbs: a 2 deg climb
gains 35 m per km, so a climb of more than about 100 m over a few kilometres needs a helix or a
longer route, while a descent of up to 15 deg is flown straight.

* **low** altitude, ``l_req <= L``: the car path flown at the constant ``gamma = atan(dz / L)``.
* **high** altitude, ``l_req >= L + 2 pi R``: ``k = floor((l_req - L) / (2 pi R))`` full helical
  turns at the constant limit angle. *Helix radius rule (our choice)*: the car path keeps ``R``
  and only the helix radius is enlarged to ``R_h = (l_req - L) / (2 pi k)`` (in
  ``[R, 2R)``), which is closed form and vectorises. The paper (and OMPL) instead enlarge the
  radius of the whole path and find it by bisection. Both give a horizontal length of exactly
  ``l_req``, which is the lower bound of every admissible path, so **the lengths are equal**;
  only the geometry differs. The helix turns in the direction of the adjacent arc and is flown at
  the start for climbs (``H_L LSL``) and at the end for descents (``LSL H_L``), as in eq. (2.7).
* **medium** altitude, otherwise: an intermediate arc is inserted (the paper's approach) so that
  the horizontal length becomes exactly ``l_req``: for climbs the path starts with a turn of
  angle ``psi`` on one of the two start circles and continues with a Dubins word from the state
  reached (words such as ``RLSR``, ``LRSL``, ``LRLR``); ``psi`` is found by a vectorised grid
  scan over ``[0, 2 pi]`` followed by bisection, accepting a root only when the residual is below
  1e-9 R (a bracket around a jump of the word length is rejected). Only the words that turn
  against the intermediate arc can have a root (one that continues it stays on the same circle,
  so ``psi`` + its length is constant but for 2 pi jumps) and are refined; brackets found to
  straddle a jump are dropped after the bisections, and the first three brackets of every pair
  are refined in one pass (the rest only where none held a root); the right-turn grid is
  scanned only for the pairs whose left-turn brackets do not fill the pass. The same roots, bit
  for bit, as the eager round-by-round refinement before, at 0.7-0.85x its CPU. For descents the reversed
  problem is solved and the path reversed, which puts the intermediate arc before the final turn
  (``LSRL``, ``RSLR``, ...), as in the thesis's eq. (2.7). The result again reaches the lower
  bound ``|dz| / sin(gamma_lim)``. For close poses (horizontal distance below about 4 R) the
  lengths of bounded-curvature paths can have gaps (Ayala & Rubinstein: the shortest path may lie
  in an isolated homotopy class whose paths cannot be lengthened continuously), and about 4 % of
  medium pairs (0.5 % of uniformly random pairs in a 5 km box) have no root in these families.
  The path is then the shortest candidate at least ``l_req`` long on a fine grid (512 cells) of
  all families, flown at the shallower angle ``atan(|dz| / length_2d_m)``; a turn of
  ``psi = 2 pi`` followed by the car path (``L + 2 pi R``) is always such a candidate. Scanning
  radius-enlarged words (the other classic lengthening) found nothing shorter for those pairs.
  These paths are admissible but not proven shortest; OMPL returns no path at all for them.

Speed: ``dubins_airplane_sample(..., compiled=True)`` solves the medium pairs and samples the
paths in numba kernels (`shared.flight.dubins_kernel`; the same roots, psi to 1e-9, samples to
1e-6 m); the GPP uses it, the onboard processes use the numpy code here and never load numba.

Outputs: ``length_m`` is the 3D arc length ``hypot(length_2d_m, dz)`` (the flight-path angle is
constant along a path). Poses are ``(x east m, y north m, z AMSL m, heading_rad clockwise from
north)``; sampled headings are wrapped to ``[0, 2 pi)``.

Coincident start and goal positions (all three coordinates within 1e-6 m) raise
:class:`FlightError`, whatever the headings: a zero-length path has no direction of travel, and a
turn on the spot is not a Dubins path (the aircraft would have to fly a full loop, which the caller
should ask for explicitly with an intermediate pose).

Where we differ from OMPL's ``OwenStateSpace`` (OMPL 2.0.1, measured in
tests/shared/flight/test_dubins_ompl.py on 3 x 1000 seeded pairs): OMPL takes one symmetric pitch
limit (we take the asymmetric range; the Twin Stratos envelope is compared per case, Owen at
pi/90 for climbs and at pi/12 for descents); wherever OMPL returns a path its length agrees with ours
(low altitude to 1e-9, medium/high to 1e-6 relative, limited by OMPL's bisections) and its
geometry is never shorter than ours; but ``getPath`` returns None for 6 % (pi/12) to 14 % (pi/90)
of the pairs (a third of the medium pairs at pi/12), where we return an admissible path whose
sampled geometry the tests check. High-altitude geometry differs (helix radius rule, above) at
equal length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.flight.dubins2d import (
    TWO_PI, WORD_SIGNS, WORDS, dubins_word, dubins_words, shortest_words,
)
from shared.flight.envelope import Envelope
from shared.flight.errors import FlightError

__all__ = [
    "DubinsAirplanePath",
    "DubinsSegment",
    "dubins_airplane_lengths",
    "dubins_airplane_path",
    "dubins_airplane_sample",
    "dubins_path_through",
]

Case = Literal["low", "medium", "high"]
_CASES: Final[tuple[Case, Case, Case]] = ("low", "medium", "high")
_LOW, _MEDIUM, _HIGH = 0, 1, 2
#: Segment kinds in the plan table.
_EMPTY, _LINE, _ARC, _HELIX = 0, 1, 2, 3
_NSEG: Final[int] = 4
#: Positions closer than this (m, in every coordinate) are coincident.
COINCIDENT_TOL_M: Final[float] = 1e-6
_GRID: Final[int] = 32  # medium case: grid cells over psi in [0, 2 pi]
_ROUNDS: Final[int] = 4  # medium case: rounds of ...
_BRACKETS: Final[int] = 3  # ... brackets refined together per pair before the grid fallback
# (the same 12 brackets per pair as 2 x 6, in the same order, so the same root; measured on
# 6340 medium pairs of GPP runs: only 40 % of the pairs have their root in the first bracket,
# 99.9 % in the first three, and 3 x 4 refines 17 % fewer rows than 6 x 2)
_REFINE: Final[int] = 24  # root refinement steps per bracket ...
_BISECT_FIRST: Final[int] = 8  # ... of which the first are bisection, then Illinois
_CHUNK: Final[int] = 4096  # medium pairs solved per batch (bounds the scan's memory)
_FINE_GRID: Final[int] = 512  # grid cells of the no-root fallback
_JUMP: Final[float] = 0.05  # |f| (units of R) at both ends of a refined bracket: a jump
_ROOT_TOL: Final[float] = 1e-9  # accepted residual, in units of R
_PER_WORD_MIN: Final[int] = 2048  # rows from which `_family_value` evaluates only the needed word
_FLAT: Final[float] = 1e-6  # |f| (units of R) above which a flat family's bracket is a jump


# ----------------------------------------------------------------------------------------------
# Input checks
# ----------------------------------------------------------------------------------------------


def _check_env(env: Envelope) -> Envelope:
    if not isinstance(env, Envelope):
        raise FlightError(f"env must be an Envelope, got {type(env).__name__}")
    return env


def _as_pose_array(name: str, poses: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise FlightError(f"{name} must be a numeric (N, 4) array, got {poses!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise FlightError(f"{name} must have shape (N, 4), got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FlightError(f"{name}[{i}] must be finite, got {arr[i].tolist()}")
    return arr


def _as_pose(name: str, pose: ArrayLike) -> NDArray[np.float64]:
    try:
        arr = np.asarray(pose, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise FlightError(f"{name} must be a numeric pose (4,), got {pose!r}") from exc
    if arr.shape != (4,):
        raise FlightError(f"{name} must have shape (4,) = (x, y, z, heading_rad), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise FlightError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _check_pairs(
    starts: ArrayLike, goals: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    s = _as_pose_array("starts", starts)
    g = _as_pose_array("goals", goals)
    if s.shape != g.shape:
        raise FlightError(f"starts and goals must have the same shape, got {s.shape} and {g.shape}")
    same = (np.abs(g[:, :3] - s[:, :3]) <= COINCIDENT_TOL_M).all(axis=1)
    if same.any():
        i = int(np.flatnonzero(same)[0])
        raise FlightError(
            f"start and goal positions coincide at pair {i}: start={s[i].tolist()}, "
            f"goal={g[i].tolist()} (no Dubins path between poses at the same position)"
        )
    return s, g


def _check_step(step_m: float) -> float:
    try:
        st = float(step_m)
    except (TypeError, ValueError) as exc:
        raise FlightError(f"step_m must be a number, got {step_m!r}") from exc
    if not math.isfinite(st) or st <= 0.0:
        raise FlightError(f"step_m must be finite and > 0, got {step_m!r}")
    return st


# ----------------------------------------------------------------------------------------------
# The plan table: every path as four typed segments (N, 4) plus one flight-path angle per path
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Plan:
    """Vectorised description of N paths (internal). Turn signs are map-frame: +1 = R
    (clockwise, heading increases), -1 = L, 0 = straight."""

    kind: NDArray[np.int8]  # (N, 4) _EMPTY/_LINE/_ARC/_HELIX
    turn: NDArray[np.float64]  # (N, 4)
    radius_m: NDArray[np.float64]  # (N, 4) (inf for lines and empty)
    len2d_m: NDArray[np.float64]  # (N, 4)
    helix_turns: NDArray[np.int64]  # (N,) full helical turns (0 if none)
    tan_gamma: NDArray[np.float64]  # (N,)
    case: NDArray[np.int8]  # (N,)
    exact: NDArray[np.bool_]  # (N,) False for medium paths longer than the lower bound

    @property
    def length_2d_m(self) -> NDArray[np.float64]:
        out: NDArray[np.float64] = self.len2d_m.sum(axis=1)
        return out


def _word_segments(
    k: NDArray[np.intp], t: NDArray[np.float64], p: NDArray[np.float64], q: NDArray[np.float64],
    r_m: float,
) -> tuple[NDArray[np.int8], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(kind, turn, radius, len2d) of shape (N, 3) for the 2D words ``k`` with params t, p, q."""
    sg = WORD_SIGNS[k]  # (N, 3) math signs, +1 = L
    turn = -sg  # map frame: +1 = R
    ang = np.stack([t, p, q], axis=1)
    kind = np.where(sg == 0.0, _LINE, _ARC).astype(np.int8)
    radius = np.where(sg == 0.0, np.inf, r_m)
    len2d = ang * r_m  # arcs: angle * R; straight: p is length / R
    return kind, turn, radius, len2d


def _state_after_arc(
    x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
    sigma: float | NDArray[np.float64], psi: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Normalised (radius 1) math-frame state after turning ``psi`` rad (sigma +1 = left)."""
    th1 = th + sigma * psi
    return x + sigma * (np.sin(th1) - np.sin(th)), y - sigma * (np.cos(th1) - np.cos(th)), th1


def _continuation_problem(
    x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
    gx: NDArray[np.float64], gy: NDArray[np.float64], gth: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(d, alpha, beta)`` of the normalised car problem from math-frame states to the goals."""
    dx, dy = gx - x, gy - y
    bearing = np.arctan2(dy, dx)
    return np.hypot(dx, dy), th - bearing, gth - bearing


def _continuation(
    x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
    gx: NDArray[np.float64], gy: NDArray[np.float64], gth: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """All six words (t, p, q), each (6, ...), from normalised math-frame states to the goals."""
    return dubins_words(*_continuation_problem(x, y, th, gx, gy, gth))


def _family_value(
    th0: NDArray[np.float64], gx: NDArray[np.float64], gy: NDArray[np.float64],
    gth: NDArray[np.float64], l_req: NDArray[np.float64], sigma: NDArray[np.float64],
    fam: NDArray[np.intp], psi: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.float64],
           NDArray[np.float64]]:
    """``f(psi) - l_req`` of family ``fam`` (0-5 one word, 6 the shortest word) after a turn of
    ``psi`` in direction ``sigma``, and the word and its (t, p, q). All arrays (n,).

    A fixed word is evaluated alone (`dubins_word`: the same closed form as `dubins_words`, so
    the same values bit for bit); only family 6 needs all six."""
    z = np.zeros_like(psi)
    xs, ys, ths = _state_after_arc(z, z, th0, sigma, psi)
    d, al, be = _continuation_problem(xs, ys, ths, gx, gy, gth)
    if psi.size < _PER_WORD_MIN:  # few rows: fewer numpy calls beat fewer words
        ta, pa, qa = dubins_words(d, al, be)
        tot = np.where(np.isnan(ta), np.inf, ta + pa + qa)
        wk = np.where(fam == 6, np.argmin(tot, axis=0), fam)[None]
        sel = np.take_along_axis(tot, wk, axis=0)[0]
        return (psi + sel - l_req, wk[0], np.take_along_axis(ta, wk, axis=0)[0],
                np.take_along_axis(pa, wk, axis=0)[0], np.take_along_axis(qa, wk, axis=0)[0])
    t, p, q = np.empty_like(psi), np.empty_like(psi), np.empty_like(psi)
    w = np.asarray(fam, dtype=np.intp).copy()
    for k in range(7):
        i = np.flatnonzero(fam == k)
        if i.size == 0:
            continue
        if k < 6:
            t[i], p[i], q[i] = dubins_word(k, d[i], al[i], be[i])
            continue
        ta, pa, qa = dubins_words(d[i], al[i], be[i])
        tot = np.where(np.isnan(ta), np.inf, ta + pa + qa)
        wk = np.argmin(tot, axis=0)[None]
        w[i] = wk[0]
        t[i] = np.take_along_axis(ta, wk, axis=0)[0]
        p[i] = np.take_along_axis(pa, wk, axis=0)[0]
        q[i] = np.take_along_axis(qa, wk, axis=0)[0]
    sel = np.where(np.isnan(t), np.inf, t + p + q)
    return psi + sel - l_req, w, t, p, q


def _scan(
    gx: NDArray[np.float64], gy: NDArray[np.float64], th0: NDArray[np.float64],
    gth: NDArray[np.float64], l_req: NDArray[np.float64], sigma: float,
    psi_grid: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``f - l_req`` of the 7 families after a turn in direction ``sigma`` on the grid over psi,
    ``(m, 7, G + 1)``: the 6 words (-> NaN = inf when infeasible) and their minimum."""
    m, g1 = gx.size, psi_grid.size
    psi2 = np.broadcast_to(psi_grid, (m, g1))
    z = np.zeros((m, g1))
    xs, ys, ths = _state_after_arc(z, z, th0[:, None], sigma, psi2)
    t, p, q = _continuation(xs, ys, ths, gx[:, None], gy[:, None], gth[:, None])
    tot = np.where(np.isnan(t), np.inf, t + p + q)  # (6, m, G+1)
    fams = np.concatenate([tot, tot.min(axis=0)[None]], axis=0) + psi2 - l_req[:, None]
    out: NDArray[np.float64] = fams.transpose(1, 0, 2)
    return out


def _refine(
    gx: NDArray[np.float64], gy: NDArray[np.float64], th0: NDArray[np.float64],
    gth: NDArray[np.float64], l_req: NDArray[np.float64], psi_grid: NDArray[np.float64],
    h: NDArray[np.float64], rank_lo: int, rank_hi: int, todo: NDArray[np.bool_],
) -> tuple[NDArray[np.bool_], tuple[NDArray[np.float64], ...]]:
    """Refine the grid brackets of rank ``rank_lo + 1 .. rank_hi`` (in the order sigma, family,
    psi; ``h`` is ``(m, 2, 7, G + 1)`` from `_scan`) of the pairs ``todo`` all at once; the
    first accepted root of every pair wins (see `_solve_medium`).

    Returns ``ok (m,)`` and ``sigma, psi, word, t, p, q`` (m,) (meaningful where ok)."""
    m = gx.size
    ok = np.zeros(m, dtype=bool)
    res = [np.ones(m), np.zeros(m), np.zeros(m, dtype=np.intp), np.zeros(m), np.zeros(m),
           np.zeros(m)]
    finite = np.isfinite(h[..., :-1]) & np.isfinite(h[..., 1:])
    cand = (finite & (h[..., :-1] <= 0.0) & (h[..., 1:] >= 0.0)).reshape(m, -1)
    rank = np.cumsum(cand, axis=1)
    rows, c = np.nonzero(cand & (rank > rank_lo) & (rank <= rank_hi) & todo[:, None])
    ks, fam, j = c // (7 * _GRID), (c // _GRID) % 7, c % _GRID
    sig = np.where(ks == 0, 1.0, -1.0)
    flo, fhi = h[rows, ks, fam, j], h[rows, ks, fam, j + 1]
    # a word whose first turn continues the intermediate arc (LSL, LSR, LRL after a left turn;
    # RSL, RSR, RLR after a right one) stays on the same circle: psi + its length is constant
    # but for a jump of 2 pi where its first arc wraps, so its bracket straddles that jump and
    # refining it could only reject it (unless the constant is within _FLAT of l_req: then it
    # is refined like the others)
    flat = (fam < 6) & (WORD_SIGNS[np.minimum(fam, 5), 0] == sig)
    flat &= np.minimum(-flo, fhi) > _FLAT
    keep = np.flatnonzero(~flat)
    rows, fam, j, sig, flo, fhi = rows[keep], fam[keep], j[keep], sig[keep], flo[keep], fhi[keep]
    lo, hi = psi_grid[j], psi_grid[j + 1]
    side = np.zeros(rows.size)
    for it in range(_REFINE):
        if rows.size == 0:
            break
        if it < _BISECT_FIRST:
            x = 0.5 * (lo + hi)
        else:  # Illinois: regula falsi halving the stale end's value
            den = fhi - flo
            use = np.isfinite(den) & (den > 0.0)  # else bisect (infeasible word inside)
            x = np.where(use, hi - np.where(use, fhi, 0.0) * (hi - lo)
                         / np.where(use, den, 1.0), 0.5 * (lo + hi))
            x = np.clip(x, lo, hi)
        fx = _family_value(th0[rows], gx[rows], gy[rows], gth[rows], l_req[rows], sig, fam, x)[0]
        fx = np.where(np.isnan(fx), np.inf, fx)  # an infeasible word counts as too long
        left = fx <= 0.0
        lo, flo = np.where(left, x, lo), np.where(left, fx, flo)
        hi, fhi = np.where(left, hi, x), np.where(left, fhi, fx)
        if it >= _BISECT_FIRST:
            fhi = np.where(left & (side == 1.0), 0.5 * fhi, fhi)
            flo = np.where(~left & (side == -1.0), 0.5 * flo, flo)
        side = np.where(left, 1.0, -1.0)
        if it == _BISECT_FIRST - 1:
            # after the bisections a bracket is ~8e-4 rad wide; if f is still far from 0 at both
            # ends (a slope above ~60), it straddles a jump of the word length: dropped
            live = np.flatnonzero(np.minimum(-flo, fhi) <= _JUMP)
            rows, fam, sig, lo, hi, flo, fhi, side = (
                v[live] for v in (rows, fam, sig, lo, hi, flo, fhi, side))
        # done when every bracket has its root
        elif it >= _BISECT_FIRST and np.all(
            (np.minimum(-flo, fhi) <= 1e-3 * _ROOT_TOL) | (hi - lo <= 1e-15)
        ):
            break
    x = np.where(np.abs(flo) <= np.abs(fhi), lo, hi)
    fx, w, tw, pw, qw = _family_value(th0[rows], gx[rows], gy[rows], gth[rows], l_req[rows],
                                      sig, fam, x)
    good = np.flatnonzero(np.isfinite(fx) & (np.abs(fx) <= _ROOT_TOL))
    # first good bracket per pair (rows are ordered by pair, then by bracket)
    upair, first = np.unique(rows[good], return_index=True)
    kk = good[first]
    ok[upair] = True
    for r, v in zip(res, (sig, x, w, tw, pw, qw)):
        r[upair] = v[kk]
    return ok, tuple(res)


def _solve_medium(
    gx: NDArray[np.float64], gy: NDArray[np.float64], th0: NDArray[np.float64],
    gth: NDArray[np.float64], l_req: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.intp],
           NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Intermediate-arc paths of normalised horizontal length ``l_req`` (radius 1).

    The start is at the origin with math heading ``th0``; the goal at ``(gx, gy, gth)``.
    Candidate families: a turn ``psi`` in direction sigma (+1 L, -1 R), then either one fixed
    word (6 choices) or the shortest word (family 6): f(psi) = psi + word length. Each pair's
    grid over ``psi`` in [0, 2 pi] gives brackets with a sign change of ``f - l_req``; the first
    ``_ROUNDS * _BRACKETS`` brackets (in the order sigma, family, psi) are refined together by
    bisection and Illinois regula falsi, and the first accepted (residual below ``_ROOT_TOL``)
    is the root (a bracket around a jump of the word length converges to the jump and is
    rejected). One pass over all brackets: the GPP solves ~150 medium pairs per call, where the
    number of numpy calls, not the rows, sets the cost.

    Returns ``ok, sigma, psi, word, t, p, q`` (each (M,)); where ``ok`` is False the shortest
    grid path at least ``l_req`` long is returned instead (always exists: psi = 2 pi and the
    shortest word give the car length + 2 pi >= l_req).
    """
    m = gx.size
    if m == 0:
        e = np.zeros(0)
        return np.zeros(0, dtype=bool), e, e, np.zeros(0, dtype=np.intp), e, e, e
    psi_grid = np.linspace(0.0, TWO_PI, _GRID + 1)
    a = (gx, gy, th0, gth, l_req)
    h = np.full((m, 2, 7, _GRID + 1), np.nan)  # NaN: no bracket (right turns not scanned yet)
    h[:, 0] = _scan(*a, 1.0, psi_grid)
    # the right-turn brackets rank after the left-turn ones: they are needed only by pairs with
    # fewer left-turn brackets than a pass takes (most pairs have their root after a left turn)
    h0 = h[:, 0]
    n_left = (np.isfinite(h0[..., :-1]) & np.isfinite(h0[..., 1:]) & (h0[..., :-1] <= 0.0)
              & (h0[..., 1:] >= 0.0)).sum(axis=(1, 2))
    scanned = n_left < _BRACKETS

    def scan_right(need: NDArray[np.bool_]) -> None:
        i = np.flatnonzero(need)
        if i.size:
            h[i, 1] = _scan(*(v[i] for v in a), -1.0, psi_grid)

    scan_right(scanned)
    # the first _BRACKETS brackets of every pair, then the rest of the budget where none held
    # a root (99.9 % of the GPP's pairs have it in the first three)
    ok, (out_sigma, out_psi, out_w, out_t, out_p, out_q) = _refine(
        *a, psi_grid, h, 0, _BRACKETS, np.ones(m, dtype=bool))
    if not ok.all():
        scan_right(~ok & ~scanned & (n_left < _ROUNDS * _BRACKETS))
        ok2, more = _refine(*a, psi_grid, h, _BRACKETS, _ROUNDS * _BRACKETS, ~ok)
        for o, v in zip((out_sigma, out_psi, out_w, out_t, out_p, out_q), more):
            o[ok2] = v[ok2]
        ok |= ok2

    rest = np.flatnonzero(~ok)
    if rest.size:
        # no exact root (close poses, where bounded-curvature path lengths can have gaps): the
        # shortest admissible path at least l_req long on a fine grid (psi = 2 pi with the
        # shortest word, the car length + 2 pi >= l_req, is always on it)
        nf = _FINE_GRID + 1
        fine = np.linspace(0.0, TWO_PI, nf)
        k_r = rest.size
        best = np.full(k_r, np.inf)
        b_sig, b_fam, b_psi = np.ones(k_r), np.full(k_r, 6, dtype=np.intp), np.full(k_r, TWO_PI)
        for sigma in (1.0, -1.0):
            psif = np.broadcast_to(fine, (k_r, nf))
            xs, ys, ths = _state_after_arc(np.zeros((k_r, nf)), np.zeros((k_r, nf)),
                                           th0[rest, None], sigma, psif)
            t, p, q = _continuation(xs, ys, ths, gx[rest, None], gy[rest, None], gth[rest, None])
            tot = np.where(np.isnan(t), np.inf, t + p + q) + psif - l_req[rest, None]
            tot = np.where(tot >= 0.0, tot, np.inf)  # (6, k_r, nf)
            flat = tot.transpose(1, 0, 2).reshape(k_r, -1)
            c = np.argmin(flat, axis=1)
            v = flat[np.arange(k_r), c]
            better = v < best
            best = np.where(better, v, best)
            b_sig = np.where(better, sigma, b_sig)
            b_fam = np.where(better, c // nf, b_fam)
            b_psi = np.where(better, fine[c % nf], b_psi)
        _, w, tw, pw, qw = _family_value(th0[rest], gx[rest], gy[rest], gth[rest], l_req[rest],
                                         b_sig, b_fam, b_psi)
        out_sigma[rest], out_psi[rest], out_w[rest] = b_sig, b_psi, w
        out_t[rest], out_p[rest], out_q[rest] = tw, pw, qw
    return ok, out_sigma, out_psi, out_w, out_t, out_p, out_q


def _solve_medium_compiled(
    gx: NDArray[np.float64], gy: NDArray[np.float64], th0: NDArray[np.float64],
    gth: NDArray[np.float64], l_req: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64], NDArray[np.intp],
           NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """`_solve_medium` in the compiled kernel (`shared.flight.dubins_kernel`, numba, imported
    here so that only callers asking for it load numba)."""
    from shared.flight.dubins_kernel import solve_medium

    m = gx.size
    ok = np.zeros(m, dtype=bool)
    word = np.zeros(m, dtype=np.intp)
    sigma, psi, t, p, q = (np.zeros(m) for _ in range(5))
    solve_medium(*(np.ascontiguousarray(v, dtype=np.float64) for v in (gx, gy, th0, gth, l_req)),
                 np.linspace(0.0, TWO_PI, _GRID + 1), np.linspace(0.0, TWO_PI, _FINE_GRID + 1),
                 ok, sigma, psi, word, t, p, q)
    return ok, sigma, psi, word, t, p, q


def _plan(starts: NDArray[np.float64], goals: NDArray[np.float64], env: Envelope,
          compiled: bool = False) -> _Plan:
    """Shortest Dubins airplane paths for validated (N, 4) pose pairs (``compiled``: solve the
    medium pairs in `_solve_medium_compiled`)."""
    n = starts.shape[0]
    r = env.r_min_m
    x0, y0, z0, c0 = starts.T
    x1, y1, z1, c1 = goals.T
    th0 = np.pi / 2 - c0  # math-frame headings
    th1 = np.pi / 2 - c1
    dz = z1 - z0
    dxn = (x1 - x0) / r
    dyn = (y1 - y0) / r
    bearing = np.arctan2(dyn, dxn)
    k2, t2, p2, q2 = shortest_words(np.hypot(dxn, dyn), th0 - bearing, th1 - bearing)
    l_car = (t2 + p2 + q2) * r  # (N,) shortest car length, eq. (2.6)
    tan_lim = np.where(dz >= 0.0, env.tan_gamma_max, env.tan_gamma_min_abs)
    l_req = np.abs(dz) / tan_lim
    case = np.where(l_req <= l_car, _LOW, np.where(l_req >= l_car + TWO_PI * r, _HIGH, _MEDIUM))
    case = case.astype(np.int8)

    kind = np.zeros((n, _NSEG), dtype=np.int8)
    turn = np.zeros((n, _NSEG))
    radius = np.full((n, _NSEG), np.inf)
    len2d = np.zeros((n, _NSEG))
    helix_turns = np.zeros(n, dtype=np.int64)

    wk, wt, wr, wl = _word_segments(k2, t2, p2, q2, r)
    climb = dz > 0.0
    # low: the car path in slots 0..2
    lo = case == _LOW
    kind[lo, :3], turn[lo, :3], radius[lo, :3], len2d[lo, :3] = wk[lo], wt[lo], wr[lo], wl[lo]

    # high: k helical turns of radius R_h >= R (closed form, see the module docstring)
    hi = case == _HIGH
    if hi.any():
        extra = l_req[hi] - l_car[hi]
        k = np.maximum(np.floor(extra / (TWO_PI * r)), 1.0)
        r_h = extra / (TWO_PI * k)
        hc = climb[hi]
        first = wt[hi, 0]
        last = wt[hi, 2]
        rows = np.flatnonzero(hi)
        cr, dr = rows[hc], rows[~hc]
        # climbs: helix first (turning like the first arc), then the car path
        kind[cr, 0], turn[cr, 0], radius[cr, 0], len2d[cr, 0] = (
            _HELIX, first[hc], r_h[hc], extra[hc])
        kind[cr, 1:], turn[cr, 1:], radius[cr, 1:], len2d[cr, 1:] = (
            wk[cr], wt[cr], wr[cr], wl[cr])
        # descents: the car path, then the helix (turning like the last arc)
        kind[dr, :3], turn[dr, :3], radius[dr, :3], len2d[dr, :3] = (
            wk[dr], wt[dr], wr[dr], wl[dr])
        kind[dr, 3], turn[dr, 3], radius[dr, 3], len2d[dr, 3] = (
            _HELIX, last[~hc], r_h[~hc], extra[~hc])
        helix_turns[hi] = k.astype(np.int64)

    me = np.flatnonzero(case == _MEDIUM)
    if me.size:
        mc = climb[me]
        # climbs: solve forward; descents: solve the reversed problem (goal with the opposite
        # heading to the start with the opposite heading) and reverse the result.
        fx = np.where(mc, dxn[me], -dxn[me])
        fy = np.where(mc, dyn[me], -dyn[me])
        fth0 = np.where(mc, th0[me], th1[me] + np.pi)
        fth1 = np.where(mc, th1[me], th0[me] + np.pi)
        # in chunks: the grid scan holds ~(chunk x 33 x 6) floats per temporary
        solve = _solve_medium_compiled if compiled else _solve_medium
        parts = [solve(fx[c:c + _CHUNK], fy[c:c + _CHUNK], fth0[c:c + _CHUNK],
                       fth1[c:c + _CHUNK], l_req[me][c:c + _CHUNK] / r)
                 for c in range(0, me.size, _CHUNK)]
        ok, sigma, psi, w, t, p, q = (np.concatenate(x) for x in zip(*parts))
        mk, mt, mr, ml = _word_segments(w, t, p, q, r)
        f_kind = np.concatenate([np.full((me.size, 1), _ARC, np.int8), mk], axis=1)
        f_turn = np.concatenate([-sigma[:, None], mt], axis=1)
        f_rad = np.concatenate([np.full((me.size, 1), r), mr], axis=1)
        f_len = np.concatenate([psi[:, None] * r, ml], axis=1)
        # reversal: segment order reversed, every turn direction flipped
        f_kind = np.where(mc[:, None], f_kind, f_kind[:, ::-1])
        f_turn = np.where(mc[:, None], f_turn, -f_turn[:, ::-1])
        f_rad = np.where(mc[:, None], f_rad, f_rad[:, ::-1])
        f_len = np.where(mc[:, None], f_len, f_len[:, ::-1])
        kind[me], turn[me], radius[me], len2d[me] = f_kind, f_turn, f_rad, f_len
        medium_exact = np.ones(n, dtype=bool)
        medium_exact[me] = ok
    else:
        medium_exact = np.ones(n, dtype=bool)

    l2 = len2d.sum(axis=1)
    tan_gamma = np.where(l2 > 0.0, dz / np.where(l2 > 0.0, l2, 1.0), 0.0)
    return _Plan(kind, turn, radius, len2d, helix_turns, tan_gamma, case, medium_exact)


# ----------------------------------------------------------------------------------------------
# Geometry of the plan table
# ----------------------------------------------------------------------------------------------


def _advance(
    x: NDArray[np.float64], y: NDArray[np.float64], chi: NDArray[np.float64],
    turn: NDArray[np.float64], radius: NDArray[np.float64], s: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Pose after ``s`` horizontal metres on a segment (map frame, chi clockwise from north).

    Turn ``c`` = +1 (R) / -1 (L), radius rho: chi(s) = chi0 + c s / rho,
    x = x0 + c rho (cos chi0 - cos chi), y = y0 + c rho (sin chi - sin chi0)
    (Beard & McLain 11.2); straight (c = 0): x += s sin chi0, y += s cos chi0.
    """
    arc = turn != 0.0
    rho = np.where(arc, radius, 1.0)
    chi1 = chi + np.where(arc, turn * s / rho, 0.0)
    xa = x + turn * rho * (np.cos(chi) - np.cos(chi1))
    ya = y + turn * rho * (np.sin(chi1) - np.sin(chi))
    xl = x + s * np.sin(chi)
    yl = y + s * np.cos(chi)
    return np.where(arc, xa, xl), np.where(arc, ya, yl), chi1


def _segment_starts(starts: NDArray[np.float64], plan: _Plan) -> NDArray[np.float64]:
    """(N, 4, 4) start pose of every segment (the last slot's end is the path end)."""
    n = starts.shape[0]
    out = np.empty((n, _NSEG + 1, 4))
    x, y, z, chi = starts[:, 0].copy(), starts[:, 1].copy(), starts[:, 2].copy(), starts[:, 3]
    chi = np.mod(chi, TWO_PI)
    for j in range(_NSEG):
        out[:, j] = np.stack([x, y, z, chi], axis=1)
        x, y, chi = _advance(x, y, chi, plan.turn[:, j], plan.radius_m[:, j], plan.len2d_m[:, j])
        z = z + plan.len2d_m[:, j] * plan.tan_gamma
    out[:, _NSEG] = np.stack([x, y, z, chi], axis=1)
    return out


def _sample_plan(
    starts: NDArray[np.float64], goals: NDArray[np.float64], plan: _Plan, step_m: float,
    compiled: bool = False,
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Evenly spaced samples of every path (the hot path of the GPP cost function).

    Per segment the constants of its closed form are tabulated once, so a sample costs one
    gather and one sin/cos pair: on an arc of turn ``c`` and radius rho about the centre
    ``(x0 + c rho cos chi0, y0 - c rho sin chi0)``, ``x = cx - c rho cos chi``,
    ``y = cy + c rho sin chi`` (the closed form of `_advance`); on a line
    ``x = x0 + s sin chi0``, ``y = y0 + s cos chi0``. The segment of each sample comes from
    counting, per path, the samples at or before each segment end (no per-sample search).
    ``compiled``: the per-sample part in one pass of `dubins_kernel.sample_segments`.
    """
    n = starts.shape[0]
    l2 = plan.length_2d_m
    dz = goals[:, 2] - starts[:, 2]
    l3 = np.hypot(l2, dz)
    nseg = np.maximum(np.ceil(l3 / step_m - 1e-9), 1).astype(np.int64)  # intervals per path
    counts = nseg + 1
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    total = int(offsets[-1])
    seg_starts = _segment_starts(starts, plan)
    cum = np.cumsum(plan.len2d_m, axis=1)  # (N, 4) end of each segment
    # per-segment table: x = ax + bx cos(chi) + s sx, y = ay + by sin(chi) + s sy,
    # chi = chi0 + k s, base = horizontal distance at the segment start
    st = seg_starts[:, :_NSEG].reshape(-1, 4)
    turn = plan.turn.reshape(-1)
    arc = turn != 0.0
    rho = np.where(arc, plan.radius_m.reshape(-1), 1.0)
    c0, s0 = np.cos(st[:, 3]), np.sin(st[:, 3])
    tab = np.empty((n * _NSEG, 8))
    tab[:, 0] = np.where(arc, st[:, 0] + turn * rho * c0, st[:, 0])
    tab[:, 1] = np.where(arc, -turn * rho, 0.0)
    tab[:, 2] = np.where(arc, 0.0, s0)
    tab[:, 3] = np.where(arc, st[:, 1] - turn * rho * s0, st[:, 1])
    tab[:, 4] = np.where(arc, turn * rho, 0.0)
    tab[:, 5] = np.where(arc, 0.0, c0)
    tab[:, 6] = st[:, 3]
    tab[:, 7] = np.where(arc, turn / rho, 0.0)
    base = np.concatenate([np.zeros((n, 1)), cum[:, :-1]], axis=1).reshape(-1)
    if compiled:
        from shared.flight.dubins_kernel import sample_segments
        pts = np.empty((total, 4))
        sample_segments(tab, base, cum, l2, nseg, offsets, plan.tan_gamma,
                        np.ascontiguousarray(starts[:, 2]), pts)
    else:
        pts = _sample_rows(tab, base, cum, l2, nseg, offsets, plan.tan_gamma, starts[:, 2])
    ends = np.concatenate([offsets[:-1], offsets[1:] - 1])   # exact start and goal poses
    pose = np.concatenate([starts, goals])
    pts[ends, :3] = pose[:, :3]
    h = np.mod(pose[:, 3], TWO_PI)
    pts[ends, 3] = np.where((h >= TWO_PI) | (h < 0.0), 0.0, h)
    return pts, offsets


def _sample_rows(tab: NDArray[np.float64], base: NDArray[np.float64], cum: NDArray[np.float64],
                 l2: NDArray[np.float64], nseg: NDArray[np.int64], offsets: NDArray[np.int64],
                 tan_gamma: NDArray[np.float64], z0: NDArray[np.float64]) -> NDArray[np.float64]:
    """(M, 4) samples of every path from the segment table (numpy; see `_sample_plan`)."""
    n = l2.size
    total = int(offsets[-1])
    pair = np.repeat(np.arange(n), nseg + 1)
    j = np.arange(total) - offsets[pair]
    frac = j / nseg[pair]
    s2 = frac * l2[pair]  # horizontal distance along the path
    # samples j with s2_j <= cum[:, k] (s2_j = j / nseg * l2, as above): segment k holds the
    # samples after the end of k - 1 up to its own end; the last segment takes the rest
    nf = nseg.astype(np.float64)[:, None]
    l2c = l2[:, None]
    safe = np.where(l2c > 0.0, l2c, 1.0)
    je = np.floor(cum / safe * nf)
    je = np.clip(je, -1.0, nf)
    # correct the estimate by the exact comparison used for s2 (rounding at segment ends)
    for _ in range(2):
        up = (je + 1.0 <= nf) & ((je + 1.0) / nf * l2c <= cum)
        je = np.where(up, je + 1.0, je)
        down = (je >= 0.0) & (je / nf * l2c > cum)
        je = np.where(down, je - 1.0, je)
    le = np.where(l2c > 0.0, je + 1.0, np.where(cum >= 0.0, nf + 1.0, 0.0))  # (N, 4) at or before
    le[:, _NSEG - 1] = nf[:, 0] + 1.0
    le = np.maximum.accumulate(le, axis=1)
    per = np.diff(le, axis=1, prepend=0.0).astype(np.int64)  # samples per (path, segment)
    seg_flat = np.repeat(np.arange(n * _NSEG), per.ravel())  # path * 4 + segment, per sample
    row = np.take(tab, seg_flat, axis=0)
    ds = s2 - base[seg_flat]
    np.maximum(ds, 0.0, out=ds)
    chi = row[:, 7] * ds
    chi += row[:, 6]
    pts = np.empty((total, 4))
    x = pts[:, 0]
    np.cos(chi, out=x)
    x *= row[:, 1]
    x += row[:, 0]
    x += ds * row[:, 2]
    y = pts[:, 1]
    np.sin(chi, out=y)
    y *= row[:, 4]
    y += row[:, 3]
    y += ds * row[:, 5]
    np.multiply(s2, tan_gamma[pair], out=pts[:, 2])
    pts[:, 2] += z0[pair]
    h = chi - TWO_PI * np.floor(chi * (1.0 / TWO_PI))
    pts[:, 3] = np.where((h >= TWO_PI) | (h < 0.0), 0.0, h)
    return pts


# ----------------------------------------------------------------------------------------------
# Public API
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DubinsSegment:
    """One segment of a Dubins airplane path.

    Attributes:
        kind: ``'arc'`` (a turn of less than a full circle, possibly climbing), ``'line'`` or
            ``'helix'`` (``turns`` full circles of ``radius_m``).
        turn: ``'L'`` (counter-clockwise seen from above), ``'R'`` (clockwise) or ``'S'``.
        start_pose: ``(x, y, z, heading_rad)`` where the segment begins (map frame).
        length_2d_m: horizontal length in metres.
        radius_m: turn radius in metres (``inf`` for a line).
        gamma_rad: constant flight-path angle (positive = climbing).
        turns: full helical turns (0 unless ``kind == 'helix'``).
    """

    kind: Literal["arc", "line", "helix"]
    turn: Literal["L", "R", "S"]
    start_pose: tuple[float, float, float, float]
    length_2d_m: float
    radius_m: float
    gamma_rad: float
    turns: int = 0

    @property
    def length_m(self) -> float:
        """3D arc length in metres."""
        return self.length_2d_m / math.cos(self.gamma_rad)

    @property
    def center_m(self) -> tuple[float, float] | None:
        """Horizontal centre ``(x, y)`` of the turn circle (None for a line)."""
        if self.turn == "S":
            return None
        x, y, _, chi = self.start_pose
        c = 1.0 if self.turn == "R" else -1.0
        # centre is to the right of the velocity (cos chi, -sin chi) for R, to the left for L
        return (x + c * self.radius_m * math.cos(chi), y - c * self.radius_m * math.sin(chi))

    @property
    def end_pose(self) -> tuple[float, float, float, float]:
        """``(x, y, z, heading_rad)`` at the end of the segment (heading not wrapped)."""
        x, y, z, chi = self.start_pose
        c = {"R": 1.0, "L": -1.0, "S": 0.0}[self.turn]
        xe, ye, ce = _advance(np.array([x]), np.array([y]), np.array([chi]), np.array([c]),
                              np.array([self.radius_m]), np.array([self.length_2d_m]))
        return (float(xe[0]), float(ye[0]), z + self.length_2d_m * math.tan(self.gamma_rad),
                float(ce[0]))


@dataclass(frozen=True, eq=False)
class DubinsAirplanePath:
    """The shortest admissible Dubins airplane path between two poses (eq. 2.7).

    Attributes:
        start, goal: ``(4,)`` poses ``(x east m, y north m, z AMSL m, heading_rad)`` (read-only
            copies of the input).
        env: the envelope the path respects.
        length_m: 3D arc length in metres.
        length_2d_m: horizontal length in metres.
        word: the turn letters, helices as ``HL``/``HR`` (``'RSL'``, ``'HLLSR'``, ``'RLSR'``).
        case: ``'low'``, ``'medium'`` or ``'high'`` altitude (Owen et al. 2014).
        gamma_rad: the constant flight-path angle in radians.
        segments: the typed segments in flight order (zero-length segments omitted).
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    env: Envelope
    length_m: float
    length_2d_m: float
    word: str
    case: Case
    gamma_rad: float
    segments: tuple[DubinsSegment, ...]
    _plan: _Plan = field(repr=False)

    def __post_init__(self) -> None:
        self.start.setflags(write=False)
        self.goal.setflags(write=False)

    def sample(self, step_m: float) -> NDArray[np.float64]:
        """Poses every at most ``step_m`` metres of 3D arc length, evenly spaced, ``(M, 4)``.

        The first row is the start and the last the goal (positions copied exactly, headings
        wrapped to ``[0, 2 pi)``).
        """
        st = _check_step(step_m)
        pts, _ = _sample_plan(self.start[None], self.goal[None], self._plan, st)
        return pts


_KIND_NAME: Final[dict[int, Literal["arc", "line", "helix"]]] = {
    _LINE: "line", _ARC: "arc", _HELIX: "helix"}


def _turn_letter(c: float) -> Literal["L", "R", "S"]:
    return "R" if c > 0 else ("L" if c < 0 else "S")


def dubins_airplane_path(start: ArrayLike, goal: ArrayLike, env: Envelope) -> DubinsAirplanePath:
    """Shortest Dubins airplane path from ``start`` to ``goal`` (``(4,)`` map-frame poses).

    Raises:
        FlightError: non-finite or wrongly shaped poses, coincident positions, bad envelope.
    """
    env = _check_env(env)
    s = _as_pose("start", start)
    g = _as_pose("goal", goal)
    s2, g2 = _check_pairs(s[None], g[None])
    plan = _plan(s2, g2, env)
    seg_starts = _segment_starts(s2, plan)[0]
    gamma = math.atan(float(plan.tan_gamma[0]))
    # slots -> (kind, letter, 2D length, radius, start pose); an arc that continues the previous
    # arc on the same circle (the intermediate turn of a medium path followed by a word that
    # starts turning the same way) is merged into it, so words read like eq. (2.7)
    kinds: list[int] = []
    turns: list[Literal["L", "R", "S"]] = []
    lens: list[float] = []
    radii: list[float] = []
    poses: list[tuple[float, float, float, float]] = []
    for j in range(_NSEG):
        kd = int(plan.kind[0, j])
        if kd == _EMPTY:
            continue
        letter = _turn_letter(float(plan.turn[0, j]))
        ln = float(plan.len2d_m[0, j])
        rad = float(plan.radius_m[0, j])
        if kinds and kd == _ARC and kinds[-1] == _ARC and turns[-1] == letter and radii[-1] == rad:
            lens[-1] += ln
            continue
        kinds.append(kd)
        turns.append(letter)
        lens.append(ln)
        radii.append(rad)
        x, y, z, c = (float(v) for v in seg_starts[j])
        poses.append((x, y, z, c))
    segs: list[DubinsSegment] = []
    letters: list[str] = []
    for kd, letter, ln, rad, start_pose in zip(kinds, turns, lens, radii, poses):
        letters.append(("H" + letter) if kd == _HELIX else letter)
        if ln <= 0.0:
            continue  # zero-length segments keep their letter in the word only
        segs.append(DubinsSegment(
            kind=_KIND_NAME[kd], turn=letter, start_pose=start_pose, length_2d_m=ln,
            radius_m=rad, gamma_rad=gamma, turns=int(plan.helix_turns[0]) if kd == _HELIX else 0,
        ))
    l2 = float(plan.length_2d_m[0])
    return DubinsAirplanePath(
        start=s.copy(), goal=g.copy(), env=env,
        length_m=float(np.hypot(l2, g[2] - s[2])), length_2d_m=l2,
        word="".join(letters) if letters else "S", case=_CASES[int(plan.case[0])],
        gamma_rad=gamma, segments=tuple(segs), _plan=plan,
    )


def dubins_airplane_lengths(
    starts: ArrayLike, goals: ArrayLike, env: Envelope
) -> NDArray[np.float64]:
    """3D lengths (m) of the shortest Dubins airplane paths for N pose pairs, ``(N,)``.

    ``starts``, ``goals``: ``(N, 4)`` map-frame poses. Equal to
    ``dubins_airplane_path(starts[i], goals[i], env).length_m``. Vectorised over N.
    """
    env = _check_env(env)
    s, g = _check_pairs(starts, goals)
    plan = _plan(s, g, env)
    return np.hypot(plan.length_2d_m, g[:, 2] - s[:, 2])


def dubins_airplane_sample(
    starts: ArrayLike, goals: ArrayLike, env: Envelope, step_m: float, *, compiled: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Sample N shortest paths every at most ``step_m`` metres of 3D arc length.

    ``compiled=True`` solves the medium-altitude pairs in the numba kernel
    (`shared.flight.dubins_kernel`) and samples the paths in one compiled pass: ~4x less CPU for
    the medium pairs of the GPP's populations and ~5x for the sampling, the same paths (the
    kernel's docstring says how close), at the price of loading numba (~60 MB, ~0.5 s once per
    process) — for the ground station, not the onboard processes.

    Returns:
        ``points (M, 4)`` poses and ``offsets (N + 1,)``: pair i is
        ``points[offsets[i]:offsets[i + 1]]``, from its exact start to its exact goal.
    """
    env = _check_env(env)
    st = _check_step(step_m)
    s, g = _check_pairs(starts, goals)
    plan = _plan(s, g, env, compiled)
    return _sample_plan(s, g, plan, st, compiled)


def dubins_path_through(poses: ArrayLike, env: Envelope, step_m: float, *,
                        compiled: bool = False) -> NDArray[np.float64]:
    """Chain of shortest Dubins airplane paths through ``poses (K, 4)``, K >= 2, sampled every at
    most ``step_m`` metres; each joint pose appears once. Returns ``(M, 4)``. ``compiled``: as
    `dubins_airplane_sample` (a caller that evaluates with the kernels must also draw its paths
    with them: where a medium pair has no exact root, two candidates of the same length can
    tie to the last bit, and the two implementations may break the tie differently)."""
    env = _check_env(env)
    st = _check_step(step_m)
    p = _as_pose_array("poses", poses)
    if p.shape[0] < 2:
        raise FlightError(f"poses must hold at least 2 poses, got {p.shape[0]}")
    pts, off = dubins_airplane_sample(p[:-1], p[1:], env, st, compiled=compiled)
    keep = np.ones(pts.shape[0], dtype=bool)
    keep[off[1:-1]] = False  # first point of every later leg == last point of the previous
    return pts[keep]


_ = WORDS  # re-exported vocabulary of the 2D words (eq. 2.6)
