"""The daemon against what real PX4 does (issue 16.3-16.4, 16.7) and autopilot faults (21.3), with
real processes on loopback: `stratos-sil` injecting the PX4 behaviour, `stratos-onboard run`
(MAVSDK, LPP worker), the ground link holder and, where the operator's view matters, a MAVSDK
ground station on the SIL's second link. Flat synthetic map, x30, each run well under a minute.

Each test names the behaviour it pins; each fails on the daemon before this change (which
re-uploaded after a lost ACK, flew nothing after a finished mission, re-asserted its mission over
PX4's failsafes, never read a parameter, planned on a stale position and knew no battery).
"""

from __future__ import annotations

import math
import time

import pytest
from autopilot_kit import GcsListener, flying, free_port
from onboard_fixtures import CRUISE_M, FRAME, east_plan

pytestmark = [pytest.mark.timeout(240)]


def mission_uploads(run, after: float = -1.0) -> list[dict]:
    return [e for e in run.sil_events("mission_uploaded", after) if e.get("mission_type") == "mission"]


def test_param_set_at_connect_lost_final_ack_finished_mission_hold_resume_identical_reupload(tmp_path) -> None:
    """Parameters: NAV_LOITER_RAD 80 m (below the 470 m turn radius) is set to 500 m at connect
    (``on_param_mismatch: set``). Lost final MISSION_ACK: the upload is verified by download, not
    repeated. A finished mission stays finished in PX4 (no restart on Mission mode): hold then
    resume sets the current item explicitly; the same path as a new plan is an identical upload
    (PX4 changes nothing) and flies again only because the daemon sets item 0 before starting."""
    with flying(tmp_path, x1_m=-2000.0, sil_args=("--param", "NAV_LOITER_RAD=80", "--fault", "drop-final-ack@0"),
                daemon_config={"autopilot": {"on_param_mismatch": "set"}}) as run:
        ev = run.wait_sil("param_set", 20, pred=lambda e: e["name"] == "NAV_LOITER_RAD")
        assert ev["value"] == 500.0
        run.wait_daemon("autopilot_params", 20, pred=lambda e: not e["mismatches"])
        t0 = time.time()
        run.fly_plan(min_seq=1)
        assert run.sil_events("final_ack_dropped"), "the fault did not fire"
        assert run.daemon_events("upload_verified"), run.v.daemon.tail(30)
        ups = mission_uploads(run)
        assert len(ups) == 1 and ups[0]["changed"], ups                  # verified, not uploaded again
        n = len(run.plan.local_path)
        s = run.wait_state(lambda s: s.state == "COMPLETE", 60, "COMPLETE")
        assert run.wait_sil("mission_finished", 5)
        # finished -> hold -> resume: flies to the last item again, explicitly set
        assert run.command("hold").accepted
        run.wait_state(lambda s: s.state == "HOLD", 20, "HOLD")
        t_resume = time.time()
        assert run.command("resume").accepted
        run.wait_sil("current_set", 20, after=t_resume, pred=lambda e: e["seq"] == n - 1)
        run.wait_state(lambda s: s.state == "COMPLETE", 60, "COMPLETE after resume")
        # the same path as a new plan version: identical upload, flown again from item 0
        plan2 = east_plan(run.bundle, x0=-5000.0, x1=-2000.0, version=2)
        t_plan2 = time.time()
        r = run.uplink.send_plan(plan2)
        assert r.accepted, r.reason
        run.wait_state(lambda s: s.state == "READY" and s.plan_version == 2, 20, "READY v2")
        up = run.wait_sil("mission_uploaded", 20, after=t_plan2, pred=lambda e: e["mission_type"] == "mission")
        assert up["changed"] is False                                      # identical: PX4 changes nothing
        assert run.command("start").accepted
        reached = run.wait_sil("item_reached", 60, after=t_plan2, pred=lambda e: e["seq"] >= 2)
        assert reached["seq"] < n - 1                                      # a new pass, not the old end
        run.wait_state(lambda s: s.state == "COMPLETE" and s.plan_version == 2, 90, "COMPLETE v2")
        assert time.time() - t0 < 200 and s is not None


def test_param_mismatch_at_connect_refuses_to_fly(tmp_path) -> None:
    """``on_param_mismatch: refuse`` (the default): the plan is refused naming the parameter, the
    status says why, and nothing reaches the autopilot."""
    with flying(tmp_path, sil_args=("--param", "NAV_ACC_RAD=200", "--param", "RTL_RETURN_ALT=60")) as run:
        run.wait_daemon("autopilot_params", 20)
        r = run.uplink.send_plan(run.plan)
        assert not r.accepted
        assert "NAV_ACC_RAD 200" in r.reason and "RTL_RETURN_ALT 60" in r.reason, r.reason
        s = run.wait_state(lambda s: "refusing to fly" in s.reason, 10, "the refusal in the status")
        assert "NAV_ACC_RAD" in s.reason and s.state == "IDLE"
        assert not mission_uploads(run) and not run.sil_events("param_set")


