"""Snapshots: the part of the mission core that survives a restart, as JSON-ready dicts.

A snapshot holds the state and its reason, the active plan, the mission the autopilot has (or will
get), the remaining goals, the progress along the mission and the identity of the loaded map.
Decoding a bad snapshot raises `KeyError` / `ValueError` / `TypeError` (the caller starts idle).
`resume` says how a restored core carries on.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from shared.plan import Plan, Waypoint
from onboard.core.mission.goals import GoalTracker
from onboard.core.mission.model import Mission, MissionState, PlanKind
from onboard.core.mission.policy import Request
from onboard.core.mission.transitions import RESUME_AFTER_RESTART, StateMachine

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Snapshot:
    """The persisted part of a `MissionCore`."""

    state: MissionState
    reason: str
    plan: Plan | None
    mission: Mission | None
    goals: tuple[tuple[Waypoint, int], ...]
    current_seq: int
    map_bundle_id: str
    map_checksum: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "state": self.state.value, "reason": self.reason,
            "plan": None if self.plan is None else self.plan.to_dict(),
            "mission": None if self.mission is None else self.mission.to_dict(),
            "goals": [[w.to_dict(), i] for w, i in self.goals],
            "current_seq": self.current_seq,
            "map_bundle_id": self.map_bundle_id, "map_checksum": self.map_checksum,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Snapshot:
        return cls(state=MissionState(d["state"]), reason=str(d.get("reason", "")),
                   plan=None if d.get("plan") is None else Plan.from_dict(d["plan"]),
                   mission=None if d.get("mission") is None else Mission.from_dict(d["mission"]),
                   goals=tuple((Waypoint.from_dict(w), int(i)) for w, i in d.get("goals", [])),
                   current_seq=int(d.get("current_seq", -1)),
                   map_bundle_id=str(d.get("map_bundle_id", "")), map_checksum=str(d.get("map_checksum", "")))


def resume_planning(core: MissionCore, state: MissionState) -> MissionState:
    """The state to carry on in after an interruption of ``state``: a planning state is the state
    it was flying in (`transitions.RESUME_AFTER_RESTART`), with its planning asked again at the
    first tick; any other state is itself."""
    if state not in RESUME_AFTER_RESTART:
        return state
    state, kind = RESUME_AFTER_RESTART[state]
    nxt = core.next_goal() if kind is PlanKind.REPLAN else (core.cfg.home, None)
    if nxt is not None:
        core.policy.defer(Request(kind, nxt[0], nxt[1], 0), core.now_ns, delay_s=0.0)
    return state


def resume(core: MissionCore, s: Snapshot) -> None:
    """Make a fresh ``core`` carry on from ``s``.

    A planning state resumes as the state it was flying in and re-plans at the first tick
    (`transitions.RESUME_AFTER_RESTART`). With a mission in READY or an airborne state the
    persisted mission is *ensured* on the first autopilot connection (`reconnect.on_vehicle`: kept
    when the autopilot already has it, else uploaded again and continued), never replaced. A core
    restored in NAIVE_RTL expects the autopilot in its RTL (the daemon's own: no stand-down).
    """
    core.plan, core.mission, core.current_seq = s.plan, s.mission, s.current_seq
    core.tracker, core.map_bundle_id, core.map_checksum = GoalTracker(s.goals), s.map_bundle_id, s.map_checksum
    state = resume_planning(core, s.state)
    core.machine = StateMachine(state, f"restored: {s.reason}")
    if state is MissionState.NAIVE_RTL:
        core.modes.expected = "RETURN_TO_LAUNCH"
    log.info("mission core restored in %s", state.value,
             extra={"event": "restored", "state": state.value, "current_seq": core.current_seq,
                    "mission_id": core.mission.mission_id if core.mission else None})
