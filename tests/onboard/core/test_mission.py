"""Mission state machine with a fake clock: every behaviour of issue 7."""

from __future__ import annotations

import logging
from dataclasses import replace

import pytest

from shared.plan import Command, GeoPoint, Waypoint
from shared.planning import PlannerStatus
from onboard.core import (ActionDone, CancelPlanning, CommandReceived, EnsureMission, HoldPosition, LinkChanged,
                          LinkState, MapUpdated, MissionCore, MissionKind, MissionState as S, NaiveRtl, Persist,
                          PlanKind, PlannerResult, PlanReceived, RequestPlanning, SetCurrentItem, StartMission,
                          Telemetry, Tick, UploadMission)
from onboard.core.mission.geometry import horizontal_distance_m

from core_fixtures import DLON, HOME, LAT, LON0, BoxChecker, make_plan, vehicle


def of(step, cls):
    return [a for a in step.actions if isinstance(a, cls)]


def path_to(goal: Waypoint, start_lon: float, n: int = 5) -> tuple[GeoPoint, ...]:
    return tuple(GeoPoint(LAT + (goal.lat_deg - LAT) * k / (n - 1),
                          start_lon + (goal.lon_deg - start_lon) * k / (n - 1), goal.alt_amsl_m) for k in range(n))


def flying(core, clock):
    plan = make_plan()
    st = core.step(clock(), PlanReceived(plan))
    assert st.reply.accepted
    core.step(clock(), CommandReceived(Command("start")))
    core.step(clock(1), Telemetry(vehicle(seq=5)))
    assert core.state is S.MISSION
    return plan


def test_plan_needs_map_and_matching_bundle(cfg, clock) -> None:
    c = MissionCore(cfg, clock())
    r = c.step(clock(), PlanReceived(make_plan())).reply
    assert not r.accepted and "no map" in r.reason
    c.step(clock(), MapUpdated("other", "bb" * 32, BoxChecker()))
    r = c.step(clock(), PlanReceived(make_plan())).reply
    assert not r.accepted and "plan.map_bundle_id" in r.reason and "other" in r.reason
    assert c.state is S.IDLE and c.plan is None


def test_blocked_plan_rejected_with_index(cfg, clock) -> None:
    c = MissionCore(cfg, clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker([(LON0 + 9.5 * DLON, LON0 + 10.5 * DLON)])))
    st = c.step(clock(), PlanReceived(make_plan()))
    assert not st.reply.accepted and "plan.local_path[10]" in st.reply.reason
    assert [type(a).__name__ for a in st.actions] == ["Notify"] and c.state is S.IDLE   # told, nothing done
    assert st.actions[0].text.startswith("TS: plan rejected: plan.local_path[10]")


def test_accept_upload_then_start(core, clock, caplog) -> None:
    caplog.set_level(logging.INFO, logger="onboard.core.mission")
    plan = make_plan()
    st = core.step(clock(), PlanReceived(plan))
    assert st.reply.accepted and st.reply.detail["plan_id"] == plan.plan_id
    (up,) = of(st, UploadMission)
    assert up.start is False and up.mission.points == plan.local_path and up.mission.kind is MissionKind.PLAN
    assert core.state is S.READY and of(st, Persist)
    # Same plan again: acknowledged, nothing uploaded.
    st = core.step(clock(), PlanReceived(plan))
    assert st.reply.accepted and "already" in st.reply.reason and st.actions == ()
    # An older version of the same scenario is refused.
    core.plan = make_plan(version=5)
    r = core.step(clock(), PlanReceived(make_plan(version=2, alt=2100))).reply
    assert not r.accepted and "plan.version" in r.reason
    core.plan = plan
    st = core.step(clock(), CommandReceived(Command("start")))
    assert st.reply.accepted and of(st, StartMission) and core.state is S.MISSION
    recs = [r for r in caplog.records if getattr(r, "event", None) == "transition"]
    assert [(r.__dict__["from"], r.to) for r in recs] == [("IDLE", "READY"), ("READY", "MISSION")]


def test_commands_rejected_when_not_flying(core, clock) -> None:
    for cmd in ("start", "rth", "hold", "resume", "replan"):
        r = core.step(clock(), CommandReceived(Command(cmd))).reply
        assert not r.accepted and "command.kind" in r.reason and "IDLE" in r.reason


