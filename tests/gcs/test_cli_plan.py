"""`stratos-gcs scenario`, `plan` and `validate` end to end (in process)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from gcs.cli import main

TINY: dict[str, Any] = {
    "version": 1, "id": "TinyCli", "description": "CLI test on synthetic terrain",
    "map": {"box": {"south_deg": 49.65, "west_deg": 19.13, "north_deg": 49.75, "east_deg": 19.28},
            "origin": {"lat_deg": 49.685, "lon_deg": 19.19, "alt_m": 348.0},
            "terrain": {"source": "synthetic", "spacing_m": 200.0, "seed": 4},
            "wind": {"model": "constant", "speed_mps": 3.0, "from_deg": 250.0}},
    "start": {"x_m": -400.0, "y_m": -200.0, "alt_amsl_m": 518.0, "heading_deg": 225.0},
    "goal": {"x_m": 100.0, "y_m": 200.0, "alt_amsl_m": 544.0, "heading_deg": 45.0},
    "measurement": {"radius_m": 2000.0, "vertices": 8, "alt_amsl_m": 1300.0,
                    "lane_spacing_m": 1200.0},
    "pollution": {"center": {"x_m": 500.0, "y_m": 1000.0, "alt_amsl_m": 1300.0}},
    "decision": {"max_waypoints_start": 2, "max_waypoints_goal": 2, "alt_min_m": 600.0,
                 "alt_max_m": 1600.0, "box_margin_m": 200.0},
    "criteria": {"weights": {"obstacle": 0.25, "length": 0.25, "energy": 0.25, "pollution": 0.25},
                 "scaling": {"obstacle": 1000.0, "length": 0.01, "energy": 10.0,
                             "pollution": 100.0},
                 "sample_step_m": 150.0},
    "optimizer": {"algorithm": "aco_r", "seed": 1},
}


@pytest.fixture
def tiny_path(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(yaml.safe_dump(TINY))
    return p


def test_scenario_list_and_show(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenario", "list"]) == 0
    out = capsys.readouterr().out
    assert "zywiec" in out and "APPBlackCarbonKongsvegen" in out and "algorithms_comparison:1..10" in out
    assert main(["scenario", "show", "algorithms_comparison:2"]) == 0
    assert "AlgorithmsComparisonGPP:2" in capsys.readouterr().out
    assert main(["scenario", "show", "nowhere"]) == 2
    assert "scenario: 'nowhere'" in capsys.readouterr().err


def test_plan_then_validate(tmp_path: Path, tiny_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = tmp_path / "plan.json"
    png = tmp_path / "plan.png"
    qgc, kml = tmp_path / "plan.plan", tmp_path / "plan.kml"
    rc = main(["plan", str(tiny_path), "--seed", "2", "--max-cfe", "1200", "-o", str(plan),
               "--plot", str(png), "--qgc", str(qgc), "--kml", str(kml), "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    fig = json.loads(out.strip().splitlines()[-1])
    assert {"cost", "cfe", "ct_s", "len_m", "eee_wh", "ft_s", "ncol", "smoo", "status", "stop_reason",
            "plan_id", "terrain_source", "files"} <= set(fig)
    assert fig["ncol"] == 0 and fig["cfe"] <= 1200 and fig["stop_reason"] == "BUDGET_EXHAUSTED"
    assert fig["files"] == {"plan": str(plan), "qgc": str(qgc), "kml": str(kml), "plot": str(png)}
    assert fig["plan_id"] == json.loads(plan.read_text())["plan_id"]
    doc = json.loads(plan.read_text())
    assert doc["version"] == 1 and doc["scenario_id"] == "TinyCli"
    assert len(doc["map_checksum"]) == 64 and doc["map_bundle_id"] == doc["map_checksum"][:16]
    assert set(doc["global_waypoints"][0]) == {"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"}
    assert doc["global_waypoints"][0]["heading_deg"] == pytest.approx(225.0)
    assert set(doc["local_path"][0]) == {"lat_deg", "lon_deg", "alt_amsl_m"}
    lp = doc["local_path"]
    for a, b in zip(lp[:-1], lp[1:]):
        dn = (b["lat_deg"] - a["lat_deg"]) * 111_200.0
        de = (b["lon_deg"] - a["lon_deg"]) * 111_200.0 * math.cos(math.radians(a["lat_deg"]))
        assert math.sqrt(dn * dn + de * de + (b["alt_amsl_m"] - a["alt_amsl_m"]) ** 2) <= 101.0
    assert {"c_o", "c_m", "c_w", "c_e", "c_p", "cost"} <= set(doc["criteria"])
    assert {"ft_s", "len_m", "smoo", "eee_wh", "ncol", "ft_bound_s"} <= set(doc["mil_metrics"])
    assert doc["gpp"]["algorithm"] == "aco_r" and doc["gpp"]["seed"] == 2
    assert png.stat().st_size > 10_000
    items = json.loads(qgc.read_text())["mission"]["items"]
    assert items[0]["command"] == 178                       # DO_CHANGE_SPEED, then the path
    assert [it["params"][4:] for it in items[1:]] == [[p["lat_deg"], p["lon_deg"], p["alt_amsl_m"]]
                                                      for p in lp]
    import xml.etree.ElementTree as ET
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    line = ET.fromstring(kml.read_text()).find(".//k:LineString/k:coordinates", ns)
    assert len(line.text.split()) == len(lp)

    assert main(["validate", str(plan), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["passed"] and rep["ncol"] == 0
    assert rep["ft_s"] == pytest.approx(doc["mil_metrics"]["ft_s"])

    # a plan pushed into the ground fails the MIL validation with exit 1
    for p in doc["local_path"][5:]:
        p["alt_amsl_m"] = 250.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["validate", str(bad)]) == 1
    assert "FAILED" in capsys.readouterr().out


def test_plan_on_a_forecast_map_with_launch_time_and_safety_exports(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from shared.paths import shared_data_dir
    grib = shared_data_dir() / "wind" / "gfs.t12z.pgrbf120.2p5deg.grib2"
    if not grib.is_file():
        pytest.skip(f"real GFS file not found at {grib}")
    pymavlink_wp = pytest.importorskip("pymavlink.mavwp")
    # Zones: a UAS zone 0-150 m AGL under the measurement area (the path flies over it: no
    # geofence) and a restricted area in the box's north-east corner (a geofence).
    (tmp_path / "uas.json").write_text(json.dumps({"features": [{
        "identifier": "EPZ-UAS", "name": "UAS zone", "restriction": "PROHIBITED",
        "geometry": [{"uomDimensions": "M", "lowerLimit": 0, "lowerVerticalReference": "AGL",
                      "upperLimit": 150, "upperVerticalReference": "AGL",
                      "horizontalProjection": {"type": "Circle", "center": [19.197, 49.694],
                                               "radius": 400}}]}]}))
    (tmp_path / "r.openair").write_text("AC R\nAN EPR-CORNER\nAL GND\nAH FL65\n"
                                        "DP 49:44:30 N 019:15:30 E\nDP 49:44:30 N 019:16:30 E\n"
                                        "DP 49:44:50 N 019:16:30 E\nDP 49:44:50 N 019:15:30 E\n")
    bundle = tmp_path / "m.stmap"
    assert main(["map", "build", "--box", "49.60,19.02,49.80,19.36", "--origin", "49.685,19.19,348",
                 "--synthetic", "4", "--spacing", "200", "--airspace", str(tmp_path / "uas.json"),
                 "--airspace", str(tmp_path / "r.openair"), "--wind-grib", str(grib),
                 "--launch-utc", "2011-01-15T12:00Z", "--pollution", "49.694,19.197,1300",
                 "-o", str(bundle)]) == 0
    doc = dict(TINY, map={"bundle": str(bundle)}, id="TinyForecast")
    doc["measurement"] = dict(TINY["measurement"], lane_spacing_m=1200.0)
    # The FT bound of eq. (5.11) assumes still air; the real GFS wind here is 15-17 m/s at the
    # mission's levels (a 22 m/s aircraft), so the bound gets the room the headwind legs need.
    doc["success"] = {"ft_safety_factor": 4.0}
    sc = tmp_path / "forecast.yaml"
    sc.write_text(yaml.safe_dump(doc))
    capsys.readouterr()
    plan = tmp_path / "plan.json"
    # A launch the forecast does not cover is refused and writes nothing.
    assert main(["plan", str(sc), "--launch-utc", "2011-01-17T12:00Z", "--max-cfe", "100",
                 "-o", str(plan)]) == 2
    err = capsys.readouterr().err
    assert "--launch-utc: launch 2011-01-17T12:00:00Z is outside the wind of map" in err
    assert not plan.exists()
    qgc, kml, wpl = tmp_path / "p.plan", tmp_path / "p.kml", tmp_path / "p.waypoints"
    rc = main(["plan", str(sc), "--launch-utc", "2011-01-15T12:30Z", "--seed", "2",
               "--max-cfe", "1200", "-o", str(plan), "--qgc", str(qgc), "--kml", str(kml),
               "--waypoints", str(wpl)])
    cap = capsys.readouterr()
    assert rc == 0, cap.out + cap.err
    assert "'EPZ-UAS'" in cap.err and "not written as a geofence" in cap.err
    pdoc = json.loads(plan.read_text())
    assert pdoc["launch_utc"] == "2011-01-15T12:30:00Z"
    q = json.loads(qgc.read_text())
    home = q["mission"]["plannedHomePosition"]
    first = q["mission"]["items"][1]["params"][4:]
    # Home is the ground under the start (the launch site), not the first airborne waypoint.
    assert home[:2] == pytest.approx(first[:2]) and home[2] < first[2] - 100.0
    assert q["mission"]["items"][0]["params"][1] == 22.0                 # cruise airspeed
    fences = q["geoFence"]["polygons"]
    assert len(fences) == 1 and fences[0]["inclusion"] is False
    assert q["stratos"]["zones_not_fenced"] == ["EPZ-UAS"]
    assert q["rallyPoints"]["points"][0][:2] == home[:2] and q["rallyPoints"]["points"][0][2] >= 100
    text = kml.read_text()
    for name in ("home", "start", "goal", "W1", "measurement polygon", "EPZ-UAS", "EPR-CORNER"):
        assert f"<name>{name}</name>" in text
    loader = pymavlink_wp.MAVWPLoader()
    assert loader.load(str(wpl)) == len(pdoc["local_path"]) + 2
    assert loader.wp(0).x == pytest.approx(home[0]) and loader.wp(1).command == 178
    assert loader.wp(2).z == pytest.approx(pdoc["local_path"][0]["alt_amsl_m"], abs=1e-3)


def test_plan_errors_are_reported(tmp_path: Path, tiny_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    doc = yaml.safe_load(tiny_path.read_text())
    doc["start"]["alt_amsl_m"] = 200.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    assert main(["plan", str(bad), "-o", str(tmp_path / "x.json")]) == 2
    assert "start.alt_amsl_m: 200.0 is inside terrain" in capsys.readouterr().err
    assert main(["validate", str(tmp_path / "missing.json")]) == 2


def test_real_terrain_fallback_is_announced(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("STRATOS_SRTM_DIR", raising=False)
    main(["plan", "zywiec", "--max-cfe", "60", "--no-mil", "-o", str(tmp_path / "z.json")])
    assert "using synthetic terrain" in capsys.readouterr().err


@pytest.mark.srtm
def test_zywiec_on_the_real_tile(tmp_path: Path, srtm_tile_dir: Path,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    plan = tmp_path / "z.json"
    rc = main(["plan", "zywiec", "--srtm-dir", str(srtm_tile_dir), "--max-cfe", "700",
               "-o", str(plan), "--json"])
    cap = capsys.readouterr()
    assert "synthetic" not in cap.err
    assert rc == 0
    fig = json.loads(cap.out.strip().splitlines()[-1])
    assert fig["ncol"] == 0 and fig["ft_s"] > 1000
    assert json.loads(plan.read_text())["scenario"]["terrain_source"] == "srtm"
    # the climb from the 518 m start to the 900 m lanes keeps the 2 deg limit: >= 10.9 km of path
    # (a helix or a ramp); descents may be steep (15 deg)
    from gcs.gpp.plan_document import local_path_to_map
    from shared.plan import load_plan_file
    from shared.geo import LocalFrame
    p = load_plan_file(str(plan))
    lp = local_path_to_map(p, LocalFrame(49.685, 19.19, 348.0))
    d = np.diff(lp[:, :3], axis=0)
    slope = d[:, 2] / np.hypot(d[:, 0], d[:, 1])
    assert slope.max() <= math.tan(math.pi / 90) * 1.01
    along = np.r_[0.0, np.cumsum(np.linalg.norm(d, axis=1))]
    assert along[np.argmax(lp[:, 2] >= 899.0)] >= 382.0 / math.sin(math.pi / 90) * 0.99
    assert fig["ft_s"] < 2964.0                       # Tab. 5.24's bound holds too


def test_upload_checks_the_plan_against_its_map_before_connecting(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from shared.geo import LocalFrame
    from shared.maps import MapBundle, Terrain, WindMap
    from shared.plan.schemas import Plan
    fr = LocalFrame(49.685, 19.19, 348.0)
    box = (49.65, 19.13, 49.75, 19.28)
    t = Terrain.synthetic(fr, box, 500.0, seed=4)
    wind = WindMap(np.zeros(1), np.zeros(1), np.zeros(1), np.array([0.0, 3600.0]),
                   np.zeros((1, 1, 1, 2, 3)))
    b = MapBundle(fr, box, t, wind=wind, wind_t0_utc="2011-01-15T12:00Z")
    bpath = b.save(tmp_path / "m.stmap")
    doc = {"version": 1, "scenario_id": "x", "map_bundle_id": b.bundle_id,
           "map_checksum": b.checksum, "launch_utc": "2011-01-15T18:00Z",
           "global_waypoints": [{"lat_deg": 49.7, "lon_deg": 19.2, "alt_amsl_m": 900.0,
                                 "heading_deg": 0.0}],
           "local_path": [{"lat_deg": 49.7, "lon_deg": 19.2, "alt_amsl_m": 900.0},
                          {"lat_deg": 49.71, "lon_deg": 19.2, "alt_amsl_m": 900.0}]}
    late = tmp_path / "late.json"
    late.write_text(json.dumps(doc))
    assert Plan.from_dict(doc).launch_utc == "2011-01-15T18:00:00Z"
    assert main(["upload", str(late), "--map", str(bpath), "--vehicle", "ts1",
                 "--connect", "tcp/127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "launch 2011-01-15T18:00:00Z is outside the wind of map" in err
    other = tmp_path / "other.json"
    other.write_text(json.dumps(dict(doc, map_bundle_id="0123456789abcdef", launch_utc=None)))
    assert main(["upload", str(other), "--map", str(bpath), "--vehicle", "ts1",
                 "--connect", "tcp/127.0.0.1:9"]) == 2
    assert "was made on map 0123456789abcdef" in capsys.readouterr().err
