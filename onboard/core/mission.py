"""The mission state machine of the onboard daemon (sans-I/O).

``MissionCore.step(now_ns, event) -> Step`` is the whole interface: events in (plan received, map
updated, link changed, telemetry, command, planner result, action done, tick), actions out (upload
/ start / hold / naive RTL for the autopilot, planning requests for the LPP, snapshots to persist)
plus, for requests, the reply to the GCS. Time is injected (monotonic ns); nothing here blocks,
sleeps or touches the network, so every behaviour is tested with a fake clock.

Behaviours (issue 7):

- A plan is accepted only if its map matches the loaded bundle, its version is not older than the
  active plan's, and the injected `PathChecker` finds it flyable. It is uploaded at once (READY)
  and started on the ``start`` command. A new plan while airborne replaces the mission at once.
  The same plan again is acknowledged without a new upload.
- Map update: if the path ahead is no longer free, plan from the pose ``lookahead_s`` ahead to
  the next *reachable* (free) global waypoint; the mission keeps flying meanwhile and the result
  is swapped in without a gap (new path + the rest of the plan after that waypoint).
- GCS link LOST (after the monitor's grace time) while airborne: plan a terrain/NFZ-safe return to
  the configured home / landing approach pose, upload it and fly it.
- Planner failure: hold at a safe altitude and retry every ``retry_s``; after
  ``max_plan_attempts`` a REPLAN/GOTO escalates to RTH and an RTH to the autopilot's naive RTL,
  the last resort.
- ``set_goal`` / ``replan`` / ``goto`` / ``rth`` / ``hold`` / ``resume`` commands; optional periodic
  re-planning every ``replan_period_s`` (AdaptiveLPP2) and re-planning after a deviation of more
  than ``deviation_m`` from the path.
- Autopilot disconnected: the state is kept, autopilot actions are deferred (only the latest upload
  and the latest mode change are kept, logged once) and sent on reconnection.

Every transition is logged as a structured record (``extra={"event": "transition", ...}``) and
returned in ``Step.transitions``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from typing import Any

from shared.plan import Command, GeoPoint, Plan, Pose, Reply, Waypoint
from shared.planning import PlannerStatus
from onboard.core import geometry as geo
from onboard.core.link import LinkState
from onboard.core.model import (AIRBORNE, Action, ActionDone, AutopilotAction, CancelPlanning, CommandReceived,
                                EnsureMission, Event, HoldPosition, LinkChanged, MapUpdated, Mission, MissionKind,
                                MissionState, NaiveRtl, PathChecker, Persist, PlanKind, PlannerResult, PlanReceived,
                                RequestPlanning, StartMission, Step, Telemetry, Tick, Transition, UploadMission,
                                VehicleState)

log = logging.getLogger(__name__)

S = MissionState
_OK_STATUSES = (PlannerStatus.EXACT, PlannerStatus.APPROXIMATE)


@dataclass(frozen=True)
class CoreConfig:
    """Decision parameters of the mission core (units in the names)."""

    home: Waypoint                       # home / landing approach pose (RTH goal)
    lookahead_s: float = 5.0             # plan from the pose this far ahead
    planner_budget_s: float = 10.0       # LPP time budget per request
    max_plan_attempts: int = 3           # failures before escalating (REPLAN->RTH, RTH->naive RTL)
    retry_s: float = 5.0                 # wait between planning attempts (holding meanwhile)
    goal_tolerance_m: float = 50.0       # an APPROXIMATE path ending this close counts as reaching
    deviation_m: float = 0.0             # re-plan if the cross-track error exceeds this (0 = off)
    replan_period_s: float = 0.0         # periodic re-plan to the same goal (0 = off)
    hold_min_alt_amsl_m: float = 0.0     # never hold below this altitude
    autopilot_retry_s: float = 2.0       # retry a failed autopilot action after this

    def __post_init__(self) -> None:
        for name in ("lookahead_s", "planner_budget_s", "retry_s", "goal_tolerance_m", "autopilot_retry_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be a positive number, got {v!r}")
        for name in ("deviation_m", "replan_period_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be >= 0, got {v!r}")
        if not (isinstance(self.max_plan_attempts, int) and self.max_plan_attempts >= 1):
            raise ValueError(f"max_plan_attempts: must be an integer >= 1, got {self.max_plan_attempts!r}")


@dataclass
class _Planning:
    request_id: int
    kind: PlanKind
    goal: Waypoint
    goal_index: int | None     # index into self._goals (REPLAN), else None
    attempts: int
    started_ns: int


class MissionCore:
    """The decision logic. Not thread safe: one owner calls ``step``."""

    def __init__(self, config: CoreConfig, now_ns: int) -> None:
        self.cfg = config
        self.state = S.IDLE
        self.reason = "no plan"
        self.plan: Plan | None = None
        self.mission: Mission | None = None          # what the autopilot has (or will get)
        self.goals: list[tuple[Waypoint, int]] = []  # remaining global waypoints + index in mission
        self.map_bundle_id = ""
        self.map_checksum = ""
        self.checker: PathChecker | None = None
        self.link = LinkState.SUSPECT
        self.vehicle = VehicleState()
        self.current_seq = -1
        self._planning: _Planning | None = None
        self._retry: tuple[PlanKind, Waypoint, int | None, int] | None = None   # kind, goal, index, attempts
        self._retry_at_ns: int | None = None
        self._resume_state: MissionState | None = None
        self._next_id = 1
        self._deferred: dict[str, AutopilotAction] = {}    # "mission" / "mode" -> latest action
        self._inflight: dict[int, tuple[str, AutopilotAction]] = {}
        self._ap_retry_at_ns: int | None = None
        self._deferred_logged = False
        self._last_replan_ns = now_ns
        self._restored = False
        self._now = now_ns

    # ------------------------------------------------------------------------------ public API
    def step(self, now_ns: int, event: Event) -> Step:
        self._now = now_ns
        self._out: list[Action] = []
        self._trans: list[Transition] = []
        self._dirty = False
        reply: Reply | None = None
        if isinstance(event, PlanReceived):
            reply = self._on_plan(event.plan)
        elif isinstance(event, MapUpdated):
            self._on_map(event)
        elif isinstance(event, LinkChanged):
            self._on_link(event.state)
        elif isinstance(event, Telemetry):
            self._on_telemetry(event.vehicle)
        elif isinstance(event, CommandReceived):
            reply = self._on_command(event.command)
        elif isinstance(event, PlannerResult):
            self._on_planner(event)
        elif isinstance(event, ActionDone):
            self._on_action_done(event)
        elif isinstance(event, Tick):
            self._on_tick()
        else:
            raise TypeError(f"event: {type(event).__name__} is not a mission event")
        if self._dirty:
            self._out.append(Persist(self.snapshot()))
        return Step(tuple(self._out), reply, tuple(self._trans))

    @property
    def planning(self) -> bool:
        return self._planning is not None

    def snapshot(self) -> dict[str, Any]:
        """JSON-ready state to persist (plan, mission, progress, map, state)."""
        return {
            "state": self.state.value, "reason": self.reason,
            "plan": None if self.plan is None else self.plan.to_dict(),
            "mission": None if self.mission is None else self.mission.to_dict(),
            "goals": [[w.to_dict(), i] for w, i in self.goals],
            "current_seq": self.current_seq,
            "map_bundle_id": self.map_bundle_id, "map_checksum": self.map_checksum,
        }

    @classmethod
    def restore(cls, config: CoreConfig, now_ns: int, snap: dict[str, Any]) -> MissionCore:
        """A core resuming a persisted snapshot (after a crash or restart).

        A planning state resumes as the state it was flying in and re-plans on the first tick;
        on the first autopilot connection the persisted mission is *ensured* (kept if the autopilot
        already has it, else re-uploaded and continued at the persisted item), never replaced.
        """
        core = cls(config, now_ns)
        state = S(snap["state"])
        core.plan = None if snap.get("plan") is None else Plan.from_dict(snap["plan"])
        core.mission = None if snap.get("mission") is None else Mission.from_dict(snap["mission"])
        core.goals = [(Waypoint.from_dict(w), int(i)) for w, i in snap.get("goals", [])]
        core.current_seq = int(snap.get("current_seq", -1))
        core.map_bundle_id = snap.get("map_bundle_id", "")
        core.map_checksum = snap.get("map_checksum", "")
        if state is S.REPLANNING:
            state = S.MISSION
            nxt = core._next_goal()
            core._retry = (PlanKind.REPLAN, nxt[0], nxt[1], 0) if nxt is not None else None
        elif state is S.RTH_PLANNING:
            state = S.HOLD
            core._retry = (PlanKind.RTH, config.home, None, 0)
        if core._retry is not None:
            core._retry_at_ns = now_ns
        core.state = state
        core.reason = f"restored: {snap.get('reason', '')}"
        core._restored = core.mission is not None and state in AIRBORNE | {S.READY}
        log.info("mission core restored in %s", state.value,
                 extra={"event": "restored", "state": state.value, "current_seq": core.current_seq,
                        "mission_id": core.mission.mission_id if core.mission else None})
        return core

    # --------------------------------------------------------------------------------- helpers
    def _id(self) -> int:
        i = self._next_id
        self._next_id += 1
        return i

    def _go(self, new: MissionState, cause: str, reason: str) -> None:
        old = self.state
        self.reason = reason
        self._dirty = True
        if new is old:
            return
        self.state = new
        t = Transition(self._now, old, new, cause, reason)
        self._trans.append(t)
        log.info("mission %s -> %s (%s): %s", old.value, new.value, cause, reason,
                 extra={"event": "transition", "from": old.value, "to": new.value, "cause": cause,
                        "reason": reason, "t_mono_ns": self._now,
                        "plan_id": self.plan.plan_id if self.plan else None,
                        "current_seq": self.current_seq})

    def _autopilot(self, slot: str, action: AutopilotAction) -> None:
        """Emit an autopilot action now, or defer it (latest per slot) while disconnected."""
        if not self.vehicle.connected:
            self._deferred[slot] = action
            if not self._deferred_logged:
                log.warning("autopilot absent: deferring %s", type(action).__name__,
                            extra={"event": "autopilot_deferred", "action": type(action).__name__})
                self._deferred_logged = True
            return
        if slot == "mission":
            # A newer mission supersedes a deferred mode change made for the old one.
            self._deferred.pop("mission", None)
        self._inflight[action.action_id] = (slot, action)
        self._out.append(action)

    def _upload(self, mission: Mission, start: bool, current_seq: int = 0) -> None:
        self.mission = mission
        self.current_seq = current_seq
        self._recompute_goals_for(mission)
        self._autopilot("mission", UploadMission(self._id(), mission, start, current_seq))
        if start:
            self._deferred.pop("mode", None)

    def _recompute_goals_for(self, mission: Mission) -> None:
        ws = [w for w, _ in self.goals]
        idx = geo.nearest_indices(mission.points, ws)
        self.goals = list(zip(ws, idx))

    def _pose(self) -> Pose | None:
        return self.vehicle.pose

    def _start_pose(self) -> Waypoint | None:
        """Where the aircraft will be when a plan asked for now can be flown: ``lookahead_s``
        along the mission the autopilot is flying (it keeps flying it meanwhile), else straight
        ahead along the current heading and climb rate."""
        pose = self._pose()
        if pose is None:
            return None
        v = self.vehicle
        if (self.mission is not None and v.flight_mode == "MISSION"
                and v.mission_total == len(self.mission.points)
                and 0 <= self.current_seq < len(self.mission.points)):
            return geo.pose_by_follower(pose, self.mission.points, self.current_seq, self.cfg.lookahead_s)
        return geo.dead_reckon(pose, self.cfg.lookahead_s)

    def _hold_alt(self) -> float | None:
        pose = self._pose()
        if pose is None:
            return None
        alt = max(pose.alt_amsl_m, self.cfg.hold_min_alt_amsl_m)
        if self.checker is not None:
            alt = max(alt, self.checker.min_safe_alt_m(pose))
        return alt

    def _next_goal(self, after_index: int | None = None, free_only: bool = True,
                   beyond_seq: int | None = None) -> tuple[Waypoint, int] | None:
        """The first remaining global waypoint ahead (index into ``goals``) that is free.

        Ahead means at a mission index above ``beyond_seq`` (default: the current item - 1, so the
        waypoint being flown to counts), or, with ``after_index``, after that entry of ``goals``.
        """
        floor = self.current_seq - 1 if beyond_seq is None else beyond_seq
        for k, (w, i) in enumerate(self.goals):
            if after_index is None and i <= floor:
                continue
            if after_index is not None and k <= after_index:
                continue
            if free_only and self.checker is not None and not self.checker.is_free(w):
                log.info("global waypoint %d is not free, skipping", k,
                         extra={"event": "goal_skipped", "goal_index": k})
                continue
            return w, k
        return None

    def _request(self, kind: PlanKind, goal: Waypoint, goal_index: int | None, attempts: int, cause: str) -> None:
        """Ask the planner for a path from the pose ahead to ``goal`` (cancelling any running)."""
        start = self._start_pose()
        self._cancel_planning()
        self._retry = None
        self._retry_at_ns = None
        if start is None:
            # No position yet: try again later (keeps the intent).
            self._retry = (kind, goal, goal_index, attempts)
            self._retry_at_ns = self._now + int(self.cfg.retry_s * 1e9)
            self.reason = f"{kind.value} planning waits for a position"
            return
        rid = self._id()
        self._planning = _Planning(rid, kind, goal, goal_index, attempts, self._now)
        self._out.append(RequestPlanning(rid, kind, start, goal, self.cfg.planner_budget_s))
        if cause == "retry":
            self._dirty = True       # keep holding while the retry plans
        elif kind is PlanKind.RTH:
            self._go(S.RTH_PLANNING, cause, "planning a safe return home")
        elif self.state in AIRBORNE:
            self._go(S.REPLANNING, cause, f"planning {kind.value} to {goal.lat_deg:.5f},{goal.lon_deg:.5f}")
        log.info("planning request %d %s", rid, kind.value,
                 extra={"event": "plan_request", "request_id": rid, "kind": kind.value,
                        "start": start.to_dict(), "goal": goal.to_dict(), "attempt": attempts + 1})

    def _cancel_planning(self) -> None:
        if self._planning is not None:
            self._out.append(CancelPlanning(self._planning.request_id))
            self._planning = None

    def _start_rth(self, cause: str, attempts: int = 0) -> None:
        self._request(PlanKind.RTH, self.cfg.home, None, attempts, cause)

    def _replan_to_next(self, cause: str, beyond_seq: int | None = None) -> bool:
        nxt = self._next_goal(beyond_seq=beyond_seq)
        if nxt is None:
            return False
        self._request(PlanKind.REPLAN, nxt[0], nxt[1], 0, cause)
        return True

    # ----------------------------------------------------------------------------------- plans
    def _on_plan(self, plan: Plan) -> Reply:
        if self.plan is not None and plan.fingerprint == self.plan.fingerprint:
            return Reply.ok("plan already active", plan_id=plan.plan_id, version=plan.version)
        if self.checker is None:
            return Reply.reject("plan: no map bundle loaded onboard; upload the map first", plan_id=plan.plan_id)
        if plan.map_bundle_id != self.map_bundle_id or plan.map_checksum != self.map_checksum:
            return Reply.reject(f"plan.map_bundle_id: {plan.map_bundle_id!r}/{plan.map_checksum[:12]} does not "
                                f"match the loaded map {self.map_bundle_id!r}/{self.map_checksum[:12]}",
                                plan_id=plan.plan_id)
        if self.plan is not None and plan.scenario_id == self.plan.scenario_id and plan.version < self.plan.version:
            return Reply.reject(f"plan.version: {plan.version} is older than the active {self.plan.version}",
                                plan_id=plan.plan_id)
        problem = self.checker.check_plan(plan)
        if problem is not None:
            return Reply.reject(problem, plan_id=plan.plan_id)
        self.plan = plan
        self.goals = [(w, 0) for w in plan.global_waypoints]
        self._cancel_planning()
        self._retry = None
        airborne = self.state in AIRBORNE and self.state is not S.COMPLETE
        self._upload(Mission(MissionKind.PLAN, plan.local_path, plan.plan_id), start=airborne)
        if airborne:
            self._go(S.MISSION, "plan", f"new plan {plan.plan_id} v{plan.version} flown at once")
        else:
            self._go(S.READY, "plan", f"plan {plan.plan_id} v{plan.version} uploaded; waiting for start")
        return Reply.ok("plan accepted", plan_id=plan.plan_id, version=plan.version,
                        mission_id=self.mission.mission_id if self.mission else "")

    # ------------------------------------------------------------------------------------- map
    def _on_map(self, ev: MapUpdated) -> None:
        self.checker = ev.checker
        changed = (ev.bundle_id, ev.checksum) != (self.map_bundle_id, self.map_checksum)
        self.map_bundle_id, self.map_checksum = ev.bundle_id, ev.checksum
        self._dirty = True
        log.info("map %s loaded", ev.bundle_id, extra={"event": "map_updated", "bundle_id": ev.bundle_id,
                                                     "checksum": ev.checksum, "changed": changed})
        if self.mission is None or self.state not in (S.MISSION, S.REPLANNING, S.RTH, S.GOTO, S.READY):
            return
        first = max(self.current_seq - 1, 0)
        ahead = list(self.mission.points[first:])
        pose = self._pose()
        with_pose = pose is not None and self.state is not S.READY
        if pose is not None and with_pose:
            ahead.insert(0, GeoPoint(pose.lat_deg, pose.lon_deg, pose.alt_amsl_m))
        hit = ev.checker.first_collision(ahead) if len(ahead) >= 2 else None
        if hit is None:
            log.info("path ahead still free on the new map", extra={"event": "path_free"})
            return
        log.warning("path ahead blocked at point %d of the new map", hit,
                    extra={"event": "path_blocked", "index": hit})
        if self.state is S.READY:
            self._go(S.READY, "map", f"uploaded path blocked by map {ev.bundle_id} at point {hit}; send a new plan")
            return
        if self.state in (S.RTH, S.RTH_PLANNING) or self.mission.kind is MissionKind.RTH:
            self._start_rth("map")
        elif self.mission.kind is MissionKind.GOTO:
            self._request(PlanKind.GOTO, self.mission_goal(), None, 0, "map")
        else:
            # The next reachable global waypoint beyond the blocked point (mission index).
            blocked = max(first + hit - (1 if with_pose else 0), self.current_seq)
            if not self._replan_to_next("map", beyond_seq=blocked):
                self._start_rth("map")

    def mission_goal(self) -> Waypoint:
        assert self.mission is not None
        p = self.mission.points[-1]
        pose = self._pose()
        return Waypoint(p.lat_deg, p.lon_deg, p.alt_amsl_m, pose.heading_deg if pose else 0.0)

    # ------------------------------------------------------------------------------------ link
    def _on_link(self, state: LinkState) -> None:
        old, self.link = self.link, state
        if state is old:
            return
        if state is LinkState.LOST:
            if self.state in (S.MISSION, S.REPLANNING, S.GOTO, S.HOLD, S.COMPLETE):
                self._start_rth("link_lost")
            else:
                log.info("gcs link lost in %s: no action", self.state.value,
                         extra={"event": "link_lost_ignored", "state": self.state.value})
        elif state is LinkState.UP:
            log.info("gcs link up", extra={"event": "link_up", "state": self.state.value})

    # ------------------------------------------------------------------------------- telemetry
    def _on_telemetry(self, v: VehicleState) -> None:
        was_connected = self.vehicle.connected
        self.vehicle = v
        if v.connected and not was_connected:
            self._on_reconnect()
        elif not v.connected and was_connected:
            log.warning("autopilot disconnected; keeping state %s", self.state.value,
                        extra={"event": "autopilot_lost", "state": self.state.value})
            self._deferred_logged = False
            # In-flight actions will fail; re-send the latest mission/mode on reconnect.
            for slot, action in self._inflight.values():
                self._deferred.setdefault(slot, action)
            self._inflight.clear()
        if not v.connected or self.mission is None:
            return
        # Progress on the mission we uploaded.
        if v.mission_total == len(self.mission.points) and v.mission_current_seq >= 0:
            if v.mission_current_seq != self.current_seq and self.state in AIRBORNE:
                if v.mission_current_seq > self.current_seq:
                    log.info("waypoint %d reached", v.mission_current_seq - 1,
                             extra={"event": "waypoint_reached", "seq": v.mission_current_seq - 1,
                                    "mission_id": self.mission.mission_id})
                self.current_seq = v.mission_current_seq
                self._dirty = True
            if v.mission_finished and self.state in (S.MISSION, S.RTH, S.GOTO):
                if self.state is S.RTH:
                    self._go(S.HOME, "finished", "return path flown; loitering at home")
                elif self.state is S.GOTO:
                    self._go(S.HOLD, "finished", "goto target reached; loitering")
                    self._resume_state = S.MISSION if self.plan else None
                else:
                    self._go(S.COMPLETE, "finished", "mission flown to its end")
            elif self.state is S.READY and v.in_air and v.flight_mode == "MISSION":
                self._go(S.MISSION, "autopilot", "mission started on the autopilot")
        # Deviation from the path.
        if (self.cfg.deviation_m > 0 and self.state is S.MISSION and v.pose is not None
                and 1 <= self.current_seq < len(self.mission.points)):
            xt = geo.cross_track_m(v.pose, self.mission.points[self.current_seq - 1],
                                   self.mission.points[self.current_seq])
            if xt > self.cfg.deviation_m:
                log.warning("deviation %.0f m from the path", xt, extra={"event": "deviation", "cross_track_m": xt})
                if not self._replan_to_next("deviation"):
                    self._start_rth("deviation")

    def _on_reconnect(self) -> None:
        log.info("autopilot connected", extra={"event": "autopilot_connected", "state": self.state.value,
                                               "deferred": sorted(self._deferred)})
        self._deferred_logged = False
        if self._restored and self.mission is not None and "mission" not in self._deferred:
            start = self.state in AIRBORNE and self.state not in (S.HOLD, S.NAIVE_RTL, S.HOME, S.COMPLETE)
            action = EnsureMission(self._id(), self.mission, max(self.current_seq, 0), start)
            self._inflight[action.action_id] = ("mission", action)
            self._out.append(action)
        self._restored = False
        for slot in ("mission", "mode"):
            act = self._deferred.pop(slot, None)
            if act is not None:
                self._autopilot(slot, act)

    def _on_action_done(self, ev: ActionDone) -> None:
        entry = self._inflight.pop(ev.action_id, None)
        if entry is None:
            return
        slot, action = entry
        if ev.ok:
            return
        log.warning("autopilot action %s failed: %s; retrying", type(action).__name__, ev.reason,
                    extra={"event": "autopilot_action_failed", "action": type(action).__name__,
                           "reason": ev.reason})
        self._deferred.setdefault(slot, action)
        self._ap_retry_at_ns = self._now + int(self.cfg.autopilot_retry_s * 1e9)

    # -------------------------------------------------------------------------------- commands
    def _on_command(self, cmd: Command) -> Reply:
        st = self.state
        if cmd.kind == "start":
            if st is not S.READY or self.mission is None:
                return Reply.reject(f"command.kind: start needs state READY, not {st.value}")
            self._autopilot("mode", StartMission(self._id()))
            self._go(S.MISSION, "command", "mission started by the operator")
            self._last_replan_ns = self._now
            return Reply.ok("mission started")
        if st in (S.IDLE, S.READY) and cmd.kind != "set_goal":
            return Reply.reject(f"command.kind: {cmd.kind} needs an airborne mission, state is {st.value}")
        if cmd.kind == "hold":
            self._cancel_planning()
            self._retry = None
            self._resume_state = st if st is not S.HOLD else self._resume_state
            self._autopilot("mode", HoldPosition(self._id(), self._hold_alt()))
            self._go(S.HOLD, "command", "holding on operator command")
            return Reply.ok("holding")
        if cmd.kind == "rth":
            self._start_rth("command")
            return Reply.ok("planning return home")
        if cmd.kind == "resume":
            if self.plan is None:
                return Reply.reject("command.kind: resume needs a plan")
            if self.mission is not None and self.mission.kind in (MissionKind.PLAN, MissionKind.REPLAN) \
                    and st in (S.HOLD, S.NAIVE_RTL):
                self._autopilot("mode", StartMission(self._id()))
                self._go(S.MISSION, "command", "mission resumed")
                return Reply.ok("mission resumed")
            if self._replan_to_next("command"):
                return Reply.ok("planning back to the mission")
            return Reply.reject("command.kind: resume: no global waypoint left to return to")
        if cmd.kind == "replan":
            if self._planning is not None:
                return Reply.reject("command.kind: replan: a planning request is already running")
            if self._replan_to_next("command"):
                self._last_replan_ns = self._now
                return Reply.ok("re-planning to the next global waypoint")
            return Reply.reject("command.kind: replan: no reachable global waypoint ahead")
        assert cmd.target is not None
        if self.checker is not None and not self.checker.is_free(cmd.target):
            return Reply.reject(f"command.target: {cmd.target.lat_deg:.6f},{cmd.target.lon_deg:.6f},"
                                f"{cmd.target.alt_amsl_m:.0f} is not free on the obstacle map")
        if cmd.kind == "goto":
            self._request(PlanKind.GOTO, cmd.target, None, 0, "command")
            return Reply.ok("planning to the goto target")
        # set_goal: the target replaces the remaining global waypoints (AdaptiveLPP1's goal change).
        if st in (S.IDLE, S.READY):
            return Reply.reject(f"command.kind: set_goal needs an airborne mission, state is {st.value}")
        self.goals = [(cmd.target, len(self.mission.points) if self.mission else 0)]   # new end: keep no old points
        self._dirty = True
        self._request(PlanKind.REPLAN, cmd.target, 0, 0, "command")
        return Reply.ok("planning to the new goal")

    # --------------------------------------------------------------------------------- planner
    def _on_planner(self, ev: PlannerResult) -> None:
        p = self._planning
        if p is None or ev.request_id != p.request_id:
            log.info("stale planner result %d ignored", ev.request_id,
                     extra={"event": "plan_result_stale", "request_id": ev.request_id})
            return
        self._planning = None
        dt_s = (self._now - p.started_ns) / 1e9
        problem = self._path_problem(ev, p.goal)
        log.info("planner result %d %s in %.2f s%s", ev.request_id, ev.status, dt_s,
                 f": {problem}" if problem else "",
                 extra={"event": "plan_result", "request_id": ev.request_id, "status": ev.status,
                        "planning_s": dt_s, "n_points": len(ev.path), "problem": problem})
        if problem is None:
            self._accept_path(p, ev.path)
            return
        if ev.status is PlannerStatus.INVALID_GOAL and p.kind is PlanKind.REPLAN and p.goal_index is not None:
            nxt = self._next_goal(after_index=p.goal_index)
            if nxt is not None:
                self._request(PlanKind.REPLAN, nxt[0], nxt[1], 0, "invalid_goal")
                return
            self._start_rth("invalid_goal")
            return
        attempts = p.attempts + 1
        if attempts >= self.cfg.max_plan_attempts:
            if p.kind is PlanKind.RTH:
                self._autopilot("mode", NaiveRtl(self._id()))
                self._go(S.NAIVE_RTL, "planner_failed",
                         f"RTH planning failed {attempts} times ({problem}); autopilot RTL as last resort")
            else:
                self._hold_once()
                self._start_rth("planner_failed")
            return
        self._hold_once()
        self._go(S.HOLD, "planner_failed", f"{p.kind.value} planning failed ({problem}); "
                                           f"holding, retry {attempts + 1} in {self.cfg.retry_s:g} s")
        self._retry = (p.kind, p.goal, p.goal_index, attempts)
        self._retry_at_ns = self._now + int(self.cfg.retry_s * 1e9)

    def _hold_once(self) -> None:
        if self.state is not S.HOLD:
            self._autopilot("mode", HoldPosition(self._id(), self._hold_alt()))

    def _path_problem(self, ev: PlannerResult, goal: Waypoint) -> str | None:
        if ev.status not in _OK_STATUSES:
            return f"status {ev.status}" + (f": {ev.reason}" if ev.reason else "")
        if len(ev.path) < 2:
            return f"path has {len(ev.path)} points"
        miss = geo.distance_m(ev.path[-1], goal)
        if miss > self.cfg.goal_tolerance_m:
            return f"path ends {miss:.0f} m from the goal (tolerance {self.cfg.goal_tolerance_m:g} m)"
        if self.checker is not None:
            hit = self.checker.first_collision(list(ev.path))
            if hit is not None:
                return f"path point {hit} collides on the current map"
        return None

    def _accept_path(self, p: _Planning, path: tuple[GeoPoint, ...]) -> None:
        plan_id = self.plan.plan_id if self.plan else ""
        if p.kind is PlanKind.RTH:
            self.goals = []
            self._upload(Mission(MissionKind.RTH, path, plan_id), start=True)
            self._go(S.RTH, "planned", f"flying the planned return home ({len(path)} points)")
        elif p.kind is PlanKind.GOTO:
            self._upload(Mission(MissionKind.GOTO, path, plan_id), start=True)
            self._go(S.GOTO, "planned", f"flying to the goto target ({len(path)} points)")
        else:
            assert p.goal_index is not None
            rest: tuple[GeoPoint, ...] = ()
            if self.mission is not None and p.goal_index < len(self.goals):
                gi = self.goals[p.goal_index][1]
                if self.mission.kind in (MissionKind.PLAN, MissionKind.REPLAN) and gi + 1 < len(self.mission.points):
                    rest = self.mission.points[gi + 1:]
            self.goals = self.goals[p.goal_index:]
            self._upload(Mission(MissionKind.REPLAN, path + rest, plan_id), start=True)
            self._go(S.MISSION, "planned", f"mission swapped: {len(path)} planned + {len(rest)} remaining points")
        self._last_replan_ns = self._now

    # ------------------------------------------------------------------------------------ tick
    def _on_tick(self) -> None:
        now = self._now
        if self._ap_retry_at_ns is not None and now >= self._ap_retry_at_ns and self.vehicle.connected:
            self._ap_retry_at_ns = None
            for slot in ("mission", "mode"):
                act = self._deferred.pop(slot, None)
                if act is not None:
                    self._autopilot(slot, replace(act, action_id=self._id()))
        if self._retry is not None and self._retry_at_ns is not None and now >= self._retry_at_ns:
            kind, goal, index, attempts = self._retry
            self._request(kind, goal, index, attempts, "retry")
            return
        if (self.cfg.replan_period_s > 0 and self.state is S.MISSION and self._planning is None
                and now - self._last_replan_ns >= int(self.cfg.replan_period_s * 1e9)):
            self._last_replan_ns = now
            self._replan_to_next("periodic")
