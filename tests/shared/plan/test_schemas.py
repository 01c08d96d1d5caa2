"""Plan / command / map-transfer / status schemas: round trips and every kind of bad input."""

from __future__ import annotations

import copy
import json

import pytest

from shared.plan import Command, MapChunk, MapTransferBegin, Plan, PlanError, Reply, Status, Waypoint, decode, encode
from shared.plan.codec import load_plan_file, save_plan_file


def plan_dict() -> dict:
    return {
        "version": 3, "scenario_id": "AdaptiveLPP1",
        "map": {"bundle_id": "zywiec-1", "checksum": "ab" * 32},
        "global_waypoints": [
            {"lat_deg": 49.17, "lon_deg": 19.96, "alt_amsl_m": 2100.0, "heading_deg": 270.0},
            {"lat_deg": 49.18, "lon_deg": 19.81, "alt_amsl_m": 1900.0, "heading_deg": -90.0}],
        "local_path": [{"lat_deg": 49.17, "lon_deg": 19.96 - i * 0.001, "alt_amsl_m": 2100.0 - i}
                       for i in range(5)],
        "criteria": {"c_o": 0, "c_m": 12345.6},
        "mil_metrics": {"ncol": 0, "ft_s": 812.5, "ok": True},
        "created_utc": "2026-12-13T02:00:00Z",
    }


def test_plan_roundtrip_and_content_id() -> None:
    p = Plan.from_dict(plan_dict())
    assert p.plan_id.startswith("p-") and len(p.plan_id) == 18
    assert p.map_bundle_id == "zywiec-1" and p.map_checksum == "ab" * 32
    assert p.global_waypoints[1].heading_deg == 270.0          # -90 wrapped to [0, 360)
    assert p.extras == {"created_utc": "2026-12-13T02:00:00Z"}
    again = decode("plan", encode(p))
    assert again == p and again.fingerprint == p.fingerprint
    # Same content, same derived id; different content, different id.
    assert Plan.from_dict(plan_dict()).plan_id == p.plan_id
    d = plan_dict()
    d["local_path"][2]["alt_amsl_m"] = 1.0
    assert Plan.from_dict(d).plan_id != p.plan_id


def test_plan_flat_map_fields_and_explicit_id(tmp_path) -> None:
    d = plan_dict()
    del d["map"]
    d.update(map_bundle_id="zywiec-1", map_checksum="AB" * 32, plan_id="mission-7")
    p = Plan.from_dict(d)
    assert p.plan_id == "mission-7" and p.map_checksum == "ab" * 32
    f = tmp_path / "plan.json"
    save_plan_file(p, f)
    assert load_plan_file(f) == p


def test_plan_file_write_is_atomic(tmp_path, monkeypatch) -> None:
    """The one plan-file codec: a failed write keeps the previous file whole and leaves no temp file."""
    import os
    import shared.files
    p = Plan.from_dict(plan_dict())
    f = tmp_path / "sub" / "plan.json"
    assert save_plan_file(p, f) == f                       # creates the folder
    before = f.read_bytes()
    assert before.endswith(b"\n") and save_plan_file(p, f).read_bytes() == before   # same plan, same bytes

    def fail(src, dst):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(shared.files.os, "replace", fail)
    d = plan_dict()
    d["scenario_id"] = "other"
    with pytest.raises(OSError):
        save_plan_file(Plan.from_dict(d), f)
    assert f.read_bytes() == before and os.listdir(f.parent) == ["plan.json"]


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.pop("version"), "version"),
    (lambda d: d.update(version=0), "version"),
    (lambda d: d.update(version=True), "version"),
    (lambda d: d.update(version="3"), "version"),
    (lambda d: d.pop("scenario_id"), "scenario_id"),
    (lambda d: d.update(map={"bundle_id": "x"}), "map.checksum"),
    (lambda d: d.update(map={"bundle_id": "a b", "checksum": "00"}), "map.bundle_id"),
    (lambda d: d.update(map={"bundle_id": "x", "checksum": "zz"}), "map.checksum"),
    (lambda d: d.update(map_bundle_id="x"), "map"),
    (lambda d: d.update(global_waypoints=[]), "global_waypoints"),
    (lambda d: d["global_waypoints"][1].update(lat_deg=91.0), "global_waypoints[1].lat_deg"),
    (lambda d: d["global_waypoints"][0].update(lon_deg=float("nan")), "global_waypoints[0].lon_deg"),
    (lambda d: d["global_waypoints"][0].pop("heading_deg"), "global_waypoints[0].heading_deg"),
    (lambda d: d["global_waypoints"][0].update(heading_deg=400), "global_waypoints[0].heading_deg"),
    (lambda d: d["global_waypoints"][0].update(speed=3), "global_waypoints[0].speed"),
    (lambda d: d.update(local_path=d["local_path"][:1]), "local_path"),
    (lambda d: d["local_path"][3].update(alt_amsl_m=40000), "local_path[3].alt_amsl_m"),
    (lambda d: d["local_path"][3].update(alt_amsl_m="high"), "local_path[3].alt_amsl_m"),
    (lambda d: d["local_path"].__setitem__(2, [1, 2, 3]), "local_path[2]"),
    (lambda d: d.update(criteria={"c_o": [1]}), "criteria.c_o"),
    (lambda d: d.update(plan_id=""), "plan_id"),
])
def test_plan_rejects_bad_field(mutate, field) -> None:
    d = copy.deepcopy(plan_dict())
    mutate(d)
    with pytest.raises(PlanError) as err:
        Plan.from_dict(d)
    assert field in str(err.value), str(err.value)


