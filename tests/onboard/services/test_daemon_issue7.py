"""Issue 7 gaps, with real separate processes on loopback: `stratos-sil`, `stratos-onboard run` (real
MAVSDK, real LPP worker) and the GCS over Zenoh (`stratos-gcs link` holds the liveliness token;
requests from an in-process `ZenohUplink` and a raw Zenoh client), on a flat synthetic map (no
SRTM needed, unlike the e2e scenarios of tests/sil):

1. bad signatures, replays and malformed payloads sent raw over Zenoh are rejected and change
   nothing (daemon state, plan, mission, map; no upload to the autopilot);
2. a no-fly zone pushed mid-flight across the path ahead: the replanned mission avoids it
   (NCOL = 0 planned on the new map with its margins, and flown through the band's x-range);
3. the GCS silenced by SIGSTOP (radio loss, sockets open): the planned RTH is flown home (state
   HOME) with NCOL = 0 on the flown track, across the band, back to home.

The three are phases of one test on one vehicle (each needs the state the previous one left: a
flying mission, then the band between the aircraft and home), about 40 s in all; one test
function so that ``pytest -n 2`` cannot split them across workers.
"""

from __future__ import annotations

import asyncio
import base64
import json
import math
from pathlib import Path

import numpy as np
import pytest
from onboard_fixtures import CRUISE_M, FRAME, east_plan, flat_bundle, lla
from zenoh_gcs_client import ZenohGcs

from gcs.mission_runner.procs import ProcessSet, RunError
from gcs.mission_runner.run import MissionSpec, Vehicle, _read_jsonl
from shared.maps import MapBundle, ObstacleMap
from shared.plan import (
    Command,
    Signer,
    Status,
    Waypoint,
    generate_private_key,
    load_private_key,
)
from shared.plan.codec import save_plan_file
from shared.plan.schemas import canonical_json
from shared.plan.signing import ENVELOPE_VERSION

pytestmark = [pytest.mark.timeout(150)]

SPEED = 30.0
BAND_DEPTH_M, BAND_HALF_M = 500.0, 800.0


@pytest.fixture
def vehicle(tmp_path: Path):
    out = tmp_path
    free = flat_bundle()
    bpath = free.save(out / "free.bundle")
    plan = east_plan(free, x0=-5000.0, x1=8000.0)
    ppath = out / "plan.json"
    save_plan_file(plan, ppath)
    start, home = lla(-6000.0, 0.0, CRUISE_M), lla(-8000.0, 0.0, CRUISE_M)
    spec = MissionSpec(name="issue7", bundle_path=bpath, plan_path=ppath,
                       start=(start.lat_deg, start.lon_deg, CRUISE_M, 90.0),
                       home=Waypoint(home.lat_deg, home.lon_deg, CRUISE_M, 270.0), speed=SPEED,
                       budget_s=1.0, max_attempts=3)
    with ProcessSet() as procs:
        v = Vehicle(spec, out / "run", procs).start()
        uplink = v.open_uplink()
        uplink.on_status()
        raw = ZenohGcs(spec.vehicle_id, v.endpoint)
        try:
            r = uplink.push_map(bpath, bundle_id=free.bundle_id)
            assert r.accepted, r.reason
            r = uplink.send_plan(plan)
            assert r.accepted, r.reason
            yield {"v": v, "uplink": uplink, "raw": raw, "plan": plan, "free": free, "out": out,
                   "signer": Signer(load_private_key(v.key), spec.vehicle_id)}
        finally:
            asyncio.run(raw.close())
            uplink.close()


def snapshot(v: Vehicle) -> dict:
    s = v.status()
    assert s is not None
    ups = [e for e in _read_jsonl(v.run_dir / "sil_events.jsonl") if e.get("event") == "mission_uploaded"]
    return {"state": s.state, "plan": s.plan_id, "mission": s.mission_id, "map": s.map_bundle_id,
            "autopilot_uploads": len(ups)}


