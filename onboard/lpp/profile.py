"""Altitude profiles over a fixed horizontal route, with loiter climbs where the route needs them.

Tree vertices (and the straight start-goal chain) fix a horizontal route but not a good altitude
profile: a vertex higher than the terrain needs costs loops later, and a climb of more than
``tan(gamma_max)`` (35 m per km at 2 deg) over a route cannot be flown along it at all. The
shortest admissible path over a route climbs at the limit until it is high enough and holds or
descends after that; when the climb limit cannot keep up with the terrain ahead (a ridge) or with
the goal (a goal far above), it must lengthen the path where it climbs, and the most compact
lengthening is a loiter to altitude (a helix, `onboard.lpp.climb.loiter_exit`).

`fit_altitudes(poses, env, floor_m, ...)`:

1. The route is the chain of planar Dubins car paths through the vertices' (x, y, heading),
   sampled every ``step_m`` at horizontal arc length s. ``floor_m(x, y)`` plus ``clearance_m``
   is required along it (at least 1 m over the floor; the buffer gives way where a reachable
   start or goal needs it).
2. The lowest admissible profile is the upper envelope of one cone per sample, rising at most at
   ``up = tan(gamma_max)`` and falling at most at ``down = tan|gamma_min|`` (both times
   ``slope_factor``): ``env(s) = max_i max(req_i - up (s_i - s) [s <= s_i], req_i - down (s - s_i)
   [s >= s_i])``, two running maxima. Knots are put on it by Douglas-Peucker insertion until the
   piecewise-linear profile is within ``tol_m``; chords between envelope points respect both
   slope limits, so every leg is a low-altitude Dubins path whose horizontal geometry is the car
   path it was sampled on (a sub-path of a shortest path is shortest). The original vertices keep
   (x, y, heading); knots are new vertices on the route.
3. **Climb deficit** (the start cannot reach the envelope: ``max_i (req_i - up s_i) > z_0``): a
   loiter climb is inserted at a route sample h before the first sample the climb limit cannot
   reach: the route up to h is flown at the limit (``z_0 + up s_h`` at h), the loiter
   (``loiter_exit``, side +1 or -1) climbs the deficit of the rest of the route, and the rest is
   fitted again from the loiter's exit (recursively, so a later descent deficit is handled too).
   Up to ``n_loiter_points`` samples from the start to the last admissible one are tried with both
   sides. A loiter is screened on the site map first (``sites``, `LoiterSites.clear`: its helix
   circle clear at the entry altitude), then ``legs_free(entries, exits)`` (the caller's exact
   check of the helices against terrain + margins, one call for all survivors); one that fails
   with the exact climb (a helix radius in [R, 2R)) is tried with whole turns of radius R (at
   most one turn more); a climb under one turn is one whole turn. The other answer: the climb
   to the binding sample spread over k = 1..``n_stretched`` legs between route samples, each
   lengthened to climb at the limit (the medium / high-altitude Dubins cases; their geometry
   leaves the route and is left to the exact verification).
4. **Descent deficit** (the goal is lower than the descent limit reaches after the last high
   point): the reversed problem (chain reversed, headings turned by pi, climb and descent limits
   swapped) has a climb deficit; it is solved as in 3 and reversed back, so the loiter descends
   before the goal.

Returns up to ``n_alternatives`` loiter chains (different loiter points) and the stretched ones,
candidate vertex arrays ``(K', 4)``, best first; empty when nothing can be fitted (a leg cannot be built, the floor is undefined on the
route, or no loiter point is usable). They are not verified: the caller verifies them against the
exact obstacle map and keeps the shortest that passes. Our addition (the thesis's smoothing never
changes altitudes). Pure numpy; blocking, about a millisecond per 10 km of route plus the
``legs_free`` checks.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.climb import LOITER_ARC_RAD, LoiterSites, helix_radius_m, loiter_exit
from onboard.lpp.routes import bisector_headings
from shared.flight import Envelope, FlightError
from shared.flight.dubins import dubins_airplane_sample

FloatArray = NDArray[np.float64]
#: ``floor_m(x (N,), y (N,)) -> (N,)`` the lowest free altitude over the terrain, m AMSL (NaN
#: outside the map)
FloorFn = Callable[[FloatArray, FloatArray], FloatArray]
#: ``legs_free(a (N, 4), b (N, 4)) -> (N,) bool``: the exact check of N Dubins airplane legs
LegsFn = Callable[[FloatArray, FloatArray], NDArray[np.bool_]]
#: a loiter climbs this much more than the deficit (m), so rounding never leaves it short
LOITER_SPARE_M = 2.0


@dataclass(frozen=True)
class _Route:
    """The horizontal route of a vertex chain: samples ``pts`` (n, 4) (x, y, -, heading) at arc
    length ``s`` (n,), ``vidx`` (K,) the sample index of every vertex."""

    s: FloatArray
    pts: FloatArray
    vidx: NDArray[np.intp]


def _route(poses: FloatArray, env: Envelope, step_m: float) -> _Route | None:
    """Sample the planar car paths through the vertices (one Dubins call for every leg; the arc
    length is the sum of the sample chords, within 5e-5 of the arc at a 15 m step)."""
    a = poses[:-1]
    b_flat = poses[1:].copy()
    b_flat[:, 2] = a[:, 2]
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            pts, off = dubins_airplane_sample(a, b_flat, env, step_m)
    except FlightError:
        return None
    if not np.all(np.isfinite(pts)):
        return None
    keep = np.ones(len(pts), dtype=bool)
    keep[off[1:-1]] = False                      # a joint appears once (the next leg's start)
    pts = pts[keep]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts[:, :2], axis=0).T))])
    vidx = np.concatenate([[0], off[1:-1] - np.arange(1, len(off) - 1), [len(pts) - 1]])
    return _Route(s, pts, vidx.astype(np.intp))


def _floor(route: _Route, floor_m: FloorFn) -> FloatArray | None:
    """``floor_m`` at the route's samples; None where it is undefined (outside the map)."""
    raw = np.asarray(floor_m(route.pts[:, 0], route.pts[:, 1]), dtype=np.float64)
    return raw if np.all(np.isfinite(raw)) else None


