"""PlanningWorld: the terrain floor and the floor grid follow the obstacle map's horizontal
terrain margin when it models one (terrain_floor_m / terrain_envelope), else elevation + margin."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from onboard.lpp.world import PlanningWorld
from shared.maps import MapBundle


def test_the_floor_is_the_obstacle_maps_terrain_floor(world) -> None:  # type: ignore[no-untyped-def]
    """With the obstacle map's horizontal terrain margin (shared.maps.ObstacleMap) the floor is
    its terrain floor: the elevation max-filtered over the margin disc, plus the vertical margin."""
    x, y = np.array([3000.0, 10000.0]), np.array([2000.0, 7500.0])
    np.testing.assert_allclose(world.terrain_floor_m(x, y), world.obstacle_map.terrain_floor_m(x, y))
    assert np.all(world.terrain_floor_m(x, y) >= world.terrain.elevation_m(x, y) + world.margin_v_m - 1e-6)


def test_without_a_terrain_floor_the_floor_is_elevation_plus_margin(bundle: MapBundle) -> None:
    """An obstacle map that models no horizontal terrain margin: elevation + vertical margin."""
    om = bundle.obstacle_map()
    bare = SimpleNamespace(is_free=om.is_free, count_collisions=om.count_collisions,
                           bounds_m=om.bounds_m, margin_h_m=om.margin_h_m, margin_v_m=om.margin_v_m)
    w = PlanningWorld(bundle.terrain, bundle.airspace, bare, om.margin_h_m, om.margin_v_m,
                      frame=bundle.frame)
    x, y = np.array([3000.0, 10000.0]), np.array([2000.0, 7500.0])
    np.testing.assert_allclose(w.terrain_floor_m(x, y), bundle.terrain.elevation_m(x, y) + om.margin_v_m)


def test_the_obstacle_maps_terrain_floor_and_envelope_are_used(bundle: MapBundle) -> None:
    om = bundle.obstacle_map()
    t = bundle.terrain
    raised = SimpleNamespace(x_m=t.x_m, y_m=t.y_m, elev_m=np.asarray(t.elev_m) + 300.0,
                             elevation_m=lambda xx, yy: t.elevation_m(xx, yy) + 300.0)

    class WithMargin:
        """The obstacle map with a (fake) horizontal terrain margin of +300 m everywhere."""

        def __getattr__(self, name: str) -> object:
            return getattr(om, name)

        terrain_envelope = raised

        def terrain_floor_m(self, xx: np.ndarray, yy: np.ndarray) -> np.ndarray:
            return np.asarray(t.elevation_m(xx, yy)) + 300.0 + om.margin_v_m

    w = PlanningWorld(t, bundle.airspace, WithMargin(), om.margin_h_m, om.margin_v_m,
                      frame=bundle.frame)
    x, y = np.array([3000.0]), np.array([2000.0])
    base = float(t.elevation_m(x, y)[0])
    assert float(w.terrain_floor_m(x, y)[0]) == base + 300.0 + om.margin_v_m
    g = w.grid(100.0, 0.0)
    assert g.column(3000.0, 2000.0)[0] >= base + 300.0 + om.margin_v_m
    assert not g.is_valid(3000.0, 2000.0, base + 350.0)      # above the bare floor, not the raised
