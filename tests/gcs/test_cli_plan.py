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
    assert set(fig) == {"cost", "cfe", "ct_s", "len_m", "eee_wh", "ft_s", "ncol", "smoo"}
    assert fig["ncol"] == 0 and fig["cfe"] <= 1200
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
    assert [it["params"][4:] for it in items] == [[p["lat_deg"], p["lon_deg"], p["alt_amsl_m"]] for p in lp]
    assert kml.read_text().count(",") == 2 * len(lp)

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
    from gcs.adapters.plan_file import local_path_to_map, read_plan
    from shared.geo import LocalFrame
    p = read_plan(str(plan))
    lp = local_path_to_map(p, LocalFrame(49.685, 19.19, 348.0))
    d = np.diff(lp[:, :3], axis=0)
    slope = d[:, 2] / np.hypot(d[:, 0], d[:, 1])
    assert slope.max() <= math.tan(math.pi / 90) * 1.01
    along = np.r_[0.0, np.cumsum(np.linalg.norm(d, axis=1))]
    assert along[np.argmax(lp[:, 2] >= 899.0)] >= 382.0 / math.sin(math.pi / 90) * 0.99
    assert fig["ft_s"] < 2964.0                       # Tab. 5.24's bound holds too
