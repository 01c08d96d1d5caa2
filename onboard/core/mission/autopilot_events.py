"""What the autopilot does on its own: mode changes the daemon did not ask for, and taking over again.

PX4 changes modes by itself (its datalink-loss, geofence and position-loss failsafes; an operator
in QGroundControl switching to Hold or Return). The daemon then **stands down**: it never
re-asserts its mission over the autopilot's decision. Rules:

- `ModeWatch` knows the mode the daemon last put the autopilot in (``expected``: the target of
  its last mode-changing action, `MODE_OF`) and the mode last reported. A reported change to a
  mode other than the expected one, while the daemon is flying (`FLYING`), is the autopilot's own:
  `stand_down` cancels planning, forgets every pending autopilot action, and enters STOOD_DOWN
  with a reason naming the mode, the autopilot's latest warning (e.g. "Geofence breached") and how
  control comes back. Reconnecting to an autopilot in a mode the daemon never commands (RTL,
  Land / Descend, a manual mode) stands down the same way instead of resuming the mission.
- Every mode-changing action carries ``expect_mode``, the mode the core saw when it decided
  (`stamp`); the adapter refuses to change the mode if the autopilot has switched meanwhile, and
  that refusal (``ActionDone.autopilot_mode``) stands down too. This closes the race with the
  daemon's own return-home planning: a path planned before PX4's failsafe fired is never started
  over it (a late planner result is stale once planning is cancelled).
- In READY, the autopilot entering Mission mode with the uploaded mission (an operator in
  QGroundControl) is the start: MISSION.
- Control comes back (`take_over`) when the mode returns to Mission by someone else (the
  operator in QGroundControl, or PX4 clearing its failsafe: GPS back, data link back) while the
  autopilot holds the daemon's mission: the daemon carries on in the state of that mission's kind
  (and plans the return home at once if the ground link is lost meanwhile); or on an operator's
  explicit command over the ground link (`gates.on_request`). Such a command takes over whatever
  mode the autopilot is in (its actions carry ``expect_mode`` None).
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import TYPE_CHECKING

from onboard.core.link import LinkState
from onboard.core.mission.model import (AIRBORNE, AutopilotAction, EnsureMission, HoldPosition, MissionKind,
                                        MissionState, NaiveRtl, StartMission, UploadMission, VehicleState)
from onboard.core.mission.transitions import RTH_ON_LINK_LOSS

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

S = MissionState

#: the states in which the daemon flies the aircraft (a foreign mode change stands it down)
FLYING = AIRBORNE - {S.STOOD_DOWN}
#: the modes the daemon itself commands; on reconnection any other one is the autopilot's
OWN_MODES = frozenset({"MISSION", "HOLD", "UNKNOWN"})
#: the state the daemon takes over in, by the kind of the mission the autopilot holds
TAKEOVER_STATE = {MissionKind.PLAN: S.MISSION, MissionKind.REPLAN: S.MISSION, MissionKind.RTH: S.RTH,
                  MissionKind.GOTO: S.GOTO}


def mode_of(action: AutopilotAction) -> str | None:
    """The flight mode ``action`` puts the autopilot in (MAVSDK names), None if it changes none."""
    if isinstance(action, (UploadMission, EnsureMission)):
        return "MISSION" if action.start else None
    if isinstance(action, StartMission):
        return "MISSION"
    if isinstance(action, HoldPosition):
        return "HOLD"
    if isinstance(action, NaiveRtl):
        return "RETURN_TO_LAUNCH"
    return None


class ModeWatch:
    """The expected and the reported flight mode; ``takeover``: the next mode-changing action
    takes over whatever the mode (an operator's explicit command). Not thread safe (one owner)."""

    def __init__(self) -> None:
        self.expected: str | None = None
        self.reported = "UNKNOWN"
        self.takeover = False
        self.text = ""                      # the autopilot's latest warning, and when it came
        self.text_ns = 0
        # the last stand-down: (state, expected mode) before it, and when (`undo_for_restart`)
        self.stood: tuple[MissionState, str | None, int] | None = None


def stamp(core: MissionCore, action: AutopilotAction) -> AutopilotAction:
    """``action`` as it goes out: a mode change carries the mode seen now (or None when taking
    over) and becomes the expected mode; a start gets the item the core is at."""
    target = mode_of(action)
    if target is None or isinstance(action, EnsureMission):
        if target is not None:
            core.modes.expected = target
        return action
    w = core.modes
    seen = None if w.takeover or core.vehicle.flight_mode == "UNKNOWN" else core.vehicle.flight_mode
    w.takeover, w.expected = False, target
    if isinstance(action, StartMission):
        return replace(action, seq=max(core.current_seq, 0), expect_mode=seen)
    return replace(action, expect_mode=seen)


def on_telemetry(core: MissionCore, v: VehicleState, was: VehicleState) -> None:
    """Watch the reported mode (called before progress is judged)."""
    w = core.modes
    if v.autopilot_text and v.autopilot_text != was.autopilot_text:
        w.text, w.text_ns = v.autopilot_text, core.now_ns
    if not v.connected:
        w.reported = "UNKNOWN"               # a reconnection starts from what the autopilot says
        return
    prev, w.reported = w.reported, v.flight_mode
    if v.flight_mode == prev or v.flight_mode == "UNKNOWN":
        return
    m = core.mission
    if core.state is S.READY:
        if v.flight_mode == "MISSION" and v.in_air and m is not None and v.mission_total == len(m.points):
            core.go(S.MISSION, "autopilot", "mission started on the autopilot")
        return
    if core.state is S.STOOD_DOWN:
        if v.flight_mode == "MISSION" and m is not None and v.mission_total == len(m.points):
            take_over(core, "mission mode set on the autopilot")
        return
    if core.state not in FLYING:
        return
    if prev == "UNKNOWN":                    # (re)connected: only a mode the daemon never sets is foreign
        if v.flight_mode not in OWN_MODES and v.flight_mode != w.expected:
            stand_down(core, v.flight_mode)
        return
    if w.expected is not None and v.flight_mode != w.expected:
        stand_down(core, v.flight_mode)


def stand_down(core: MissionCore, mode: str) -> None:
    """The autopilot flies on its own (``mode``): hands off until `take_over`."""
    core.cancel_planning()
    core.ledger.abandon()
    w = core.modes
    w.stood = (core.state, w.expected, core.now_ns)
    w.expected, w.takeover = None, False
    why = f" after {w.text!r}" if w.text and core.now_ns - w.text_ns < 10_000_000_000 else ""
    fault = core.faults.active_reason()
    core.go(S.STOOD_DOWN, f"autopilot_{mode}".lower(),
            f"autopilot switched to {mode}{why}{f' ({fault})' if fault else ''}, not asked by the daemon: "
            "standing down; the daemon takes over again on `resume` (or another command) from the ground, "
            "or when the autopilot is switched back to Mission")
    log.warning("autopilot changed mode to %s on its own: standing down", mode,
                extra={"event": "stand_down", "mode": mode, "autopilot_text": w.text})


#: A stand-down this close before a restart is seen was the reboot's boot mode: the autopilot's
#: HEARTBEAT can come before the SYSTEM_TIME whose boot time shows the reboot (both ~1 Hz).
RESTART_RACE_NS = 5_000_000_000


def undo_for_restart(core: MissionCore) -> bool:
    """After a restart was seen: a stand-down of the last `RESTART_RACE_NS` into a mode the daemon
    sets itself (HOLD: the mode PX4 boots in) is undone; the core is back in the state it flew,
    for the reconnection to ensure its mission. True if it was undone."""
    w = core.modes
    if core.state is not S.STOOD_DOWN or w.stood is None:
        return False
    state, expected, at_ns = w.stood
    if core.now_ns - at_ns > RESTART_RACE_NS or core.vehicle.flight_mode not in OWN_MODES:
        return False
    from onboard.core.mission.snapshot import resume_planning
    w.stood, w.expected = None, expected
    state = resume_planning(core, state)
    core.go(state, "autopilot_restarted",
            f"the mode change {RESTART_RACE_NS / 1e9:.0f} s before was the autopilot's restart, not its decision: "
            f"flying on in {state.value}")
    log.warning("stand-down undone: the autopilot had restarted", extra={"event": "stand_down_undone",
                                                                          "state": state.value})
    return True


def take_over(core: MissionCore, cause: str) -> None:
    """The autopilot flies the daemon's mission again: carry on as that mission's kind says."""
    m = core.mission
    new = TAKEOVER_STATE[m.kind] if m is not None else S.HOLD
    core.modes.expected = "MISSION"
    core.go(new, "takeover", f"{cause}: the daemon flies its {m.kind.value if m else ''} mission again")
    if core.link is LinkState.LOST and new in RTH_ON_LINK_LOSS:
        core.rth("link_lost")
