"""Compiled medium-altitude Dubins airplane solver (the intermediate arc of Owen et al. 2014).

The same search as `shared.flight.dubins._solve_medium`, one pair at a time in machine code: the
grid scan of ``f(psi) = psi + word length - l_req`` over ``psi`` in [0, 2 pi] for a left turn
(and for a right turn only when the left one has fewer than the budgeted brackets), the brackets
in the order turn, family, psi, each refined by 8 bisections and Illinois regula falsi until the
first accepted root (residual below 1e-9 R), and the fine-grid fallback for pairs without one.
The numpy version does this for all pairs at once; its cost is set by the number of numpy calls
(~10 refinement steps of ~30 calls each, for the ~150 medium pairs of a GPP population), which is
why the ground station's cost function uses this kernel (`dubins_airplane_sample(...,
compiled=True)`). Results agree with the numpy solver: the same turn, word and exactness, psi to
1e-9 (tests/shared/flight/test_dubins_medium.py). They are not bit-identical: libm and numpy's
vectorised trigonometry differ in the last ulp, so roots differ at ~1e-14, and where a pair has
no exact root two fine-grid candidates of equal length can tie to the last bit and be broken
differently (the same length, another geometry: a caller must draw with the solver it costs
with). Each bracket is refined until f is exactly 0 at an end, the bracket collapses, or 24
steps, as far as the numpy batch goes for its slowest row.

Numba compiles on first use and caches the machine code beside this file (~9 s once per
install). Importing numba costs ~60 MB of resident memory, so only callers that ask for the
kernel load it; the onboard processes never do.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["solve_medium", "sample_segments"]

_TWO_PI = 2.0 * np.pi
_WRAP_EPS = 1e-9          # as shared.flight.dubins2d
_ZERO_EPS = 1e-12
_REFINE = 24              # as shared.flight.dubins
_BISECT_FIRST = 8
_BUDGET = 12              # brackets per pair (_ROUNDS * _BRACKETS)
_JUMP = 0.05
_ROOT_TOL = 1e-9
_FLAT = 1e-6
#: first-turn sign of each word LSL, LSR, RSL, RSR, RLR, LRL (+1 = left)
_FIRST = np.array([1.0, 1.0, -1.0, -1.0, -1.0, 1.0])


@njit(cache=True, nogil=True, inline="always")
def _mod2pi(a: float) -> float:
    m = a - _TWO_PI * math.floor(a * (1.0 / _TWO_PI))
    if m > _TWO_PI - _WRAP_EPS or m < 0.0:
        return 0.0
    return m


@njit(cache=True, nogil=True, inline="always")
def _word(k: int, d: float, a: float, b: float, sa: float, sb: float, ca: float, cb: float,
          cab: float, dd: float) -> tuple[float, float, float]:
    """(t, p, q) of word ``k`` (LSL, LSR, RSL, RSR, RLR, LRL; NaN when infeasible) from the
    shared terms: the closed forms of dubins2d, operation for operation."""
    nan = np.nan
    if k == 0:    # LSL
        p2 = 2.0 + dd - 2.0 * cab + 2.0 * d * (sa - sb)
        if p2 < -_ZERO_EPS:
            return nan, nan, nan
        th = math.atan2(cb - ca, d + sa - sb)
        return _mod2pi(th - a), math.sqrt(max(p2, 0.0)), _mod2pi(b - th)
    if k == 1:    # LSR
        p2 = -2.0 + dd + 2.0 * cab + 2.0 * d * (sa + sb)
        if p2 < -_ZERO_EPS:
            return nan, nan, nan
        pp = math.sqrt(max(p2, 0.0))
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, pp)
        return _mod2pi(th - a), pp, _mod2pi(th - b)
    if k == 2:    # RSL
        p2 = -2.0 + dd + 2.0 * cab - 2.0 * d * (sa + sb)
        if p2 < -_ZERO_EPS:
            return nan, nan, nan
        pp = math.sqrt(max(p2, 0.0))
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, pp)
        return _mod2pi(a - th), pp, _mod2pi(b - th)
    if k == 3:    # RSR
        p2 = 2.0 + dd - 2.0 * cab + 2.0 * d * (sb - sa)
        if p2 < -_ZERO_EPS:
            return nan, nan, nan
        th = math.atan2(ca - cb, d - sa + sb)
        return _mod2pi(a - th), math.sqrt(max(p2, 0.0)), _mod2pi(th - b)
    if k == 4:    # RLR
        cc = (6.0 - dd + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
        if not abs(cc) <= 1.0:
            return nan, nan, nan
        pp = _mod2pi(_TWO_PI - math.acos(cc))
        th = math.atan2(ca - cb, d - sa + sb)
        tt = _mod2pi(a - th + pp / 2.0)
        return tt, pp, _mod2pi(a - b - tt + pp)
    # LRL
    cc = (6.0 - dd + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if not abs(cc) <= 1.0:
        return nan, nan, nan
    pp = _mod2pi(_TWO_PI - math.acos(cc))
    th = math.atan2(cb - ca, d + sa - sb)
    tt = _mod2pi(-a + th + pp / 2.0)
    return tt, pp, _mod2pi(b - a - tt + pp)


@njit(cache=True, nogil=True)
def _after_turn(th0: float, gx: float, gy: float, gth: float, sigma: float, psi: float,
                only: int, t: NDArray[np.float64], p: NDArray[np.float64],
                q: NDArray[np.float64]) -> None:
    """The words from the state after a turn ``psi`` in direction ``sigma`` (radius 1, from
    the origin at math heading ``th0``) to the goal ``(gx, gy, gth)``: all six into t, p, q,
    or only word ``only`` (0-5) into its slot."""
    th1 = th0 + sigma * psi
    xs = sigma * (math.sin(th1) - math.sin(th0))
    ys = -sigma * (math.cos(th1) - math.cos(th0))
    dx, dy = gx - xs, gy - ys
    bearing = math.atan2(dy, dx)
    d = math.hypot(dx, dy)
    a = _mod2pi(th1 - bearing)
    b = _mod2pi(gth - bearing)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    dd = d * d
    if only < 6:
        t[only], p[only], q[only] = _word(only, d, a, b, sa, sb, ca, cb, cab, dd)
        return
    for k in range(6):
        t[k], p[k], q[k] = _word(k, d, a, b, sa, sb, ca, cb, cab, dd)


@njit(cache=True, nogil=True, inline="always")
def _total(t: float, p: float, q: float) -> float:
    return np.inf if np.isnan(t) else t + p + q


@njit(cache=True, nogil=True)
def _family(th0: float, gx: float, gy: float, gth: float, l_req: float, sigma: float, fam: int,
            psi: float, t: NDArray[np.float64], p: NDArray[np.float64],
            q: NDArray[np.float64]) -> tuple[float, int]:
    """``f(psi) - l_req`` of family ``fam`` (0-5 one word, 6 the shortest) and its word; the
    word's (t, p, q) are ``t[w], p[w], q[w]``."""
    _after_turn(th0, gx, gy, gth, sigma, psi, fam, t, p, q)
    w = fam
    if fam == 6:
        w, best = 0, np.inf
        for k in range(6):
            v = _total(t[k], p[k], q[k])
            if v < best:
                w, best = k, v
    return psi + _total(t[w], p[w], q[w]) - l_req, w


