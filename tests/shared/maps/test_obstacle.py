"""Obstacle map: terrain (3.8) with the horizontal margin too + airspace (3.13) with margins,
NCOL (5.4), polyline check, the terrain envelope and floor for planners."""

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
    # the ground at x = 2000 is 200 m; the highest within 200 m (at x = 2200) is 210 m
    assert np.allclose(om.clearance_m(np.array([[2000, 10, 500.0]])), [290.0])
    flat = ObstacleMap(_terrain(), None, margin_h_m=0.0, margin_v_m=0.0)
    assert np.allclose(flat.clearance_m(np.array([[2000, 10, 500.0]])), [300.0])
    assert flat.terrain_envelope is flat.terrain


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


def _cliff(height_m: float = 100.0, spacing_m: float = 10.0) -> Terrain:
    """A straight cliff along y: the foot at 500 m for x < 0, a plateau height_m higher for
    x >= 0 (a 4 km x 2 km grid)."""
    x = np.arange(-2000.0, 2000.0 + spacing_m / 2, spacing_m)
    y = np.arange(0.0, 2000.0 + spacing_m / 2, spacing_m)
    elev = np.where(x >= 0.0, 500.0 + height_m, 500.0)
    return Terrain(x_m=x, y_m=y, elev_m=np.tile(elev, (len(y), 1)).astype(np.float32))


@pytest.mark.parametrize("spacing_m", [10.0, 50.0])
def test_horizontal_margin_keeps_paths_away_from_a_cliff_face(spacing_m: float) -> None:
    """Tab. 5.5 #4: 200 m horizontal margin to terrain too. A path 150 m beside a cliff face
    100 m high, flying 150 m above the cliff's foot (clear of it by more than the 100 m
    vertical margin), is not free; 250 m beside it, it is."""
    om = ObstacleMap(_cliff(100.0, spacing_m), None, margin_h_m=200.0, margin_v_m=100.0)
    y = np.linspace(200.0, 1800.0, 33)
    near = np.column_stack([np.full(33, -150.0), y, np.full(33, 650.0)])
    far = np.column_stack([np.full(33, -250.0), y, np.full(33, 650.0)])
    assert not om.is_free(near).any() and om.count_collisions(near) == 33
    assert om.is_free(far).all() and om.count_collisions(far) == 0
    assert om.first_collision(far, step_m=10.0) is None
    hit = om.first_collision(np.array([[-250.0, 1000.0, 650.0], [-150.0, 1000.0, 650.0]]), 10.0)
    # first hit where the disc reaches the face (within one grid cell: bilinear between nodes)
    assert hit is not None and -200.0 - spacing_m <= hit.point_m[0] <= -150.0
    c = om.collision_counts(near)
    assert (c.terrain, c.airspace, c.outside, c.colliding) == (33, 0, 0, 33)
    # over the foot, up to the margin disc's edge the floor is the plateau + 100 m
    assert om.terrain_floor_m(np.array([-150.0, -250.0]), np.array([1000.0, 1000.0])).tolist() == [
        700.0, 600.0]
    assert np.allclose(om.clearance_m(near), 50.0) and np.allclose(om.clearance_m(far), 150.0)
    # the same flight clearing the cliff top by more than the vertical margin is free
    high = near.copy()
    high[:, 2] = 701.0
    assert om.is_free(high).all()
    # without the horizontal terrain margin (the old model) the near path was "free"
    vertical_only = ObstacleMap(_cliff(100.0, spacing_m), None, margin_h_m=0.0, margin_v_m=100.0)
    assert vertical_only.is_free(near).all()


def test_terrain_envelope_and_floor_for_planners() -> None:
    """`terrain_envelope` is a Terrain on the same grid; `terrain_floor_m` is NaN outside it."""
    t = _cliff(300.0, 50.0)
    om = ObstacleMap(t, None, margin_h_m=120.0, margin_v_m=80.0)
    env = om.terrain_envelope
    assert isinstance(env, Terrain) and env is not t
    assert np.array_equal(env.x_m, t.x_m) and np.array_equal(env.y_m, t.y_m)
    assert env.elev_m.shape == t.elev_m.shape and np.all(env.elev_m >= t.elev_m)
    # nodes within 120 m of the face (x >= -100 at 50 m spacing) see the plateau
    row = env.elev_m[0]
    assert np.all(row[t.x_m >= -100.0] == 800.0) and np.all(row[t.x_m <= -150.0] == 500.0)
    assert env.elevation_m(np.array([-100.0]), np.array([500.0]))[0] == pytest.approx(800.0)
    fl = om.terrain_floor_m(np.array([-1000.0, 1000.0, -3000.0, np.nan]),
                            np.array([500.0, 500.0, 500.0, 500.0]))
    assert fl.shape == (4,) and fl[:2].tolist() == [580.0, 880.0] and np.isnan(fl[2:]).all()
    # points are terrain-free exactly above the floor
    x = np.random.default_rng(3).uniform(-2000, 2000, 500)
    yy = np.full(500, 700.0)
    f = om.terrain_floor_m(x, yy)
    assert om.is_free(np.column_stack([x, yy, f + 0.01])).all()
    assert not om.is_free(np.column_stack([x, yy, f - 0.01])).any()


def test_terrain_envelope_on_real_resolution_terrain_is_the_disc_maximum() -> None:
    """On the nodes the envelope is the highest node within the margin (brute force, KD-tree)."""
    from scipy.spatial import cKDTree

    from shared.geo import LocalFrame
    terr = Terrain.synthetic(LocalFrame(49.685, 19.19, 348.0), (49.65, 19.13, 49.70, 19.21),
                             spacing_m=90.0, seed=3)
    om = ObstacleMap(terr, None, margin_h_m=200.0, margin_v_m=100.0)
    gx, gy = np.meshgrid(terr.x_m, terr.y_m)
    nodes = np.column_stack([gx.ravel(), gy.ravel()])
    elev = terr.elev_m.ravel()
    pick = np.random.default_rng(5).choice(len(nodes), 400, replace=False)
    near = cKDTree(nodes).query_ball_point(nodes[pick], r=200.0 * (1 + 1e-9))
    want = np.array([elev[ix].max() for ix in near])
    assert np.array_equal(om.terrain_envelope.elev_m.ravel()[pick], want)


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
    expect = om.terrain_envelope.is_free(p, 100.0) & ~air.contains(p, 200.0, 100.0)
    assert np.array_equal(om.is_free(p), expect)
    # the horizontal margin only ever removes free space
    assert not np.any(om.is_free(p) & ~terr.is_free(p, 100.0))
    assert om.count_collisions(p) == int((~expect).sum())
