"""Obstacle map: terrain (3.8) + airspace (3.13) with margins, NCOL (5.4), polyline check, floor grid."""

from __future__ import annotations

import numpy as np
import pytest

from shared.maps.airspace import Airspace, NoFlyZone
from shared.maps.errors import MapError
from shared.maps.obstacle import Collision, ObstacleMap
from shared.maps.terrain import Terrain


def _terrain() -> Terrain:
    """A 10 km x 8 km plane sloping east: elevation = 100 + 0.05 x on a 100 m grid."""
    x = np.arange(0.0, 10001.0, 100.0)
    y = np.arange(0.0, 8001.0, 100.0)
    elev = np.tile(100.0 + 0.05 * x, (len(y), 1)).astype(np.float32)
    return Terrain(x_m=x, y_m=y, elev_m=elev)


SQUARE = np.array([[4000.0, 3000.0], [6000.0, 3000.0], [6000.0, 5000.0], [4000.0, 5000.0]])


def _map(**kw: object) -> ObstacleMap:
    air = Airspace((NoFlyZone("N1", "block", SQUARE, 0.0, 1500.0),))
    args: dict[str, object] = dict(margin_h_m=200.0, margin_v_m=100.0)
    args.update(kw)
    return ObstacleMap(_terrain(), air, **args)  # type: ignore[arg-type]


def test_is_free_terrain_margin_airspace_margins_box_and_nan() -> None:
    om = _map()
    p = np.array([
        [1000, 1000, 300],      # ground 150, +100 margin -> free
        [1000, 1000, 250],      # exactly ground + margin -> not free (strict, eq. 3.8)
        [1000, 1000, 240],      # inside the vertical margin
        [5000, 4000, 1000],     # inside the NFZ
        [6150, 4000, 1000],     # 150 m east of it: within the 200 m horizontal margin
        [6250, 4000, 1000],     # 250 m east: free
        [5000, 4000, 1550],     # 50 m above the ceiling: within the vertical margin
        [5000, 4000, 1650],     # above ceiling + margin: free
        [-10, 1000, 3000],      # outside the terrain grid
        [np.nan, 1000, 3000],
        [1000, 1000, np.nan],
    ], float)
    assert om.is_free(p).tolist() == [True, False, False, False, False, True, False, True,
                                      False, False, False]
    assert om.count_collisions(p) == 8
    c = om.collision_counts(p)
    assert (c.total, c.outside, c.terrain, c.airspace, c.colliding) == (11, 3, 2, 3, 8)
    assert c.literal_eq_5_4 == 5


def test_box_restricts_and_is_clipped_to_the_grid() -> None:
    om = _map(box_m=(500.0, 20000.0, 500.0, 7000.0))
    assert om.bounds_m == (500.0, 10000.0, 500.0, 7000.0)
    p = np.array([[400, 1000, 3000], [600, 1000, 3000], [9999, 6999, 3000],
                  [9999, 7001, 3000]], float)
    assert om.is_free(p).tolist() == [False, True, True, False]
    with pytest.raises(MapError, match="does not overlap"):
        _map(box_m=(20000.0, 30000.0, 0.0, 1.0))
    with pytest.raises(MapError, match="box_m must be"):
        _map(box_m=(5.0, 1.0, 0.0, 1.0))
    with pytest.raises(MapError, match="margin_v_m must be finite and >= 0, got -1"):
        _map(margin_v_m=-1)


def test_without_airspace_only_terrain_counts() -> None:
    om = ObstacleMap(_terrain(), None, margin_h_m=200.0, margin_v_m=0.0)
    assert om.is_free(np.array([[5000, 4000, 1000.0]])).tolist() == [True]
    assert np.allclose(om.clearance_m(np.array([[2000, 10, 500.0]])), [300.0])


