"""Dubins airplane paths: known cases, admissibility of the sampled geometry, batch consistency.

The geometry checks are independent of the path construction: they look only at the sampled
poses (positions and headings) and test curvature (from the heading change per horizontal metre
and from the circle through three consecutive points), flight-path angle per sample interval,
continuity of position and heading, heading consistent with the direction of motion, exact end
poses and the sampled arc length against ``length_m``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.flight.dubins import (
    DubinsAirplanePath,
    dubins_airplane_lengths,
    dubins_airplane_path,
    dubins_airplane_sample,
    dubins_path_through,
)
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE, Envelope
from shared.flight.errors import FlightError

ENV = TWIN_STRATOS_ENVELOPE
R = ENV.r_min_m


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def check_geometry(
    pts: np.ndarray, off: np.ndarray, starts: np.ndarray, goals: np.ndarray, env: Envelope,
    lengths: np.ndarray, step_m: float,
) -> None:
    """Assert that the sampled paths are admissible and consistent (see the module docstring)."""
    n = len(starts)
    assert off.shape == (n + 1,) and off[0] == 0 and off[-1] == len(pts)
    assert (np.diff(off) >= 2).all()
    first, last = off[:-1], off[1:] - 1
    np.testing.assert_array_equal(pts[first, :3], starts[:, :3])
    np.testing.assert_array_equal(pts[last, :3], goals[:, :3])
    assert np.abs(_wrap(pts[first, 3] - starts[:, 3])).max() < 1e-12
    assert np.abs(_wrap(pts[last, 3] - goals[:, 3])).max() < 1e-12
    assert ((pts[:, 3] >= 0.0) & (pts[:, 3] < 2 * np.pi)).all()

    inner = np.ones(len(pts) - 1, dtype=bool)
    inner[last[:-1]] = False  # intervals that cross from one pair to the next
    d = np.diff(pts, axis=0)[inner]
    h0 = pts[:-1, 3][inner]
    dh = np.hypot(d[:, 0], d[:, 1])
    d3 = np.hypot(dh, d[:, 2])
    dchi = _wrap(d[:, 3])
    # continuity of position: uniform samples at most step_m apart (chords <= arcs)
    assert d3.max() <= step_m * (1 + 1e-9)
    assert dh.min() > 0.0
    # on an arc of radius >= R the horizontal chord is shorter than the arc by at most
    # (step / R)^2 / 24 relative: the tolerance of every chord-based check below
    rtol = (step_m / env.r_min_m) ** 2 / 12 + 1e-9
    # curvature from the heading: |dchi| <= arc / R
    assert (np.abs(dchi) <= dh / env.r_min_m * (1 + rtol) + 1e-9).all()
    # heading consistent with motion: the chord points along the mean heading of its ends
    course = np.arctan2(d[:, 0], d[:, 1])
    assert (np.abs(_wrap(course - (h0 + dchi / 2))) <= 0.5 * dh / env.r_min_m + 1e-7).all()
    # flight-path angle per interval (asymmetric limits)
    slope = d[:, 2] / dh
    assert (slope <= env.tan_gamma_max * (1 + rtol) + 1e-9).all()
    assert (slope >= -env.tan_gamma_min_abs * (1 + rtol) - 1e-9).all()
    # curvature from positions: the circle through three consecutive points of one pair
    idx = np.arange(len(pts) - 2)
    same = np.searchsorted(off, idx, side="right") == np.searchsorted(off, idx + 2, side="right")
    a, b, c = pts[idx[same], :2], pts[idx[same] + 1, :2], pts[idx[same] + 2, :2]
    ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                  np.linalg.norm(a - c, axis=1))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    kappa = 2.0 * np.abs(cross) / (ab * bc * ca)
    big = ab > 1e-3 * step_m  # ignore degenerate (sub-millimetre) triples
    assert (kappa[big] <= (1 + 1e-3) / env.r_min_m).all()
    # sampled 3D arc length (sum of chords) equals length_m
    pair = np.searchsorted(off, np.flatnonzero(inner), side="right") - 1
    sampled = np.bincount(pair, weights=d3, minlength=n)
    np.testing.assert_allclose(sampled, lengths, rtol=rtol, atol=1e-6)
    assert (sampled <= lengths * (1 + 1e-12) + 1e-9).all()  # chords never exceed the arc


def random_pairs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Mixed pairs: spread out, close together (within ~2 R) and steep (helices)."""
    rng = np.random.default_rng(seed)
    s = np.c_[rng.uniform(0, 6000, (n, 2)), rng.uniform(500, 2500, n), rng.uniform(-7, 7, n)]
    g = np.c_[rng.uniform(0, 6000, (n, 2)), rng.uniform(500, 2500, n), rng.uniform(-7, 7, n)]
    k = n // 3
    g[:k, :2] = s[:k, :2] + rng.normal(0.0, 900.0, (k, 2))
    g[k : 2 * k, 2] = s[k : 2 * k, 2] + rng.uniform(-400, 400, k)
    return s, g


