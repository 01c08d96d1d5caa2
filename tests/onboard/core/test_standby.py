"""The standby return home (`onboard.core.mission.standby`): planned in idle time, flown at once
on LOST while valid, replaced by the ordinary RTH planning when it is not."""

from __future__ import annotations

from dataclasses import replace

import pytest

from shared.plan import Command, GeoPoint
from shared.planning import PlannerStatus
from onboard.core import (CommandReceived, LinkChanged, LinkState, MapUpdated, MissionCore, MissionKind,
                          MissionState as S, PlanKind, PlannerResult, PlanReceived, RequestPlanning, Telemetry,
                          Tick, UploadMission)
from onboard.core.mission.geometry import thin_straights

from core_fixtures import DLON, HOME, LAT, LON0, BoxChecker, make_plan, vehicle


def of(step, cls):
    return [a for a in step.actions if isinstance(a, cls)]


def home_path(start_lon: float, n: int = 30) -> tuple[GeoPoint, ...]:
    """West along the plan's line, then level to home at its altitude (the fixture checker only
    blocks longitudes)."""
    return tuple(GeoPoint(LAT, start_lon + (HOME.lon_deg - start_lon) * k / (n - 1), 2000.0 - 500.0 * (k == n - 1))
                 for k in range(n))


@pytest.fixture
def sb_core(cfg, clock):
    c = MissionCore(replace(cfg, standby_rth=True), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    c.step(clock(), Telemetry(vehicle(seq=-1, total=0)))
    assert c.step(clock(), PlanReceived(make_plan())).reply.accepted
    c.step(clock(), CommandReceived(Command("start")))
    c.step(clock(1), Telemetry(vehicle(seq=5)))
    assert c.state is S.MISSION
    return c


def ready(c, clock) -> RequestPlanning:
    (req,) = of(c.step(clock(1), Tick()), RequestPlanning)
    st = c.step(clock(1), PlannerResult(req.request_id, PlannerStatus.EXACT, home_path(req.start.lon_deg)))
    assert not st.actions and c.state is S.MISSION and c.standby.ready is not None
    return req


def test_planned_in_idle_time_from_a_junction_ahead(sb_core, clock) -> None:
    st = sb_core.step(clock(1), Tick())
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.RTH and req.goal == HOME and req.budget_s == 4.0   # half the core's 8 s
    assert sb_core.state is S.MISSION and not sb_core.planning      # the core's own state is untouched
    j = sb_core.standby.pending.junction
    assert j == 8          # the first item 3 x 5 s x 22 m = 330 m of mission ahead (350 m from item 4.5)
    assert req.start.lon_deg == pytest.approx(LON0 + j * DLON) and req.start.heading_deg == pytest.approx(90.0)
    assert not of(sb_core.step(clock(1), Tick()), RequestPlanning)   # one at a time


def test_flown_at_once_on_lost(sb_core, clock) -> None:
    req = ready(sb_core, clock)
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))
    assert not of(st, RequestPlanning)                 # no planning between LOST and the upload
    (up,) = of(st, UploadMission)
    assert up.start and up.mission.kind is MissionKind.RTH and sb_core.state is S.RTH
    pts = up.mission.points
    assert pts[0] == make_plan().local_path[4]         # the mission from the item being flown to ...
    assert pts[-1] == home_path(req.start.lon_deg)[-1]  # ... then the standby path home
    path = home_path(req.start.lon_deg)
    head = thin_straights(make_plan().local_path[4:8] + path[:1], 5.0)
    assert pts == head + thin_straights(path, 5.0)[1:] and len(pts) < 4 + len(path)
    assert up.first_part == len(head) + 1 and up.current_seq < up.first_part   # flown first
    assert "standby" in sb_core.reason


def test_a_changed_map_or_a_passed_junction_falls_back_to_planning(sb_core, clock, cfg) -> None:
    ready(sb_core, clock)
    sb_core.step(clock(), MapUpdated("m2", "cc" * 32, BoxChecker()))
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.RTH and sb_core.state is S.RTH_PLANNING and not of(st, UploadMission)