def test_first_collision_finds_the_first_bad_segment() -> None:
    om = _map()
    line = np.array([[1000, 4000, 1000], [3000, 4000, 1000], [7000, 4000, 1000],
                     [7000, 7000, 1000]], float)
    hit = om.first_collision(line, step_m=10.0)
    assert isinstance(hit, Collision) and hit.segment_index == 1
    # The grown zone starts at x = 4000 - 200: the first colliding sample is within 10 m of it.
    assert 3800.0 <= hit.point_m[0] <= 3810.0 and hit.point_m[1] == 4000.0
    assert np.isclose(hit.fraction, (hit.point_m[0] - 3000.0) / 4000.0)
    assert om.first_collision(line[:2]) is None
    assert om.first_collision(np.array([[1000, 1000, 300.0]])) is None
    single = om.first_collision(np.array([[1000, 1000, 200.0]]))
    assert single is not None and (single.segment_index, single.fraction) == (0, 0.0)
    assert single.point_m.tolist() == [1000.0, 1000.0, 200.0]
    # A segment that dips into the terrain margin only in its middle.
    dip = np.array([[1000, 1000, 400], [2000, 1000, 100], [3000, 1000, 400]], float)
    hit = om.first_collision(dip, step_m=50.0)
    assert hit is not None and hit.segment_index == 0
    # Last vertex is sampled.
    end = np.array([[1000, 1000, 400], [1000, 1100, 400], [1000, 1150, 200]], float)
    hit = om.first_collision(end, step_m=1000.0)
    assert hit is not None and hit.segment_index == 1 and hit.fraction == 1.0
    # A NaN vertex: the free start is not blamed, the NaN end is.
    nan_end = om.first_collision(np.array([[1000, 1000, 400], [np.nan, 1000, 400]], float))
    assert nan_end is not None and (nan_end.segment_index, nan_end.fraction) == (0, 1.0)
    with pytest.raises(MapError, match="step_m"):
        om.first_collision(line, step_m=0.0)


def test_floor_grid_is_conservative_and_tight() -> None:
    om = _map()
    fg = om.floor_grid_m(250.0)
    assert fg.shape == (32, 40)
    # Cell (0, 0) covers x in [0, 250): terrain nodes 0..300 m -> max 100 + 0.05*300 = 115.
    assert fg.floor_amsl_m[0, 0] == pytest.approx(115.0 + 100.0)
    assert np.isinf(fg.floor_at_m(np.array([-1.0]), np.array([0.0]))[0])
    assert fg.nfz_mask.shape == (1, 32, 40)
    assert fg.nfz_floor_m.tolist() == [-100.0] and fg.nfz_ceiling_m.tolist() == [1600.0]
    rng = np.random.default_rng(0)
    n = 200_000
    p = np.column_stack([rng.uniform(-100, 10100, n), rng.uniform(-100, 8100, n),
                         rng.uniform(100, 2000, n)])
    quick, exact = fg.is_free(p), om.is_free(p)
    assert not np.any(quick & ~exact)             # conservative
    assert quick.sum() > 0.95 * exact.sum()       # and not much more pessimistic
    with pytest.raises(MapError, match="cell_m"):
        om.floor_grid_m(-5.0)


def test_is_free_on_synthetic_terrain_matches_layer_definitions() -> None:
    from shared.geo import LocalFrame
    frame = LocalFrame(49.685, 19.19, 348.0)
    terr = Terrain.synthetic(frame, (49.65, 19.13, 49.72, 19.25), spacing_m=200.0, seed=3)
    rng = np.random.default_rng(1)
    polys = [c + 600 * np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 6, 7)])
             for c in rng.uniform(-3000, 3000, (5, 2))]
    air = Airspace.from_polygons(polys, [300.0] * 5, [1500.0] * 5)
    om = ObstacleMap(terr, air, margin_h_m=200.0, margin_v_m=100.0)
    x0, x1, y0, y1 = om.bounds_m
    n = 100_000
    p = np.column_stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n),
                         rng.uniform(0, 2500, n)])
    expect = terr.is_free(p, 100.0) & ~air.contains(p, 200.0, 100.0)
    assert np.array_equal(om.is_free(p), expect)
    assert om.count_collisions(p) == int((~expect).sum())
