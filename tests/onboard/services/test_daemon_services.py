"""The services wired by the Supervisor, with fakes: map upload, plan, start, replan, RTH, restart."""

from __future__ import annotations

import json

import pytest

from shared.plan import Command, Pose, generate_private_key
from shared.planning import PlannerStatus
from onboard.adapters.planner import FakePlanner

from daemon_harness import Daemon, make_gcs, until, write_config
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla


@pytest.fixture
def setup(tmp_path):
    key = generate_private_key()
    cfg = write_config(tmp_path, key)
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "free.bundle")
    start = lla(-6000, 0, CRUISE_M)
    pose = Pose(start.lat_deg, start.lon_deg, CRUISE_M, 90.0, 22.0)
    return tmp_path, key, cfg, bundle, bpath, pose


async def fly_plan(d: Daemon, gcs, bundle, bpath, plan=None):
    r = await gcs.push_map(bpath)
    assert r.accepted and r.detail["complete"], r
    await until(lambda: d.sup.core.map_bundle_id == bundle.bundle_id, what="map active")
    plan = plan or east_plan(bundle)
    r = await gcs.plan(plan)
    assert r.accepted, r.reason
    await until(lambda: d.autopilot.mission and d.autopilot.vehicle.mission_total == len(plan.local_path),
                what="mission uploaded")
    assert d.autopilot.vehicle.flight_mode != "MISSION"          # waits for "start"
    r = await gcs.cmd("start")
    assert r.accepted, r.reason
    await until(lambda: d.autopilot.vehicle.flight_mode == "MISSION", what="mission started")
    return plan


async def test_map_plan_start_and_status(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        await until(lambda: d.link.statuses and d.status()["autopilot_connected"], what="status")
        s = d.status()
        assert s["state"] == "IDLE" and s["autopilot_connected"] is True
        r = await gcs.plan(east_plan(bundle))
        assert not r.accepted and "no map" in r.reason
        plan = await fly_plan(d, gcs, bundle, bpath)
        await until(lambda: d.sup.core.current_seq >= 3, what="progress")
        await until(lambda: d.status().get("plan_id") == plan.plan_id and d.status()["state"] == "MISSION",
                    what="status shows the mission")
    # Persisted: map in the cache, state on disk.
    state = json.loads((tmp / "cache" / "state.json").read_text())["snapshot"]
    assert state["plan"]["plan_id"] == plan.plan_id and state["current_seq"] >= 3
    assert (tmp / "cache" / "maps" / f"{bundle.bundle_id}.bundle").is_file()


async def test_status_and_mission_report_are_what_the_core_published(setup) -> None:
    """The ground sees the core's published status (state, mission id and kind) and, when the
    mission changes, a report of its points; the telemetry task reads only the published status."""
    from shared.plan.codec import decode
    from onboard.core import MissionStatus
    from onboard.services.mission import MissionService
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose) as d:
        assert isinstance(d.sup.telemetry.source, MissionService)
        assert isinstance(d.sup.mission.status, MissionStatus)
        gcs = make_gcs(d, key)
        plan = await fly_plan(d, gcs, bundle, bpath)
        await until(lambda: d.status().get("state") == "MISSION" and d.link.missions, what="mission report")
        s, report = d.status(), decode("mission", d.link.missions[-1])
        published = d.sup.mission.status
        assert s["mission_id"] == report.mission_id == published.mission_id == d.sup.core.mission.mission_id
        assert s["mission_kind"] == report.kind == "PLAN" and report.plan_id == plan.plan_id
        assert report.points == plan.local_path and report.map_bundle_id == bundle.bundle_id
        assert published.state.value == "MISSION" and published.plan_id == plan.plan_id


async def test_rejects_bad_signature_and_replay(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose) as d:
        stranger = make_gcs(d, generate_private_key())
        r = await stranger.cmd("hold")
        assert not r.accepted and r.reason.startswith("unknown_key")
        gcs = make_gcs(d, key)
        wire = gcs.signer.sign(Command("hold"))
        first = json.loads(await gcs.side.request("cmd", wire))
        again = json.loads(await gcs.side.request("cmd", wire))
        assert "IDLE" in first["reason"] and again["reason"].startswith("replayed_seq")
        r = await gcs.send("plan", Command("hold"))
        assert not r.accepted and r.reason.startswith("wrong_kind")


class DetourPlanner(FakePlanner):
    """Straight lines start -> (2000, 2500) -> (3600, 2500) -> goal: around the NFZ x 2500-3000, |y| <= 1500 m."""

    async def plan(self, start, goal, budget_s):
        self.requests.append((start, goal, budget_s))
        from onboard.adapters.planner import PlanOutcome
        from onboard_fixtures import FRAME
        a = FRAME.map_from_lla(start.lat_deg, start.lon_deg, start.alt_amsl_m)[0]
        b = FRAME.map_from_lla(goal.lat_deg, goal.lon_deg, goal.alt_amsl_m)[0]
        corners = [a[:2], (2000.0, 2500.0), (3600.0, 2500.0), b[:2]]
        pts = []
        for (x0, y0), (x1, y1) in zip(corners, corners[1:]):
            pts += [lla(x0 + (x1 - x0) * k / 20, y0 + (y1 - y0) * k / 20, CRUISE_M) for k in range(20)]
        pts.append(goal.point)
        pts[-1] = goal.point
        return PlanOutcome(PlannerStatus.EXACT, tuple(pts))