def _lowest_profile(s: FloatArray, req: FloatArray, up: float, down: float) -> FloatArray:
    """Lowest altitude over arc length ``s`` that is >= ``req`` at every sample and rises at most
    ``up``, falls at most ``down`` per metre: the upper envelope of one cone per sample (two
    running maxima)."""
    fwd = np.maximum.accumulate(req + down * s) - down * s                      # after a sample
    bwd = (np.maximum.accumulate((req - up * s)[::-1]) + up * s[::-1])[::-1]    # before it
    return np.maximum(fwd, bwd)


def _knots_on(s: FloatArray, env_z: FloatArray, tol_m: float, max_knots: int) -> dict[int, float]:
    """Douglas-Peucker knots on ``env_z`` (first and last sample fixed): insert the sample of the
    largest deficit of each segment until the piecewise-linear profile is within ``tol_m``."""
    n = len(s)
    kz = {0: float(env_z[0]), n - 1: float(env_z[-1])}
    for _ in range(max_knots):
        ks = np.asarray(sorted(kz))
        deficit = env_z - np.interp(s, s[ks], np.asarray([kz[i] for i in ks]))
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


def _flip(poses: FloatArray) -> FloatArray:
    """The poses with their headings turned by pi (the same order)."""
    r = np.array(poses, dtype=np.float64)
    r[:, 3] = np.mod(r[:, 3] + math.pi, 2.0 * math.pi)
    return r


def _reverse(poses: FloatArray) -> FloatArray:
    """The chain flown backwards: vertices in reverse order, headings turned by pi."""
    return _flip(poses[::-1])


@dataclass(frozen=True)
class FitSettings:
    """The parameters of `fit_altitudes` (see the module docstring)."""

    step_m: float = 15.0
    clearance_m: float = 10.0
    slope_factor: float = 0.98
    tol_m: float = 1.0
    max_knots: int = 64
    n_alternatives: int = 2
    n_loiter_points: int = 6
    n_stretched: int = 2
    #: straight after a loiter's exit arc (`onboard.lpp.climb.loiter_exit`), m; 0 keeps the
    #: still-air planner's loiters as they were
    loiter_lead_m: float = 0.0


