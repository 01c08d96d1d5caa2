"""The SYNTHETIC TERRAIN shaped like the thesis's Everest box (shared/maps/synthetic_everest.py)."""

from __future__ import annotations

import numpy as np

from shared.geo import LocalFrame
from shared.maps import MapBundle
from shared.maps.synthetic_everest import (FLOOR_M, PEAKS, TAB_5_6_BOX, TAB_5_6_ORIGIN,
                                           everest_elevation_m)
from shared.maps.terrain import Terrain

FRAME = LocalFrame(*TAB_5_6_ORIGIN)


def _at(name: str) -> np.ndarray:
    lat, lon, _ = PEAKS[name]
    return FRAME.map_from_lla(np.array([lat]), np.array([lon]), np.array([0.0]))[0, :2]


def test_summits_stand_at_their_heights_and_everest_is_the_top() -> None:
    for name, (_, _, h) in PEAKS.items():
        x, y = _at(name)
        assert everest_elevation_m(FRAME, np.array([x]), np.array([y]))[0, 0] == h, name
    t = Terrain.synthetic_everest(FRAME, TAB_5_6_BOX, 90.0)
    top = np.unravel_index(int(np.argmax(t.elev_m)), t.elev_m.shape)
    peak = _at("Everest")
    assert abs(t.x_m[top[1]] - peak[0]) <= 90.0 and abs(t.y_m[top[0]] - peak[1]) <= 90.0
    assert 8848.0 - 60.0 < float(t.elev_m.max()) <= 8848.0          # the grid misses the summit
    assert float(t.elev_m.min()) >= FLOOR_M


def test_extent_is_tab_5_6_box_with_the_corner_origin() -> None:
    t = Terrain.synthetic_everest(FRAME, TAB_5_6_BOX, 90.0)
    xmin, xmax, ymin, ymax = t.bounds_m
    # 0.23 deg of longitude at 28 N ~ 22.6 km, 0.12 deg of latitude ~ 13.3 km, from the SW corner
    assert 0.0 <= xmin < 90.0 and 22_500.0 < xmax < 22_700.0
    assert 0.0 <= ymin < 100.0 and 13_200.0 < ymax < 13_400.0
    x, y = _at("Everest")
    assert 13_000.0 < x < 13_600.0 and 6_200.0 < y < 6_700.0       # the summit inside the box


def test_deterministic_and_flagged_synthetic() -> None:
    a = Terrain.synthetic_everest(FRAME, TAB_5_6_BOX, 200.0)
    b = Terrain.synthetic_everest(FRAME, TAB_5_6_BOX, 200.0)
    assert np.array_equal(a.elev_m, b.elev_m)
    assert a.source == "synthetic:everest"
    bundle = MapBundle(frame=FRAME, box=TAB_5_6_BOX, terrain=a, spacing_m=200.0)
    assert bundle.synthetic_terrain           # every map view then says SYNTHETIC TERRAIN
    # the same ground at the same point whatever the grid
    c = Terrain.synthetic_everest(FRAME, TAB_5_6_BOX, 100.0)
    i, j = int(np.searchsorted(c.x_m, a.x_m[7])), int(np.searchsorted(c.y_m, a.y_m[5]))
    assert (c.x_m[i], c.y_m[j]) == (a.x_m[7], a.y_m[5])
    assert float(a.elev_m[5, 7]) == float(c.elev_m[j, i])
