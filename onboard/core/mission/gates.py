"""What stands between a plan or command from the ground and the mission logic (`commands`).

In order, for each request (`on_request`):

1. Refusals that do not depend on the request's content: autopilot parameters that do not fit
   the plans (`autopilot_params.refusal`, policy ``refuse``) refuse plans, ``start``, ``goto``
   and ``set_goal`` (the commands also wait for the first check); a plan or goal that would leave less than the energy reserve on arrival
   home is refused (`faults.energy_refusal`). ``hold``, ``rth`` and ``resume`` are never refused here.
2. In STOOD_DOWN an accepted request takes control back from the autopilot
   (`autopilot_events`): its actions carry no ``expect_mode``; ``resume`` flies the plan from its
   current item, or re-plans the return home / goto from where the aircraft is now.
3. Everything else is `commands.on_plan` / `commands.on_command`. A refused plan is told to the
   operator as a notice too (the GCS has the reply; QGroundControl does not).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from shared.plan import Command, Plan, Reply
from onboard.core.mission import autopilot_params, commands, faults
from onboard.core.mission.goals import goal_of
from onboard.core.mission.model import MissionKind, MissionState, PlanKind, StartMission
from onboard.core.mission.policy import Request

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

S = MissionState

#: commands refused while the autopilot's parameters do not fit the plans
_NEEDS_FIT_PARAMS = frozenset({"start", "goto", "set_goal"})


def refusal(core: MissionCore, request: Plan | Command) -> str | None:
    """Why ``request`` is refused before the mission logic looks at it (None: it is not)."""
    is_plan = isinstance(request, Plan)
    field = "plan" if is_plan else f"command.kind: {request.kind}"
    problem = autopilot_params.refusal(core, fly=not is_plan)
    if problem is not None and (is_plan or request.kind in _NEEDS_FIT_PARAMS):
        return f"{field}: {problem}"
    if is_plan:
        return faults.energy_refusal(core, "plan.local_path", request.local_path)
    if request.kind in ("goto", "set_goal") and request.target is not None:
        return faults.energy_refusal(core, "command.target", [request.target])
    if request.kind == "start" and core.mission is not None:
        return faults.energy_refusal(core, "command.kind: start", core.mission.points[max(core.current_seq, 0):])
    return None


def on_request(core: MissionCore, request: Plan | Command) -> Reply:
    """A verified plan or command: refused here, or handed to `commands` (taking control back
    from a stand-down)."""
    problem = refusal(core, request)
    if problem is not None:
        reply = Reply.reject(problem, plan_id=request.plan_id) if isinstance(request, Plan) else Reply.reject(problem)
    else:
        stood_down = core.state is S.STOOD_DOWN
        if stood_down:
            core.modes.takeover = True
        if stood_down and isinstance(request, Command) and request.kind == "resume":
            reply = _resume(core)
        elif isinstance(request, Plan):
            reply = commands.on_plan(core, request)
        else:
            reply = commands.on_command(core, request)
        if stood_down and not reply.accepted:
            core.modes.takeover = False
    if isinstance(request, Plan) and not reply.accepted:
        core.notify("WARNING", f"plan rejected: {reply.reason}")
    return reply


def _resume(core: MissionCore) -> Reply:
    m = core.mission
    if m is None or core.plan is None:
        return Reply.reject("command.kind: resume needs a plan")
    if m.kind in (MissionKind.PLAN, MissionKind.REPLAN):
        core.send(StartMission(core.new_id()))
        core.go(S.MISSION, "command", "mission resumed by the operator after a stand-down")
        return Reply.ok("mission resumed")
    if m.kind is MissionKind.RTH:
        core.rth("resume")
        return Reply.ok("planning the return home from here")
    core.plan_to(Request(PlanKind.GOTO, goal_of(m, core.vehicle.pose), None, 0), "resume")
    return Reply.ok("planning to the goto target from here")