@njit(cache=True, nogil=True)
def _scan(th0: float, gx: float, gy: float, gth: float, l_req: float, sigma: float,
          grid: NDArray[np.float64], h: NDArray[np.float64], t: NDArray[np.float64],
          p: NDArray[np.float64], q: NDArray[np.float64]) -> None:
    """``h (7, G + 1)``: f - l_req of the six words and their minimum on the psi grid."""
    for j in range(grid.size):
        _after_turn(th0, gx, gy, gth, sigma, grid[j], 6, t, p, q)
        lo = np.inf
        for k in range(6):
            v = _total(t[k], p[k], q[k])
            lo = min(lo, v)
            h[k, j] = v + grid[j] - l_req
        h[6, j] = lo + grid[j] - l_req


@njit(cache=True, nogil=True)
def _refine(th0: float, gx: float, gy: float, gth: float, l_req: float, sigma: float, fam: int,
            lo: float, hi: float, flo: float, fhi: float, t: NDArray[np.float64],
            p: NDArray[np.float64], q: NDArray[np.float64]) -> tuple[bool, float, int]:
    """Root of one bracket: (accepted, psi, word); the word's (t, p, q) are left in t, p, q."""
    side = 0.0
    for it in range(_REFINE):
        if it < _BISECT_FIRST:
            x = 0.5 * (lo + hi)
        else:  # Illinois: regula falsi halving the stale end's value
            den = fhi - flo
            if np.isfinite(den) and den > 0.0:
                x = min(max(hi - fhi * (hi - lo) / den, lo), hi)
            else:
                x = 0.5 * (lo + hi)
        fx = _family(th0, gx, gy, gth, l_req, sigma, fam, x, t, p, q)[0]
        if np.isnan(fx):
            fx = np.inf
        left = fx <= 0.0
        if left:
            lo, flo = x, fx
        else:
            hi, fhi = x, fx
        if it >= _BISECT_FIRST:
            if left and side == 1.0:
                fhi *= 0.5
            elif not left and side == -1.0:
                flo *= 0.5
        side = 1.0 if left else -1.0
        if it == _BISECT_FIRST - 1:
            if min(-flo, fhi) > _JUMP:   # straddles a jump of the word length
                return False, 0.0, 0
        elif it >= _BISECT_FIRST and (min(-flo, fhi) <= 0.0 or hi - lo <= 1e-15):
            break
    x = lo if abs(flo) <= abs(fhi) else hi
    fx, w = _family(th0, gx, gy, gth, l_req, sigma, fam, x, t, p, q)
    return bool(np.isfinite(fx) and abs(fx) <= _ROOT_TOL), x, w


