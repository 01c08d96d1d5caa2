"""The floor grid must be conservative: grid-valid implies free in the exact obstacle map."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.lpp import LppError
from onboard.lpp.floor_grid import FloorGrid, ZonePrism


def test_grid_valid_points_are_exactly_free(world) -> None:  # type: ignore[no-untyped-def]
    grid = world.grid(100.0, 0.0)
    rng = np.random.default_rng(5)
    x_lo, x_hi, y_lo, y_hi = world.bounds_m
    pts = np.column_stack([rng.uniform(x_lo - 500, x_hi + 500, 200_000),
                           rng.uniform(y_lo - 500, y_hi + 500, 200_000),
                           rng.uniform(300, 2600, 200_000)])
    g = grid.is_valid_many(pts)
    exact = world.is_free(pts)
    assert g.sum() > 50_000                      # not trivially conservative
    assert not np.any(g & ~exact)               # never valid where the exact map is blocked
    # the scalar path agrees with the vectorised one
    idx = rng.choice(len(pts), 3000, replace=False)
    assert [grid.is_valid(*p) for p in pts[idx]] == list(g[idx])


def test_nfz_band_and_outside_box() -> None:
    x = np.arange(0.0, 5001.0, 100.0)
    y = np.arange(0.0, 5001.0, 100.0)
    elev = np.full((y.size, x.size), 100.0)
    zone = ZonePrism(np.array([[2000, 2000], [3000, 2000], [3000, 3000], [2000, 3000]], float),
                     1000.0, 2000.0)
    g = FloorGrid(x, y, elev, [zone], margin_h_m=100.0, margin_v_m=50.0, cell_m=100.0)
    assert g.is_valid(2500, 2500, 2100) and g.is_valid(2500, 2500, 900)
    assert not g.is_valid(2500, 2500, 1500)
    assert not g.is_valid(2500, 2500, 1960)      # ceiling + vertical margin
    assert not g.is_valid(1950, 2500, 1500)      # horizontal margin
    assert not g.is_valid(2500, 2500, 140)       # terrain + margin
    assert not g.is_valid(-1, 2500, 1500) and not g.is_valid(2500, 5001, 1500)
    assert not g.is_valid(float("nan"), 1, 1)


def test_bad_terrain_shape_raises() -> None:
    with pytest.raises(LppError, match="elev_m"):
        FloorGrid(np.arange(3.0), np.arange(4.0), np.zeros((3, 3)), [], 0, 0)
