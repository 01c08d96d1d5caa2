"""The mission state machine: the current state, its reason, and the transition tables.

`StateMachine.go` is the only way the state changes; every change is logged as a structured
record (``extra={"event": "transition", ...}``) and kept for the `Step` that made it. The tables
below say, as data, which states react to which events; `MissionCore` looks them up.
"""

from __future__ import annotations

import logging

from onboard.core.mission.model import MissionState, PlanKind, Transition

log = logging.getLogger(__name__)

S = MissionState

#: the GCS link declared LOST in one of these states plans the return home
RTH_ON_LINK_LOSS = frozenset({S.MISSION, S.REPLANNING, S.GOTO, S.HOLD, S.COMPLETE})

#: a new map is checked against the path ahead in these states
MAP_CHECKED = frozenset({S.MISSION, S.REPLANNING, S.RTH, S.GOTO, S.READY})

#: the autopilot finished the mission it flies: the next state and its reason
ON_FINISHED: dict[MissionState, tuple[MissionState, str]] = {
    S.MISSION: (S.COMPLETE, "mission flown to its end"),
    S.RTH: (S.HOME, "return path flown; loitering at home"),
    S.GOTO: (S.HOLD, "goto target reached; loitering"),
}

#: a restart in a planning state resumes the state it was flying in and re-plans this kind
RESUME_AFTER_RESTART: dict[MissionState, tuple[MissionState, PlanKind]] = {
    S.REPLANNING: (S.MISSION, PlanKind.REPLAN),
    S.RTH_PLANNING: (S.HOLD, PlanKind.RTH),
}

#: after a restart the persisted mission is ensured and started again in these states
RESTART_FLIES = frozenset({S.MISSION, S.REPLANNING, S.GOTO, S.RTH_PLANNING, S.RTH})


class StateMachine:
    """The current `MissionState` and the reason for it. Not thread safe (one owner)."""

    def __init__(self, state: MissionState = S.IDLE, reason: str = "no plan") -> None:
        self.state = state
        self.reason = reason
        self.transitions: list[Transition] = []     # made since the last ``take()``

    def go(self, now_ns: int, new: MissionState, cause: str, reason: str, *,
           plan_id: str | None = None, current_seq: int = -1) -> None:
        """Enter ``new`` (or stay) with ``reason``; a change is logged and kept for ``take()``."""
        old = self.state
        self.reason = reason
        if new is old:
            return
        self.state = new
        self.transitions.append(Transition(now_ns, old, new, cause, reason))
        log.info("mission %s -> %s (%s): %s", old.value, new.value, cause, reason,
                 extra={"event": "transition", "from": old.value, "to": new.value, "cause": cause,
                        "reason": reason, "t_mono_ns": now_ns, "plan_id": plan_id, "current_seq": current_seq})

    def take(self) -> tuple[Transition, ...]:
        """The transitions made since the last call (and forget them)."""
        out, self.transitions = tuple(self.transitions), []
        return out
