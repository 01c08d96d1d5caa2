"""profile.fit_altitudes: the altitude profile over a fixed horizontal route, with loiter climbs
(and loiter descents) where the 2 deg climb limit (15 deg descent limit) cannot keep up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp.climb import loiter_exit
from onboard.lpp.postprocess import segments_free, verify_through
from onboard.lpp.profile import (FitSettings, climb_deficit_m, fit_altitudes, loiter_chain,
                                 route_estimate_m, shortened_route)
from onboard.lpp.routes import bisector_headings
from shared.flight import TWIN_STRATOS_ENVELOPE as ENV
from shared.flight.dubins import dubins_airplane_lengths, dubins_airplane_path, dubins_path_through

STEP_M = 15.0


def _flat(level_m: float):  # type: ignore[no-untyped-def]
    return lambda x, y: np.full(np.shape(x), level_m)


def _ridge(level_m: float, top_m: float, x0_m: float, half_width_m: float):  # type: ignore[no-untyped-def]
    """A ridge along y at x = x0 (a cosine bump), ``level`` elsewhere."""
    def floor(x, y):  # type: ignore[no-untyped-def]
        d = np.abs(np.asarray(x, dtype=float) - x0_m) / half_width_m
        return level_m + (top_m - level_m) * np.where(d < 1.0, 0.5 * (1.0 + np.cos(np.pi * d)), 0.0)
    return floor


def _free_over(floor):  # type: ignore[no-untyped-def]
    return lambda p: p[:, 2] > floor(p[:, 0], p[:, 1])


def _legs(poses: np.ndarray):  # type: ignore[no-untyped-def]
    return [dubins_airplane_path(a, b, ENV) for a, b in zip(poses[:-1], poses[1:])]


def _chain_len(poses: np.ndarray) -> float:
    return float(np.sum(dubins_airplane_lengths(poses[:-1], poses[1:], ENV)))


def _check_within_envelope(w: np.ndarray) -> None:
    for p in _legs(w):
        assert ENV.gamma_min_rad - 1e-9 <= p.gamma_rad <= ENV.gamma_max_rad + 1e-9


def test_a_too_high_vertex_is_lowered_and_the_climb_loops_vanish() -> None:
    # start and goal at 1000 m, one tree vertex 500 m higher half-way: at 2 deg its 500 m cannot
    # be climbed in 5 km, so the first leg is a long high-altitude path (helices)
    poses = np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                      [5000.0, 0.0, 1500.0, math.pi / 2],
                      [10000.0, 0.0, 1000.0, math.pi / 2]])
    assert _legs(poses)[0].case == "high"
    fits = fit_altitudes(poses, ENV, _flat(500.0))
    assert len(fits) == 1
    w = fits[0]
    assert {p.case for p in _legs(w)} == {"low"}
    assert _chain_len(w) == pytest.approx(10000.0, abs=1.0)      # the straight route itself
    np.testing.assert_array_equal(w[0], poses[0])
    np.testing.assert_array_equal(w[-1], poses[-1])
    k = int(np.argmin(np.hypot(w[:, 0] - 5000.0, w[:, 1])))
    np.testing.assert_allclose(w[k, [0, 1, 3]], poses[1, [0, 1, 3]])


def test_a_ridge_the_climb_limit_reaches_is_crossed_by_a_ramp() -> None:
    # 300 m up over 12 km of route at 2 deg (420 m possible): no loiter, lowest crossing
    floor = _ridge(900.0, 1290.0, 12000.0, 1500.0)
    poses = np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                      [6000.0, 0.0, 1900.0, math.pi / 2],   # a tree vertex far above the ridge
                      [20000.0, 0.0, 1050.0, math.pi / 2]])
    assert climb_deficit_m(poses, ENV, floor) <= 0.0
    w = fit_altitudes(poses, ENV, floor)[0]
    assert {p.case for p in _legs(w)} == {"low"}
    pts = dubins_path_through(w, ENV, STEP_M)
    assert np.all(pts[:, 2] > floor(pts[:, 0], pts[:, 1]))
    assert float(np.max(pts[:, 2])) < 1290.0 + 10.0 + 15.0      # floor + clearance + tolerance
    vp, why = verify_through(w, ENV, _free_over(floor), STEP_M)
    assert vp is not None, why
    assert vp.length_m < _chain_len(poses)
    _check_within_envelope(w)


def test_a_ridge_too_high_for_the_climb_limit_gets_one_loiter_before_it() -> None:
    # 510 m up before x = 6 km: a 2 deg ramp reaches 210 m there, so the route needs a loiter
    floor = _ridge(900.0, 1500.0, 6000.0, 1500.0)
    poses = np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                      [16000.0, 0.0, 1250.0, math.pi / 2]])
    deficit = climb_deficit_m(poses, ENV, floor)
    assert deficit > 250.0
    free = _free_over(floor)
    calls: list[tuple[np.ndarray, np.ndarray]] = []

    def legs_free(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        calls.append((a, b))
        return segments_free(a, b, ENV, free, STEP_M)

    fits = fit_altitudes(poses, ENV, floor, FitSettings(), legs_free)
    assert len(fits) >= 2 and calls
    loiters = 0
    for w in fits:
        legs = _legs(w)
        cases = [p.case for p in legs]
        if cases.count("high") == 1 and set(cases) == {"low", "high"}:
            loiter = legs[cases.index("high")]
            loiters += loiter.segments[0].kind == "helix"
            assert loiter.gamma_rad == pytest.approx(ENV.gamma_max_rad)
        # the loiter, or the lengthened legs of the climb, all before the ridge's crest
        assert all(w[i + 1, 0] <= 6000.0 for i, c in enumerate(cases) if c != "low")
        vp, why = verify_through(w, ENV, free, STEP_M)
        assert vp is not None, why
        # the shortest climb: the whole path is hardly longer than the climb at the limit needs
        bound = (1500.0 + 10.0 - 1000.0) / math.sin(ENV.gamma_max_rad) + (16000.0 - 6000.0)
        assert vp.length_m < 1.15 * bound
        _check_within_envelope(w)
        np.testing.assert_array_equal(w[0], poses[0])
        np.testing.assert_array_equal(w[-1], poses[-1])
    assert loiters >= 1


def test_a_goal_far_below_a_ridge_gets_a_loiter_descent_after_it() -> None:
    # a narrow 2000 m ridge 1 km before a goal at 1100 m: 900 m down at 15 deg needs 3.4 km;
    # the mirrored loiter (less than one 790 m turn at 15 deg: a medium-altitude lengthening)
    floor = _ridge(500.0, 2000.0, 9000.0, 300.0)
    poses = np.array([[0.0, 0.0, 2100.0, math.pi / 2],
                      [10000.0, 0.0, 1100.0, math.pi / 2]])
    fits = fit_altitudes(poses, ENV, floor, FitSettings(), None)
    assert fits
    w = fits[0]
    legs = _legs(w)
    i = [p.case != "low" for p in legs].index(True)
    assert legs[i].gamma_rad < 0 and legs[i].length_2d_m > 3000.0    # a lengthened descent
    assert w[i, 0] > 9000.0                                    # after the ridge
    vp, why = verify_through(w, ENV, _free_over(floor), STEP_M)
    assert vp is not None, why
    _check_within_envelope(w)
    np.testing.assert_array_equal(w[-1], poses[-1])


def test_loiter_chain_climbs_at_a_given_site_and_respects_legs_free() -> None:
    floor = _ridge(900.0, 1700.0, 12000.0, 1000.0)
    start = np.array([0.0, 0.0, 1000.0, math.pi / 2])
    goal = np.array([16000.0, 0.0, 1300.0, math.pi / 2])
    entry = np.array([3000.0, 2000.0, 0.0, math.pi / 2])       # the altitude comes from the ramp
    w = loiter_chain(start, entry, 1, goal, ENV, floor)
    assert w is not None
    np.testing.assert_allclose(w[1, :2], entry[:2])
    assert w[1, 2] == pytest.approx(1000.0 + ENV.tan_gamma_max * 0.98 * _legs(w[:2])[0].length_2d_m,
                                    abs=1.0)
    np.testing.assert_allclose(w[2], loiter_exit(w[1], w[2, 2] - w[1, 2], 1, ENV.r_min_m))
    assert _legs(w)[1].case == "high"
    vp, why = verify_through(w, ENV, _free_over(floor), STEP_M)
    assert vp is not None, why
    assert loiter_chain(start, entry, 1, goal, ENV, floor,
                        legs_free=lambda a, b: np.zeros(len(a), dtype=bool)) is None
    # a ramp to the entry that would hit the ridge itself is refused
    assert loiter_chain(start, np.array([12000.0, 0.0, 0.0, math.pi / 2]), 1, goal, ENV, floor) is None


def _mountain(level_m: float, top_m: float, x0_m: float, y0_m: float, radius_m: float):  # type: ignore[no-untyped-def]
    def floor(x, y):  # type: ignore[no-untyped-def]
        d = np.hypot(np.asarray(x, dtype=float) - x0_m, np.asarray(y, dtype=float) - y0_m)
        return np.where(d < radius_m, top_m, level_m)
    return floor


def test_shortened_route_drops_the_vertices_whose_turns_loop() -> None:
    # a grid route with a dogleg of vertices 300-420 m apart (closer than 2 R_min = 939 m):
    # the car path through them loops; on flat terrain the straight line is the shortest
    route = bisector_headings(np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                                        [5000.0, 0.0, 1000.0, 0.0],
                                        [5300.0, 300.0, 1000.0, 0.0],
                                        [5600.0, 0.0, 1000.0, 0.0],
                                        [15000.0, 0.0, 1000.0, math.pi / 2]]))
    floor = _flat(500.0)
    short = shortened_route(route, ENV, floor)
    assert route_estimate_m(route, ENV, floor) > 15500.0
    np.testing.assert_array_equal(short[[0, -1]], route[[0, -1]])
    assert not np.any(short[:, 1] > 0.0)          # the dogleg's apex is gone, no loop is left
    assert route_estimate_m(short, ENV, floor) == pytest.approx(15000.0, abs=1.0)


def test_shortened_route_keeps_the_vertex_round_a_mountain_the_climb_cannot_clear() -> None:
    # the straight route crosses a 3000 m mountain a 2 deg climb from 1000 m never reaches: the
    # estimate counts the loiter that climb would need, so the vertex that goes round it stays,
    # while its looping neighbour goes
    route = bisector_headings(np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                                        [5000.0, 3000.0, 1000.0, 0.0],
                                        [5300.0, 3300.0, 1000.0, 0.0],
                                        [10000.0, 0.0, 1000.0, math.pi / 2]]))
    floor = _mountain(500.0, 3000.0, 5000.0, 0.0, 1500.0)
    short = shortened_route(route, ENV, floor)
    assert len(short) == 3 and short[1, 1] >= 3000.0
    assert route_estimate_m(short, ENV, floor) < route_estimate_m(route, ENV, floor) - 100.0
    assert route_estimate_m(short, ENV, floor) < 13000.0


def test_degenerate_input_fits_nothing() -> None:
    assert fit_altitudes(np.zeros((1, 4)), ENV, _flat(0.0)) == []
    # a floor undefined on the route (outside the map)
    poses = np.array([[0.0, 0.0, 1000.0, 0.0], [0.0, 5000.0, 1000.0, 0.0]])
    assert fit_altitudes(poses, ENV, lambda x, y: np.full(np.shape(x), np.nan)) == []