def fit_altitudes(poses: FloatArray, env: Envelope, floor_m: FloorFn,
                  settings: FitSettings = FitSettings(), legs_free: LegsFn | None = None,
                  sites: LoiterSites | None = None) -> list[FloatArray]:
    """Candidate vertex chains with the altitudes fitted over the route of ``poses`` (K, 4); see
    the module docstring. ``poses[0]`` and ``poses[-1]`` are kept exactly. ``sites`` screens
    loiters before their exact check (`LoiterSites.clear`)."""
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[0] < 2:
        return []
    return _Fitter(env, floor_m, settings, legs_free, sites).fit(p)


def loiter_chain(start: FloatArray, entry: FloatArray, side: int, goal: FloatArray, env: Envelope,
                 floor_m: FloorFn, settings: FitSettings = FitSettings(),
                 legs_free: LegsFn | None = None,
                 sites: LoiterSites | None = None) -> FloatArray | None:
    """``[start, entry, exit, ..., goal]``: a ramp at the climb limit from ``start`` to the loiter
    ``entry`` (its altitude is set by the ramp; None if the ramp does not clear floor +
    clearance), a loiter climb on ``side`` just high enough for the rest, and the rest's fitted
    profile (`fit_altitudes` from the loiter's exit). For loiter sites chosen off any route
    (`onboard.lpp.climb.LoiterSites.entries`). None if the loiter fails its checks or nothing
    fits."""
    f = _Fitter(env, floor_m, settings, legs_free, sites)
    head = np.vstack([start, entry[:4]])
    route = _route(head, env, settings.step_m)
    if route is None:
        return None
    raw = _floor(route, floor_m)
    ramp = float(start[2]) + f.up * route.s
    if raw is None or np.any((raw + settings.clearance_m)[1:] > ramp[1:]):
        return None
    e = np.array(entry[:4], dtype=np.float64)
    e[2] = float(ramp[-1])
    g = np.asarray(goal, dtype=np.float64)[None]
    # the climb the rest needs from the loiter's exit (the exit at the entry's altitude)
    deficit = climb_deficit_m(np.vstack([loiter_exit(e, 0.0, side, env.r_min_m,
                                                     lead_m=settings.loiter_lead_m), g[0]]),
                              env, floor_m, settings)
    if not 0.0 < deficit < math.inf:
        return None
    chains = f._loiters([(head[:1], e, g)], deficit, sides=(side,))
    return chains[0] if chains else None


def climb_deficit_m(poses: FloatArray, env: Envelope, floor_m: FloorFn,
                    settings: FitSettings = FitSettings()) -> float:
    """How much higher than a climb at the limit from ``poses[0]`` reaches the route of ``poses``
    must go somewhere (floor + clearance, or the goal), m; <= 0 when no loiter is needed."""
    return _deficits_and_length(poses, env, floor_m, settings)[0]


def route_estimate_m(poses: FloatArray, env: Envelope, floor_m: FloorFn,
                     settings: FitSettings = FitSettings()) -> float:
    """The horizontal length a fit of the route of ``poses`` will have, roughly: the route's own
    length plus the loiter its climb deficit needs at the limit (inf if nothing can be fitted).
    One Dubins sampling call: what to fit first."""
    deficit, strict, length = _deficits_and_length(poses, env, floor_m, settings)
    return length + _loiter_length_m(deficit, strict, env, settings)


def _loiter_length_m(deficit_m: float, strict_m: float, env: Envelope,
                     settings: FitSettings) -> float:
    """The horizontal length the loiter for a route's climb deficit adds, roughly: none when a
    climb at the limit reaches 1 m over the floor everywhere (``strict_m <= 0``: the fit lets the
    clearance give way, `fit_altitudes` step 1), else a helix that climbs ``deficit_m`` at the
    limit, at least one whole turn of radius R_min (a loiter under one turn is one whole turn,
    `_Fitter._loiters`)."""
    if not strict_m > 0.0:
        return 0.0
    one_turn_m = (LOITER_ARC_RAD + 2.0 * math.pi) * env.r_min_m
    return max(deficit_m / (env.tan_gamma_max * settings.slope_factor), one_turn_m)


