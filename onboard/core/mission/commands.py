"""What the ground station sends: plans and operator commands, their acceptance rules and what
the core does with them.

The ``*_refusal`` functions return None when a request may be carried out, else the reason it is
refused, naming the field (``command.kind``, ``command.target``, ``plan.map_bundle_id``,
``plan.version``, ...); a refused request changes nothing. Reactions (called by `MissionCore.step`,
each returning the `Reply` for the GCS):

- ``on_plan``: the same plan again is acknowledged; an accepted plan replaces the goals and the
  mission; it is uploaded at once, flown at once when airborne, else READY until ``start``.
- ``on_command``: ``start`` (READY -> MISSION), ``hold`` (at a safe altitude, planning
  cancelled), ``rth``, ``resume`` (the mission in place after a hold / naive RTL, else a re-plan
  back to it), ``replan`` (to the next free global waypoint), ``goto`` (a planned path to the
  target, then loiter), ``set_goal`` (the target replaces the remaining global waypoints:
  AdaptiveLPP1's goal change).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from shared.plan import Command, Plan, Reply
from onboard.core.mission.model import (AIRBORNE, Mission, MissionKind, MissionState, PathChecker, PlanKind,
                                        StartMission)
from onboard.core.mission.policy import Request

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

S = MissionState

#: ``resume`` in these states continues the mission in place when it is the plan (or a re-plan)
RESUMES_IN_PLACE = frozenset({S.HOLD, S.NAIVE_RTL})
_PLAN_KINDS = frozenset({MissionKind.PLAN, MissionKind.REPLAN})


def command_refusal(cmd: Command, state: MissionState, plan: Plan | None, mission: Mission | None,
                    planning: bool, checker: PathChecker | None) -> str | None:
    """Why ``cmd`` cannot be carried out in ``state`` (None: it can)."""
    kind = cmd.kind
    if kind == "start":
        if state is not S.READY or mission is None:
            return f"command.kind: start needs state READY, not {state.value}"
        return None
    if state in (S.IDLE, S.READY) and kind != "set_goal":
        return f"command.kind: {kind} needs an airborne mission, state is {state.value}"
    if kind == "resume" and plan is None:
        return "command.kind: resume needs a plan"
    if kind == "replan" and planning:
        return "command.kind: replan: a planning request is already running"
    if kind in ("goto", "set_goal"):
        t = cmd.target
        assert t is not None
        if checker is not None and not checker.is_free(t):
            return (f"command.target: {t.lat_deg:.6f},{t.lon_deg:.6f},{t.alt_amsl_m:.0f} "
                    "is not free on the obstacle map")
        if kind == "set_goal" and state in (S.IDLE, S.READY):
            return f"command.kind: set_goal needs an airborne mission, state is {state.value}"
    return None


def resumes_in_place(state: MissionState, mission: Mission | None) -> bool:
    """True when ``resume`` only needs the autopilot to continue the mission it has."""
    return mission is not None and mission.kind in _PLAN_KINDS and state in RESUMES_IN_PLACE


def plan_refusal(plan: Plan, active: Plan | None, checker: PathChecker | None,
                 map_bundle_id: str, map_checksum: str) -> str | None:
    """Why ``plan`` cannot replace ``active`` on the loaded map (None: it can).

    A plan needs a loaded map, must be made for that map (bundle id and checksum), must not be an
    older version of the active plan's scenario, and must be flyable (``checker.check_plan``).
    """
    if checker is None:
        return "plan: no map bundle loaded onboard; upload the map first"
    if plan.map_bundle_id != map_bundle_id or plan.map_checksum != map_checksum:
        return (f"plan.map_bundle_id: {plan.map_bundle_id!r}/{plan.map_checksum[:12]} does not "
                f"match the loaded map {map_bundle_id!r}/{map_checksum[:12]}")
    if active is not None and plan.scenario_id == active.scenario_id and plan.version < active.version:
        return f"plan.version: {plan.version} is older than the active {active.version}"
    return checker.check_plan(plan)


# -------------------------------------------------------------------------------------- reactions
def on_plan(core: MissionCore, plan: Plan) -> Reply:
    """A verified plan from the GCS: acknowledged, refused (nothing changes), or made active."""
    if core.plan is not None and plan.fingerprint == core.plan.fingerprint:
        return Reply.ok("plan already active", plan_id=plan.plan_id, version=plan.version)
    problem = plan_refusal(plan, core.plan, core.checker, core.map_bundle_id, core.map_checksum)
    if problem is not None:
        return Reply.reject(problem, plan_id=plan.plan_id)
    core.plan = plan
    core.tracker.reset(plan.global_waypoints)
    core.cancel_planning()
    airborne = core.state in AIRBORNE and core.state is not S.COMPLETE
    mission = Mission(MissionKind.PLAN, plan.local_path, plan.plan_id)
    core.upload(mission, start=airborne)
    if airborne:
        core.go(S.MISSION, "plan", f"new plan {plan.plan_id} v{plan.version} flown at once")
    else:
        core.go(S.READY, "plan", f"plan {plan.plan_id} v{plan.version} uploaded; waiting for start")
    return Reply.ok("plan accepted", plan_id=plan.plan_id, version=plan.version, mission_id=mission.mission_id)


def on_command(core: MissionCore, cmd: Command) -> Reply:
    """A verified operator command: refused (nothing changes) or carried out."""
    st, kind = core.state, cmd.kind
    refusal = command_refusal(cmd, st, core.plan, core.mission, core.planning, core.checker)
    if refusal is not None:
        return Reply.reject(refusal)
    if kind == "start" or (kind == "resume" and resumes_in_place(st, core.mission)):
        core.send(StartMission(core.new_id()))
        if kind == "resume":
            core.go(S.MISSION, "command", "mission resumed")
            return Reply.ok("mission resumed")
        core.go(S.MISSION, "command", "mission started by the operator")
        core.last_replan_ns = core.now_ns
        return Reply.ok("mission started")
    if kind == "hold":
        core.cancel_planning()
        core.hold()
        core.go(S.HOLD, "command", "holding on operator command")
        return Reply.ok("holding")
    if kind == "rth":
        core.rth("command")
        return Reply.ok("planning return home")
    if kind == "resume":
        if core.replan_next("command"):
            return Reply.ok("planning back to the mission")
        return Reply.reject("command.kind: resume: no global waypoint left to return to")
    if kind == "replan":
        if core.replan_next("command"):
            core.last_replan_ns = core.now_ns
            return Reply.ok("re-planning to the next global waypoint")
        return Reply.reject("command.kind: replan: no reachable global waypoint ahead")
    assert cmd.target is not None
    if kind == "goto":
        core.plan_to(Request(PlanKind.GOTO, cmd.target, None, 0), "command")
        return Reply.ok("planning to the goto target")
    core.tracker.retarget(cmd.target, len(core.mission.points) if core.mission else 0)   # set_goal
    core.touch()
    core.plan_to(Request(PlanKind.REPLAN, cmd.target, 0, 0), "command")
    return Reply.ok("planning to the new goal")
