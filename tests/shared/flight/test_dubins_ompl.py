"""Our Dubins airplane lengths against OMPL's ``OwenStateSpace`` (Owen, Beard & McLain 2014).

Reference used: **Owen, with a symmetric limit per case**. OMPL's Owen space takes one symmetric
pitch limit; VanaStateSpace's asymmetric ``(R, pitchRange)`` constructor cannot be called from
the Python bindings (OMPL 2.0.1: TypeError for a tuple or a list), and Vana's model (curvature
bounded in 3D, pitch varying along the path) is not the Dubins airplane of eq. (2.7) anyway. A
Dubins airplane path flies one constant flight-path angle, so only the limit in the direction of
the height change enters: the Twin Stratos envelope (climb pi/90, descent pi/12) is compared
pair by pair with ``OwenStateSpace(R, pi/90)`` for climbs and ``OwenStateSpace(R, pi/12)`` for
descents (`test_twin_stratos_envelope_agrees_with_owen_per_case` and the Hypothesis test), and
both symmetric envelopes as a whole. Measured on these seeded pairs (mixed: spread out, close,
steep):

* Twin Stratos per case (1000 pairs, seed 2026): OMPL answers 91.5 % (90 % of the climbs, 93 %
  of the descents); wherever it does the lengths agree to 4e-8 relative (low altitude, 48 % of
  the pairs, to 1e-15) and ours is never the longer one;
* low altitude: every pair has an OMPL path and the lengths agree to 1e-9 relative;
* medium and high altitude: wherever OMPL returns a path the lengths agree to 1e-6 relative
  (OMPL's bisection on the radius / the intermediate angle is the limit: ~1e-8);
* OMPL's ``getPath`` returns None for about 6 % (pi/12) and 14 % (pi/90) of the pairs, a third
  of the medium pairs at pi/12, mostly close poses (``distance`` then returns the maximum extent
  and ``interpolate`` copies the start). Our paths for those pairs are checked independently
  from their sampled geometry (curvature, flight-path angle, continuity, exact ends, length).
  Some of them (close poses, see shared/flight/dubins.py) have no exact intermediate-arc solution
  and are longer than the |dz| / sin(gamma) bound, still admissible;
* /work/shared/notes/ompl.md reports OMPL lengths that disagree with OMPL's own geometry for about
  1 in 30 medium paths; none occurred in these samples (nor in 20,000 further close pairs), but
  the test re-measures OMPL's geometry (``interpolate``) for 150 non-low pairs, and any pair on
  which we disagreed would have to show our sampled geometry admissible and not longer than
  OMPL's curve.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hypothesis import example, given, settings
from hypothesis import strategies as st

from shared.flight.dubins import dubins_airplane_lengths, dubins_airplane_sample
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE, Envelope
from test_dubins_airplane import check_geometry, random_pairs, straight_line_bound_m

ob = pytest.importorskip("ompl.base")

R = TWIN_STRATOS_ENVELOPE.r_min_m


def _space(gamma: float):  # type: ignore[no-untyped-def]
    sp = ob.OwenStateSpace(R, gamma)
    b = ob.RealVectorBounds(3)
    for k in range(3):
        b.setLow(k, -1e5)
        b.setHigh(k, 1e5)
    sp.setBounds(b)
    return sp


def _set(state, pose: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    state[0], state[1], state[2] = float(pose[0]), float(pose[1]), float(pose[2])
    state.setYaw(math.pi / 2 - float(pose[3]))  # OMPL yaw is counter-clockwise from +x


def _ompl_curve_length(  # type: ignore[no-untyped-def]
    sp, a, b, n: int = 1000
) -> tuple[float, np.ndarray]:
    c = sp.allocState()
    pts = np.empty((n + 1, 3))
    for j, t in enumerate(np.linspace(0.0, 1.0, n + 1)):
        sp.interpolate(a, b, float(t), c)
        pts[j] = (c[0], c[1], c[2])
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), pts[-1]


@pytest.mark.parametrize("gamma", [math.pi / 12, math.pi / 90])
def test_lengths_agree_with_ompl_owen(gamma: float) -> None:
    env = Envelope(R, -gamma, gamma)
    s, g = random_pairs(1000, 2022)
    ours = dubins_airplane_lengths(s, g, env)
    dz = g[:, 2] - s[:, 2]
    # our case, from the definition: low when the car path is long enough for the climb
    from shared.flight.dubins2d import dubins_car_lengths

    l_car = dubins_car_lengths(s, g, R)
    low = np.abs(dz) <= l_car * math.tan(gamma)

    sp = _space(gamma)
    a, b = sp.allocState(), sp.allocState()
    ref = np.full(len(s), np.nan)
    dist = np.empty(len(s))
    for i in range(len(s)):
        _set(a, s[i])
        _set(b, g[i])
        p = sp.getPath(a, b)
        dist[i] = sp.distance(a, b)
        if p is not None:
            ref[i] = p.length()
    has = ~np.isnan(ref)
    rel = np.abs(ours - ref) / ours
    agree = has & (rel <= 1e-6)

    # low altitude: OMPL always answers and matches to 1e-9
    assert has[low].all()
    assert (rel[low] <= 1e-9).all()
    # wherever OMPL has a path, the large majority agree (here: all)
    assert agree.sum() >= 0.99 * has.sum()
    assert agree.mean() >= 0.8
    np.testing.assert_allclose(dist[has], ref[has], rtol=1e-12)  # distance == length

    # OMPL's own geometry for every non-low pair it answers: reaches the goal, has the length
    # it reports, and is never shorter than our path (ours is the shortest admissible one)
    # (all of them where we disagree, else the first 150: the curve costs one call per 40 m)
    check = np.flatnonzero(has & ~low)
    check = np.union1d(check[:150], np.flatnonzero(has & ~agree))
    for i in check:
        _set(a, s[i])
        _set(b, g[i])
        n = max(100, math.ceil(ref[i] / 40.0))
        curve, end = _ompl_curve_length(sp, a, b, n)
        chord_rtol = (ref[i] / n / R) ** 2 / 12  # chords of <= 40 m on radius >= R
        np.testing.assert_allclose(end, g[i, :3], atol=1e-6)
        assert curve == pytest.approx(ref[i], rel=chord_rtol + 1e-9)
        assert curve >= ours[i] * (1 - chord_rtol - 1e-9)
        if not agree[i]:
            # a disagreement: our sampled geometry must be admissible and of our length
            pts, off = dubins_airplane_sample(s[i : i + 1], g[i : i + 1], env, 5.0)
            check_geometry(pts, off, s[i : i + 1], g[i : i + 1], env, ours[i : i + 1], 5.0)

    # pairs OMPL cannot answer: ours exist and their sampled geometry is admissible
    none = np.flatnonzero(~has)
    assert 0 < none.size < 0.25 * len(s)
    pts, off = dubins_airplane_sample(s[none], g[none], env, 10.0)
    check_geometry(pts, off, s[none], g[none], env, ours[none], 10.0)
    lim = np.abs(dz[none]) / math.sin(gamma)
    assert (ours[none] >= lim * (1 - 1e-12)).all()


def _owen_length(sp, a, b, s: np.ndarray, g: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    """OMPL's length for one pair, NaN where ``getPath`` returns None."""
    _set(a, s)
    _set(b, g)
    p = sp.getPath(a, b)
    return math.nan if p is None else float(p.length())