def shortened_route(poses: FloatArray, env: Envelope, floor_m: FloorFn,
                    settings: FitSettings = FitSettings()) -> FloatArray:
    """The route of ``poses`` with intermediate vertices dropped while that lowers its
    `route_estimate_m` by more than a metre: each round drops the vertex whose removal lowers it
    most, and the vertices left get the bisector headings of their legs again
    (`routes.bisector_headings`); ``poses[0]`` and ``poses[-1]`` are kept. A route pulled taut on
    a coarse grid can keep vertices closer than a turn diameter (2 R_min), and the Dubins car
    path through them loops; the estimate counts the loops, the climb the terrain under the
    shorter route needs, and the loiter that climb costs. A heuristic: the caller fits and
    verifies it like any route (it ignores no-fly zones, which the floor does not hold).

    The estimate is assembled from per-leg figures (`_leg_stats`: length L_j and the largest
    ``floor + clearance - up * s`` over the leg): deficit = max(z_0, max_j (M_j - up S_j),
    z_K - up S) - z_0 with S_j the length before leg j (the strict deficit the same with
    ``clearance - 1`` less), so a round samples only the up to three legs each drop changes (one
    Dubins sampling call for all of them)."""
    best = np.array(poses, dtype=np.float64)
    if len(best) <= 2:
        return best
    up = env.tan_gamma_max * settings.slope_factor
    z0, zk = float(best[0, 2]), float(best[-1, 2])

    def estimate(length: FloatArray, top: FloatArray) -> float:
        s0 = np.concatenate([[0.0], np.cumsum(length)[:-1]])
        total = float(np.sum(length))
        if not math.isfinite(total):
            return math.inf
        deficit, strict = (max(z0, float(np.max(top - below - up * s0)), zk - up * total) - z0
                           for below in (0.0, settings.clearance_m - 1.0))
        return total + _loiter_length_m(deficit, strict, env, settings)

    n = len(best) - 1
    length, top = _leg_stats(best[:-1], best[1:], np.arange(n) == 0, np.arange(n) == n - 1,
                             env, floor_m, settings)
    best_m = estimate(length, top)
    while len(best) > 2:
        n = len(best) - 1                       # legs now; a drop leaves n - 1
        drops, spans, a, b, first, last = [], [], [], [], [], []
        for k in range(1, n):
            d = bisector_headings(np.delete(best, k, axis=0), (k - 1, k))
            lo, hi = max(0, k - 2), min(k, n - 2)      # the changed legs of the new chain
            drops.append(d)
            spans.append((lo, hi, len(a)))
            for j in range(lo, hi + 1):
                a.append(d[j])
                b.append(d[j + 1])
                first.append(j == 0)
                last.append(j == n - 2)
        new_len, new_top = _leg_stats(np.array(a), np.array(b), np.array(first), np.array(last),
                                      env, floor_m, settings)
        est = []
        for k, (lo, hi, i0) in zip(range(1, n), spans):
            m = hi - lo + 1
            est.append(estimate(np.concatenate([length[:lo], new_len[i0:i0 + m], length[k + 2:]]),
                                np.concatenate([top[:lo], new_top[i0:i0 + m], top[k + 2:]])))
        i = int(np.argmin(est))
        if not est[i] < best_m - 1.0:
            break
        lo, hi, i0 = spans[i]
        m, k = hi - lo + 1, i + 1                       # k: the vertex dropped
        length = np.concatenate([length[:lo], new_len[i0:i0 + m], length[k + 2:]])
        top = np.concatenate([top[:lo], new_top[i0:i0 + m], top[k + 2:]])
        best, best_m = drops[i], est[i]
    return best