# ------------------------------------------------------------------------------------ cases


def test_low_altitude_straight_climb_and_descent() -> None:
    # 60 m up over 2 km is 1.7 deg: within the 2 deg climb limit, flown straight
    p = dubins_airplane_path([0, 0, 1000, 0], [0, 2000, 1060, 0], ENV)
    assert p.case == "low"
    assert p.length_2d_m == pytest.approx(2000.0)
    assert p.length_m == pytest.approx(math.hypot(2000.0, 60.0))
    assert p.gamma_rad == pytest.approx(math.atan(60.0 / 2000.0))
    assert [s.kind for s in p.segments] == ["line"]
    # 500 m down over 2 km is 14 deg: within the 15 deg descent limit, flown straight too
    d = dubins_airplane_path([0, 0, 1500, 0], [0, 2000, 1000, 0], ENV)
    assert d.case == "low" and [s.kind for s in d.segments] == ["line"]
    assert d.length_m == pytest.approx(math.hypot(2000.0, 500.0))
    assert d.gamma_rad == pytest.approx(-math.atan(0.25))


def test_climb_uses_the_shallow_limit() -> None:
    # 100 m up over 2 km would be 2.9 deg: steeper than the 2 deg climb limit -> not low
    p = dubins_airplane_path([0, 0, 900, 0], [0, 2000, 1000, 0], ENV)
    assert p.case in ("medium", "high")
    assert p.gamma_rad == pytest.approx(ENV.gamma_max_rad, abs=1e-9)
    assert p.length_m == pytest.approx(100.0 / math.sin(math.pi / 90), rel=1e-9)
    # the same drop is low altitude (15 deg allowed)
    assert dubins_airplane_path([0, 0, 1000, 0], [0, 2000, 900, 0], ENV).case == "low"


@pytest.mark.parametrize("gamma_deg", [3.5, 10.0, 14.9])
def test_steeper_than_2_deg_straight_descents_are_admissible_climbs_are_not(
        gamma_deg: float) -> None:
    """Would fail if the limits were swapped back: a straight 3.5 deg (up to 15 deg) descent is
    the shortest path as it stands; the same climb needs more than the straight line."""
    run = 3000.0
    dz = run * math.tan(math.radians(gamma_deg))
    down = dubins_airplane_path([0, 0, 2000 + dz, 0], [0, run, 2000, 0], ENV)
    assert down.case == "low" and [s.kind for s in down.segments] == ["line"]
    assert down.gamma_rad == pytest.approx(-math.radians(gamma_deg), rel=1e-12)
    assert down.length_m == pytest.approx(math.hypot(run, dz), rel=1e-12)
    up = dubins_airplane_path([0, 0, 2000, 0], [0, run, 2000 + dz, 0], ENV)
    assert up.case in ("medium", "high")
    assert up.gamma_rad == pytest.approx(math.pi / 90, abs=1e-9)
    assert up.length_m == pytest.approx(dz / math.sin(math.pi / 90), rel=1e-9)
    assert up.length_m > 1.5 * down.length_m
    pts = down.sample(10.0)
    slope = np.diff(pts[:, 2]) / np.hypot(*np.diff(pts[:, :2], axis=0).T)
    assert slope.min() >= -math.tan(math.pi / 12) and slope.max() < -math.tan(math.pi / 90)