def test_px4_datalink_failsafe_during_own_rth_planning_stands_down(tmp_path) -> None:
    """The ground link is lost: the daemon plans its return home (a slow 3 s budget); meanwhile
    PX4's own datalink-loss failsafe (NAV_DLL_ACT 2: Hold, then RTL) fires. The daemon stands
    down: it never starts its return path over PX4's RTL, and says so."""
    with flying(tmp_path, budget_s=3.0, grace_s=1.0,
                sil_args=("--param", "NAV_DLL_ACT=2", "--param", "COM_DL_LOSS_T=1"),
                daemon_config={"autopilot": {"on_param_mismatch": "warn"},
                               "planner": {"standby_rth": False}}) as run:   # it plans on LOST
        run.fly_plan()
        run.v.link.pause()                                            # the ground station falls silent
        try:
            run.wait_state(lambda s: s.state == "RTH_PLANNING", 30, "RTH_PLANNING")
            t_fs = run.fault("datalink-loss")                        # PX4's radio link is gone too
            s = run.wait_state(lambda s: s.state == "STOOD_DOWN", 30, "STOOD_DOWN")
            assert "not asked by the daemon" in s.reason and ("HOLD" in s.reason or "RETURN_TO_LAUNCH" in s.reason)
            run.wait_sil("mode_changed", 20, after=t_fs, pred=lambda e: e["mode"] == "AUTO.RTL")
            time.sleep(4.0)                                          # the late path, retries: none flown
            assert not [e for e in run.sil_events("mode_changed", t_fs) if e["mode"] == "AUTO.MISSION"]
            assert run.sil_mode() == "AUTO.RTL"
            assert run.v.status().state == "STOOD_DOWN"
        finally:
            run.v.link.resume()


def test_geofence_breach_stands_down_resume_takes_over_and_the_gcs_sees_statustext(tmp_path) -> None:
    """A geofence breach mid-mission (GF_ACTION 2: Hold) stands the daemon down with the
    autopilot's reason; ``resume`` takes control back. A MAVSDK ground station on the SIL's
    second link (PX4 forwards between its links) receives the daemon's STATUSTEXT all along."""
    gcs_port = free_port()
    with flying(tmp_path, sil_args=("--gcs-link", f"udpout:127.0.0.1:{gcs_port}")) as run, GcsListener(gcs_port) as gcs:
        run.fly_plan()
        t_b = run.fault("geofence-breach")
        s = run.wait_state(lambda s: s.state == "STOOD_DOWN", 30, "STOOD_DOWN")
        assert "HOLD" in s.reason and "geofence breached" in s.reason.lower(), s.reason
        time.sleep(2.0)
        assert not [e for e in run.sil_events("mode_changed", t_b) if e["mode"] == "AUTO.MISSION"]
        t_r = time.time()
        r = run.command("resume")
        assert r.accepted, r.reason
        run.wait_sil("mode_changed", 20, after=t_r, pred=lambda e: e["mode"] == "AUTO.MISSION")
        run.wait_state(lambda s: s.state == "MISSION", 20, "MISSION after resume")
        def stand_down_then_takeover() -> bool:      # the operator sees both, in that order
            t = gcs.daemon_texts()
            return "TS: stand-down: autopilot hold" in t and \
                "TS: mission: command" in t[t.index("TS: stand-down: autopilot hold"):]
        end = time.monotonic() + 10
        while not stand_down_then_takeover() and time.monotonic() < end:
            time.sleep(0.2)
        assert stand_down_then_takeover(), gcs.texts
        assert any("Geofence" in t for _, t in gcs.texts)             # and the autopilot's own, as before


def test_operator_in_the_ground_station_switches_to_hold_then_back_to_mission(tmp_path) -> None:
    """An operator in QGroundControl (a MAVSDK ground station on the SIL's second link) switches
    the aircraft to Hold: the daemon stands down and does not re-assert its mission; the operator
    starts the mission again (Mission mode): the daemon takes over and flies on from where it is."""
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    async def hold(system) -> None:
        act = ActionAsync(system)
        try:
            await act.hold()
        finally:
            act.destroy()

    async def mission(system) -> None:
        mr = MissionRawAsync(system)
        try:
            await mr.start_mission()
        finally:
            mr.destroy()

    gcs_port = free_port()
    with flying(tmp_path, sil_args=("--gcs-link", f"udpout:127.0.0.1:{gcs_port}")) as run, GcsListener(gcs_port) as gcs:
        seq = run.fly_plan().mission_current_seq
        t_h = time.time()
        gcs.call(hold)
        s = run.wait_state(lambda s: s.state == "STOOD_DOWN", 20, "STOOD_DOWN")
        assert "HOLD" in s.reason and "not asked by the daemon" in s.reason, s.reason
        time.sleep(2.0)
        assert [e["mode"] for e in run.sil_events("mode_changed", t_h)] == ["AUTO.LOITER"]   # not re-asserted
        gcs.call(mission)
        s = run.wait_state(lambda s: s.state == "MISSION", 20, "MISSION after the operator's Mission mode")
        assert "mission mode set on the autopilot" in s.reason, s.reason
        reached = run.wait_sil("item_reached", 30, after=time.time())
        assert reached["seq"] >= seq                                        # on from here, not from item 0
        assert run.v.status().state == "MISSION"