def wait_state(v: Vehicle, pred, timeout_s: float, what: str) -> Status:
    """The daemon's published status once ``pred(status)`` holds."""
    try:
        return v.observer().wait(pred, timeout_s, what, v.daemon.alive)
    except RunError as exc:
        raise AssertionError(f"{exc}\n{v.daemon.tail()}") from None


def aircraft_xy(ctx) -> np.ndarray:
    st = ctx["uplink"].latest_status
    assert st is not None and st.pose is not None
    return FRAME.map_from_lla(st.pose.lat_deg, st.pose.lon_deg, st.pose.alt_amsl_m)[0]


def flown_m(v: Vehicle, t_from_sim_s: float) -> np.ndarray:
    import csv
    with open(v.run_dir / "trajectory.csv") as f:
        rows = [r for r in csv.DictReader(f) if float(r["t_s"]) >= t_from_sim_s]
    if not rows:
        return np.zeros((0, 3))
    lat, lon, alt = (np.array([float(r[k]) for r in rows]) for k in ("lat_deg", "lon_deg", "alt_amsl_m"))
    return FRAME.map_from_lla(lat, lon, alt)


def sil_t(v: Vehicle) -> float:
    ev = _read_jsonl(v.run_dir / "sil_events.jsonl")
    return float(ev[-1]["t_sim_s"]) if ev else 0.0


def reply(raw: ZenohGcs, kind: str, wire: bytes) -> dict:
    return json.loads(asyncio.run(raw.request(kind, wire, timeout_s=10)))


def phase_1_bad_signatures_replays_malformed_change_nothing(vehicle) -> None:
    v, raw, signer = vehicle["v"], vehicle["raw"], vehicle["signer"]
    start_wire = signer.sign(Command("start"))
    r = reply(raw, "cmd", start_wire)
    assert r["accepted"], r
    wait_state(v, lambda s: s.state == "MISSION" and snapshot(v)["autopilot_uploads"] == 1, 20,
               "MISSION with the plan on the autopilot")
    before = snapshot(v)
    body = json.loads(json.loads(signer.sign(Command("rth")))["body"])
    forged_body = canonical_json({**body, "seq": body["seq"] + 1})          # changed after signing
    good = json.loads(signer.sign(Command("rth")))
    cases = {
        "replayed start": ("cmd", start_wire, "replayed_seq"),
        "garbage bytes": ("cmd", b"\x00\xff not json", "malformed"),
        "json, not an envelope": ("plan", b'{"hello": 1}', "malformed"),
        "map request of garbage": ("map", b"[1, 2, 3]", "malformed"),
        "body changed after signing": ("cmd", json.dumps({**good, "body": forged_body.decode()}).encode(),
                                       "bad_signature"),
        "signature of another body": ("cmd", json.dumps({**good, "sig": json.loads(signer.sign(Command("hold")))["sig"]}
                                                        ).encode(), "bad_signature"),
        "untrusted key": ("cmd", Signer(generate_private_key(), "ts1").sign(Command("rth")), "unknown_key"),
        "validly signed, payload not a plan": ("plan", _signed_raw(v, "plan", {"local_path": "nope"}), ""),
        "another kind on the plan key": ("plan", signer.sign(Command("rth")), "wrong_kind"),
    }
    for name, (kind, wire, code) in cases.items():
        r = reply(raw, kind, wire)
        assert not r["accepted"], (name, r)
        assert r["reason"].startswith(code), (name, r["reason"])
    assert snapshot(v) == before
    # A good signature still passes verification afterwards: refused by the mission logic only.
    r = vehicle["uplink"].send_command(Command("start"))
    assert not r.accepted and "READY" in r.reason, r.reason
    assert snapshot(v) == before


def _signed_raw(v: Vehicle, kind: str, payload: dict) -> bytes:
    """An envelope correctly signed by the trusted key around a payload that is not a valid one."""
    import time
    key = load_private_key(v.key)
    from shared.plan.signing import key_id_of
    body = canonical_json({"vehicle_id": "ts1", "key_id": key_id_of(key), "seq": time.time_ns() // 1000,
                           "t_unix_ns": time.time_ns(), "kind": kind, "payload": payload})
    return json.dumps({"v": ENVELOPE_VERSION, "body": body.decode("ascii"),
                       "sig": base64.b64encode(key.sign(body)).decode("ascii")}).encode()