def test_not_flown_when_the_aircraft_reached_the_junction(sb_core, clock) -> None:
    ready(sb_core, clock)
    sb_core.step(clock(1), Telemetry(vehicle(seq=9)))   # past the junction: too late for it
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))
    assert of(st, RequestPlanning) and sb_core.state is S.RTH_PLANNING


def test_not_flown_when_the_return_collides_on_the_current_map(sb_core, clock) -> None:
    ready(sb_core, clock)
    sb_core.checker.boxes.append((LON0 + 7.9 * DLON, LON0 + 8.1 * DLON))   # at the junction, same map id
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))
    assert of(st, RequestPlanning) and not of(st, UploadMission) and sb_core.standby.ready is None


def test_a_standby_never_delays_the_cores_own_requests(sb_core, clock) -> None:
    (sreq,) = of(sb_core.step(clock(1), Tick()), RequestPlanning)
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))       # nothing ready yet: plan home now
    (rreq,) = of(st, RequestPlanning)
    assert rreq.request_id != sreq.request_id and sb_core.state is S.RTH_PLANNING
    # the standby's late result is its own (never judged as the core's), the RTH's is flown
    assert not sb_core.step(clock(1), PlannerResult(sreq.request_id, PlannerStatus.CANCELLED, ())).actions
    st = sb_core.step(clock(1), PlannerResult(rreq.request_id, PlannerStatus.EXACT, home_path(rreq.start.lon_deg)))
    (up,) = of(st, UploadMission)
    assert up.mission.kind is MissionKind.RTH and sb_core.state is S.RTH


def test_thin_straights_keeps_turns_and_descents() -> None:
    level = [GeoPoint(LAT, LON0 + i * DLON, 2000.0) for i in range(20)]
    climb = [GeoPoint(LAT, LON0 + i * DLON, 2000.0 + 3.5 * i) for i in range(20)]
    down = [GeoPoint(LAT, LON0 + i * DLON, 2000.0 - 20.0 * i) for i in range(20)]
    turn = [GeoPoint(LAT + 0.0009 * k, LON0 + 19 * DLON, 2000.0) for k in range(1, 6)]
    assert thin_straights(level) == (level[0], level[-1])
    assert thin_straights(climb) == (climb[0], climb[-1])
    assert thin_straights(down) == tuple(down)             # a long descending leg would be flown below it
    assert thin_straights(level + turn) == (level[0], level[-1], turn[-1])
    assert thin_straights(level[:2]) == tuple(level[:2])


def test_an_upload_with_a_first_part_flies_it_first_then_the_whole_list() -> None:
    import asyncio
    from shared.plan import Pose
    from onboard.adapters.autopilot import FakeAutopilot
    from onboard.core import Mission
    from onboard.services.autopilot import AutopilotService

    pts = tuple(GeoPoint(LAT, LON0 + i * DLON, 2000.0) for i in range(12))
    ap = FakeAutopilot(Pose(LAT, LON0, 2000.0, 90.0, 22.0, 0.0))
    svc = AutopilotService(ap, lambda ev: None)
    asyncio.run(svc._execute(UploadMission(1, Mission(MissionKind.RTH, pts, "p"), True, 1, first_part=4)))
    uploads = [c for c in ap.calls if c[0] == "upload_mission"]
    assert [c[1][0] for c in uploads] == [4, 12] and ap.mission == list(pts)


def test_nothing_planned_or_flown_on_an_untrusted_position(sb_core, clock) -> None:
    ready(sb_core, clock)
    sb_core.faults.frozen = True                       # frozen telemetry: the pose is not the aircraft's
    sb_core.standby.ready = None
    assert not of(sb_core.step(clock(1), Tick()), RequestPlanning) and sb_core.standby.ready is None
    sb_core.faults.frozen = False
    ready(sb_core, clock)
    sb_core.faults.gps_lost = True
    st = sb_core.step(clock(1), LinkChanged(LinkState.LOST))
    assert not of(st, UploadMission) and sb_core.state is not S.RTH   # the core's RTH waits for a position
