from __future__ import annotations

import json
from pathlib import Path

import pytest

from onboard.cli import main
from shared.maps import MapBundle
from shared.planning import PlannerStatus


def test_plan_local_json_enu(bundle_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["plan-local", "--map", str(bundle_path), "--from", "2000,7500,1200,90",
               "--to", "18000,7500,1300,90", "--budget", "0.5", "--seed", "4", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and PlannerStatus(doc["status"]) is PlannerStatus.EXACT and doc["ncol"] == 0
    assert {"ct_s", "len_m", "smoo", "ntree", "nrrt", "npts", "waypoints"} <= doc.keys()
    wp = doc["waypoints"]
    assert len(wp) == doc["npts"] and {"lat_deg", "lon_deg", "alt_amsl_m"} == set(wp[0])
    assert abs(wp[0]["alt_amsl_m"] - 1200.0) < 1e-6 and abs(wp[-1]["alt_amsl_m"] - 1300.0) < 1e-6


def test_plan_local_lla_frame_and_invalid_goal(bundle_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    frame = MapBundle.load(bundle_path).frame
    lat, lon, _ = frame.lla_from_map([[2000.0, 7500.0, 1200.0]])
    rc = main(["plan-local", "--map", str(bundle_path), "--frame", "lla",
               "--from", f"{lat[0]},{lon[0]},1200,90", "--to", f"{lat[0]},{lon[0]},300,90",
               "--budget", "0.3", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 1 and PlannerStatus(doc["status"]) is PlannerStatus.INVALID_GOAL
    assert "below terrain" in doc["reason"]
    assert doc["waypoints"] == [] and doc["len_m"] is None


@pytest.mark.parametrize("args,msg", [
    (["--from", "1,2,3", "--to", "1,2,3,4"], "--from"),
    (["--from", "1,2,3,4", "--to", "1,x,3,4"], "--to"),
    (["--from", "nan,2,3,4", "--to", "1,2,3,4"], "--from: E must be a finite number"),
    (["--from", "1,2,3,4", "--to", "5,6,7,8", "--planner", "prm"], "--planner: invalid choice: 'prm'"),
    (["--from", "1,2,3,4", "--to", "5,6,7,8", "--budget", "0"], "--budget: must be > 0"),
    (["--from", "1,2,3,4", "--to", "5,6,7,8", "--budget", "1e9"], "--budget: must be <= 600"),
    (["--from", "1,2,3,4", "--to", "5,6,7,8", "--budget", "nan"], "--budget: must be a finite"),
    (["--frame", "lla", "--from", "91,2,3,4", "--to", "5,6,7,8"], "--from: LAT must be <= 90"),
])
def test_bad_input_exits_2_with_a_message(bundle_path: Path, capsys: pytest.CaptureFixture[str],
                                          args: list[str], msg: str) -> None:
    rc = main(["plan-local", "--map", str(bundle_path), *args])
    assert rc == 2 and msg in capsys.readouterr().err


def test_missing_map_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["plan-local", "--map", str(tmp_path / "nope"), "--from", "1,2,3,4", "--to", "5,6,7,8"])
    assert rc == 2 and "no such file" in capsys.readouterr().err