def test_decode_rejects_non_json_and_unknown_kind() -> None:
    with pytest.raises(PlanError, match="not JSON"):
        decode("plan", b"{nope")
    with pytest.raises(PlanError, match="kind"):
        decode("banana", b"{}")
    with pytest.raises(PlanError, match="plan: expected a JSON object"):
        decode("plan", b"[1]")


def test_commands() -> None:
    assert Command.parse("rth") == Command("rth")
    g = Command.parse("goto 49.2,19.9,2000,90")
    assert g.target == Waypoint(49.2, 19.9, 2000.0, 90.0)
    assert decode("command", encode(g)) == g
    for bad, field in [("fly", "command.kind"), ("goto", "command"), ("rth 1,2,3,4", "command"),
                       ("goto 1,2,3", "command.target"), ("set_goal 95,2,3,4", "command.target.lat_deg")]:
        with pytest.raises(PlanError) as err:
            Command.parse(bad)
        assert field in str(err.value)
    with pytest.raises(PlanError, match="target"):
        Command.from_dict({"kind": "hold", "target": {"lat_deg": 1, "lon_deg": 2, "alt_amsl_m": 3, "heading_deg": 4}})
    with pytest.raises(PlanError, match="command.kind"):
        Command("jump")


def test_map_transfer_messages() -> None:
    b = MapTransferBegin("t1", "zywiec-1", 10_000_000, "0f" * 32, 1 << 20)
    assert b.n_chunks == 10
    assert decode("map_begin", encode(b)) == b
    ch = MapChunk("t1", 2, 2 << 20, b"\x00\x01" * 10)
    assert decode("map_chunk", encode(ch)) == ch
    with pytest.raises(PlanError, match="sha256"):
        MapTransferBegin.from_dict({**b.to_dict(), "sha256": "00"})
    with pytest.raises(PlanError, match="total_size"):
        MapTransferBegin.from_dict({**b.to_dict(), "total_size": 0})
    with pytest.raises(PlanError, match="data_b64"):
        MapChunk.from_dict({**ch.to_dict(), "data_b64": "!!!"})
    with pytest.raises(PlanError, match="index"):
        MapChunk.from_dict({**ch.to_dict(), "index": -1})


def test_status_and_reply_roundtrip() -> None:
    s = Status.from_dict({"vehicle_id": "ts1", "t_unix_ns": 1, "state": "MISSION", "reason": "",
                          "pose": {"lat_deg": 49.0, "lon_deg": 19.0, "alt_amsl_m": 900.0, "heading_deg": 10.0},
                          "flight_mode": "MISSION", "armed": True, "mission_current_seq": 3,
                          "mission_total": 40, "plan_id": "p-1", "plan_version": 2, "map_bundle_id": "m",
                          "autopilot_connected": True, "gcs_link": "up"})
    assert decode("status", encode(s)) == s
    r = Reply.reject("plan.local_path[3]: collides", index=3)
    assert decode("reply", encode(r)) == r
    assert json.loads(encode(Reply.ok()))["accepted"] is True