def test_adaptive_lpp1_net_descent_is_shorter_than_14_3_km() -> None:
    """AdaptiveLPP1's final leg (Tab. 5.18, SPEC.md map frame): 500 m down from (12000, 2500,
    2100, pi) to (8700, 5700, 1600, pi/4). At a 2 deg descent limit no path could be shorter
    than 500 / sin(2 deg) = 14.3 km, yet Tab. 5.19 rows 27-28 fly it in 9.5-9.6 km: at 15 deg
    the shortest Dubins airplane path is a low-altitude one, well below both."""
    s = np.array([12000.0, 2500.0, 2100.0, math.pi])
    g = np.array([8700.0, 5700.0, 1600.0, math.pi / 4])
    p = dubins_airplane_path(s, g, ENV)
    assert 500.0 / math.sin(math.pi / 90) == pytest.approx(14326.0, abs=1.0)
    assert p.length_m < 9518.0                      # Tab. 5.19 row 28, the shortest flown
    assert p.case == "low" and -math.pi / 12 < p.gamma_rad < -math.pi / 90
    straight = max(float(np.linalg.norm(g[:3] - s[:3])), 500.0 / math.sin(math.pi / 12))
    assert p.length_m >= straight


def test_high_altitude_climb_helix_first() -> None:
    dz = 3000.0
    p = dubins_airplane_path([0, 0, 0, 0], [3000, 3000, dz, 1.0], ENV)
    assert p.case == "high"
    assert p.word.startswith("H")
    h = p.segments[0]
    assert h.kind == "helix" and h.turns >= 1 and R <= h.radius_m < 2 * R
    assert p.gamma_rad == pytest.approx(ENV.gamma_max_rad, abs=1e-12)
    assert p.length_m == pytest.approx(dz / math.sin(ENV.gamma_max_rad), rel=1e-12)


def test_helices_serve_climbs_a_15_deg_descent_needs_one_only_when_very_steep() -> None:
    # 400 m up from a 3 km leg needs 11.5 km of horizontal path at 2 deg: helical turns first
    up = dubins_airplane_path([0, 0, 1000, 0], [0, 3000, 1400, 0], ENV)
    assert up.case == "high" and up.segments[0].kind == "helix" and up.segments[0].turns >= 2
    assert up.length_2d_m == pytest.approx(400.0 / math.tan(math.pi / 90), rel=1e-12)
    # the same 400 m down is a straight glide at 7.6 deg
    down = dubins_airplane_path([0, 0, 1400, 0], [0, 3000, 1000, 0], ENV)
    assert down.case == "low" and [s.kind for s in down.segments] == ["line"]
    # 2000 m down over 3 km is beyond 15 deg: the helix comes last
    steep = dubins_airplane_path([0, 0, 3000, 0], [3000, 0, 1000, 2.0], ENV)
    assert steep.case == "high" and steep.segments[-1].kind == "helix" and steep.word[-2] == "H"
    assert steep.length_m == pytest.approx(2000.0 / math.sin(math.pi / 12), rel=1e-12)


def test_pure_vertical_climb_is_helical_turns_only() -> None:
    v = dubins_airplane_path([0, 0, 0, 1.0], [0, 0, 1000, 1.0], ENV)
    assert v.case == "high" and [s.kind for s in v.segments] == ["helix"]
    assert v.length_m == pytest.approx(1000.0 / math.sin(math.pi / 90), rel=1e-12)
    l_req = 1000.0 / math.tan(math.pi / 90)             # 28.6 km: 9 turns of 506 m
    k = math.floor(l_req / (2 * math.pi * R))
    assert v.segments[0].turns == k == 9
    assert v.segments[0].radius_m == pytest.approx(l_req / (2 * math.pi * k))


