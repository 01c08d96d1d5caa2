"""Shortest planar Dubins car paths, vectorised over batches of pose pairs (dissertation 2.6.1).

The six admissible words of eq. (2.6), ``LSL, LSR, RSL, RSR, RLR, LRL``, are evaluated for every
pair in numpy and the shortest is taken (Dubins 1957; closed forms of Shkel & Lumelsky 2001,
also Beard & McLain, *Small Unmanned Aircraft*, 11.2). ``L`` is a left (counter-clockwise seen
from above) turn, ``R`` a right (clockwise) turn, ``S`` a straight line.

Frames: poses are ``(x east m, y north m, heading_rad clockwise from north)`` as everywhere in the
project (docs/interfaces.md). Internally the formulas use the mathematical angle
``theta = pi/2 - chi`` (counter-clockwise from +x) and lengths normalised by the turn radius.

Numerical choices: an arc angle within 1e-9 rad of 2 pi is taken as 0 (a wrapped zero, which
otherwise adds a spurious full circle), and a squared straight length (normalised) within -1e-12 of zero is
clamped to 0, so tangent configurations keep their CSC solution (a looser clamp, -1e-9, let the
integrated end of a 5 mm path miss its goal by 3.5e-8 m; OMPL clamps from -1e-7; with -1e-12 the
worst miss measured over 20,000 near-coincident, near-parallel pose pairs is 7e-7 m on loops of
about 2 pi R, median 5e-11 m).
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.flight.errors import FlightError

#: Words in the order of the rows returned by :func:`dubins_words` (eq. 2.6 set).
WORDS: Final[tuple[str, ...]] = ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")
#: Turn sign of each letter: +1 = left (counter-clockwise, math angle increases), -1 = right.
_LETTER_SIGN: Final[dict[str, float]] = {"L": 1.0, "R": -1.0, "S": 0.0}
#: (6, 3) turn signs of the three segments of each word (0 = straight).
WORD_SIGNS: Final[NDArray[np.float64]] = np.array(
    [[_LETTER_SIGN[c] for c in w] for w in WORDS], dtype=np.float64
)

TWO_PI: Final[float] = 2.0 * np.pi
_WRAP_EPS: Final[float] = 1e-9
_ZERO_EPS: Final[float] = 1e-12


def _mod2pi(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrap to [0, 2 pi); values within _WRAP_EPS below 2 pi become 0."""
    m = a - TWO_PI * np.floor(a * (1.0 / TWO_PI))  # faster than np.mod; may round to 2 pi
    return np.where((m > TWO_PI - _WRAP_EPS) | (m < 0.0), 0.0, m)


_Terms = tuple[NDArray[np.float64], ...]
_Word = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _terms(d: ArrayLike, alpha: ArrayLike, beta: ArrayLike) -> _Terms:
    """The terms every word shares: ``(d, a, b, sin a, sin b, cos a, cos b, cos(a - b), d^2)``."""
    d = np.asarray(d, dtype=np.float64)
    a = _mod2pi(np.asarray(alpha, dtype=np.float64))
    b = _mod2pi(np.asarray(beta, dtype=np.float64))
    return d, a, b, np.sin(a), np.sin(b), np.cos(a), np.cos(b), np.cos(a - b), d * d


def _lsl(c: _Terms) -> _Word:
    d, a, b, sa, sb, ca, cb, cab, dd = c
    p2 = 2.0 + dd - 2.0 * cab + 2.0 * d * (sa - sb)
    ok = p2 >= -_ZERO_EPS
    th = np.arctan2(cb - ca, d + sa - sb)
    pp = np.sqrt(np.maximum(p2, 0.0))
    return (np.where(ok, _mod2pi(th - a), np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(b - th), np.nan))


def _lsr(c: _Terms) -> _Word:
    d, a, b, sa, sb, ca, cb, cab, dd = c
    p2 = -2.0 + dd + 2.0 * cab + 2.0 * d * (sa + sb)
    ok = p2 >= -_ZERO_EPS
    pp = np.sqrt(np.maximum(p2, 0.0))
    th = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, pp)
    return (np.where(ok, _mod2pi(th - a), np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(th - b), np.nan))


def _rsl(c: _Terms) -> _Word:
    d, a, b, sa, sb, ca, cb, cab, dd = c
    p2 = -2.0 + dd + 2.0 * cab - 2.0 * d * (sa + sb)
    ok = p2 >= -_ZERO_EPS
    pp = np.sqrt(np.maximum(p2, 0.0))
    th = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, pp)
    return (np.where(ok, _mod2pi(a - th), np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(b - th), np.nan))


def _rsr(c: _Terms) -> _Word:
    d, a, b, sa, sb, ca, cb, cab, dd = c
    p2 = 2.0 + dd - 2.0 * cab + 2.0 * d * (sb - sa)
    ok = p2 >= -_ZERO_EPS
    th = np.arctan2(ca - cb, d - sa + sb)
    pp = np.sqrt(np.maximum(p2, 0.0))
    return (np.where(ok, _mod2pi(a - th), np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(th - b), np.nan))