def _not_longer_than_ompl(sp, a, b, s: np.ndarray, g: np.ndarray, ours: float,  # type: ignore[no-untyped-def]
                          ref: float) -> None:
    """Ours is never longer than OMPL's path: its reported length, or (where OMPL's length()
    is off, /work/shared/notes/ompl.md) its own geometry re-measured."""
    if ours <= ref * (1 + 1e-6):
        return
    n = max(100, math.ceil(ours / 40.0))
    curve, end = _ompl_curve_length(sp, a, b, n)
    np.testing.assert_allclose(end, g[:3], atol=1e-6)
    assert ours <= curve * (1 + (ours / n / R) ** 2 / 12 + 1e-9)


def test_twin_stratos_envelope_agrees_with_owen_per_case() -> None:
    """The asymmetric envelope: climbs against Owen at pi/90, descents against Owen at pi/12."""
    env = TWIN_STRATOS_ENVELOPE
    assert (env.climb_max_rad, env.descent_max_rad) == (math.pi / 90, math.pi / 12)
    s, g = random_pairs(1000, 2026)
    ours = dubins_airplane_lengths(s, g, env)
    dz = g[:, 2] - s[:, 2]
    climb_sp, descent_sp = _space(math.pi / 90), _space(math.pi / 12)
    a, b = climb_sp.allocState(), climb_sp.allocState()
    ref = np.array([_owen_length(climb_sp if dz[i] > 0 else descent_sp, a, b, s[i], g[i])
                    for i in range(len(s))])
    has = ~np.isnan(ref)
    rel = np.abs(ours - ref) / ours
    from shared.flight.dubins2d import dubins_car_lengths

    l_car = dubins_car_lengths(s, g, R)
    low = np.abs(dz) <= l_car * np.where(dz > 0, env.tan_gamma_max, env.tan_gamma_min_abs)
    assert has[low].all() and (rel[low] <= 1e-9).all()
    assert (rel[has] <= 1e-6).mean() >= 0.99
    assert has.mean() >= 0.75
    for i in np.flatnonzero(has):
        sp = climb_sp if dz[i] > 0 else descent_sp
        _not_longer_than_ompl(sp, a, b, s[i], g[i], float(ours[i]), float(ref[i]))
    # pairs OMPL cannot answer: ours exist, admissible, not below the straight-line bound
    none = np.flatnonzero(~has)
    pts, off = dubins_airplane_sample(s[none], g[none], env, 10.0)
    check_geometry(pts, off, s[none], g[none], env, ours[none], 10.0)
    for i in none:
        assert ours[i] >= straight_line_bound_m(s[i], g[i], env) * (1 - 1e-12) - 1e-8