def test_medium_altitude_climb_and_descent_reach_the_lower_bound() -> None:
    # 2 km apart; a 120 m climb needs 3436 m horizontal (< 2000 + 2 pi R): medium
    up = dubins_airplane_path([0, 0, 1000, 0], [0, 2000, 1120, 0], ENV)
    assert up.case == "medium" and len(up.word) == 4
    assert up.length_m == pytest.approx(120.0 / math.sin(ENV.gamma_max_rad), rel=1e-9)
    # a descent of 1400 m over 4 km needs 5225 m at 15 deg: intermediate arc before the final
    # turn (the reversed construction)
    down = dubins_airplane_path([0, 0, 2400, 0], [0, 4000, 1000, 0], ENV)
    assert down.case == "medium" and len(down.word) == 4
    assert down.length_m == pytest.approx(1400.0 / math.sin(math.pi / 12), rel=1e-9)


def test_segments_chain_and_word_letters() -> None:
    s, g = random_pairs(60, 3)
    for i in range(60):
        p = dubins_airplane_path(s[i], g[i], ENV)
        assert p.case in ("low", "medium", "high")
        assert sum(x.length_2d_m for x in p.segments) == pytest.approx(p.length_2d_m)
        assert sum(x.length_m for x in p.segments) == pytest.approx(p.length_m)
        assert set(p.word) <= set("LRSH")
        pose = np.array(p.segments[0].start_pose)
        np.testing.assert_allclose(pose[:3], s[i, :3], atol=1e-9)
        for a, b in zip(p.segments, p.segments[1:]):
            e, st_ = np.array(a.end_pose), np.array(b.start_pose)
            np.testing.assert_allclose(e[:3], st_[:3], atol=1e-6)
            assert abs(_wrap(np.array([e[3] - st_[3]]))[0]) < 1e-9
            if b.turn != "S":
                cx, cy = b.center_m  # type: ignore[misc]
                assert math.hypot(st_[0] - cx, st_[1] - cy) == pytest.approx(b.radius_m)
        end = np.array(p.segments[-1].end_pose)
        np.testing.assert_allclose(end[:3], g[i, :3], atol=1e-6)


EQ_2_7 = {"LSL", "RSR", "RSL", "LSR", "RLR", "LRL", "HLLSL", "HLLSR", "HRRSL", "HRRSR",
          "HRRLR", "HLLRL", "LSLHL", "LSRHR", "RSLHL", "RSRHR", "RLRHR", "LRLHL", "LRSL",
          "LRSR", "LRLR", "RLSR", "RLRL", "RLSL", "LSRL", "RSRL", "LSLR", "RSLR"}


def test_words_are_those_of_eq_2_7() -> None:
    """Every word is one of the thesis's set (2.7) (its duplicate RLRL read as RLSL); no two
    consecutive arcs turn the same way on the same circle."""
    s, g = random_pairs(400, 21)
    words = {}
    for i in range(400):
        p = dubins_airplane_path(s[i], g[i], ENV)
        words[p.word] = p.case
        for a, b in zip(p.segments, p.segments[1:]):
            assert not (a.kind == b.kind == "arc" and a.turn == b.turn
                        and a.radius_m == b.radius_m)
    assert set(words) <= EQ_2_7
    assert len(set(words)) >= 15
    assert {c for w, c in words.items() if len(w) == 4 and "H" not in w} == {"medium"}


def test_half_turn_is_a_single_right_arc() -> None:
    p = dubins_airplane_path([0, 0, 100, 0], [2 * R, 0, 100, math.pi], ENV)
    assert [(s.kind, s.turn) for s in p.segments] == [("arc", "R")]
    assert p.length_m == pytest.approx(math.pi * R)