def _rlr(c: _Terms) -> _Word:
    """RLR (middle arc longer than pi: the shorter CCC solution)."""
    d, a, b, sa, sb, ca, cb, cab, dd = c
    cc = (6.0 - dd + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    ok = np.abs(cc) <= 1.0
    pp = _mod2pi(TWO_PI - np.arccos(np.clip(cc, -1.0, 1.0)))
    th = np.arctan2(ca - cb, d - sa + sb)
    tt = _mod2pi(a - th + pp / 2.0)
    return (np.where(ok, tt, np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(a - b - tt + pp), np.nan))


def _lrl(c: _Terms) -> _Word:
    d, a, b, sa, sb, ca, cb, cab, dd = c
    cc = (6.0 - dd + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    ok = np.abs(cc) <= 1.0
    pp = _mod2pi(TWO_PI - np.arccos(np.clip(cc, -1.0, 1.0)))
    th = np.arctan2(cb - ca, d + sa - sb)
    tt = _mod2pi(-a + th + pp / 2.0)
    return (np.where(ok, tt, np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(b - a - tt + pp), np.nan))


#: Closed form of each word, in the order of :data:`WORDS`.
_WORD_FORMS: Final = (_lsl, _lsr, _rsl, _rsr, _rlr, _lrl)


# Signs that fold the four CSC forms (rows LSL, LSR, RSL, RSR) and the two CCC forms (RLR, LRL)
# into one stacked evaluation each; every product by +-1 and every reordered sum is exact in
# IEEE arithmetic, so the rows equal the single-word forms above bit for bit (tested).
_CSC_E = np.array([1.0, -1.0, -1.0, 1.0])[:, None]    # +-2 constant, sign of cos(a - b)
_CSC_SA = np.array([1.0, 1.0, -1.0, -1.0])[:, None]   # sign of sin a
_CSC_SB = np.array([-1.0, 1.0, -1.0, 1.0])[:, None]   # sign of sin b
_CSC_CA = np.array([-1.0, -1.0, 1.0, 1.0])[:, None]   # sign of cos a in the bearing's y
_CSC_CB = np.array([1.0, -1.0, 1.0, -1.0])[:, None]   # sign of cos b
_CSC_MIX = np.array([-2.0, 2.0])[:, None]              # LSR, RSL: the tangent's offset angle
_CSC_Q = np.array([1.0, -1.0, 1.0, -1.0])[:, None]    # last turn L: b - th, R: th - b
_CCC_S = np.array([1.0, -1.0])[:, None]                # RLR +1, LRL -1


def _csc_all(c: _Terms) -> _Word:
    """LSL, LSR, RSL, RSR stacked, each output (4, N)."""
    d, a, b, sa, sb, ca, cb, cab, dd = c
    p2 = (2.0 * _CSC_E + dd) - (2.0 * _CSC_E) * cab + (2.0 * d) * (_CSC_SA * sa + _CSC_SB * sb)
    ok = p2 >= -_ZERO_EPS
    pp = np.sqrt(np.maximum(p2, 0.0))
    th = np.arctan2(_CSC_CA * ca + _CSC_CB * cb, (d + _CSC_SA * sa) + _CSC_SB * sb)
    th[1:3] -= np.arctan2(_CSC_MIX, pp[1:3])
    th_a = th - a
    th_a[2:] *= -1.0                                   # first turn R: a - th
    return (np.where(ok, _mod2pi(th_a), np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi(_CSC_Q * (b - th)), np.nan))


def _ccc_all(c: _Terms) -> _Word:
    """RLR, LRL stacked, each output (2, N)."""
    d, a, b, sa, sb, ca, cb, cab, dd = c
    cc = (((6.0 - dd) + 2.0 * cab) + (2.0 * d) * (_CCC_S * sa + (-_CCC_S) * sb)) / 8.0
    ok = np.abs(cc) <= 1.0
    pp = _mod2pi(TWO_PI - np.arccos(np.clip(cc, -1.0, 1.0)))
    th = np.arctan2(_CCC_S * ca + (-_CCC_S) * cb, (d + (-_CCC_S) * sa) + _CCC_S * sb)
    tt = _mod2pi(_CCC_S * (a - th) + pp / 2.0)
    return (np.where(ok, tt, np.nan), np.where(ok, pp, np.nan),
            np.where(ok, _mod2pi((_CCC_S * (a - b) - tt) + pp), np.nan))


def dubins_words(
    d: ArrayLike, alpha: ArrayLike, beta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Segment parameters of all six words in normalised form.

    Args:
        d: distance start-goal divided by the turn radius, shape (N,).
        alpha, beta: math-frame start and goal headings minus the bearing start->goal (rad).

    Returns:
        ``(t, p, q)`` each of shape (6, N) in the row order of :data:`WORDS`: ``t`` and ``q`` the
        first and last arc angles (rad), ``p`` the middle straight length / radius (CSC) or the
        middle arc angle (CCC). Infeasible words are NaN.
    """
    c = _terms(d, alpha, beta)
    shape = c[0].shape
    if len(shape) != 1:        # the stacked forms broadcast over a leading word axis of (N,)
        flat = tuple(np.ravel(v) for v in c)
        t, p, q = (w.reshape((6,) + shape) for w in _stacked_words(flat))
        return t, p, q
    return _stacked_words(c)


def _stacked_words(c: _Terms) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    t4, p4, q4 = _csc_all(c)
    t2, p2, q2 = _ccc_all(c)
    return np.concatenate([t4, t2]), np.concatenate([p4, p2]), np.concatenate([q4, q2])


def dubins_word(
    k: int, d: ArrayLike, alpha: ArrayLike, beta: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(t, p, q)`` of the single word ``WORDS[k]``, each (N,): row ``k`` of
    :func:`dubins_words`, bit for bit (the same closed form), at a sixth of the cost."""
    return _WORD_FORMS[k](_terms(d, alpha, beta))


def normalised_problem(
    x0: NDArray[np.float64],
    y0: NDArray[np.float64],
    chi0: NDArray[np.float64],
    x1: NDArray[np.float64],
    y1: NDArray[np.float64],
    chi1: NDArray[np.float64],
    r_m: float | NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(d, alpha, beta)`` of the normalised Dubins problem for map-frame poses (chi clockwise
    from north), radius ``r_m``."""
    dx = x1 - x0
    dy = y1 - y0
    bearing = np.arctan2(dy, dx)  # math angle of the start->goal line
    d = np.hypot(dx, dy) / r_m
    alpha = (np.pi / 2 - chi0) - bearing
    beta = (np.pi / 2 - chi1) - bearing
    return d, alpha, beta


def shortest_words(
    d: NDArray[np.float64], alpha: NDArray[np.float64], beta: NDArray[np.float64]
) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Index into :data:`WORDS` of the shortest word and its ``(t, p, q)``, shape (N,) each.

    The normalised length is ``t + p + q`` (multiply by the radius for metres).
    """
    t, p, q = dubins_words(d, alpha, beta)
    total = np.where(np.isnan(t), np.inf, t + p + q)
    k = np.argmin(total, axis=0)
    idx = np.arange(k.size)
    kr = k.reshape(-1)
    tk = t.reshape(6, -1)[kr, idx].reshape(k.shape)
    pk = p.reshape(6, -1)[kr, idx].reshape(k.shape)
    qk = q.reshape(6, -1)[kr, idx].reshape(k.shape)
    return k, tk, pk, qk


def _as_poses(name: str, poses: ArrayLike, width: int) -> NDArray[np.float64]:
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise FlightError(f"{name} must have shape (N, {width}), got {np.shape(poses)}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FlightError(f"{name}[{i}] must be finite, got {arr[i].tolist()}")
    return arr


def dubins_car_lengths(starts: ArrayLike, goals: ArrayLike, r_min_m: float) -> NDArray[np.float64]:
    """Shortest Dubins car path lengths (m) for N pose pairs.

    Args:
        starts, goals: ``(N, 3)`` ``(x east m, y north m, heading_rad clockwise from north)``;
            ``(N, 4)`` map-frame poses are accepted too (z is ignored).
        r_min_m: turn radius in metres (> 0).

    Returns:
        ``(N,)`` lengths in metres; 0 for identical poses.
    """
    r = float(r_min_m)
    if not np.isfinite(r) or r <= 0.0:
        raise FlightError(f"r_min_m must be finite and > 0, got {r_min_m!r}")
    s = np.asarray(starts, dtype=np.float64)
    width = s.shape[-1] if s.ndim in (1, 2) and s.shape[-1] in (3, 4) else 3
    s = _as_poses("starts", starts, width)
    g = _as_poses("goals", goals, width)
    if s.shape != g.shape:
        raise FlightError(f"starts and goals must have the same shape, got {s.shape} and {g.shape}")
    h = width - 1
    d, al, be = normalised_problem(s[:, 0], s[:, 1], s[:, h], g[:, 0], g[:, 1], g[:, h], r)
    _, t, p, q = shortest_words(d, al, be)
    return (t + p + q) * r


def dubins_car_word(start: ArrayLike, goal: ArrayLike, r_min_m: float) -> str:
    """Word (e.g. ``'RSL'``) of the shortest Dubins car path between two ``(x, y, heading_rad)``
    (or map-frame ``(x, y, z, heading_rad)``) poses."""
    s = np.asarray(start, dtype=np.float64).reshape(1, -1)
    g = np.asarray(goal, dtype=np.float64).reshape(1, -1)
    s = _as_poses("start", s, s.shape[1] if s.shape[1] in (3, 4) else 3)
    g = _as_poses("goal", g, s.shape[1])
    h = s.shape[1] - 1
    d, al, be = normalised_problem(s[:, 0], s[:, 1], s[:, h], g[:, 0], g[:, 1], g[:, h], r_min_m)
    k, _, _, _ = shortest_words(d, al, be)
    return WORDS[int(k[0])]