def _leg_stats(a: FloatArray, b: FloatArray, first: NDArray[np.bool_], last: NDArray[np.bool_],
               env: Envelope, floor_m: FloorFn,
               settings: FitSettings) -> tuple[FloatArray, FloatArray]:
    """Per leg ``a[i] -> b[i]`` (the planar car path): its length and the largest ``floor +
    clearance - up * s`` over its samples (s from the leg's start; a ``first`` leg without its
    first sample, a ``last`` leg without its last, as the estimate sets the start's and the
    goal's own altitudes there); both inf where the leg cannot be built or leaves the map. One
    Dubins sampling and one floor call for all the legs."""
    n = len(a)
    b_flat = np.array(b, dtype=np.float64)
    b_flat[:, 2] = a[:, 2]
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            pts, off = dubins_airplane_sample(a, b_flat, env, settings.step_m)
    except FlightError:
        if n == 1:
            return np.full(1, math.inf), np.full(1, math.inf)
        parts = [_leg_stats(a[i:i + 1], b[i:i + 1], first[i:i + 1], last[i:i + 1], env, floor_m,
                            settings) for i in range(n)]
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
    start = off[:-1]
    leg = np.repeat(np.arange(n), np.diff(off))                      # the leg of every sample
    chord = np.hypot(*np.diff(pts[:, :2], axis=0).T)
    chord[off[1:-1] - 1] = 0.0                                       # no chord across legs
    cs = np.concatenate([[0.0], np.cumsum(chord)])
    s_local = cs - cs[start][leg]
    length = cs[off[1:] - 1] - cs[start]
    raw = np.asarray(floor_m(pts[:, 0], pts[:, 1]), dtype=np.float64)
    bad = ~(np.all(np.isfinite(pts), axis=1) & np.isfinite(raw))
    up = env.tan_gamma_max * settings.slope_factor
    v = np.where(bad, 0.0, raw) + settings.clearance_m - up * s_local
    v[start[first]] = -math.inf
    v[off[1:][last] - 1] = -math.inf
    top = np.maximum.reduceat(v, start)
    broken = np.add.reduceat(bad, start) > 0
    return np.where(broken, math.inf, length), np.where(broken, math.inf, top)


def _deficits_and_length(poses: FloatArray, env: Envelope, floor_m: FloorFn,
                         settings: FitSettings) -> tuple[float, float, float]:
    """The climb deficit over floor + clearance (`climb_deficit_m`), the same over floor + 1 m
    (the strict floor of `fit_altitudes`) and the route's horizontal length; inf where the route
    cannot be built or leaves the map."""
    p = np.asarray(poses, dtype=np.float64)
    route = _route(p, env, settings.step_m)
    raw = None if route is None else _floor(route, floor_m)
    if route is None or raw is None:
        return math.inf, math.inf, math.inf
    up = env.tan_gamma_max * settings.slope_factor
    out = []
    for above_m in (settings.clearance_m, 1.0):
        need = raw + above_m
        need[0], need[-1] = p[0, 2], p[-1, 2]
        out.append(float(np.max(need - up * route.s)) - float(p[0, 2]))
    return out[0], out[1], float(route.s[-1])