def test_heading_convention_clockwise_from_north() -> None:
    # east-bound (chi = pi/2) turning right ends south-bound R east and R south of the start
    p = dubins_airplane_path([0, 0, 100, math.pi / 2], [R, -R, 100, math.pi], ENV)
    assert [(s.kind, s.turn) for s in p.segments] == [("arc", "R")]
    assert p.segments[0].center_m == pytest.approx((0.0, -R))
    # north-bound turning left ends west-bound (chi = 3 pi / 2)
    q = dubins_airplane_path([0, 0, 100, 0.0], [-R, R, 100, 1.5 * math.pi], ENV)
    assert [(s.kind, s.turn) for s in q.segments] == [("arc", "L")]
    assert q.length_m == pytest.approx(math.pi * R / 2)
    mid = q.sample(q.length_m / 2)[1]  # halfway: north-west bound, on the circle about (-R, 0)
    assert mid[3] == pytest.approx(1.75 * math.pi)
    assert mid[:2] == pytest.approx([-R + R * math.cos(math.pi / 4), R * math.sin(math.pi / 4)])


# ------------------------------------------------------------------------------ properties


@pytest.mark.filterwarnings("error")  # no invalid-value warnings from the vectorised core
def test_batch_geometry_is_admissible() -> None:
    s, g = random_pairs(1500, 42)
    lengths = dubins_airplane_lengths(s, g, ENV)
    pts, off = dubins_airplane_sample(s, g, ENV, 10.0)
    check_geometry(pts, off, s, g, ENV, lengths, 10.0)


def test_batch_equals_scalar() -> None:
    s, g = random_pairs(300, 5)
    batch = dubins_airplane_lengths(s, g, ENV)
    paths = [dubins_airplane_path(s[i], g[i], ENV) for i in range(300)]
    np.testing.assert_allclose(batch, [p.length_m for p in paths], rtol=1e-12)
    pts, off = dubins_airplane_sample(s, g, ENV, 50.0)
    for i in (0, 1, 150, 299):
        np.testing.assert_allclose(pts[off[i] : off[i + 1]], paths[i].sample(50.0), atol=1e-9)
    cases = {p.case for p in paths}
    assert cases == {"low", "medium", "high"}


def test_lengths_not_below_the_bounds() -> None:
    """length_2d >= the car path; length >= |dz| / sin(gamma_lim) and >= the straight line."""
    s, g = random_pairs(2000, 8)
    lengths = dubins_airplane_lengths(s, g, ENV)
    dz = g[:, 2] - s[:, 2]
    lim = np.where(dz > 0, ENV.gamma_max_rad, -ENV.gamma_min_rad)
    assert (lengths >= np.abs(dz) / np.sin(lim) * (1 - 1e-12)).all()
    assert (lengths >= np.linalg.norm(g[:, :3] - s[:, :3], axis=1) * (1 - 1e-12)).all()


_coord = st.floats(-4000, 4000, allow_nan=False)
_pose = st.tuples(_coord, _coord, st.floats(0, 3000, allow_nan=False),
                  st.floats(-10, 10, allow_nan=False))


@settings(derandomize=True, max_examples=150, deadline=None)
@given(_pose, _pose, st.sampled_from([ENV, Envelope(300.0, -0.3, 0.05)]))
def test_hypothesis_single_paths_are_admissible(
    a: tuple[float, ...], b: tuple[float, ...], env: Envelope
) -> None:
    s, g = np.array([a]), np.array([b])
    if np.abs(g[0, :3] - s[0, :3]).max() <= 1e-6:
        return
    p = dubins_airplane_path(s[0], g[0], env)
    assert isinstance(p, DubinsAirplanePath)
    pts = p.sample(20.0)
    # every sampled segment within the envelope: climb <= gamma_max, descent <= |gamma_min|,
    # curvature <= 1 / R_min (small tolerances for the chords, see check_geometry)
    check_geometry(pts, np.array([0, len(pts)]), s, g, env, np.array([p.length_m]), 20.0)
    assert p.length_m >= straight_line_bound_m(s[0], g[0], env) * (1 - 1e-12) - 1e-8


def straight_line_bound_m(s: np.ndarray, g: np.ndarray, env: Envelope) -> float:
    """No admissible path is shorter than the 3D distance, nor than |dz| / sin(the limit in the
    direction of dz)."""
    dz = float(g[2] - s[2])
    lim = env.climb_max_rad if dz > 0 else env.descent_max_rad
    return max(float(np.linalg.norm(g[:3] - s[:3])), abs(dz) / math.sin(lim))


