"""Airspace importers on hand-written fixtures (OpenAir, ED-269, GeoJSON): every unit, reference
and shape, and every failure named by file, feature and field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs.importers.airspace import airspace_format, read_airspace_files
from gcs.importers.checks import check_zones_in_box
from gcs.importers.limits import flight_level_m
from gcs.importers.openair import parse_altitude
from shared.geo import LocalFrame
from shared.maps import Airspace, MapError, Terrain
from shared.maps.airspace import VerticalLimit

FIX = Path(__file__).parent / "fixtures"
FRAME = LocalFrame(49.685, 19.19, 347.0)
BOX = (49.65, 19.13, 49.82, 19.28)


@pytest.fixture(scope="module")
def terrain() -> Terrain:
    return Terrain.synthetic(FRAME, BOX, 200.0, seed=4)


def _zones(paths: list[Path], terrain: Terrain, **kw: object) -> tuple[dict[str, object], list[str]]:
    zones, warnings = read_airspace_files(paths, FRAME, terrain, 100.0, **kw)  # type: ignore[arg-type]
    return {z.id: z for z in zones}, warnings


@pytest.mark.parametrize("text, field, value_m, ref", [
    ("GND", "AL", 0.0, "agl"), ("SFC", "AL", 0.0, "agl"),
    ("3500ft AMSL", "AH", 1066.8, "amsl"), ("3500 FT MSL", "AH", 1066.8, "amsl"),
    ("3500F", "AH", 1066.8, "amsl"), ("2000", "AL", 609.6, "amsl"), ("3000 ALT", "AH", 914.4, "amsl"),
    ("1000ft AGL", "AH", 304.8, "agl"), ("1000 ft GND", "AH", 304.8, "agl"),
    ("500 ft SFC", "AL", 152.4, "agl"), ("1500m", "AL", 1500.0, "amsl"),
    ("1500 m MSL", "AL", 1500.0, "amsl"), ("300m AGL", "AH", 300.0, "agl"),
    ("FL95", "AH", flight_level_m(9500.0), "amsl"), ("FL 095", "AH", flight_level_m(9500.0), "amsl"),
    ("6500ft STD", "AH", flight_level_m(6500.0), "amsl"), ("UNL", "AH", 30000.0, "amsl"),
    ("unlimited", "AH", 30000.0, "amsl"),
])
def test_openair_altitudes(text: str, field: str, value_m: float, ref: str) -> None:
    lim = parse_altitude(text, field, "f.txt: line 1")
    assert isinstance(lim, VerticalLimit)
    assert (lim.value_m, lim.ref) == (pytest.approx(value_m), ref)


def test_flight_levels_use_the_standard_atmosphere() -> None:
    # FL100 = 10 000 ft pressure altitude = 3048 gpm in the ISA = 3049.5 m geometric.
    assert flight_level_m(10_000.0) == pytest.approx(3048.0 * 6356766.0 / (6356766.0 - 3048.0))
    assert flight_level_m(10_000.0) - 3048.0 == pytest.approx(1.46, abs=0.01)


@pytest.mark.parametrize("text, field, pattern", [
    ("3500 furlongs", "AH", r"f.txt: line 1: AH '3500 furlongs' is not an altitude"),
    ("UNL", "AL", r"AL 'UNL': a floor cannot be unlimited"),
    ("GND", "AH", r"AH 'GND': a ceiling at the ground is empty"),
    ("", "AL", r"AL is missing"),
    ("1500m STD", "AH", r"pressure altitude \(STD\) must be in feet"),
])
def test_openair_bad_altitudes(text: str, field: str, pattern: str) -> None:
    with pytest.raises(MapError, match=pattern):
        parse_altitude(text, field, "f.txt: line 1")


def test_openair_fixture_every_shape(terrain: Terrain) -> None:
    z, warnings = _zones([FIX / "zywiec.openair"], terrain)
    assert list(z) == ["EPR-TEST1", "EPP-TEST2 DAM CIRCLE", "EPD-TEST3 GLIDER SECTOR ARC",
                       "EPCT-TEST4 ARC BY POINTS", "EPTR-TEST5 UNLIMITED", "EPTR-TEST6 METRES AGL"]
    assert not warnings
    r = z["EPR-TEST1"]
    assert (r.floor_ref, r.floor_agl_m, r.ceiling_m) == ("agl", 0.0, pytest.approx(1066.8))
    c = z["EPP-TEST2 DAM CIRCLE"]
    assert c.ceiling_agl_m == pytest.approx(304.8) and len(c.polygon_m) == 72
    # The circle's polygon contains the whole 1 NM circle (vertices outside it).
    # (Edges are tangent to the circle: test a ring 0.02 % inside, the rounding of the frames.)
    centre = FRAME.map_from_lla(49.75, 19.2, FRAME.alt0_m)[0, :2]
    ang = np.linspace(0.0, 2 * np.pi, 721)
    ring = centre + 1852.0 * (1 - 2e-4) * np.column_stack([np.sin(ang), np.cos(ang)])
    from shared.maps.geometry import points_within_margin
    assert points_within_margin(ring[:, 0], ring[:, 1], c.polygon_m, 0.0).all()
    assert np.max(np.hypot(*(c.polygon_m - centre).T)) < 1852.0 * 1.002
    a = z["EPD-TEST3 GLIDER SECTOR ARC"]
    assert a.floor_m == 1500.0 and a.ceiling_m == pytest.approx(flight_level_m(9500.0))
    # DA 1.3 NM from bearing 90 to 180 clockwise around the centre: the arc's far point (135 deg)
    arc_mid = FRAME.map_from_lla(49.7, 19.2667, 1500.0)[0, :2] + 1.3 * 1852.0 * 0.99 * np.array(
        [np.sin(np.radians(135.0)), np.cos(np.radians(135.0))])
    assert points_within_margin(arc_mid[:1], arc_mid[1:], a.polygon_m, 0.0)[0]
    s = z["EPCT-TEST4 ARC BY POINTS"]
    assert s.floor_agl_m == pytest.approx(152.4) and s.ceiling_m == pytest.approx(flight_level_m(6500.0))
    assert z["EPTR-TEST5 UNLIMITED"].ceiling_m == 30000.0
    assert z["EPTR-TEST5 UNLIMITED"].floor_m == pytest.approx(609.6)
    m = z["EPTR-TEST6 METRES AGL"]
    assert (m.floor_agl_m, m.ceiling_agl_m) == (100.0, 300.0)


_GOOD = (FIX / "zywiec.openair").read_text()


@pytest.mark.parametrize("edit, pattern", [
    (("AC UNC", "XX UNC"), r"line \d+: unknown record type XX"),
    (("AH 3500ft AMSL", "AH 3500 fathoms"), r"line \d+ \(EPR-TEST1 ZYWIEC RESTRICTED\): AH '3500 fathoms' is not an altitude"),
    (("AL 2000\n", ""), r"\(EPTR-TEST5 UNLIMITED\): AL is missing"),
    (("V X=49:45.000 N 019:12.000 E\n", ""), r"DC circle|center undefined|without a centre"),
    (("DP 49:44:00 N 019:08:00 E", "DP 49:44:00 X 019:08:00 E"), r"line \d+: invalid coordinate format"),
    (("DP 49:39:30 N 019:09:30 E", "DP 49:39:30 N 189:09:30 E"), r"EPTR-TEST5 UNLIMITED.*out of range"),
])
def test_openair_bad_files_name_file_line_and_field(tmp_path: Path, terrain: Terrain,
                                                    edit: tuple[str, str], pattern: str) -> None:
    p = tmp_path / "bad.openair"
    text = _GOOD.replace(*edit, 1)
    assert text != _GOOD
    p.write_text(text)
    with pytest.raises(MapError, match=pattern) as err:
        _zones([p], terrain)
    assert "bad.openair" in str(err.value)


def test_ed269_fixture_units_references_shapes(terrain: Terrain) -> None:
    z, warnings = _zones([FIX / "zywiec_ed269.json"], terrain)
    assert airspace_format(FIX / "zywiec_ed269.json") == "ed269"
    assert list(z) == ["EPZ-HOSP1", "EPZ-DAM2#1", "EPZ-DAM2#2", "EPZ-PARK3#1", "EPZ-PARK3#2",
                       "EPZ-PRISON5"]
    h = z["EPZ-HOSP1"]
    assert (h.floor_agl_m, h.ceiling_agl_m) == (0.0, 120.0)
    d1, d2 = z["EPZ-DAM2#1"], z["EPZ-DAM2#2"]
    assert d1.ceiling_agl_m == pytest.approx(121.92)                # 400 ft AGL
    assert (d2.floor_m, d2.ceiling_m) == (pytest.approx(914.4), pytest.approx(1371.6))
    # A 3000 ft radius circle: ~914 m.
    centre = FRAME.map_from_lla(49.73, 19.205, 914.4)[0, :2]
    r = np.hypot(*(d2.polygon_m - centre).T)
    assert 914.4 * 0.9998 <= r.min() and r.max() < 914.4 * 1.002
    p1 = z["EPZ-PARK3#1"]
    assert (p1.floor_m, p1.ceiling_m) == (200.0 - 85.0, 1500.0 + 106.0)   # WGS84: conservative
    assert sum("WGS84" in w for w in warnings) == 2
    assert any("EPZ-INFO4" in w and "NO_RESTRICTION" in w for w in warnings)
    pr = z["EPZ-PRISON5"]
    assert pr.floor_agl_m == 0.0 and pr.ceiling_m == 30000.0


def _ed269(vol: dict[str, object] | None = None, **zone: object) -> dict[str, object]:
    v = {"uomDimensions": "M", "lowerLimit": 0, "lowerVerticalReference": "AGL",
         "upperLimit": 120, "upperVerticalReference": "AGL",
         "horizontalProjection": {"type": "Circle", "center": [19.205, 49.692], "radius": 800}}
    v.update(vol or {})
    z: dict[str, object] = {"identifier": "EPZ-X", "name": "x", "restriction": "PROHIBITED",
                            "geometry": [v]}
    z.update(zone)
    return {"features": [z]}


@pytest.mark.parametrize("doc, pattern", [
    (_ed269({"uomDimensions": "NM"}), r"zone 0 \('EPZ-X'\) volume 0: uomDimensions must be 'M' or 'FT', got 'NM'"),
    (_ed269({"lowerVerticalReference": "QNH"}), r"volume 0: lowerVerticalReference must be one of.*'QNH'"),
    (_ed269({"upperLimit": "high"}), r"volume 0: upperLimit must be a finite number, got 'high'"),
    (_ed269({"horizontalProjection": {"type": "Circle", "center": [19.2, 49.7]}}),
     r"volume 0: a Circle needs center \[lon, lat\] and radius"),
    (_ed269({"horizontalProjection": {"type": "Point", "coordinates": [19.2, 49.7]}}),
     r"horizontalProjection type must be 'Polygon' or 'Circle', got 'Point'"),
    (_ed269(identifier=""), r"zone 0: identifier must be a non-empty string"),
    (_ed269(geometry=[]), r"\('EPZ-X'\): geometry must be a non-empty list of volumes"),
    (_ed269({"lowerLimit": 200, "upperLimit": 100}), r"volume 0: floor \(200 m AGL\) must be below"),
    ({"UASZoneList": "nope"}, r"'UASZoneList' must be a list of zones"),
])
def test_ed269_bad_documents_name_zone_volume_and_field(tmp_path: Path, terrain: Terrain,
                                                        doc: dict[str, object], pattern: str) -> None:
    p = tmp_path / "bad_ed269.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(MapError, match=pattern) as err:
        _zones([p], terrain)
    assert "bad_ed269.json" in str(err.value)


def test_geojson_fixture_holes_multipolygon_and_skips(terrain: Terrain) -> None:
    z, warnings = _zones([FIX / "zywiec_zones.geojson"], terrain)
    assert airspace_format(FIX / "zywiec_zones.geojson") == "geojson"
    assert sorted(z) == ["city#1", "city#2", "masts#1", "masts#2"]
    assert len(warnings) == 2 and "'Point'" in warnings[0] and "'LineString'" in warnings[1]
    air = Airspace(tuple(z[k] for k in ("city#1", "city#2")))   # type: ignore[misc]
    inside = FRAME.map_from_lla(np.array([49.677, 49.693, 49.685, 49.685]),
                                np.array([19.19, 19.19, 19.178, 19.202]), np.full(4, 600.0))
    hole = FRAME.map_from_lla(49.685, 19.19, 600.0)
    assert air.contains(inside).all()                 # the ring around the park: no gap
    assert not air.contains(hole)[0]                  # the park (the hole) stays free
    assert z["masts#1"].ceiling_agl_m == 300.0       # type: ignore[attr-defined]


def _write_geojson(tmp_path: Path, ring: list[list[float]], name: str = "z.geojson") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "id": "nfz-a", "properties": {"floor_m": 0, "ceiling_m": 900},
         "geometry": {"type": "Polygon", "coordinates": [ring]}}]}))
    return p


RING = [[19.20, 49.70], [19.22, 49.70], [19.22, 49.72], [19.20, 49.72], [19.20, 49.70]]


def test_swapped_lat_lon_is_refused_with_a_hint(tmp_path: Path, terrain: Terrain) -> None:
    p = _write_geojson(tmp_path, [[lat, lon] for lon, lat in RING])
    with pytest.raises(MapError, match=r"z.geojson: no-fly zone 'nfz-a' lies outside the map box, "
                                       r"but would be inside with latitude and longitude swapped"):
        _zones([p], terrain)


def test_zones_outside_the_box_are_refused_or_dropped_on_request(tmp_path: Path,
                                                                 terrain: Terrain) -> None:
    far = [[lon + 3.0, lat] for lon, lat in RING]
    p = _write_geojson(tmp_path, far)
    with pytest.raises(MapError, match=r"'nfz-a' does not intersect the map box.*"
                                       r"--airspace-skip-outside"):
        _zones([p], terrain)
    with pytest.raises(MapError, match=r"none of its 1 no-fly zones intersects the map box"):
        _zones([p], terrain, skip_outside=True)
    both = tmp_path / "both.geojson"
    doc = json.loads(p.read_text())
    doc["features"].append({"type": "Feature", "id": "near", "properties": {"floor_m": 0,
                            "ceiling_m": 900}, "geometry": {"type": "Polygon", "coordinates": [RING]}})
    both.write_text(json.dumps(doc))
    z, warnings = _zones([both], terrain, skip_outside=True)
    assert list(z) == ["near"] and "1 no-fly zone(s) outside the map box dropped (nfz-a)" in warnings[0]
    # A zone larger than the box (no vertex inside) still counts as inside.
    big = [[19.0, 49.5], [19.5, 49.5], [19.5, 50.0], [19.0, 50.0], [19.0, 49.5]]
    z, _ = _zones([_write_geojson(tmp_path, big, "big.geojson")], terrain)
    assert list(z) == ["nfz-a"]


def test_zone_ids_must_be_unique_across_files(tmp_path: Path, terrain: Terrain) -> None:
    a = _write_geojson(tmp_path, RING, "a.geojson")
    b = _write_geojson(tmp_path, RING, "b.geojson")
    with pytest.raises(MapError, match=r"b.geojson: no-fly zone id 'nfz-a' is also in .*a.geojson"):
        _zones([a, b], terrain)


def test_unknown_format_is_named(tmp_path: Path, terrain: Terrain) -> None:
    p = tmp_path / "zones.kml"
    p.write_text("<kml/>")
    with pytest.raises(MapError, match=r"zones.kml: unknown airspace format '.kml'"):
        _zones([p], terrain)


def test_check_zones_in_box_keeps_inside_zones() -> None:
    t = Terrain.synthetic(FRAME, BOX, 500.0, seed=1)
    from shared.maps import NoFlyZone
    inside = NoFlyZone("in", "in", np.array([[0.0, 0.0], [500.0, 0.0], [0.0, 500.0]]), 0.0, 1.0)
    assert check_zones_in_box([inside], FRAME, t.bounds_m, "x") == [inside]
