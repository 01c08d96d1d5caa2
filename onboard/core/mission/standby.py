"""The standby return home: a verified return path kept ready before the ground link drops.

The return home after a link loss (5.7.2, 5.7.3) used to be planned when the link was declared
LOST: the LPP's budget (up to ~1 s) plus the upload sat between LOST and the return mission
running on the autopilot. Here the return is planned in the planner's idle time instead, and on
LOST it is flown at once when still valid (`fly`); otherwise the core plans it as before.

A standby is a return from a *junction*: the mission item about ``lead_s`` (3 x the core's
``lookahead_s``) ahead of the aircraft along the mission it flies; the LPP plans from the
junction's position and the heading of the leg into it to the home pose (eq. 4.16 with w_1^L the
junction). The return mission is the mission from the item being flown to up to the junction,
then the standby path, so the aircraft never leaves a verified path; its straight, non-descending
stretches are flown as single legs (`geometry.thin_straights`: fewer items, a faster upload), and
the part up to the junction (+ one item) is uploaded and flown first while the rest uploads
(`model.UploadMission.first_part`): a few items, but kilometres of flight.

Rules (pure; the core calls `maybe_plan` on every tick, `on_result` for planner results and
`fly` on LOST):

- A standby is planned, with half the planning budget, only in MISSION with a trusted position
  (`faults.position_stale`: not on a lost GPS or frozen telemetry) while no other request
  runs or waits (it never delays a re-plan; a new request of the core supersedes it in the
  planner service), when there is none, when the mission or the map changed, or when the
  aircraft is less than 1.5 x ``lookahead_s`` of flight from the junction. A missing result is
  given up after 5 budgets.
- A result is kept when `policy.PlanningPolicy.path_problem` finds nothing (solved, reaches home,
  free on the current map) and the mission and the map are still the ones it was planned for.
- On LOST it is flown when the position is trusted, the mission and the map are unchanged, the aircraft is at least
  ``min_lead_s`` (0.5 x ``lookahead_s``) from the junction (the upload must finish before it), and
  the whole return mission is free on the current map (checked again, exactly).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

from shared.plan import GeoPoint, Waypoint
from onboard.core.mission import geometry as geo
from onboard.core.mission.faults import position_stale
from onboard.core.mission.model import (Mission, MissionKind, MissionState, PlanKind, PlannerResult,
                                        RequestPlanning)

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

S = MissionState
LEAD_X = 3.0          # junction: this many look-ahead times ahead
REFRESH_X = 1.5       # re-plan when the aircraft is closer to the junction than this
MIN_LEAD_X = 0.5      # fly it on LOST only when at least this far from the junction
GIVE_UP_BUDGETS = 5.0
BUDGET_X = 0.5        # a standby query gets half the core's planning budget: it is not urgent, and
                      # a shorter query leaves the worker (and the CPU) to the core's own requests
CRUISE_MPS = 22.0     # Twin Stratos cruise airspeed (Tab. 5.5): look-ahead seconds -> metres
THIN_TOL_M = 5.0      # chord tolerance of the return's single legs (<< the 100 m margins; the
                      # thinned mission is the one checked on the map)


@dataclass(frozen=True)
class Ready:
    """A verified return from item ``junction`` of mission ``mission_id`` on map ``map_id``."""

    mission_id: str
    map_id: str
    junction: int
    path: tuple[GeoPoint, ...]


@dataclass(frozen=True)
class Pending:
    request_id: int
    mission_id: str
    map_id: str
    junction: int
    asked_ns: int


class StandbyReturn:
    """The standby return of one core (at most one ready, at most one being planned)."""

    def __init__(self) -> None:
        self.ready: Ready | None = None
        self.pending: Pending | None = None


def along_m(core: MissionCore, junction: int) -> float | None:
    """Metres of mission from the aircraft to item ``junction`` (None without a position or
    progress on this mission, or when the junction is behind the item being flown to)."""
    v, m, seq = core.vehicle, core.mission, core.current_seq
    if v.pose is None or m is None or not 0 <= seq <= junction < len(m.points):
        return None
    d = geo.horizontal_distance_m(v.pose, m.points[seq])
    for k in range(seq, junction):
        d += geo.horizontal_distance_m(m.points[k], m.points[k + 1])
    return d


def _junction(core: MissionCore, lead_m: float) -> int | None:
    """The first mission item at least ``lead_m`` of mission ahead of the aircraft."""
    m, seq, v = core.mission, core.current_seq, core.vehicle
    if m is None or v.pose is None or not 0 <= seq < len(m.points):
        return None
    d = geo.horizontal_distance_m(v.pose, m.points[seq])
    for k in range(seq, len(m.points) - 1):
        if d >= lead_m and k >= 1:
            return k
        d += geo.horizontal_distance_m(m.points[k], m.points[k + 1])
    return None


def _lead_m(core: MissionCore, factor: float) -> float:
    return factor * core.cfg.lookahead_s * CRUISE_MPS


def _valid(core: MissionCore, r: Ready | Pending) -> bool:
    return (core.mission is not None and r.mission_id == core.mission.mission_id
            and r.map_id == core.map_bundle_id)


def maybe_plan(core: MissionCore) -> None:
    """Plan a standby return if one is due (see the module docstring); called on every tick."""
    sb, v, m = core.standby, core.vehicle, core.mission
    if not core.cfg.standby_rth:
        return
    if sb.pending is not None:
        if core.now_ns - sb.pending.asked_ns < GIVE_UP_BUDGETS * core.cfg.planner_budget_s * 1e9:
            return
        sb.pending = None                      # superseded in the planner service: no result comes
    if (core.state is not S.MISSION or core.planning or core.policy.retry is not None or m is None
            or position_stale(core)
            or v.flight_mode != "MISSION" or v.mission_total != len(m.points) or core.checker is None):
        return
    if sb.ready is not None and _valid(core, sb.ready):
        left = along_m(core, sb.ready.junction)
        if left is not None and left >= _lead_m(core, REFRESH_X):
            return
    j = _junction(core, _lead_m(core, LEAD_X))
    if j is None:
        return                                 # the mission ends before: the core plans on LOST
    p, q = m.points[j - 1], m.points[j]
    start = Waypoint(q.lat_deg, q.lon_deg, q.alt_amsl_m, geo.bearing_deg(p, q))
    rid = core.new_id()
    sb.pending = Pending(rid, m.mission_id, core.map_bundle_id, j, core.now_ns)
    core.emit(RequestPlanning(rid, PlanKind.RTH, start, core.cfg.home, BUDGET_X * core.cfg.planner_budget_s))
    log.info("standby return request %d from item %d", rid, j,
             extra={"event": "standby_request", "request_id": rid, "junction": j, "start": start.to_dict()})


def on_result(core: MissionCore, ev: PlannerResult) -> bool:
    """Take the result of a standby request (True: it was one, the core ignores it)."""
    sb = core.standby
    if sb.pending is None or ev.request_id != sb.pending.request_id:
        return False
    pend, sb.pending = sb.pending, None
    problem = core.policy.path_problem(ev, core.cfg.home, core.checker)
    if problem is None and not _valid(core, pend):
        problem = "the mission or the map changed while it was planned"
    if problem is None:
        sb.ready = Ready(pend.mission_id, pend.map_id, pend.junction, ev.path)
    log.info("standby return %d %s", ev.request_id, "ready" if problem is None else f"not kept: {problem}",
             extra={"event": "standby_result", "request_id": ev.request_id, "junction": pend.junction,
                    "n_points": len(ev.path), "problem": problem})
    return True


def fly(core: MissionCore, cause: str) -> bool:
    """On LOST: fly the standby return when it is still valid (True), else leave it to the core."""
    sb, r, m = core.standby, core.standby.ready, core.mission
    if (r is None or m is None or core.state not in (S.MISSION, S.REPLANNING) or not _valid(core, r)
            or position_stale(core)):
        return False
    left = along_m(core, r.junction)
    if left is None or left < _lead_m(core, MIN_LEAD_X):
        return False
    head = geo.thin_straights(m.points[max(core.current_seq - 1, 0):r.junction] + r.path[:1], THIN_TOL_M)
    points = head + geo.thin_straights(r.path, THIN_TOL_M)[1:]
    hit = core.checker.first_collision(list(points)) if core.checker is not None else None
    if hit is not None:
        log.info("standby return not flown: point %d collides", hit,
                 extra={"event": "standby_rejected", "index": hit})
        sb.ready = None
        return False
    sb.ready = None
    core.cancel_planning()
    core.tracker.clear()
    # the mission up to the junction + one item is uploaded and flown first: few items (its
    # straights are single legs) but kilometres of flight, during which the rest uploads
    core.upload(Mission(MissionKind.RTH, points, m.plan_id), start=True, first_part=len(head) + 1)
    core.go(S.RTH, cause, f"flying the standby return home ({len(points)} points, "
                          f"{left / 1e3:.1f} km of mission to item {r.junction} first)")
    return True