def test_progress_and_completion(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(1), Telemetry(vehicle(seq=6)))
    assert core.current_seq == 6 and of(st, Persist)
    assert core.step(clock(1), Telemetry(vehicle(seq=6))).actions == ()      # no change, no persist
    core.step(clock(1), Telemetry(vehicle(seq=49, finished=True)))
    assert core.state is S.COMPLETE


def test_map_update_blocks_path_replans_to_next_free_waypoint(core, clock) -> None:
    flying(core, clock)
    # New map: an NFZ around global waypoint 2 (local index 20): the next free one is waypoint 3 (index 30).
    checker = BoxChecker([(LON0 + 18.5 * DLON, LON0 + 21.5 * DLON)])
    st = core.step(clock(), MapUpdated("m2", "cc" * 32, checker))
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.REPLAN and core.state is S.REPLANNING
    assert req.goal.lon_deg == LON0 + 30 * DLON
    pose_lon = LON0 + 4.5 * DLON
    ahead = horizontal_distance_m(req.start, GeoPoint(LAT, pose_lon, 2000))
    assert 105 < ahead < 115                       # 5 s at 22 m/s ahead of the pose
    assert not of(st, UploadMission)               # keeps flying the old mission meanwhile
    path = path_to(req.goal, req.start.lon_deg)
    st = core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path))
    (up,) = of(st, UploadMission)
    assert up.start and up.mission.kind is MissionKind.REPLAN
    assert up.mission.points[:5] == path and len(up.mission.points) == 5 + 19   # + plan after index 30
    assert core.state is S.MISSION and core.current_seq == 0


def test_mission_report_names_the_map_the_mission_was_made_on(core, clock) -> None:
    # the mission of map m1 keeps flying while the re-plan on m2 runs: its report still says m1
    # (the end-to-end analysis counts a mission's NCOL on the map of its report)
    from onboard.services.telemetry import build_mission_report
    flying(core, clock)
    st = core.step(clock(), MapUpdated("m2", "cc" * 32, BoxChecker([(LON0 + 18.5 * DLON, LON0 + 21.5 * DLON)])))
    (req,) = of(st, RequestPlanning)
    assert core.status.map_bundle_id == "m2"
    assert build_mission_report("ts1", core.status, 0).map_bundle_id == "m1"
    core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(req.goal, req.start.lon_deg)))
    assert core.status.mission_kind is MissionKind.REPLAN
    assert build_mission_report("ts1", core.status, 0).map_bundle_id == "m2"


def test_map_update_with_free_path_changes_nothing(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(), MapUpdated("m2", "cc" * 32, BoxChecker([(LON0 - 1, LON0 - 0.5)])))
    assert not of(st, RequestPlanning) and not of(st, UploadMission) and core.state is S.MISSION
    assert core.map_bundle_id == "m2"


def test_link_lost_plans_rth_and_flies_it(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(), LinkChanged(LinkState.LOST))
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.RTH and req.goal == HOME and core.state is S.RTH_PLANNING
    st = core.step(clock(3), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(HOME, req.start.lon_deg)))
    (up,) = of(st, UploadMission)
    assert up.mission.kind is MissionKind.RTH and up.start and core.state is S.RTH
    core.step(clock(1), LinkChanged(LinkState.UP))
    assert core.state is S.RTH                      # link back: keep going home until told otherwise
    core.step(clock(60), Telemetry(vehicle(seq=4, total=5, finished=True)))
    assert core.state is S.HOME


def test_link_lost_on_ground_does_nothing(core, clock) -> None:
    core.step(clock(), PlanReceived(make_plan()))
    st = core.step(clock(), LinkChanged(LinkState.LOST))
    assert not of(st, RequestPlanning) and core.state is S.READY


def test_planner_failure_holds_retries_then_naive_rtl(core, clock) -> None:
    flying(core, clock)
    req = of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)[0]
    st = core.step(clock(8), PlannerResult(req.request_id, PlannerStatus.TIMEOUT))
    (hold,) = of(st, HoldPosition)
    assert hold.alt_amsl_m == 2000.0 and core.state is S.HOLD and "retry" in core.reason
    assert not of(core.step(clock(4), Tick()), RequestPlanning)           # before retry_s
    st = core.step(clock(1), Tick())
    (req2,) = of(st, RequestPlanning)
    assert req2.kind is PlanKind.RTH and core.state is S.HOLD
    st = core.step(clock(8), PlannerResult(req2.request_id, PlannerStatus.INVALID_START))
    assert not of(st, HoldPosition)                                      # already holding: no spam
    req3 = of(core.step(clock(5), Tick()), RequestPlanning)[0]
    st = core.step(clock(8), PlannerResult(req3.request_id, PlannerStatus.TIMEOUT))
    assert of(st, NaiveRtl) and core.state is S.NAIVE_RTL and "last resort" in core.reason