@njit(cache=True, nogil=True)
def solve_medium(gx: NDArray[np.float64], gy: NDArray[np.float64], th0: NDArray[np.float64],
                 gth: NDArray[np.float64], l_req: NDArray[np.float64], grid: NDArray[np.float64],
                 fine: NDArray[np.float64], ok: NDArray[np.bool_], sigma: NDArray[np.float64],
                 psi: NDArray[np.float64], word: NDArray[np.intp], t_out: NDArray[np.float64],
                 p_out: NDArray[np.float64], q_out: NDArray[np.float64]) -> None:
    """Fill the outputs (M,) for M normalised medium pairs, as `dubins._solve_medium` returns
    them; ``grid`` is the scan grid over psi (G + 1 nodes), ``fine`` the fallback's grid."""
    g1 = grid.size
    h = np.empty((2, 7, g1))
    t, p, q = np.empty(6), np.empty(6), np.empty(6)
    for i in range(gx.size):
        a0, ax, ay, ag, lr = th0[i], gx[i], gy[i], gth[i], l_req[i]
        ok[i] = False
        rank = 0
        for s in range(2):
            if ok[i] or rank >= _BUDGET:
                break
            sig = 1.0 if s == 0 else -1.0
            _scan(a0, ax, ay, ag, lr, sig, grid, h[s], t, p, q)
            for fam in range(7):
                if ok[i] or rank >= _BUDGET:
                    break
                for j in range(g1 - 1):
                    flo, fhi = h[s, fam, j], h[s, fam, j + 1]
                    if not (np.isfinite(flo) and np.isfinite(fhi) and flo <= 0.0 and fhi >= 0.0):
                        continue
                    rank += 1
                    if rank > _BUDGET:
                        break
                    # a word continuing the intermediate arc stays on its circle: flat but
                    # for 2 pi jumps (see dubins._refine)
                    if fam < 6 and _FIRST[fam] == sig and min(-flo, fhi) > _FLAT:
                        continue
                    good, x, w = _refine(a0, ax, ay, ag, lr, sig, fam, grid[j], grid[j + 1],
                                         flo, fhi, t, p, q)
                    if good:
                        ok[i] = True
                        sigma[i], psi[i], word[i] = sig, x, w
                        t_out[i], p_out[i], q_out[i] = t[w], p[w], q[w]
                        break
        if ok[i]:
            continue
        # no exact root: the shortest grid path at least l_req long (psi = 2 pi with the
        # shortest word, the car length + 2 pi >= l_req, is always on the fine grid)
        best, b_sig, b_fam, b_psi = np.inf, 1.0, 6, _TWO_PI
        for sig in (1.0, -1.0):
            # the first minimum in (word, psi) order, as numpy's argmin over that flat index
            v_best, c_best, j_best = np.inf, 6, 0
            for jj in range(fine.size):
                _after_turn(a0, ax, ay, ag, sig, fine[jj], 6, t, p, q)
                for k in range(6):
                    v = _total(t[k], p[k], q[k]) + fine[jj] - lr
                    if v >= 0.0 and (v < v_best or (v == v_best and k < c_best)):
                        v_best, c_best, j_best = v, k, jj
            if v_best < best:
                best, b_sig, b_fam, b_psi = v_best, sig, c_best, fine[j_best]
        w = _family(a0, ax, ay, ag, lr, b_sig, b_fam, b_psi, t, p, q)[1]
        sigma[i], psi[i], word[i] = b_sig, b_psi, w
        t_out[i], p_out[i], q_out[i] = t[w], p[w], q[w]