def phase_2_nfz_pushed_mid_flight_replanned_and_avoided(vehicle) -> None:
    v, uplink = vehicle["v"], vehicle["uplink"]
    wait_state(v, lambda s: s.state == "MISSION", 10, "MISSION")
    x = float(aircraft_xy(vehicle)[0])
    a = x + 3000.0
    nfz = flat_bundle(nfz_east_m=(a, a + BAND_DEPTH_M), nfz_half_width_m=BAND_HALF_M)
    npath = nfz.save(vehicle["out"] / "nfz.bundle")
    vehicle["nfz"], vehicle["band_x"] = nfz, (a, a + BAND_DEPTH_M)
    t_sim = sil_t(v)
    r = uplink.push_map(npath, bundle_id=nfz.bundle_id)
    assert r.accepted and r.detail.get("complete"), r
    s = wait_state(v, lambda s: s.mission_kind == "REPLAN" and s.state == "MISSION"
                   and s.map_bundle_id == nfz.bundle_id, 30, "the replanned mission")
    pts = v.observer().wait_report(s.mission_id).points
    path_m = FRAME.map_from_lla(np.array([p.lat_deg for p in pts]), np.array([p.lon_deg for p in pts]),
                                np.array([p.alt_amsl_m for p in pts]))
    om = nfz.obstacle_map()                                    # with the planning margins
    assert om.count_collisions(path_m) == 0
    assert om.first_collision(path_m) is None
    # Flown past the band: no point of the flown track inside the zone (nor the ground).
    wait_state(v, lambda s: aircraft_xy(vehicle)[0] > a + BAND_DEPTH_M + 300.0, 40, "flight past the band")
    flown = flown_m(v, t_sim)
    assert len(flown) > 20
    strict = ObstacleMap(nfz.terrain, nfz.airspace, margin_h_m=0.0, margin_v_m=0.0)
    assert strict.count_collisions(flown) == 0
    assert (s.state, snapshot(v)["autopilot_uploads"]) == ("MISSION", 2)


def phase_3_gcs_sigstopped_rth_flown_home_ncol0(vehicle) -> None:
    v = vehicle["v"]
    nfz: MapBundle = vehicle["nfz"]
    assert aircraft_xy(vehicle)[0] > vehicle["band_x"][1]      # home lies beyond the band
    t_sim = sil_t(v)
    v.link.pause()                                             # SIGSTOP: silent, sockets open
    try:
        s = wait_state(v, lambda s: s.state == "RTH" and s.mission_kind == "RTH", 30, "the planned RTH")
        s = wait_state(v, lambda s: s.state in ("HOME", "NAIVE_RTL"), 60, "home")
    finally:
        v.link.resume()
    assert s.state == "HOME", s.reason
    h = v.spec.home
    home = FRAME.map_from_lla(h.lat_deg, h.lon_deg, h.alt_amsl_m)[0]
    here = aircraft_xy(vehicle)                                # status at 5 Hz: <= 130 m old at x30
    assert math.hypot(*(here[:2] - home[:2])) < 600.0, here
    flown = flown_m(v, t_sim)
    assert flown[:, 0].min() < vehicle["band_x"][0] - 1000.0   # crossed the band's x-range
    strict = ObstacleMap(nfz.terrain, nfz.airspace, margin_h_m=0.0, margin_v_m=0.0)
    assert strict.count_collisions(flown) == 0
    events = [json.loads(ln) for ln in v.daemon.read("err").splitlines() if ln.startswith("{")]
    assert any(e.get("event") == "link_state" and e.get("to") == "lost" for e in events)


def test_issue7_rejections_then_nfz_replan_then_silenced_gcs_rth(vehicle) -> None:
    phase_1_bad_signatures_replays_malformed_change_nothing(vehicle)
    phase_2_nfz_pushed_mid_flight_replanned_and_avoided(vehicle)
    phase_3_gcs_sigstopped_rth_flown_home_ncol0(vehicle)