def test_hold_altitude_is_safe(core, clock) -> None:
    flying(core, clock)
    core.checker = BoxChecker(min_alt_m=2300.0)
    st = core.step(clock(), CommandReceived(Command("hold")))
    assert of(st, HoldPosition)[0].alt_amsl_m == 2300.0


def test_replan_failures_escalate_to_rth(core, clock) -> None:
    flying(core, clock)
    req = of(core.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)[0]
    for _ in range(2):
        core.step(clock(8), PlannerResult(req.request_id, PlannerStatus.TIMEOUT))
        req = of(core.step(clock(5), Tick()), RequestPlanning)[0]
        assert req.kind is PlanKind.REPLAN
    st = core.step(clock(8), PlannerResult(req.request_id, PlannerStatus.TIMEOUT))
    (rth,) = of(st, RequestPlanning)
    assert rth.kind is PlanKind.RTH and core.state is S.RTH_PLANNING


def test_invalid_goal_moves_to_next_waypoint(core, clock) -> None:
    flying(core, clock)
    req = of(core.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)[0]
    assert req.goal.lon_deg == LON0 + 10 * DLON
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.INVALID_GOAL))
    (req2,) = of(st, RequestPlanning)
    assert req2.goal.lon_deg == LON0 + 20 * DLON and not of(st, HoldPosition)


def test_bad_paths_are_failures(core, clock) -> None:
    flying(core, clock)
    req = of(core.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)[0]
    far = path_to(Waypoint(LAT, req.goal.lon_deg - 5 * DLON, 2000, 90), req.start.lon_deg)
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.APPROXIMATE, far))
    assert of(st, HoldPosition) and "m from the goal" in core.reason
    req = of(core.step(clock(5), Tick()), RequestPlanning)[0]
    core.checker = BoxChecker([(req.start.lon_deg + DLON, req.start.lon_deg + 2 * DLON)])
    core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(req.goal, req.start.lon_deg, 20)))
    assert "collides" in core.reason and core.state is S.HOLD


def test_stale_result_ignored_and_new_request_cancels_old(core, clock) -> None:
    flying(core, clock)
    req = of(core.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)[0]
    st = core.step(clock(), CommandReceived(Command("rth")))
    assert of(st, CancelPlanning)[0].request_id == req.request_id
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(req.goal, req.start.lon_deg)))
    assert st.actions == () and core.state is S.RTH_PLANNING


def test_hold_resume_goto_set_goal(core, clock) -> None:
    flying(core, clock)
    core.step(clock(), CommandReceived(Command("hold")))
    assert core.state is S.HOLD
    st = core.step(clock(), CommandReceived(Command("resume")))
    assert of(st, StartMission) and core.state is S.MISSION
    target = Waypoint(LAT + 0.01, LON0, 2000, 0)
    st = core.step(clock(), CommandReceived(Command("goto", target)))
    req = of(st, RequestPlanning)[0]
    assert req.kind is PlanKind.GOTO and req.goal == target
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(target, req.start.lon_deg)))
    assert core.state is S.GOTO and of(st, UploadMission)[0].mission.kind is MissionKind.GOTO
    core.step(clock(30), Telemetry(vehicle(seq=4, total=5, finished=True)))
    assert core.state is S.HOLD
    goal = Waypoint(LAT, LON0 + 40 * DLON, 1900, 90)
    st = core.step(clock(), CommandReceived(Command("set_goal", goal)))
    req = of(st, RequestPlanning)[0]
    assert req.kind is PlanKind.REPLAN and req.goal == goal and st.reply.accepted
    path = path_to(goal, req.start.lon_deg)
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, path))
    assert of(st, UploadMission)[0].mission.points == path        # nothing of the old mission appended
    assert core.state is S.MISSION
    blocked = BoxChecker([(LON0 + 39 * DLON, LON0 + 41 * DLON)])
    core.checker = blocked
    r = core.step(clock(), CommandReceived(Command("set_goal", goal))).reply
    assert not r.accepted and "command.target" in r.reason