async def test_map_update_replans_around_new_nfz(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose, planner=DetourPlanner()) as d:
        gcs = make_gcs(d, key)
        await fly_plan(d, gcs, bundle, bpath)
        # The new map has a no-fly band across x in [2500, 3000] m.
        nfz = flat_bundle(nfz_east_m=(2500.0, 3000.0), nfz_half_width_m=1500.0)
        npath = nfz.save(tmp / "nfz.bundle")
        n_before = len(d.planner.requests)
        r = await gcs.push_map(npath)
        assert r.accepted and r.detail["complete"]
        await until(lambda: len(d.planner.requests) > n_before, what="replan request")
        start, goal, _ = d.planner.requests[-1]
        # The goal is the first global waypoint beyond the band (x = 4000 m), not the one inside it.
        g = lla(4000, 0, CRUISE_M)
        assert abs(goal.lon_deg - g.lon_deg) < 1e-6
        await until(lambda: d.sup.core.state.value == "MISSION" and d.sup.core.mission.kind.value == "REPLAN",
                    what="mission swapped")
        assert d.autopilot.vehicle.flight_mode == "MISSION"


async def test_link_loss_flies_planned_rth(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        gcs.hold_link()
        await fly_plan(d, gcs, bundle, bpath)
        await gcs.release_link()
        await until(lambda: d.sup.core.state.value == "RTH", timeout_s=5, what="RTH")
        goal = d.planner.requests[-1][1]
        assert goal == d.cfg.home
        assert d.autopilot.vehicle.flight_mode == "MISSION"
        await until(lambda: d.status()["gcs_link"] == "lost", timeout_s=2, what="status shows the link lost")


async def test_planner_failure_holds_then_naive_rtl(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    planner = FakePlanner(script=[PlannerStatus.TIMEOUT] * 10)
    async with Daemon(cfg, pose, planner=planner) as d:
        gcs = make_gcs(d, key)
        await fly_plan(d, gcs, bundle, bpath)
        r = await gcs.cmd("rth")
        assert r.accepted
        await until(lambda: ("hold", pytest.approx(CRUISE_M, abs=5)) in d.autopilot.calls or
                    any(c[0] == "hold" for c in d.autopilot.calls), what="hold")
        await until(lambda: d.autopilot.vehicle.flight_mode == "RETURN_TO_LAUNCH", timeout_s=5, what="naive RTL")
        assert d.sup.core.state.value == "NAIVE_RTL"


async def test_restart_resumes_same_mission(setup) -> None:
    tmp, key, cfg, bundle, bpath, pose = setup
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        plan = await fly_plan(d, gcs, bundle, bpath)
        old_wire = gcs.signer.sign(Command("hold"))
        await gcs.side.request("cmd", gcs.signer.sign(Command("resume")))
        await until(lambda: d.sup.core.current_seq >= 3, what="progress")
        ap_mission = list(d.autopilot.mission)
        pose2 = d.autopilot.vehicle.pose
        seq = d.sup.core.current_seq
    # Restart with an autopilot that still flies the same mission.
    d2 = Daemon(cfg, pose2)
    d2.autopilot.mission = ap_mission
    d2.autopilot.vehicle = d2.autopilot.vehicle.__class__(
        connected=True, pose=pose2, flight_mode="MISSION", armed=True, in_air=True,
        mission_current_seq=seq + 1, mission_total=len(ap_mission))
    async with d2:
        assert d2.sup.core.state.value == "MISSION" and d2.sup.core.plan.plan_id == plan.plan_id
        await until(lambda: any(c[0] == "ensure_mission" for c in d2.autopilot.calls), what="ensure")
        (call,) = [c for c in d2.autopilot.calls if c[0] == "ensure_mission"]
        assert call[1][3] is True                        # same mission kept
        assert not any(c[0] == "upload_mission" for c in d2.autopilot.calls)
        assert d2.sup.core.map_bundle_id == bundle.bundle_id
        await until(lambda: d2.sup.core.checker is not None, what="cached map reloaded")
        # The replay table survived the restart: an older signed message is refused.
        r = json.loads(await d2.link.gcs_side().request("cmd", old_wire))
        assert not r["accepted"] and r["reason"].startswith("replayed_seq")


async def test_link_loss_rth_with_real_lpp(tmp_path) -> None:
    """The real LPP worker (OMPL) plans the return home around an NFZ between the aircraft and home
    (home lies ahead, east, beyond a no-fly band across the straight line)."""
    from onboard.adapters.planner import LppPlanner
    from onboard.core.checker import ObstacleChecker
    from onboard.core.mission.geometry import distance_m
    from shared.flight import TWIN_STRATOS_ENVELOPE
    key = generate_private_key()
    cfg = write_config(tmp_path, key, home_xy_m=(4000.0, 0.0), home_heading_deg=90.0, budget_s=4, max_attempts=3)
    bundle = flat_bundle(nfz_east_m=(0.0, 500.0), nfz_half_width_m=1500.0)
    bpath = bundle.save(tmp_path / "nfz.bundle")
    start = lla(-6000, 0, CRUISE_M)
    async with Daemon(cfg, Pose(start.lat_deg, start.lon_deg, CRUISE_M, 90.0, 22.0), planner=LppPlanner(),
                      time_scale=5.0) as d:
        gcs = make_gcs(d, key)
        gcs.hold_link()
        await fly_plan(d, gcs, bundle, bpath, plan=east_plan(bundle, x1=-1500.0))
        await gcs.release_link()
        await until(lambda: d.sup.core.state.value == "RTH", timeout_s=25, what="RTH planned by the LPP")
        path = d.sup.core.mission.points
        checker = ObstacleChecker.from_bundle(bundle, TWIN_STRATOS_ENVELOPE)
        assert checker.first_collision(list(path)) is None
        assert distance_m(path[-1], d.cfg.home) < 50.0
        assert d.autopilot.mission == list(path) and d.autopilot.vehicle.flight_mode == "MISSION"