class _Fitter:
    """One fit's settings and callbacks (``mirrored``: the reversed problem of step 4)."""

    def __init__(self, env: Envelope, floor_m: FloorFn, cfg: FitSettings, legs_free: LegsFn | None,
                 sites: LoiterSites | None, mirrored: bool = False) -> None:
        self.env, self.floor_m, self.cfg = env, floor_m, cfg
        self.legs_free, self.sites, self.mirrored = legs_free, sites, mirrored
        self.up = env.tan_gamma_max * cfg.slope_factor
        self.down = env.tan_gamma_min_abs * cfg.slope_factor

    def mirror(self) -> _Fitter:
        """The fitter of the reversed problem: limits swapped, legs checked the forward way."""
        env = Envelope(self.env.r_min_m, -self.env.gamma_max_rad, -self.env.gamma_min_rad)
        lf = self.legs_free
        back = None if lf is None else (lambda a, b: lf(_flip(b), _flip(a)))
        return _Fitter(env, self.floor_m, self.cfg, back, self.sites, mirrored=True)

    def fit(self, p: FloatArray, route: _Route | None = None) -> list[FloatArray]:
        route = route if route is not None else _route(p, self.env, self.cfg.step_m)
        if route is None:
            return []
        s, cfg = route.s, self.cfg
        raw = _floor(route, self.floor_m)
        if raw is None:
            return []
        z0, zk, s_end = float(p[0, 2]), float(p[-1, 2]), float(s[-1])
        up, down = self.up, self.down
        strict = raw + 1.0                       # is_free is strict: never plan on the floor itself
        strict[0], strict[-1] = z0, zk
        env_z = _lowest_profile(s, strict, up, down)
        start_ok, end_ok = bool(env_z[0] <= z0 + 1e-6), bool(env_z[-1] <= zk + 1e-6)
        reach = np.minimum(z0 + up * s if start_ok else np.inf,
                           zk + down * (s_end - s) if end_ok else np.inf)
        req = np.maximum(strict, np.minimum(raw + cfg.clearance_m, reach))
        req[0], req[-1] = z0, zk
        if not start_ok:
            return self._with_loiter(p, route, req)
        if not end_ok:
            if self.mirrored:   # cannot happen (the mirror of a start that was reachable)
                return []
            return [_reverse(c) for c in self.mirror().fit(_reverse(p))]
        return [_on_profile(p, route, _lowest_profile(s, req, up, down), cfg)]

    def _with_loiter(self, p: FloatArray, route: _Route, req: FloatArray) -> list[FloatArray]:
        """Step 3 of the module docstring: chains with one loiter climb at a route sample."""
        s, pts, vidx, cfg, up = route.s, route.pts, route.vidx, self.cfg, self.up
        z0 = float(p[0, 2])
        lack = req - up * s - z0                       # > 0: the limit cannot reach it from z0
        first = 1 + int(np.argmax(lack[1:] > 1e-6))    # the first such sample
        deficit = float(np.max(lack))
        options = []
        for h in np.unique(np.linspace(0, first - 1, cfg.n_loiter_points).round().astype(np.intp)):
            j = int(np.searchsorted(vidx, h, side="right"))   # vertices 0..j-1 at or before h
            at_vertex = bool(vidx[j - 1] == h)                # the loiter starts at that vertex
            head = p[:j - 1 if at_vertex else j].copy()
            head[1:, 2] = z0 + up * s[vidx[1:len(head)]]       # the ramp at the limit up to h
            entry = (p[j - 1] if at_vertex else pts[h]).copy()
            entry[2] = z0 + up * float(s[h])
            options.append((head, entry, p[j:]))
        # the climb from any h before the first unreachable sample is the same: the deficit
        return self._loiters(options, deficit) + self._stretched(p, route, req, lack)

    def _stretched(self, p: FloatArray, route: _Route, req: FloatArray,
                   lack: FloatArray) -> list[FloatArray]:
        """Step 3's other answer: the climb to the binding sample b (the largest lack) spread
        over k = 1..``n_stretched`` legs between route samples, each climbing at the limit over
        its own lengthened path (medium-altitude Dubins legs, the intermediate arc of Owen et
        al.); the route after b fitted from the altitude b needs."""
        s, pts, vidx = route.s, route.pts, route.vidx
        b = int(np.argmax(lack))
        j = int(np.searchsorted(vidx, b, side="right"))
        at_vertex = bool(vidx[j - 1] == b)
        zb = float(req[b])
        turn = (p[j - 1] if at_vertex else pts[b]).copy()
        turn[2] = zb
        rest = self.fit(np.vstack([turn[None], p[j:]])) if b < len(s) - 1 else [turn[None]]
        if not rest:
            return []
        z0, out = float(p[0, 2]), []
        for k in range(1, self.cfg.n_stretched + 1):
            idx = np.unique(np.linspace(0, b, k + 1).round().astype(np.intp))[1:-1]
            mid = pts[idx].copy()
            mid[:, 2] = z0 + (zb - z0) * s[idx] / max(float(s[b]), 1.0)
            out.append(np.vstack([p[:1], mid, rest[0]]))
        return out

    def _loiters(self, options: list[tuple[FloatArray, FloatArray, FloatArray]],
                 deficit_m: float, sides: tuple[int, ...] = (1, -1)) -> list[FloatArray]:
        """``[head..., entry, exit, rest fitted...]`` for up to ``n_alternatives`` of the
        ``(head, entry, rest)`` options, in order: a loiter at the entry that climbs the deficit
        (plus ``LOITER_SPARE_M``), on the right or the left, with the exact height (a helix radius
        in [R, 2R)) or whole turns of radius R. Every loiter is screened on the site map, the
        survivors' legs checked with one ``legs_free`` call; the first free one of an option gets
        the rest of its route fitted from the exit."""
        env, tan_up, lead = self.env, self.env.tan_gamma_max, self.cfg.loiter_lead_m
        dz = deficit_m + LOITER_SPARE_M
        whole = _whole_turns(dz, tan_up, env, lead)
        # under one turn the exact height would be a medium-altitude leg between two poses 94 m
        # apart: no helix, and a root search that took up to 187 s on Tatra pair 6: one whole
        # turn instead
        exact = not math.isnan(helix_radius_m(dz, tan_up, env.r_min_m, lead_m=lead))
        climbs = (dz, whole) if exact else (whole,)
        tries: list[tuple[int, FloatArray, FloatArray]] = []       # (option, entry, exit)
        for k, (_, entry, _) in enumerate(options):
            for side in sides:
                for c in climbs:
                    if self.sites is None or self.sites.clear(entry, c, side, tan_up, lead):
                        tries.append((k, entry, loiter_exit(entry, c, side, env.r_min_m,
                                                            lead_m=lead)))
        if not tries:
            return []
        if self.legs_free is not None:
            free = self.legs_free(np.array([t[1] for t in tries]), np.array([t[2] for t in tries]))
        else:
            free = np.ones(len(tries), dtype=bool)
        out: list[FloatArray] = []
        done: set[int] = set()
        for (k, entry, exit_), ok in zip(tries, free):
            if not ok or k in done:
                continue
            head, _, rest = options[k]
            fitted = self.fit(np.vstack([exit_[None], rest]))
            if fitted:
                done.add(k)
                out.append(np.vstack([head, entry[None], fitted[0]]))
                if len(out) >= self.cfg.n_alternatives:
                    break
        return out