def test_periodic_replan(cfg, clock) -> None:
    from dataclasses import replace
    c = MissionCore(replace(cfg, replan_period_s=900.0), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    c.step(clock(), Telemetry(vehicle(seq=-1, total=0)))
    flying(c, clock)
    assert not of(c.step(clock(898), Tick()), RequestPlanning)
    assert not of(c.step(clock(0.5), Tick()), RequestPlanning)
    assert of(c.step(clock(0.5), Tick()), RequestPlanning)[0].kind is PlanKind.REPLAN


def test_deviation_triggers_replan(cfg, clock) -> None:
    from dataclasses import replace
    c = MissionCore(replace(cfg, deviation_m=200.0), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    c.step(clock(), Telemetry(vehicle(seq=-1, total=0)))
    flying(c, clock)
    v = vehicle(seq=6)
    off = Telemetry(v.__class__(**{**v.__dict__, "pose": v.pose.__class__(LAT + 0.003, v.pose.lon_deg, 2000, 90, 22, 0)}))
    st = c.step(clock(1), off)
    assert of(st, RequestPlanning) and c.state is S.REPLANNING


def test_autopilot_absent_defers_without_spam(core, clock, caplog) -> None:
    caplog.set_level(logging.WARNING, logger="onboard.core.mission")
    flying(core, clock)
    core.step(clock(), Telemetry(vehicle(seq=6, connected=False)))
    assert core.state is S.MISSION
    req = of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)[0]
    st = core.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(HOME, req.start.lon_deg)))
    assert not of(st, UploadMission) and core.state is S.RTH
    for _ in range(5):
        assert not [a for a in core.step(clock(1), Tick()).actions if not isinstance(a, Persist)]
    deferred = [r for r in caplog.records if getattr(r, "event", None) == "autopilot_deferred"]
    assert len(deferred) == 1
    st = core.step(clock(), Telemetry(vehicle(seq=0, total=5)))
    (up,) = of(st, UploadMission)
    assert up.mission.kind is MissionKind.RTH


def test_failed_upload_is_retried(core, clock) -> None:
    st = core.step(clock(), PlanReceived(make_plan()))
    up = of(st, UploadMission)[0]
    core.step(clock(), ActionDone(up.action_id, False, "TIMEOUT"))
    assert not of(core.step(clock(1), Tick()), UploadMission)
    (again,) = of(core.step(clock(1.5), Tick()), UploadMission)
    assert again.mission == up.mission and again.action_id != up.action_id


def test_restore_ensures_same_mission(core, cfg, clock) -> None:
    flying(core, clock)
    core.step(clock(1), Telemetry(vehicle(seq=12)))
    snap = core.snapshot()
    r = MissionCore.restore(cfg, clock(), snap)
    assert r.state is S.MISSION and r.current_seq == 12 and r.plan == core.plan
    r.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    st = r.step(clock(), Telemetry(vehicle(seq=12)))
    (ens,) = of(st, EnsureMission)
    assert ens.mission.mission_id == core.mission.mission_id and ens.current_seq == 12 and ens.start
    assert not of(st, UploadMission)


def test_restore_during_rth_planning_replans_home(core, cfg, clock) -> None:
    flying(core, clock)
    core.step(clock(), LinkChanged(LinkState.LOST))
    r = MissionCore.restore(cfg, clock(), core.snapshot())
    r.step(clock(), Telemetry(vehicle(seq=6)))
    st = r.step(clock(), Tick())
    assert of(st, RequestPlanning)[0].kind is PlanKind.RTH
    # the resumed intent is planned in RTH_PLANNING again: persisted, so a second restart (before
    # the return is flown) still plans home instead of holding for ever
    assert r.state is S.RTH_PLANNING and r.snapshot()["state"] == "RTH_PLANNING"
    r2 = MissionCore.restore(cfg, clock(), r.snapshot())
    r2.step(clock(), Telemetry(vehicle(seq=6)))
    assert of(r2.step(clock(), Tick()), RequestPlanning)[0].kind is PlanKind.RTH


def test_an_intent_waiting_for_a_position_is_persisted_as_planning(core, cfg, clock) -> None:
    flying(core, clock)
    core.step(clock(), Telemetry(replace(vehicle(seq=6), gps_ok=False)))   # GPS lost: a stale position
    st = core.step(clock(), CommandReceived(Command("rth")))
    assert not of(st, RequestPlanning) and core.state is S.RTH_PLANNING
    assert "waits for a fresh position" in core.status.reason
    assert MissionCore.restore(cfg, clock(), core.snapshot()).state is S.HOLD   # resumes to plan home