@settings(derandomize=True, max_examples=120, deadline=None)
@given(
    st.floats(0.0, 3.5, allow_nan=False),  # horizontal distance / R: close poses
    st.floats(-math.pi, math.pi, allow_nan=False),  # bearing of the goal
    st.floats(-math.pi, math.pi, allow_nan=False),  # start heading
    st.floats(-math.pi, math.pi, allow_nan=False),  # goal heading
    st.floats(-900.0, 900.0, allow_nan=False),  # altitude change, m
)
def test_hypothesis_close_and_steep_pairs(
    d: float, bearing: float, chi0: float, chi1: float, dz: float
) -> None:
    s = np.array([[100.0, -50.0, 1500.0, chi0]])
    g = np.array([[100.0 + d * R * math.sin(bearing), -50.0 + d * R * math.cos(bearing),
                   1500.0 + dz, chi1]])
    if np.abs(g[0, :3] - s[0, :3]).max() <= 1e-6:
        return
    p = dubins_airplane_path(s[0], g[0], ENV)
    pts = p.sample(25.0)
    check_geometry(pts, np.array([0, len(pts)]), s, g, ENV, np.array([p.length_m]), 25.0)
    lim = ENV.gamma_max_rad if dz > 0 else -ENV.gamma_min_rad
    assert p.length_m >= abs(dz) / math.sin(lim) * (1 - 1e-12)
    assert p.length_m == dubins_airplane_lengths(s, g, ENV)[0]


# ------------------------------------------------------------------------------ chaining


def test_path_through_has_no_duplicate_joints() -> None:
    poses = np.array([[0, 0, 1000, 0], [0, 3000, 1200, 1.5], [3000, 3000, 1100, 3.0],
                      [3000, 0, 1800, -1.0]])
    out = dubins_path_through(poses, ENV, 100.0)
    pts, off = dubins_airplane_sample(poses[:-1], poses[1:], ENV, 100.0)
    assert len(out) == len(pts) - (len(poses) - 2)
    seg = np.linalg.norm(np.diff(out[:, :3], axis=0), axis=1)
    assert seg.min() > 1.0 and seg.max() <= 100.0 + 1e-9
    for k in range(len(poses)):  # every control pose is on the path exactly once
        hits = np.flatnonzero((out[:, :3] == poses[k, :3]).all(axis=1))
        assert len(hits) == 1
    np.testing.assert_array_equal(dubins_path_through(poses[:2], ENV, 100.0),
                                  dubins_airplane_path(poses[0], poses[1], ENV).sample(100.0))


# ------------------------------------------------------------------------------ bad input


def test_bad_poses() -> None:
    good = [0.0, 0.0, 100.0, 0.0]
    for bad in ([math.nan, 0, 100, 0], [0, 0, math.inf, 0], [0, 0, 100, math.nan]):
        with pytest.raises(FlightError, match="start") as ei:
            dubins_airplane_path(bad, [1000, 0, 100, 0], ENV)
        assert "nan" in str(ei.value) or "inf" in str(ei.value)
        with pytest.raises(FlightError, match="goals"):
            dubins_airplane_lengths([good], [bad], ENV)
    with pytest.raises(FlightError, match=r"shape \(4,\)"):
        dubins_airplane_path([0, 0, 0], [1, 1, 1, 1], ENV)
    with pytest.raises(FlightError, match=r"\(N, 4\)"):
        dubins_airplane_lengths(np.zeros((3, 3)), np.zeros((3, 3)), ENV)
    with pytest.raises(FlightError, match=r"\(N, 4\)"):
        dubins_airplane_lengths(np.zeros(4), np.ones(4), ENV)
    with pytest.raises(FlightError, match="same shape"):
        dubins_airplane_sample(np.zeros((2, 4)), np.ones((3, 4)), ENV, 10.0)
    with pytest.raises(FlightError, match="start"):
        dubins_airplane_path("north", good, ENV)


