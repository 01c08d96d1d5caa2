"""The planning policy: where a plan starts, when a planner result is good enough, what to do
when it is not (the escalation table), and the bookkeeping of the running request and its retry.

Rules:

- A request plans from the pose ``lookahead_s`` ahead (`start_pose`): along the mission the
  autopilot is flying (it keeps flying it meanwhile), else straight ahead. Eq. (4.16) starts the
  local path W^L at the UAV's state; the look-ahead makes w_1^L the state when the path arrives.
- A result is usable when its status is a solution (`solved`), the path has >= 2 points, ends
  within ``goal_tolerance_m`` of the goal and is free on the current map, free(W^L, M_o) = 1 of
  eq. (4.16) (`path_problem`).
- INVALID_GOAL on a REPLAN moves on to the next free goal (``NEXT_GOAL``); when none is left the
  aircraft returns home. Any other failure holds at a safe altitude (`geometry.hold_alt_m`) and retries
  after ``retry_s``; after ``max_plan_attempts`` failures the request escalates along `ESCALATION`.
- An intent is planned, or waits for a position, in RTH_PLANNING / REPLANNING, so it is persisted
  and a restart resumes it; a retry after failures plans while holding.
- An accepted path is flown at once (`on_result`): an RTH or GOTO path as it is; a REPLAN path
  followed by the rest of the plan after the goal it reaches, without a gap. A mission with more
  items than the autopilot holds (`checker.mission_capacity_problem`, ``max_mission_items``) is
  never uploaded: the request escalates at once (retrying would plan the same path).
"""

from __future__ import annotations

import enum
import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

from shared.plan import GeoPoint, Waypoint
from shared.planning import PlannerStatus
import onboard.core.mission.geometry as geo
from onboard.core.checker import mission_capacity_problem
from onboard.core.mission.config import CoreConfig
from onboard.core.mission.faults import on_planned_return, position_stale
from onboard.core.mission.model import (AIRBORNE, Mission, MissionKind, MissionState, NaiveRtl, PathChecker, PlanKind,
                                        PlannerResult, RequestPlanning, VehicleState)

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

S = MissionState

log = logging.getLogger(__name__)

_SOLVED = (PlannerStatus.EXACT, PlannerStatus.APPROXIMATE)


def plan_to(core: MissionCore, req: Request, cause: str) -> None:
    """Ask the planner for a path from the pose ahead (`start_pose`) to ``req.goal``, cancelling
    any running request; without a (trusted, `faults.position_stale`) position the request waits."""
    stale = position_stale(core)
    start = None if stale else start_pose(core.vehicle, core.mission, core.current_seq, core.cfg.lookahead_s)
    core.cancel_planning()
    if start is None:                      # no (trusted) position: keep the intent, try again later
        # a stale position waits retry_s; none reported yet (just restarted) the next tick
        core.policy.defer(req, core.now_ns, delay_s=None if stale else 0.0)
        reason = f"{req.kind.value} planning waits for a {'fresh ' if stale else ''}position"
    else:
        rid = core.new_id()
        core.policy.begin(rid, req, core.now_ns)
        core.emit(RequestPlanning(rid, req.kind, start, req.goal, core.cfg.planner_budget_s))
        log.info("planning request %d %s", rid, req.kind.value,
                 extra={"event": "plan_request", "request_id": rid, "kind": req.kind.value,
                        "start": start.to_dict(), "goal": req.goal.to_dict(), "attempt": req.attempts + 1})
        reason = "planning a safe return home" if req.kind is PlanKind.RTH else \
            f"planning {req.kind.value} to {req.goal.lat_deg:.5f},{req.goal.lon_deg:.5f}"
    _enter_planning(core, req, cause, reason, waiting=start is None)


def _enter_planning(core: MissionCore, req: Request, cause: str, reason: str, waiting: bool) -> None:
    """Plan (or wait for a position) in RTH_PLANNING / REPLANNING, so the intent is persisted and
    a restart resumes it (`snapshot.resume_planning`); a retry after failures keeps holding."""
    if cause == "retry" and req.attempts > 0:
        core.touch()
    elif req.kind is PlanKind.RTH or core.state in AIRBORNE:
        core.go(S.RTH_PLANNING if req.kind is PlanKind.RTH else S.REPLANNING, cause, reason)
    if waiting:
        core.machine.reason = reason


def solved(status: PlannerStatus) -> bool:
    """True for the planner statuses that carry a path to judge (the one status comparison)."""
    return status in _SOLVED


class Fallback(enum.Enum):
    """What a request that failed ``max_plan_attempts`` times turns into."""

    RTH = "RTH"              # plan the terrain / NFZ-safe return home
    NAIVE_RTL = "NAIVE_RTL"  # the autopilot's own straight-line RTL: the last resort