def test_rth_start_follows_the_mission_round_a_lane_end(cfg, clock) -> None:
    """At a lane end the autopilot keeps flying the mission while the return is planned: the
    start of the RTH request is on the mission ahead, not straight on (a 120 s look-ahead, as
    at a x80 SIL speed-up, put it 5 km off the path in an e2e run)."""
    from dataclasses import replace as dc_replace

    from shared.plan import Plan
    dlat = 100.0 / 111_195.0
    east = [GeoPoint(LAT, LON0 + i * DLON, 2000.0) for i in range(50)]
    back = [GeoPoint(LAT + 5 * dlat, LON0 + (49 - i) * DLON, 2000.0) for i in range(50)]
    pts = east + back
    gws = [Waypoint(LAT, LON0, 2000.0, 90.0), Waypoint(LAT + 5 * dlat, LON0, 2000.0, 270.0)]
    plan = Plan.from_dict({"version": 1, "scenario_id": "test", "map_bundle_id": "m1", "map_checksum": "aa" * 32,
                           "global_waypoints": [w.to_dict() for w in gws], "local_path": [p.to_dict() for p in pts]})
    core = MissionCore(dc_replace(cfg, lookahead_s=120.0), clock())
    core.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    core.step(clock(), PlanReceived(plan))
    core.step(clock(), CommandReceived(Command("start")))
    v = vehicle(seq=47, total=len(pts))                 # 250 m before the end of the east lane
    core.step(clock(1), Telemetry(v))
    st = core.step(clock(), LinkChanged(LinkState.LOST))
    (req,) = of(st, RequestPlanning)
    # 120 s x 22 m/s = 2640 m: 250 m to the lane end, the half turn (R_min 469 m, so wider
    # than the 500 m lane spacing), then back west, settling onto the return lane
    assert min(horizontal_distance_m(req.start, p) for p in back) < 250.0
    assert abs((req.start.heading_deg - 270.0 + 180.0) % 360.0 - 180.0) < 45.0
    assert req.start.lon_deg < LON0 + 45 * DLON          # back west, 400+ m from the lane end
    # with the autopilot not flying the mission (e.g. holding), the straight dead reckoning
    core2 = MissionCore(dc_replace(cfg, lookahead_s=120.0), clock())
    core2.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    core2.step(clock(), PlanReceived(plan))
    core2.step(clock(), CommandReceived(Command("start")))
    core2.step(clock(1), Telemetry(dc_replace(v, flight_mode="HOLD")))
    st = core2.step(clock(), LinkChanged(LinkState.LOST))
    (req2,) = of(st, RequestPlanning)
    assert req2.start.heading_deg == pytest.approx(90.0)


def test_core_chooses_the_first_item_and_checks_it_when_the_upload_is_confirmed(core, clock) -> None:
    """The core decides the first mission item (the first point still ahead of the aircraft, issue
    8) and checks it again once the autopilot confirms the upload; the adapter only sets it."""
    flying(core, clock)
    core.step(clock(1), Telemetry(vehicle(seq=5)))                  # at LON0 + 4.5 DLON, heading east
    req = of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)[0]
    path = tuple(GeoPoint(LAT, LON0 + (1 + j) * DLON, 2000.0) for j in range(10)) + (GeoPoint(HOME.lat_deg, HOME.lon_deg, HOME.alt_amsl_m),)
    (up,) = of(core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path)), UploadMission)
    assert up.start and up.current_seq == 4 and core.current_seq == 4      # points 0-3 are behind
    # the transfer took long enough for the aircraft to pass two more points
    core.step(clock(), Telemetry(vehicle(seq=0, total=len(path), lon=LON0 + 6.5 * DLON)))
    st = core.step(clock(), ActionDone(up.action_id, True))
    (cur,) = of(st, SetCurrentItem)
    assert cur.seq == 6 and core.current_seq == 6 and of(st, Persist)
    # an upload confirmed before the aircraft passed anything sets nothing more
    req = of(core.step(clock(), CommandReceived(Command("rth"))), RequestPlanning)[0]
    (up2,) = of(core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path)), UploadMission)
    assert up2.current_seq == 6
    assert not of(core.step(clock(), ActionDone(up2.action_id, True)), SetCurrentItem)


def test_plan_uploaded_on_the_ground_starts_at_item_0(core, clock) -> None:
    st = core.step(clock(), PlanReceived(make_plan()))
    (up,) = of(st, UploadMission)
    assert not up.start and up.current_seq == 0
    assert not of(core.step(clock(), ActionDone(up.action_id, True)), SetCurrentItem)
