"""Measurement maps: explicit linear model (eq. 3.14, Tab. 5.6) and trilinear grid (eq. 3.15)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.maps.errors import MapError
from shared.maps.measurement import (TAB_5_6_GROWTH_PER_M, PollutionGrid, PollutionModel,
                                     pollution_from_npz_arrays)


def test_explicit_model_hand_values() -> None:
    m = PollutionModel(np.array([100.0, 200.0, 348.0]))   # Tab. 5.24 centre height, 0.005/m
    assert m.growth_per_m == TAB_5_6_GROWTH_PER_M == 0.005
    p = np.array([[100, 200, 348], [400, 600, 348], [100, 200, 1348], [130, 240, 468],
                  [np.nan, 0, 0]], float)
    got = m.pollution(p)
    # 0 at the centre; 3-4-5 triangle (500 m) -> 2.5; 1000 m straight up -> 5;
    # (30, 40, 120) -> 130 m -> 0.65.
    assert np.allclose(got[:4], [0.0, 2.5, 5.0, 0.65], rtol=0, atol=1e-12)
    assert np.isnan(got[4])
    assert np.allclose(PollutionModel([0, 0, 0], 0.01).pollution([[0, 0, 50.0]]), [0.5])


def test_grid_trilinear_hand_values_and_clamping() -> None:
    x, y, z = np.array([0.0, 100.0]), np.array([0.0, 200.0]), np.array([0.0, 10.0, 30.0])
    v = np.zeros((2, 2, 3))
    v[1, 0, 0] = 8.0     # value 8 at (100, 0, 0)
    v[:, :, 2] = 4.0     # top level all 4
    g = PollutionGrid(x, y, z, v)
    p = np.array([
        [100, 0, 0],        # a node: 8
        [50, 0, 0],         # mid x on the bottom edge: 4
        [50, 100, 0],       # centre of the bottom face: 8 / 4 = 2
        [50, 100, 20],      # halfway between level 10 (0) and level 30 (4): 2
        [100, 0, 5],        # halfway between 8 and 0: 4
        [250, -50, -100],   # clamped to the node (100, 0, 0): 8
        [0, 0, 1000],       # clamped to the top level: 4
    ], float)
    assert np.allclose(g.pollution(p), [8, 4, 2, 2, 4, 8, 4], rtol=0, atol=1e-12)
    assert np.isnan(g.pollution([[np.nan, 0, 0]]))[0]


def test_grid_from_model_reproduces_it_at_nodes_and_is_close_between() -> None:
    m = PollutionModel([500.0, 500.0, 1000.0])
    x = y = np.linspace(0, 1000, 11)
    z = np.linspace(500, 1500, 6)
    g = PollutionGrid.from_model(m, x, y, z)
    gx, gy, gz = np.meshgrid(x, y, z, indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    assert np.allclose(g.pollution(nodes), m.pollution(nodes), atol=1e-12)
    p = np.random.default_rng(0).uniform([0, 0, 500], [1000, 1000, 1500], (1000, 3))
    # Linear interpolation of a Lipschitz-0.005 field on 100 m cells: error <= 0.005*100*sqrt(3)
    assert np.max(np.abs(g.pollution(p) - m.pollution(p))) < 0.005 * 100 * np.sqrt(3)


def test_from_concentration_turns_maximum_into_zero_cost() -> None:
    x = y = z = np.array([0.0, 1.0])
    c = np.arange(8.0).reshape(2, 2, 2)
    g = PollutionGrid.from_concentration(x, y, z, c)
    assert g.pollution([[1.0, 1.0, 1.0]])[0] == 0.0
    assert g.pollution([[0.0, 0.0, 0.0]])[0] == 7.0


def test_npz_round_trip_both_kinds(tmp_path: Path) -> None:
    m = PollutionModel([1.5, -2.25, 5000.0], 0.0125)
    g = PollutionGrid(np.array([0.0, 1.0]), np.array([0.0]), np.array([0.0, 5.0, 9.0]),
                      np.random.default_rng(1).random((2, 1, 3)))
    for obj in (m, g):
        f = tmp_path / "p.npz"
        np.savez(f, **obj.to_npz_arrays())
        with np.load(f, allow_pickle=False) as z:
            back = pollution_from_npz_arrays(dict(z))
        assert type(back) is type(obj) and back == obj
    with pytest.raises(MapError, match="kind must be 'grid', got 'explicit-linear'"):
        PollutionGrid.from_npz_arrays(m.to_npz_arrays())
    with pytest.raises(MapError, match="got 'other'"):
        pollution_from_npz_arrays({"kind": np.array("other")})


def test_bad_input() -> None:
    with pytest.raises(MapError, match="center_m must be 3 finite"):
        PollutionModel([0.0, np.nan, 0.0])
    with pytest.raises(MapError, match="growth_per_m must be finite and > 0, got -1"):
        PollutionModel([0.0, 0.0, 0.0], -1)
    ax = np.array([0.0, 1.0])
    with pytest.raises(MapError, match=r"values must have shape \(nx, ny, nz\) = \(2, 2, 2\), "
                                       r"got \(2, 2\)"):
        PollutionGrid(ax, ax, ax, np.zeros((2, 2)))
    with pytest.raises(MapError, match=r"y_m must be strictly increasing: y_m\[1\] = 0.0"):
        PollutionGrid(ax, np.array([0.0, 0.0]), ax, np.zeros((2, 2, 2)))
    bad = np.zeros((2, 2, 2))
    bad[0, 1, 1] = np.inf
    with pytest.raises(MapError, match=r"first at index \(0, 1, 1\)"):
        PollutionGrid(ax, ax, ax, bad)
    with pytest.raises(MapError, match=r"shape \(N, 3\)"):
        PollutionModel([0, 0, 0]).pollution(np.zeros((2, 2)))
