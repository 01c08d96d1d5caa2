"""QGroundControl plan and KML export of a local path."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from gcs.adapters.mission_export import (ExportError, kml_document, qgc_plan, write_kml,
                                        write_qgc_plan, write_wpl)

PATH = [
    {"lat_deg": 49.685, "lon_deg": 19.19, "alt_amsl_m": 900.0},
    {"lat_deg": 49.686, "lon_deg": 19.191, "alt_amsl_m": 905.5},
    {"lat_deg": 49.687, "lon_deg": 19.193, "alt_amsl_m": 910.0},
]
HOME = (49.684, 19.188, 347.0)


def test_qgc_plan_items_are_amsl_waypoints_in_order(tmp_path: Path) -> None:
    out = tmp_path / "m.plan"
    write_qgc_plan(out, PATH, home=HOME, cruise_speed_mps=24.0)
    doc = json.loads(out.read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    items = doc["mission"]["items"]
    assert [it["doJumpId"] for it in items] == [1, 2, 3, 4]
    assert items[0]["command"] == 178 and items[0]["params"][:3] == [0, 24.0, -1]
    for it, wp in zip(items[1:], PATH):
        assert it["command"] == 16 and it["frame"] == 0 and it["AltitudeMode"] == 2
        assert it["params"][4:] == [wp["lat_deg"], wp["lon_deg"], wp["alt_amsl_m"]]
        assert it["Altitude"] == wp["alt_amsl_m"]
    # Home is the launch point given, not the first waypoint.
    assert doc["mission"]["plannedHomePosition"] == [49.684, 19.188, 347.0]


def test_kml_coordinates_are_lon_lat_alt() -> None:
    root = ET.fromstring(kml_document(PATH, name="a & b"))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    coords = root.find(".//k:coordinates", ns).text.split()
    assert coords[0] == "19.1900000,49.6850000,900.0"
    assert len(coords) == 3
    assert root.find(".//k:altitudeMode", ns).text == "absolute"


@pytest.mark.parametrize("bad, needle", [
    ([], "empty"),
    ([{"lat_deg": 91.0, "lon_deg": 0.0, "alt_amsl_m": 1.0}], "local_path[0].lat_deg: 91.0"),
    ([PATH[0], {"lat_deg": 1.0, "alt_amsl_m": 1.0}], "local_path[1]: missing field 'lon_deg'"),
    ([{"lat_deg": 1.0, "lon_deg": 2.0, "alt_amsl_m": float("nan")}], "alt_amsl_m: nan"),
])
def test_bad_waypoints_name_the_field_and_write_nothing(tmp_path: Path, bad: list, needle: str) -> None:
    for writer, name, kw in ((write_qgc_plan, "x.plan", {"home": HOME}), (write_kml, "x.kml", {}),
                             (write_wpl, "x.waypoints", {"home": HOME})):
        with pytest.raises(ExportError, match=None) as err:
            writer(tmp_path / name, bad, **kw)
        assert needle in str(err.value)
        assert not (tmp_path / name).exists()
    with pytest.raises(ExportError):
        qgc_plan(bad, home=HOME)
    with pytest.raises(ExportError, match=r"home.lat_deg: 95.0"):
        qgc_plan(PATH, home=(95.0, 19.0, 300.0))


def test_safety_context_fences_kml_prisms_and_waypoints_file(tmp_path: Path) -> None:
    import numpy as np
    from pymavlink import mavwp
    from gcs.adapters.mission_export import safety_context, wpl_document
    from shared.geo import LocalFrame
    from shared.maps import Airspace, MapBundle, NoFlyZone, Terrain
    fr = LocalFrame(49.685, 19.19, 348.0)
    box = (49.64, 19.12, 49.73, 19.26)
    t = Terrain(np.arange(-4000.0, 4001.0, 200.0), np.arange(-4000.0, 4001.0, 200.0),
                np.full((41, 41), 400.0), source="flat")
    under = NoFlyZone("under", "under", np.array([[-500.0, -200], [500, -200], [500, 200],
                                                  [-500, 200]]), 0.0, 700.0)
    beside = NoFlyZone("beside", "beside", np.array([[1000.0, 2000], [2000, 2000], [2000, 3000]]),
                       0.0, 1500.0)
    b = MapBundle(fr, box, t, Airspace((under, beside)))
    path = np.array([[-3000.0, 0.0, 900.0], [3000.0, 0.0, 900.0]])          # over "under"
    poses = np.array([[-3000.0, 0.0, 900.0, 1.5708], [3000.0, 0.0, 900.0, 1.5708]])
    ctx = safety_context(b, path, poses, measurement_polygon_m=np.array([[0.0, 0], [100, 0], [0, 100]]),
                         measurement_alt_amsl_m=900.0)
    assert ctx.home[2] == pytest.approx(400.0)                               # the ground
    assert [z.overflown for z in ctx.zones] == [True, False]
    assert any("'under'" in w for w in ctx.warnings)
    assert ctx.rally_alt_rel_m == pytest.approx(100.0)                      # flat: the margin
    doc = qgc_plan(PATH, home=ctx.home, context=ctx)
    assert [len(f["polygon"]) for f in doc["geoFence"]["polygons"]] == [3]   # only "beside"
    assert doc["stratos"]["zones_not_fenced"] == ["under"]
    root = ET.fromstring(kml_document(PATH, name="p", context=ctx))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    marks = {p.find("k:name", ns).text: p for p in root.iter("{http://www.opengis.net/kml/2.2}Placemark")}
    assert {"home", "start", "goal", "under", "beside", "measurement polygon"} <= set(marks)
    faces = marks["beside"].findall(".//k:Polygon", ns)
    assert len(faces) == 2 + 3                                   # floor, ceiling, 3 walls
    alts = {float(c.split(",")[2]) for f in faces
            for c in f.find(".//k:coordinates", ns).text.split()}
    assert alts == {0.0, 1500.0}
    wpl = tmp_path / "m.waypoints"
    wpl.write_text(wpl_document(PATH, home=ctx.home, cruise_speed_mps=23.0))
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(wpl)) == len(PATH) + 2
    assert loader.wp(1).command == 178 and loader.wp(1).param2 == pytest.approx(23.0)
    assert [loader.wp(i + 2).z for i in range(len(PATH))] == pytest.approx([p["alt_amsl_m"] for p in PATH])
    assert loader.wp(2).frame == 0