_coord = st.floats(-5000, 5000, allow_nan=False)
_pose = st.tuples(_coord, _coord, st.floats(0, 3000, allow_nan=False),
                  st.floats(0, 2 * math.pi, allow_nan=False))
_SPACES: dict[float, object] = {}


@settings(derandomize=True, max_examples=300, deadline=None)
@given(_pose, _pose)
@example((0.0, 0.0, 0.0, 1e-5), (0.0, 0.0, 1e-5, 1e-5))  # a 10 um climb in place: a whole loop
def test_hypothesis_twin_stratos_paths_admissible_and_not_longer_than_owen(
        a_pose: tuple[float, ...], b_pose: tuple[float, ...]) -> None:
    """Random pose pairs, the Twin Stratos envelope: every sampled segment climbs <= 2 deg,
    descends <= 15 deg and turns no tighter than R_min; the length is not below the
    straight-line bound and not longer than OMPL's Owen path (limit of that direction) for
    poses more than 1 mm apart (below that OMPL returns a sub-millimetre path for a climb in
    place, which no path at 2 deg can fly; ours is then the whole loop it takes)."""
    env = TWIN_STRATOS_ENVELOPE
    s, g = np.array([a_pose]), np.array([b_pose])
    if np.abs(g[0, :3] - s[0, :3]).max() <= 1e-6:
        return
    ours = float(dubins_airplane_lengths(s, g, env)[0])
    pts, off = dubins_airplane_sample(s, g, env, 20.0)
    check_geometry(pts, off, s, g, env, np.array([ours]), 20.0)
    d = np.diff(pts, axis=0)
    slope = d[:, 2] / np.hypot(d[:, 0], d[:, 1])
    rtol = (20.0 / R) ** 2 / 12 + 1e-9          # a chord of a 20 m arc is shorter than the arc
    assert slope.max() <= math.tan(math.pi / 90) * (1 + rtol)          # climb <= 2 deg
    assert slope.min() >= -math.tan(math.pi / 12) * (1 + rtol)         # descent <= 15 deg
    assert ours >= straight_line_bound_m(s[0], g[0], env) * (1 - 1e-12) - 1e-8
    gamma = math.pi / 90 if g[0, 2] > s[0, 2] else math.pi / 12
    sp = _SPACES.setdefault(gamma, _space(gamma))
    a, b = sp.allocState(), sp.allocState()  # type: ignore[attr-defined]
    ref = _owen_length(sp, a, b, s[0], g[0])
    if not math.isnan(ref) and np.abs(g[0, :3] - s[0, :3]).max() > 1e-3:
        _not_longer_than_ompl(sp, a, b, s[0], g[0], ours, ref)