#: the escalation table: REPLAN -> RTH, GOTO -> RTH, RTH -> naive RTL
ESCALATION: dict[PlanKind, Fallback] = {
    PlanKind.REPLAN: Fallback.RTH,
    PlanKind.GOTO: Fallback.RTH,
    PlanKind.RTH: Fallback.NAIVE_RTL,
}


@dataclass(frozen=True)
class Request:
    """A planning intent: ``kind`` to ``goal`` (goal index ``goal_index`` for a REPLAN)."""

    kind: PlanKind
    goal: Waypoint
    goal_index: int | None
    attempts: int                 # failed attempts so far


@dataclass(frozen=True)
class Running:
    """The request the planner is working on."""

    request_id: int
    request: Request
    started_ns: int


class Verdict(enum.Enum):
    """What to do with a planner result."""

    ACCEPT = "accept"          # fly the path
    NEXT_GOAL = "next_goal"    # the goal is not reachable: plan to the next free one
    RETRY = "retry"            # hold, plan again after retry_s
    ESCALATE = "escalate"      # max attempts reached: ESCALATION[kind]


@dataclass(frozen=True)
class Judgement:
    """A verdict with the request it is about and why the path was not usable."""

    verdict: Verdict
    request: Request            # with ``attempts`` counting this result when it failed
    problem: str | None
    planning_s: float


class PlanningPolicy:
    """The running request (at most one) and the pending retry. Not thread safe (one owner)."""

    def __init__(self, cfg: CoreConfig) -> None:
        self.cfg = cfg
        self.running: Running | None = None
        self.retry: Request | None = None
        self.retry_at_ns: int | None = None
        self.last_status: PlannerStatus | None = None      # of the last result judged

    def begin(self, request_id: int, request: Request, now_ns: int) -> None:
        self.running = Running(request_id, request, now_ns)
        self.retry = self.retry_at_ns = None

    def cancel(self) -> int | None:
        """Forget the running request and the retry; the id of the request to cancel, if any."""
        rid = self.running.request_id if self.running is not None else None
        self.running = None
        self.retry = self.retry_at_ns = None
        return rid

    def defer(self, request: Request, now_ns: int, delay_s: float | None = None) -> None:
        """Plan ``request`` again ``delay_s`` (default ``retry_s``) from now."""
        delay = self.cfg.retry_s if delay_s is None else delay_s
        self.retry, self.retry_at_ns = request, now_ns + int(delay * 1e9)

    def due(self, now_ns: int) -> Request | None:
        """The retry that is due now, if any (it stays pending until a request begins)."""
        if self.retry is not None and self.retry_at_ns is not None and now_ns >= self.retry_at_ns:
            return self.retry
        return None

    def judge(self, ev: PlannerResult, now_ns: int, checker: PathChecker | None) -> Judgement | None:
        """The verdict on a planner result; None for a stale one (not the running request)."""
        run = self.running
        if run is None or ev.request_id != run.request_id:
            log.info("stale planner result %d ignored", ev.request_id,
                     extra={"event": "plan_result_stale", "request_id": ev.request_id})
            return None
        self.running = None
        self.last_status = ev.status
        req, dt_s = run.request, (now_ns - run.started_ns) / 1e9
        problem = self.path_problem(ev, req.goal, checker)
        log.info("planner result %d %s in %.2f s%s", ev.request_id, ev.status, dt_s,
                 f": {problem}" if problem else "",
                 extra={"event": "plan_result", "request_id": ev.request_id, "status": ev.status,
                        "planning_s": dt_s, "n_points": len(ev.path), "problem": problem})
        if problem is None:
            return Judgement(Verdict.ACCEPT, req, None, dt_s)
        if ev.status is PlannerStatus.INVALID_GOAL and req.kind is PlanKind.REPLAN and req.goal_index is not None:
            return Judgement(Verdict.NEXT_GOAL, req, problem, dt_s)
        failed = Request(req.kind, req.goal, req.goal_index, req.attempts + 1)
        verdict = Verdict.ESCALATE if failed.attempts >= self.cfg.max_plan_attempts else Verdict.RETRY
        return Judgement(verdict, failed, problem, dt_s)

    def path_problem(self, ev: PlannerResult, goal: Waypoint, checker: PathChecker | None) -> str | None:
        """None when the path is usable, else why not."""
        if not solved(ev.status):
            return f"status {ev.status}" + (f": {ev.reason}" if ev.reason else "")
        if len(ev.path) < 2:
            return f"path has {len(ev.path)} points"
        miss = geo.distance_m(ev.path[-1], goal)
        if miss > self.cfg.goal_tolerance_m:
            return f"path ends {miss:.0f} m from the goal (tolerance {self.cfg.goal_tolerance_m:g} m)"
        if checker is not None:
            hit = checker.first_collision(list(ev.path))
            if hit is not None:
                return f"path point {hit} collides on the current map"
        return None


