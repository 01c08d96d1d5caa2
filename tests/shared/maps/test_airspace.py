"""Airspace map: prisms (eqs. 3.11-3.13), margins, GeoJSON input, immutability, npz round trip."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.geo import LocalFrame
from shared.maps.airspace import Airspace, NoFlyZone
from shared.maps.errors import MapError
from shared.maps.geometry import clean_polygon, points_in_polygon

FRAME = LocalFrame(49.685, 19.19, 348.0)
SQUARE = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])


def _random_airspace(rng: np.random.Generator, n: int) -> Airspace:
    polys, floors, ceils = [], [], []
    for _ in range(n):
        k = int(rng.integers(3, 13))
        ang = (np.arange(k) + rng.uniform(0, 0.8, k)) * 2 * np.pi / k  # star-shaped: simple
        r = rng.uniform(300, 2000) * rng.uniform(0.5, 1.0, k)
        c = rng.uniform(0, 20000, 2)
        polys.append(np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)]))
        f = rng.uniform(0, 2000)
        floors.append(f)
        ceils.append(f + rng.uniform(200, 3000))
    return Airspace.from_polygons(polys, floors, ceils)


def _reference(a: Airspace, p: np.ndarray, mh: float, mv: float) -> np.ndarray:
    """Brute force over zones, each tested exactly (no acceleration grid)."""
    out = np.zeros(len(p), dtype=bool)
    for z in a.zones:
        out |= z.contains(p, mh, mv)
    return out


def test_square_prism_inside_outside_and_closed_boundaries() -> None:
    a = Airspace((NoFlyZone("A", "Alpha", SQUARE, 100.0, 500.0),))
    p = np.array([[500, 500, 300], [500, 500, 600], [500, 500, 99], [1500, 500, 300],
                  [1000, 500, 300], [0, 0, 100], [500, 500, 500], [np.nan, 500, 300]], float)
    assert a.contains(p).tolist() == [True, False, False, False, True, True, True, False]


def test_margins_grow_the_prism_by_a_disc_and_vertically() -> None:
    a = Airspace((NoFlyZone("A", "Alpha", SQUARE, 100.0, 500.0),))
    # 150 m east of the east face; 150 m from the corner diagonally is sqrt(2)*150 = 212 m.
    p = np.array([[1150, 500, 300], [1000 + 150, 1000 + 150, 300], [1100, 1100, 300],
                  [500, 500, 560], [500, 500, 40]], float)
    assert a.contains(p, margin_h_m=150).tolist() == [True, False, True, False, False]
    assert a.contains(p, margin_h_m=150, margin_v_m=60).tolist() == [True, False, True, True,
                                                                     True]


def test_concave_polygon_notch_is_free() -> None:
    u = np.array([[0, 0], [300, 0], [300, 300], [200, 300], [200, 100], [100, 100], [100, 300],
                  [0, 300]], float)
    a = Airspace((NoFlyZone("U", "U", u, 0.0, 1000.0),))
    p = np.array([[150, 200, 10], [50, 200, 10], [150, 50, 10]], float)
    assert a.contains(p).tolist() == [False, True, True]
    assert a.contains(p, margin_h_m=60).tolist() == [True, True, True]  # the notch is 100 m wide


@pytest.mark.parametrize("mh, mv", [(0.0, 0.0), (200.0, 100.0), (1234.5, 0.0)])
def test_accelerated_contains_matches_brute_force(mh: float, mv: float) -> None:
    rng = np.random.default_rng(7)
    a = _random_airspace(rng, 30)
    n = 30_000
    p = np.column_stack([rng.uniform(-3000, 23000, n), rng.uniform(-3000, 23000, n),
                         rng.uniform(0, 5500, n)])
    # Plus points scattered around every vertex, where the boundary cells are.
    verts = np.vstack([z.polygon_m for z in a.zones])
    near = np.repeat(verts, 40, axis=0) + rng.normal(0, mh + 100.0, (40 * len(verts), 2))
    p = np.vstack([p, np.column_stack([near, rng.uniform(0, 5500, len(near))])])
    # Include points exactly on vertices and on edges (closed boundary with zero margin).
    z0 = a.zones[0]
    on = np.column_stack([z0.polygon_m, np.full(len(z0.polygon_m), z0.floor_m)])
    mid = 0.5 * (z0.polygon_m + np.roll(z0.polygon_m, -1, axis=0))
    on = np.vstack([on, np.column_stack([mid, np.full(len(mid), z0.ceiling_m)])])
    p = np.vstack([p, on])
    got = a.contains(p, mh, mv)
    assert np.array_equal(got, _reference(a, p, mh, mv))
    assert got[-len(on):].all()
    assert 0.01 < got.mean() < 0.9


def test_crossing_number_agrees_with_matplotlib_path() -> None:
    from matplotlib.path import Path as MplPath
    rng = np.random.default_rng(3)
    a = _random_airspace(rng, 5)
    pts = rng.uniform(-3000, 23000, (20000, 2))
    for z in a.zones:
        ref = MplPath(z.polygon_m).contains_points(pts)
        got = points_in_polygon(pts[:, 0], pts[:, 1], z.polygon_m)
        d = np.flatnonzero(ref != got)
        assert len(d) == 0


def test_empty_airspace_contains_nothing() -> None:
    a = Airspace()
    assert not a.contains(np.zeros((5, 3))).any()
    assert a.contains(np.zeros((0, 3))).shape == (0,)


def test_with_zone_and_without_return_new_maps() -> None:
    a = Airspace((NoFlyZone("A", "Alpha", SQUARE, 100.0, 500.0),))
    p = np.array([[5500, 500, 300.0]])
    b = a.with_zone(NoFlyZone("B", "Bravo", SQUARE + [5000, 0], 0.0, 1000.0))
    assert a.ids == ("A",) and b.ids == ("A", "B")
    assert not a.contains(p)[0] and b.contains(p)[0]
    c = b.without("A")
    assert c.ids == ("B",) and b.ids == ("A", "B")
    replaced = b.with_zone(NoFlyZone("B", "Bravo2", SQUARE + [5000, 0], 0.0, 200.0))
    assert replaced.ids == ("A", "B") and not replaced.contains(p)[0]
    with pytest.raises(MapError, match="'Z'"):
        a.without("Z")
    with pytest.raises(MapError, match="duplicate no-fly zone id 'A'"):
        Airspace((a.zones[0], a.zones[0]))


def test_npz_round_trip_is_exact(tmp_path: Path) -> None:
    a = _random_airspace(np.random.default_rng(5), 7)
    a = a.with_zone(NoFlyZone("ünï", "Zone with ünicode", SQUARE, -5.5, 12.25))
    f = tmp_path / "a.npz"
    np.savez(f, **a.to_npz_arrays())
    with np.load(f, allow_pickle=False) as z:
        b = Airspace.from_npz_arrays(dict(z))
    assert b == a
    for za, zb in zip(a.zones, b.zones):
        assert np.array_equal(za.polygon_m, zb.polygon_m) and za.name == zb.name
    assert Airspace.from_npz_arrays(Airspace().to_npz_arrays()) == Airspace()
    with pytest.raises(MapError, match="zone_vertices_m"):
        arrays = a.to_npz_arrays()
        del arrays["zone_vertices_m"]
        Airspace.from_npz_arrays(arrays)


# --------------------------------------------------------------------------------------------
# GeoJSON
# --------------------------------------------------------------------------------------------

def _feature(ring: list[list[float]], **props: object) -> dict[str, object]:
    return {"type": "Feature", "properties": props,
            "geometry": {"type": "Polygon", "coordinates": [ring]}}


RING = [[19.19, 49.69], [19.21, 49.69], [19.21, 49.70], [19.19, 49.70], [19.19, 49.69]]


def _write(tmp_path: Path, features: list[dict[str, object]]) -> Path:
    p = tmp_path / "airspace.geojson"
    p.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return p


def test_geojson_reads_zones_in_the_map_frame(tmp_path: Path) -> None:
    p = _write(tmp_path, [_feature(RING, id="EPR1", name="City", floor_m=0, ceiling_m=3000),
                          _feature(RING[::-1], floor_m=5000, ceiling_m=6000)])
    a = Airspace.from_geojson(p, FRAME)
    assert a.ids == ("EPR1", "nfz-1")
    assert a.zones[0].name == "City" and a.zones[1].name == "nfz-1"
    assert len(a.zones[0].polygon_m) == 4  # closing vertex dropped
    centre = FRAME.map_from_lla(49.695, 19.20, 1000.0)
    assert a.contains(centre).tolist() == [True]
    # Round trip through GeoJSON written by to_geojson_dict.
    b = Airspace.from_geojson_dict(a.to_geojson_dict(FRAME), FRAME)
    for za, zb in zip(a.zones, b.zones):
        assert np.allclose(za.polygon_m, zb.polygon_m, atol=1e-6)


@pytest.mark.parametrize("feature, pattern", [
    (_feature(RING[:2] + [RING[0]], id="few", floor_m=0, ceiling_m=10),
     r"feature 0 \(id 'few'\).*2 distinct vertices"),
    (_feature([[19.19, 49.69], [19.19, 49.69], [19.21, 49.70], [19.21, 49.70]], id="dup",
              floor_m=0, ceiling_m=10), r"'dup'.*2 distinct vertices"),
    (_feature([[19.19, 49.69], [19.21, 49.70], [19.21, 49.69], [19.19, 49.70]], id="bow",
              floor_m=0, ceiling_m=10), r"'bow'.*self-intersecting"),
    (_feature(RING, id="inv", floor_m=500, ceiling_m=500), r"'inv'.*floor_m \(500.0\).*ceiling_m"),
    (_feature(RING, id="nofloor", ceiling_m=500), r"'nofloor'.*missing property 'floor_m'"),
    (_feature(RING, id="str", floor_m="low", ceiling_m=500), r"'str'.*floor_m.*'low'"),
    (_feature(RING, id="bool", floor_m=0, ceiling_m=True), r"'bool'.*ceiling_m.*True"),
    (_feature(RING, id="numstr", floor_m="100", ceiling_m=500), r"'numstr'.*floor_m.*'100'"),
    (_feature(RING, id="nan", floor_m=0, ceiling_m=float("nan")), r"'nan'.*ceiling_m.*nan"),
    ({"type": "Feature", "properties": {"id": "mp", "floor_m": 0, "ceiling_m": 1},
      "geometry": {"type": "MultiPolygon", "coordinates": [[RING], "x"]}},
     r"'mp'\) part 2.*non-empty list of rings"),
    (_feature(RING, id="ref", floor_m=0, ceiling_m=10, floor_ref="gnd"), r"'ref'.*floor_ref.*'gnd'"),
    (_feature(RING, id="agl", floor_m=0, ceiling_m=10, ceiling_ref="agl"),
     r"'agl'.*ground-referenced.*needs the terrain"),
    ({"type": "Feature", "properties": {"id": "hole", "floor_m": 0, "ceiling_m": 1},
      "geometry": {"type": "Polygon", "coordinates": [RING, RING]}}, r"'hole'.*holes"),
])
def test_geojson_bad_input_names_file_feature_and_field(tmp_path: Path, feature: dict[str, object],
                                                        pattern: str) -> None:
    p = _write(tmp_path, [feature])
    with pytest.raises(MapError, match=pattern) as ei:
        Airspace.from_geojson(p, FRAME)
    assert str(p) in str(ei.value)


def test_geojson_skips_non_polygons_with_a_warning_and_splits_multipolygons(tmp_path: Path) -> None:
    other = [[19.30, 49.70], [19.32, 49.70], [19.32, 49.72], [19.30, 49.72], [19.30, 49.70]]
    p = _write(tmp_path, [
        {"type": "Feature", "properties": {"id": "pt", "floor_m": 0, "ceiling_m": 1},
         "geometry": {"type": "Point", "coordinates": [19.2, 49.7]}},
        {"type": "Feature", "properties": {"id": "mp", "floor_m": 0, "ceiling_m": 900},
         "geometry": {"type": "MultiPolygon", "coordinates": [[RING], [other]]}}])
    warnings: list[str] = []
    a = Airspace.from_geojson(p, FRAME, warnings=warnings)
    assert a.ids == ("mp#1", "mp#2")
    assert len(warnings) == 1 and "'pt'" in warnings[0] and "'Point'" in warnings[0]
    assert str(p) in warnings[0]


def test_geojson_bad_second_feature_is_named_by_index(tmp_path: Path) -> None:
    p = _write(tmp_path, [_feature(RING, id="ok", floor_m=0, ceiling_m=10),
                          _feature(RING, floor_m=20, ceiling_m=10)])
    with pytest.raises(MapError, match=r"feature 1 \(id 'nfz-1'\)"):
        Airspace.from_geojson(p, FRAME)


def test_geojson_not_a_feature_collection_and_bad_json(tmp_path: Path) -> None:
    p = tmp_path / "x.geojson"
    p.write_text(json.dumps({"type": "Feature"}))
    with pytest.raises(MapError, match="FeatureCollection"):
        Airspace.from_geojson(p, FRAME)
    p.write_text("{not json")
    with pytest.raises(MapError, match="not valid JSON"):
        Airspace.from_geojson(p, FRAME)
    with pytest.raises(MapError, match="cannot read"):
        Airspace.from_geojson(tmp_path / "missing.geojson", FRAME)


def test_direct_construction_validates_too() -> None:
    with pytest.raises(MapError, match="'Q'.*self-intersecting"):
        NoFlyZone("Q", "Q", np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float), 0, 1)
    with pytest.raises(MapError, match="line.*(degenerate|self-intersecting)"):
        clean_polygon(np.array([[0, 0], [1, 1], [2, 2]], float), "line")
    with pytest.raises(MapError, match="'S'.*self-intersecting"):  # a spike folding back
        NoFlyZone("S", "S", np.array([[0, 0], [2, 0], [2, 2], [2, 1]], float), 0, 1)
    with pytest.raises(MapError, match="margin_h_m"):
        Airspace((NoFlyZone("A", "A", SQUARE, 0, 1),)).contains(np.zeros((1, 3)), -1.0)
    with pytest.raises(MapError, match=r"shape \(N, 3\)"):
        Airspace().contains(np.zeros((4, 2)))


# --------------------------------------------------------------------------------------------
# Property: the accelerated query equals the exact per-zone test for any margins / layout.
# --------------------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), n_zones=st.integers(1, 12),
       mh=st.floats(0.0, 3000.0), mv=st.floats(0.0, 500.0))
def test_property_accelerated_equals_exact(seed: int, n_zones: int, mh: float, mv: float) -> None:
    rng = np.random.default_rng(seed)
    a = _random_airspace(rng, n_zones)
    verts = np.vstack([z.polygon_m for z in a.zones])
    near = np.repeat(verts, 20, axis=0) + rng.normal(0, mh + 50.0, (20 * len(verts), 2))
    far = rng.uniform(-8000, 28000, (2000, 2))
    xy = np.vstack([near, far])
    p = np.column_stack([xy, rng.uniform(-600, 5600, len(xy))])
    assert np.array_equal(a.contains(p, mh, mv), _reference(a, p, mh, mv))


def test_self_intersection_sweep_matches_all_pairs_and_scales() -> None:
    from shared.maps.geometry import _first_self_intersection, _pairs_hit
    rng = np.random.default_rng(4)
    for trial in range(600):
        k = int(rng.integers(3, 14))
        v = rng.uniform(0, 10, (k, 2))
        if trial % 2:
            v = np.round(v)  # integer grids create touching and collinear edges
        i, j = np.triu_indices(k, 1)
        brute = _pairs_hit(v, np.roll(v, -1, axis=0), i, j, k, 1e-9)
        assert _first_self_intersection(v, 1e-9) == brute
    a = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    big = clean_polygon(np.column_stack([5000 * np.cos(a), 5000 * np.sin(a)]), "3000-gon")
    assert len(big) == 3000
