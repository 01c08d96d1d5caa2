"""Issue 15 rows 7, 9 and 11 (missions the core builds) with the real processes on 127.0.0.1:
`stratos-sil` (restartable, with its dataman), `stratos-onboard run` (real MAVSDK, real LPP
worker) and the ground station (`stratos-gcs link` holding the link, a signed `ZenohUplink`, the
daemon observed only through what it publishes), on the flat synthetic map (`FaultRig`).

- Row 7: ``state.json`` turned to garbage while the aircraft flies its mission, daemon killed
  and started again: it adopts the mission the autopilot flies (MISSION at the autopilot's
  item, nothing uploaded), and a silenced ground link then returns it home.
- Row 9: the autopilot killed and restarted mid-mission, with and without its dataman: it is
  back in Hold within a second (before MAVSDK notices), and the daemon gives it the mission
  back (kept, or uploaded again) and starts it at the item it was flying to, never an earlier one.
- Row 11: a goto whose planned path has more points than ``limits.max_mission_items`` is never
  uploaded; the daemon escalates (return home, or the autopilot's RTL) and no mission above the
  limit ever reaches the autopilot.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from shared.maps import MapBundle

from fault_rig import FaultRig, flat_spec, wait_until
from onboard_fixtures import CRUISE_M, east_plan, lla

pytestmark = [pytest.mark.timeout(240)]

SPEED = 10.0


def rig_for(tmp: Path, **extra) -> tuple[FaultRig, object]:
    spec = flat_spec(tmp, "recovery", SPEED)
    return FaultRig(tmp / "run", spec, extra=extra), MapBundle.load(spec.bundle_path)


def test_row7_state_garbage_mid_mission_adopted_then_link_loss_returns_home(tmp_path) -> None:
    rig, bundle = rig_for(tmp_path)
    with rig:
        plan = east_plan(bundle, x0=-5000.0, x1=8000.0)
        rig.fly(plan)
        rig.wait(lambda s: s.mission_current_seq >= 8, 60, "progress along the plan")
        uploads = len(rig.sil_events("mission_uploaded"))
        rig.kill_daemon()
        (rig.cache_dir / "state.json").write_bytes(os.urandom(3000))
        t0 = time.monotonic()
        rig.start_daemon()
        s = rig.wait(lambda s: s.state == "MISSION" and s.reason.startswith("adopted"), 30, "the adopted mission")
        print(f"adopted {time.monotonic() - t0:.2f} s after the restart: {s.reason}")
        assert s.plan_id == "" and s.mission_current_seq >= 8 and s.mission_kind == "PLAN"
        assert len(rig.sil_events("mission_uploaded")) == uploads          # the autopilot's mission is kept
        assert (rig.cache_dir / "state.json.corrupt").exists()
        rig.wait(lambda s: s.gcs_link == "up", 20, "the link up again")
        rig.link.pause()                                                   # radio loss
        try:
            s = rig.wait(lambda s: s.state == "RTH" and s.mission_kind == "RTH", 40, "the planned return home")
        finally:
            rig.link.resume()
        n = len(rig.observer.wait_report(s.mission_id).points)     # a standby return comes in two uploads
        wait_until(lambda: [u["count"] for u in rig.sil_events("mission_uploaded")[uploads:]][-1:] == [n], 20,
                   "the whole return path on the autopilot")
        assert not rig.sil_events("crash")


@pytest.mark.parametrize("keep", [True, False], ids=["with_dataman", "without_dataman"])
def test_row9_autopilot_restart_mid_mission_gets_the_mission_back_at_its_item(tmp_path, keep) -> None:
    rig, bundle = rig_for(tmp_path)
    with rig:
        plan = east_plan(bundle, x0=-5000.0, x1=8000.0)
        rig.fly(plan)
        s = rig.wait(lambda s: s.mission_current_seq >= 8, 60, "progress along the plan")
        t0 = time.monotonic()
        rig.restart_sil(keep_mission=keep)
        k = max(e["seq"] for e in rig.sil_events("item_reached")) + 1       # the item it was flying to
        assert rig.sil_status()["mode"] == "AUTO.LOITER"                   # back in Hold, as PX4 after a reboot
        wait_until(lambda: rig.sil_status()["mode"] == "AUTO.MISSION", 30, "the mission flown again", period_s=0.2)
        print(f"mission flown again {time.monotonic() - t0:.2f} s after the restart (item {k})")
        booted = rig.sil_events("mission_uploaded", since_boot=True)
        if keep:
            assert not booted                                             # kept: the dataman had it
        else:
            assert [u["count"] for u in booted] == [len(plan.local_path)]       # uploaded again, then set
            assert rig.sil_events("current_set", since_boot=True)[0]["seq"] >= k  # to its item before the start
        wait_until(lambda: rig.sil_events("item_reached", since_boot=True), 30, "an item reached after the restart")
        first = rig.sil_events("item_reached", since_boot=True)[0]["seq"]
        assert first >= k, (first, k)                                      # never back to an earlier item
        s = rig.wait(lambda s: s.state == "MISSION" and s.mission_current_seq > k, 20, "the daemon following it")
        assert s.plan_id == plan.plan_id
        assert rig.daemon_events("autopilot_restarted")
        assert not rig.sil_events("crash")


def test_row11_goto_path_above_the_mission_capacity_never_uploaded(tmp_path) -> None:
    cap = 60
    rig, bundle = rig_for(tmp_path, limits={"max_mission_items": cap})
    with rig:
        plan = east_plan(bundle, x0=-5000.0, x1=8000.0, spacing=250.0)     # 53 points
        rig.fly(plan)
        target = lla(2000.0, 7000.0, CRUISE_M)                               # ~9 km: ~90 points at 100 m
        r = rig.command(f"goto {target.lat_deg},{target.lon_deg},{CRUISE_M},0")
        assert r.accepted, r.reason
        s = rig.wait(lambda s: s.state in ("RTH", "NAIVE_RTL"), 60, "the escalation")
        too_large = rig.daemon_events("mission_too_large")
        assert too_large and too_large[0]["kind"] == "GOTO" and too_large[0]["n_items"] > cap
        counts = [u["count"] for u in rig.sil_events("mission_uploaded") if u["mission_type"] == "mission"]
        assert counts and max(counts) <= cap, counts
        print(f"goto of {too_large[0]['n_items']} points refused; {s.state}: {s.reason}; uploads {counts}")
        assert not rig.sil_events("crash")