def test_coincident_positions() -> None:
    # same position and heading, and same position with another heading: both errors
    with pytest.raises(FlightError, match="coincide"):
        dubins_airplane_path([5, 6, 7, 0.5], [5, 6, 7, 0.5], ENV)
    with pytest.raises(FlightError, match="coincide") as ei:
        dubins_airplane_lengths(
            [[0, 0, 0, 0], [5, 6, 7, 0.5]], [[900, 0, 0, 0], [5, 6, 7, 2.0]], ENV
        )
    assert "pair 1" in str(ei.value) and "5.0" in str(ei.value)
    with pytest.raises(FlightError, match="coincide"):
        dubins_path_through([[0, 0, 0, 0], [0, 0, 0, 1.0]], ENV, 10.0)
    # same horizontal position at another altitude is a valid (helical) path: 200 m up needs
    # 5.7 km of turns at 2 deg (high), 200 m down 746 m at 15 deg (less than a turn: medium)
    assert dubins_airplane_path([5, 6, 7, 0.5], [5, 6, 207, 0.5], ENV).case == "high"
    assert dubins_airplane_path([5, 6, 207, 0.5], [5, 6, 7, 0.5], ENV).case == "medium"


def test_bad_envelope_step_and_count() -> None:
    with pytest.raises(FlightError, match="env"):
        bad_env = (469.0, -0.1, 0.1)
        dubins_airplane_path([0, 0, 0, 0], [1000, 0, 0, 0], bad_env)  # type: ignore[arg-type]
    p = dubins_airplane_path([0, 0, 0, 0], [1000, 0, 0, 0], ENV)
    for step in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(FlightError, match="step_m"):
            p.sample(step)
    with pytest.raises(FlightError, match="step_m"):
        dubins_airplane_sample([[0, 0, 0, 0]], [[1000, 0, 0, 0]], ENV, 0.0)
    with pytest.raises(FlightError, match="at least 2"):
        dubins_path_through([[0, 0, 0, 0]], ENV, 10.0)


def test_empty_batch() -> None:
    assert dubins_airplane_lengths(np.zeros((0, 4)), np.zeros((0, 4)), ENV).shape == (0,)
    pts, off = dubins_airplane_sample(np.zeros((0, 4)), np.zeros((0, 4)), ENV, 10.0)
    assert pts.shape == (0, 4) and off.tolist() == [0]


def test_compiled_sampling_matches_numpy() -> None:
    """`dubins_airplane_sample(..., compiled=True)` (the GPP's path): the same samples as the
    numpy path, exact start and goal poses, headings wrapped to [0, 2 pi)."""
    rng = np.random.default_rng(11)
    n = 2000
    env = Envelope(300.0, -math.pi / 12, math.pi / 90)
    s = np.column_stack([rng.uniform(-5e3, 5e3, (n, 2)), rng.uniform(500, 1500, n),
                         rng.uniform(-7, 7, n)])
    g = np.column_stack([rng.uniform(-5e3, 5e3, (n, 2)), rng.uniform(500, 1500, n),
                         rng.uniform(-7, 7, n)])
    g[:400, :2] = s[:400, :2] + rng.uniform(-900, 900, (400, 2))   # close pairs: CCC, fallback
    pa, oa = dubins_airplane_sample(s, g, env, 50.0)
    pb, ob = dubins_airplane_sample(s, g, env, 50.0, compiled=True)
    assert np.array_equal(oa, ob)
    assert np.max(np.abs(pa[:, :3] - pb[:, :3])) <= 1e-6
    dh = np.abs(pa[:, 3] - pb[:, 3])
    assert np.max(np.minimum(dh, 2 * math.pi - dh)) <= 1e-9
    assert ((pb[:, 3] >= 0.0) & (pb[:, 3] < 2 * math.pi)).all()
    assert np.array_equal(pb[ob[:-1], :3], s[:, :3]) and np.array_equal(pb[ob[1:] - 1, :3], g[:, :3])
