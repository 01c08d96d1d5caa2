"""Planar Dubins car paths: known values, batch consistency and agreement with OMPL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight.dubins2d import WORDS, dubins_car_lengths, dubins_car_word
from shared.flight.errors import FlightError

R = 469.57


def test_straight_ahead() -> None:
    # heading north (chi = 0), goal 2 km north
    assert dubins_car_lengths([[0, 0, 0]], [[0, 2000, 0]], R)[0] == pytest.approx(2000.0)


def test_half_turn_right_and_left() -> None:
    # north-bound at the origin, south-bound 2R east: a right (clockwise) half circle
    half = math.pi * R
    assert dubins_car_lengths([[0, 0, 0]], [[2 * R, 0, math.pi]], R)[0] == pytest.approx(half)
    # (the word is a tie between words with zero-length segments; the 3D tests check turns)
    assert dubins_car_lengths([[0, 0, 0]], [[-2 * R, 0, math.pi]], R)[0] == pytest.approx(half)
    # quarter turn right: east-bound at (R, R)
    assert dubins_car_lengths([[0, 0, 0]], [[R, R, math.pi / 2]], R)[0] == pytest.approx(
        math.pi * R / 2
    )


def test_identical_pose_is_zero_and_4_column_poses() -> None:
    same = dubins_car_lengths([[5, 5, 1.0]], [[5, 5, 1.0 + 2 * math.pi]], R)[0]
    assert same == pytest.approx(0.0)
    a = dubins_car_lengths([[0, 0, 9.0, 0.3]], [[800, -300, 50.0, 2.0]], R)
    b = dubins_car_lengths([[0, 0, 0.3]], [[800, -300, 2.0]], R)
    assert a[0] == b[0]


def test_bad_input() -> None:
    with pytest.raises(FlightError, match="r_min_m"):
        dubins_car_lengths([[0, 0, 0]], [[1, 1, 1]], 0.0)
    with pytest.raises(FlightError, match="starts"):
        dubins_car_lengths([[0, math.nan, 0]], [[1, 1, 1]], R)
    with pytest.raises(FlightError, match="same shape"):
        dubins_car_lengths([[0, 0, 0]], [[1, 1, 1], [2, 2, 2]], R)


def _random_pairs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    s = np.c_[rng.uniform(-3000, 3000, (n, 2)), rng.uniform(-7, 7, n)]
    g = np.c_[rng.uniform(-3000, 3000, (n, 2)), rng.uniform(-7, 7, n)]
    close = n // 3  # a third within about 1.5 R: where CCC words and wraps matter
    g[:close, :2] = s[:close, :2] + rng.normal(0.0, 700.0, (close, 2))
    return s, g


def test_batch_equals_single() -> None:
    s, g = _random_pairs(200, 11)
    batch = dubins_car_lengths(s, g, R)
    single = np.array([dubins_car_lengths(s[i : i + 1], g[i : i + 1], R)[0] for i in range(200)])
    np.testing.assert_allclose(batch, single, rtol=1e-13, atol=1e-9)


def test_agrees_with_ompl_dubins_state_space() -> None:
    ob = pytest.importorskip("ompl.base")
    s, g = _random_pairs(3000, 7)
    ours = dubins_car_lengths(s, g, R)
    sp = ob.DubinsStateSpace(R)  # isSymmetric false: distance is the shortest path a -> b
    a, b = sp.allocState(), sp.allocState()
    ref = np.empty(len(s))
    for i in range(len(s)):
        # OMPL yaw is counter-clockwise from +x: yaw = pi/2 - chi
        a.setX(s[i, 0]); a.setY(s[i, 1]); a.setYaw(math.pi / 2 - s[i, 2])  # noqa: E702
        b.setX(g[i, 0]); b.setY(g[i, 1]); b.setYaw(math.pi / 2 - g[i, 2])  # noqa: E702
        ref[i] = sp.distance(a, b)
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-6)
    # every word occurs in the sample
    words = {dubins_car_word(s[i], g[i], R) for i in range(0, 3000, 7)}
    assert words == set(WORDS)


def test_stacked_words_equal_the_single_word_forms_bit_for_bit() -> None:
    """dubins_words evaluates the four CSC and the two CCC words stacked (fewer numpy calls);
    every row must equal dubins_word's own closed form exactly, NaN where infeasible."""
    from shared.flight.dubins2d import dubins_word, dubins_words
    rng = np.random.default_rng(7)
    for shape in ((1,), (7,), (500,), (4, 9)):
        d = rng.uniform(0.0, 10.0, shape)
        d.flat[::5] = rng.uniform(0.0, 1e-3, d.flat[::5].size)     # near-coincident poses
        a, b = rng.uniform(-10.0, 10.0, shape), rng.uniform(-10.0, 10.0, shape)
        t, p, q = dubins_words(d, a, b)
        assert t.shape == (6,) + shape
        for k in range(6):
            for got, want in zip((t[k], p[k], q[k]), dubins_word(k, d, a, b)):
                np.testing.assert_array_equal(got, want)