def test_gps_loss_no_plan_on_a_stale_position_then_rth_from_the_fresh_one(tmp_path) -> None:
    """GPS lost mid-mission: PX4's position failsafe descends (a stand-down, the reason says GPS
    lost); the ground link is lost meanwhile and nothing is planned on the stale position. The fix
    back, PX4 flies the mission again, the daemon takes over and plans the return home from where
    the aircraft really is."""
    with flying(tmp_path, grace_s=1.0) as run:
        run.fly_plan()
        t_g = run.fault("gps-loss")
        s = run.wait_state(lambda s: s.state == "STOOD_DOWN", 30, "STOOD_DOWN on GPS loss")
        assert "GPS lost" in s.reason, s.reason
        run.v.link.pause()
        try:
            time.sleep(4.0)
            assert not run.daemon_events("plan_request", t_g)           # nothing planned on the stale pose
            t_back = run.fault("gps-restore")
            run.wait_sil("mode_changed", 20, after=t_back, pred=lambda e: e["mode"] == "AUTO.MISSION")
            req = run.wait_daemon("plan_request", 30, after=t_back)
            assert req["kind"] == "RTH"
            run.wait_state(lambda s: s.state == "RTH", 30, "RTH")
            truth = run.sil_events("mode_changed", t_back)[0]
            assert truth                                                  # PX4 back in Mission first
            start = req["start"]
            here = run.v.status().pose
            d = math.hypot(*(FRAME.map_from_lla(start["lat_deg"], start["lon_deg"], CRUISE_M)[0][:2]
                             - FRAME.map_from_lla(here.lat_deg, here.lon_deg, CRUISE_M)[0][:2]))
            assert d < 3000.0, d                                          # from the fresh position
        finally:
            run.v.link.resume()


def test_frozen_telemetry_detected_no_plan_on_it(tmp_path) -> None:
    """The autopilot's telemetry freezes (stale values repeated): detected within
    ``frozen_telemetry.after_s``; with the ground link lost meanwhile nothing is planned until the
    telemetry moves again, then the return home is planned."""
    with flying(tmp_path, grace_s=1.0, daemon_config={"faults": {"frozen_telemetry": {"after_s": 2.0}}}) as run:
        run.fly_plan()
        t_f = run.fault("freeze")
        ev = run.wait_daemon("fault", 20, after=t_f, pred=lambda e: e["fault"] == "frozen")
        assert ev["t"] - t_f < 2.0 + 2.5, ev["t"] - t_f                 # after_s + telemetry period + load
        run.wait_state(lambda s: s.reason.startswith("telemetry frozen"), 10, "the status says so")
        run.v.link.pause()
        try:
            time.sleep(3.0)
            assert not run.daemon_events("plan_request", t_f)
            t_u = run.fault("unfreeze")
            run.wait_daemon("fault_cleared", 20, after=t_u)
            assert run.wait_daemon("plan_request", 30, after=t_u)["kind"] == "RTH"
        finally:
            run.v.link.resume()


def test_energy_reserve_returns_early_and_refuses_a_plan(tmp_path) -> None:
    """A 60 Wh battery (the daemon knows its capacity) drains ten times faster mid-mission: the
    daemon returns home early, when the energy of the return (eq. (5.5) along the way home) plus
    the reserve is all that is left; a plan sent then is refused for the energy it needs."""
    with flying(tmp_path, sil_args=("--battery-wh", "60"),
                daemon_config={"faults": {"energy": {"capacity_wh": 60, "reserve_wh": 5}}}) as run:
        run.fly_plan()
        t_d = run.fault("battery-drain 10")
        s = run.wait_state(lambda s: s.state in ("RTH_PLANNING", "RTH"), 60, "the early return")
        ev = run.wait_daemon("energy_low", 5, after=t_d)
        assert ev["available_wh"] < ev["return_wh"] + 5.0 + 1.0, ev
        run.wait_state(lambda s: s.state == "RTH", 30, "RTH")
        r = run.uplink.send_plan(east_plan(run.bundle, x0=-5000.0, x1=8000.0, version=2))
        assert not r.accepted and r.reason.startswith("plan.local_path: needs") and "Wh" in r.reason, r.reason
        assert s is not None