@njit(cache=True, nogil=True)
def sample_segments(tab: NDArray[np.float64], base: NDArray[np.float64],
                    cum: NDArray[np.float64], l2: NDArray[np.float64], nseg: NDArray[np.int64],
                    offsets: NDArray[np.int64], tan_gamma: NDArray[np.float64],
                    z0: NDArray[np.float64], pts: NDArray[np.float64]) -> None:
    """The per-sample part of `dubins._sample_plan` in one pass: sample ``j`` of path ``i`` at
    horizontal distance ``s2 = j / nseg * l2`` lies on the first segment whose end ``cum``
    is not before it (the last segment takes the rest), evaluated from that segment's row of
    ``tab`` (``x = ax + bx cos(chi) + s sx``, ``y = ay + by sin(chi) + s sy``,
    ``chi = chi0 + k s``). On an arc the samples after the first are equally spaced in chi,
    so their cos and sin come from rotating the previous ones by the step (two products
    instead of two libm calls; after the ~20-200 samples of an arc the rounding is ~1e-13 of
    the radius). Writes x, y, z and the wrapped heading into ``pts``; the exact end poses are
    set by the caller."""
    two_pi_inv = 1.0 / _TWO_PI
    for i in range(l2.size):
        n = nseg[i]
        k = 0
        seg = -1
        c = sn = cd = sd = 0.0
        for j in range(n + 1):
            s2 = (j / n) * l2[i]
            while k < 3 and s2 > cum[i, k]:
                k += 1
            r = 4 * i + k
            ds = max(s2 - base[r], 0.0)
            chi = tab[r, 7] * ds + tab[r, 6]
            o = offsets[i] + j
            if tab[r, 7] != 0.0:    # an arc: cos and sin of chi
                if r != seg:        # first sample of the arc: directly, and the step's rotation
                    seg = r
                    c, sn = math.cos(chi), math.sin(chi)
                    step = tab[r, 7] * (l2[i] / n)
                    cd, sd = math.cos(step), math.sin(step)
                else:               # then by rotating (the samples are equally spaced)
                    c, sn = c * cd - sn * sd, sn * cd + c * sd
                pts[o, 0] = c * tab[r, 1] + tab[r, 0] + ds * tab[r, 2]
                pts[o, 1] = sn * tab[r, 4] + tab[r, 3] + ds * tab[r, 5]
            else:                   # a line: cos and sin would be multiplied by 0
                pts[o, 0] = tab[r, 0] + ds * tab[r, 2]
                pts[o, 1] = tab[r, 3] + ds * tab[r, 5]
            pts[o, 2] = s2 * tan_gamma[i] + z0[i]
            h = chi - _TWO_PI * math.floor(chi * two_pi_inv)
            pts[o, 3] = 0.0 if (h >= _TWO_PI or h < 0.0) else h
