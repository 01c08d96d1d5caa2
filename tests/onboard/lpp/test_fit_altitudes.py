"""postprocess.fit_altitudes: the altitude profile fitted over a fixed horizontal route."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp.postprocess import fit_altitudes, verify_through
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


def _legs_cases(poses: np.ndarray) -> list[str]:
    return [dubins_airplane_path(a, b, ENV).case for a, b in zip(poses[:-1], poses[1:])]


def _chain_len(poses: np.ndarray) -> float:
    return float(np.sum(dubins_airplane_lengths(poses[:-1], poses[1:], ENV)))


def test_a_too_high_vertex_is_lowered_and_the_descent_loops_vanish() -> None:
    # start and goal at 1000 m, one tree vertex 500 m higher half-way: at -2 deg its 500 m
    # cannot be lost in 5 km, so the second leg is a long medium/high-altitude path
    poses = np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                      [5000.0, 0.0, 1500.0, math.pi / 2],
                      [10000.0, 0.0, 1000.0, math.pi / 2]])
    assert _legs_cases(poses)[1] != "low"
    floor = _flat(500.0)
    fits = fit_altitudes(poses, ENV, floor, STEP_M)
    assert len(fits) == 1
    w = fits[0]
    assert set(_legs_cases(w)) == {"low"}
    assert _chain_len(w) == pytest.approx(10000.0, abs=1.0)      # the straight route itself
    assert _chain_len(w) < _chain_len(poses) - 1000.0
    # the original vertices keep position and heading; the ends keep everything
    np.testing.assert_array_equal(w[0], poses[0])
    np.testing.assert_array_equal(w[-1], poses[-1])
    k = int(np.argmin(np.hypot(w[:, 0] - 5000.0, w[:, 1])))
    np.testing.assert_allclose(w[k, [0, 1, 3]], poses[1, [0, 1, 3]])


def test_the_profile_clears_a_ridge_within_the_slope_limits() -> None:
    floor = _ridge(900.0, 1500.0, 6000.0, 1500.0)
    poses = np.array([[0.0, 0.0, 1000.0, math.pi / 2],
                      [6000.0, 0.0, 1900.0, math.pi / 2],   # a tree vertex far above the ridge
                      [16000.0, 0.0, 1250.0, math.pi / 2]])
    fits = fit_altitudes(poses, ENV, floor, STEP_M, clearance_m=10.0)
    assert fits
    w = fits[0]
    assert set(_legs_cases(w)) == {"low"}
    pts = dubins_path_through(w, ENV, STEP_M)
    assert np.all(pts[:, 2] > floor(pts[:, 0], pts[:, 1]))
    # lowest admissible: the crest is crossed within a few metres of floor + clearance
    assert float(np.max(pts[:, 2])) < 1500.0 + 10.0 + 15.0
    vp, why = verify_through(w, ENV, _free_over(floor), STEP_M)
    assert vp is not None, why
    assert vp.length_m < _chain_len(poses)
    # every leg within the envelope's asymmetric flight-path-angle range
    for a, b in zip(w[:-1], w[1:]):
        g = dubins_airplane_path(a, b, ENV).gamma_rad
        assert ENV.gamma_min_rad <= g <= ENV.gamma_max_rad


def test_a_goal_too_low_after_the_ridge_gets_one_lengthened_last_leg() -> None:
    # the ridge 3 km before a goal 500 m below its crest: no profile over this route reaches
    # the goal at -2 deg, so the last leg (from a sample on the route) must be lengthened
    floor = _ridge(500.0, 1500.0, 7000.0, 800.0)
    poses = np.array([[0.0, 0.0, 1200.0, math.pi / 2],
                      [5000.0, 0.0, 1700.0, math.pi / 2],
                      [10000.0, 0.0, 1100.0, math.pi / 2]])
    fits = fit_altitudes(poses, ENV, floor, STEP_M)
    assert 1 <= len(fits) <= 2
    for w in fits:
        cases = _legs_cases(w)
        assert cases[-1] in ("medium", "high")
        assert set(cases[:-1]) <= {"low"}
        np.testing.assert_array_equal(w[-1], poses[-1])


def test_degenerate_input_fits_nothing() -> None:
    assert fit_altitudes(np.zeros((1, 4)), ENV, _flat(0.0)) == []
    # a floor undefined on the route (outside the map)
    poses = np.array([[0.0, 0.0, 1000.0, 0.0], [0.0, 5000.0, 1000.0, 0.0]])
    assert fit_altitudes(poses, ENV, lambda x, y: np.full(np.shape(x), np.nan)) == []
