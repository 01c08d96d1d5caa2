"""Our Dubins airplane lengths against OMPL's ``OwenStateSpace`` (Owen, Beard & McLain 2014).

OMPL's Owen space takes one symmetric pitch limit, so the comparison uses symmetric envelopes
(pi/12 and pi/90). Measured on these 2 x 1000 seeded pairs (mixed: spread out, close, steep):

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

from shared.flight.dubins import dubins_airplane_lengths, dubins_airplane_sample
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE, Envelope
from test_dubins_airplane import check_geometry, random_pairs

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