def _whole_turns(dz_m: float, tan_climb: float, env: Envelope, lead_m: float = 0.0) -> float:
    """The smallest climb >= ``dz_m`` whose loiter leg is whole helix turns of radius R_min
    (after the `loiter_exit` arc and its ``lead_m``), at least one turn."""
    r = env.r_min_m
    turns = max(1, math.ceil(((abs(dz_m) / tan_climb - lead_m) / r - LOITER_ARC_RAD)
                             / (2.0 * math.pi)))
    return ((LOITER_ARC_RAD + 2.0 * math.pi * turns) * r + lead_m) * tan_climb * (1.0 + 1e-6)


def _on_profile(p: FloatArray, route: _Route, env_z: FloatArray, cfg: FitSettings) -> FloatArray:
    """The vertex chain of a feasible profile: the route's vertices and the profile's knots."""
    s, pts, vidx = route.s, route.pts, route.vidx
    kz = _knots_on(s, env_z, cfg.tol_m, cfg.max_knots)
    ks = np.asarray(sorted(kz))
    out_idx = np.union1d(ks, vidx)
    out = pts[out_idx].copy()
    out[:, 2] = np.interp(s[out_idx], s[ks], np.asarray([kz[i] for i in ks]))
    isv = np.isin(out_idx, vidx)
    vsel = np.searchsorted(vidx, out_idx[isv])
    out[isv, 0], out[isv, 1], out[isv, 3] = p[vsel, 0], p[vsel, 1], p[vsel, 3]
    out[0], out[-1] = p[0], p[-1]
    # a knot within a metre of a neighbour adds nothing but a degenerate leg
    gap = np.hypot(*np.diff(out[:, :2], axis=0).T)
    close = np.zeros(len(out), dtype=bool)
    close[1:] |= gap < 1.0
    close[:-1] |= gap < 1.0
    return out[~(close & ~isv)]