def start_pose(v: VehicleState, mission: Mission | None, current_seq: int, lookahead_s: float) -> Waypoint | None:
    """Where the aircraft will be when a plan asked for now can be flown: ``lookahead_s`` along
    the mission the autopilot is flying (`geometry.pose_by_follower`), else straight ahead along
    the current heading and climb rate (`geometry.dead_reckon`). None without a position."""
    pose = v.pose
    if pose is None:
        return None
    if (mission is not None and v.flight_mode == "MISSION" and v.mission_total == len(mission.points)
            and 0 <= current_seq < len(mission.points)):
        return geo.pose_by_follower(pose, mission.points, current_seq, lookahead_s)
    return geo.dead_reckon(pose, lookahead_s)


# -------------------------------------------------------------------------------------- reactions
def on_result(core: MissionCore, ev: PlannerResult) -> None:
    """A planner result: fly it, move on to the next goal, hold and retry, or escalate."""
    j = core.policy.judge(ev, core.now_ns, core.checker)
    if j is None:
        return
    req = j.request
    if j.verdict is Verdict.ACCEPT:
        mission = _mission_of(core, req, ev.path)
        problem = mission_capacity_problem(len(mission.points), core.cfg.max_mission_items,
                                           f"{req.kind.value} mission")
        if problem is None:
            _fly(core, req, mission, len(ev.path))
            return
        log.warning("%s: not uploaded", problem, extra={"event": "mission_too_large", "kind": req.kind.value,
                                                        "n_items": len(mission.points)})
        j = Judgement(Verdict.ESCALATE, Request(req.kind, req.goal, req.goal_index, req.attempts + 1), problem,
                      j.planning_s)
        req = j.request
    if j.verdict is Verdict.NEXT_GOAL:
        if not core.replan_next("invalid_goal", after=req.goal_index):
            core.rth("invalid_goal")
    elif j.verdict is Verdict.RETRY:
        if core.state is not S.HOLD:
            core.hold()
        core.go(S.HOLD, "planner_failed", f"{req.kind.value} planning failed ({j.problem}); "
                                          f"holding, retry {req.attempts + 1} in {core.cfg.retry_s:g} s")
        core.policy.defer(req, core.now_ns)
    elif ESCALATION[req.kind] is Fallback.NAIVE_RTL:
        core.send(NaiveRtl(core.new_id()))
        core.go(S.NAIVE_RTL, "planner_failed",
                f"RTH planning failed {req.attempts} times ({j.problem}); autopilot RTL as last resort")
    else:
        if core.state is not S.HOLD:
            core.hold()
        core.rth("planner_failed")


def _mission_of(core: MissionCore, req: Request, path: tuple[GeoPoint, ...]) -> Mission:
    """The mission an accepted path makes: the path itself, or for a REPLAN the path followed by
    the rest of the plan after the goal it reaches."""
    plan_id = core.plan.plan_id if core.plan else ""
    if req.kind is PlanKind.RTH:
        return Mission(MissionKind.RTH, path, plan_id)
    if req.kind is PlanKind.GOTO:
        return Mission(MissionKind.GOTO, path, plan_id)
    assert req.goal_index is not None
    m, gi = core.mission, core.tracker.mission_index(req.goal_index)
    rest: tuple[GeoPoint, ...] = ()
    if m is not None and gi is not None and m.kind in (MissionKind.PLAN, MissionKind.REPLAN):
        rest = m.points[gi + 1:]
    return Mission(MissionKind.REPLAN, path + rest, plan_id)


def _fly(core: MissionCore, req: Request, mission: Mission, n_path: int) -> None:
    n = len(mission.points)
    if req.kind is PlanKind.RTH:
        core.tracker.clear()
        core.upload(mission, start=True)
        core.go(S.RTH, "planned", f"flying the planned return home ({n} points)")
        on_planned_return(core, mission.points)
    elif req.kind is PlanKind.GOTO:
        core.upload(mission, start=True)
        core.go(S.GOTO, "planned", f"flying to the goto target ({n} points)")
    else:
        assert req.goal_index is not None
        core.tracker.keep_from(req.goal_index)
        core.upload(mission, start=True)
        core.go(S.MISSION, "planned", f"mission swapped: {n_path} planned + {n - n_path} remaining points")
    core.last_replan_ns = core.now_ns
