"""The autopilot action ledger: which actions are in flight, which wait for the autopilot, and
when a failed one is sent again.

Every autopilot action belongs to a *slot*: ``mission`` (what the autopilot flies: upload,
ensure), ``mode`` (start, set current item, hold, RTL) or ``params`` (read / set parameters).
Each action is *stamped* as it goes out, first or again (`autopilot_events.stamp`: the mode the
core sees then). Rules:

- While the autopilot is disconnected an action is deferred; only the latest one per slot is
  kept (logged once per disconnection) and all are sent, mission first, on reconnection.
- Actions in flight when the autopilot disconnects are deferred the same way (they will fail).
- A failed action is deferred (unless a newer one took its slot) and sent again, with a new id,
  ``autopilot_retry_s`` after the failure.
- A new mission supersedes a deferred mission; a started mission supersedes a deferred mode change.
- A stand-down abandons everything (`abandon`): nothing deferred or in flight is sent again.
- An action the adapter did not carry out because the autopilot changed mode on its own
  (``ActionDone.autopilot_mode``) is not retried: the core stands down.

Reactions (called by `MissionCore.step`): ``on_done`` (a mission the autopilot confirms flying
has its first item checked again: `goals.first_item` with the pose at that time, since the
aircraft may have passed items during the transfer; a later one is set with `SetCurrentItem`).
On a (re)connection or restart `reconnect.on_vehicle` ensures the mission first
(``connected(first)``), then the deferred actions go out and the parameters are read again.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

from onboard.core.mission import faults
from onboard.core.mission.autopilot_events import stand_down
from onboard.core.mission.goals import first_item
from onboard.core.mission.model import (ActionDone, AutopilotAction, EnsureMission, ReadParams, SetCurrentItem,
                                        SetParams, UploadMission)

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

SLOTS = ("mission", "mode", "params")


def slot_of(action: AutopilotAction) -> str:
    """``mission`` for what the autopilot flies, ``params`` for its parameters, ``mode`` for the rest."""
    if isinstance(action, (UploadMission, EnsureMission)):
        return "mission"
    return "params" if isinstance(action, (ReadParams, SetParams)) else "mode"


class ActionLedger:
    """Deferred and in-flight autopilot actions. Not thread safe (one owner)."""

    def __init__(self, stamp: Callable[[AutopilotAction], AutopilotAction] = lambda a: a) -> None:
        self.deferred: dict[str, AutopilotAction] = {}
        self.inflight: dict[int, AutopilotAction] = {}
        self.retry_at_ns: int | None = None
        self._stamp = stamp
        self._logged = False

    def send(self, action: AutopilotAction, connected: bool) -> list[AutopilotAction]:
        """``[action]`` to execute now (recorded in flight), or ``[]`` when it is deferred."""
        slot = slot_of(action)
        if not connected:
            self.deferred[slot] = action
            if not self._logged:
                log.warning("autopilot absent: deferring %s", type(action).__name__,
                            extra={"event": "autopilot_deferred", "action": type(action).__name__})
                self._logged = True
            return []
        if slot == "mission":
            self.deferred.pop("mission", None)
        action = self._stamp(action)
        self.inflight[action.action_id] = action
        return [action]

    def forget(self, slot: str) -> None:
        """Drop the deferred action of ``slot`` (superseded)."""
        self.deferred.pop(slot, None)

    def abandon(self) -> None:
        """Forget every deferred and in-flight action (a stand-down: the autopilot flies on its own)."""
        self.deferred.clear()
        self.inflight.clear()
        self.retry_at_ns = None

    def disconnected(self, state: str = "") -> None:
        """The autopilot went away: what was in flight is sent again on reconnection."""
        log.warning("autopilot disconnected; keeping state %s", state,
                    extra={"event": "autopilot_lost", "state": state})
        self._logged = False
        for action in self.inflight.values():
            self.deferred.setdefault(slot_of(action), action)
        self.inflight.clear()

    def connected(self, first: AutopilotAction | None = None, state: str = "") -> list[AutopilotAction]:
        """The autopilot is back: ``first`` (an ensure after a restart), then the deferred actions."""
        log.info("autopilot connected", extra={"event": "autopilot_connected", "state": state,
                                               "deferred": sorted(self.deferred)})
        self._logged = False
        out: list[AutopilotAction] = []
        if first is not None:
            out += self.send(first, connected=True)
        for slot in SLOTS:
            act = self.deferred.pop(slot, None)
            if act is not None:
                out += self.send(act, connected=True)
        return out

    def done(self, ev: ActionDone, now_ns: int, retry_s: float) -> AutopilotAction | None:
        """Record a result: the action when it succeeded; a failure is deferred for a retry."""
        action = self.inflight.pop(ev.action_id, None)
        if action is None:
            return None
        if ev.ok:
            return action
        log.warning("autopilot action %s failed: %s; retrying", type(action).__name__, ev.reason,
                    extra={"event": "autopilot_action_failed", "action": type(action).__name__, "reason": ev.reason})
        self.deferred.setdefault(slot_of(action), action)
        self.retry_at_ns = now_ns + int(retry_s * 1e9)
        return None

    def due(self, now_ns: int, connected: bool, new_id: Callable[[], int]) -> list[AutopilotAction]:
        """The deferred actions to send again now (each with a new id) once the retry time passed."""
        if self.retry_at_ns is None or now_ns < self.retry_at_ns or not connected:
            return []
        self.retry_at_ns = None
        out: list[AutopilotAction] = []
        for slot in SLOTS:
            act = self.deferred.pop(slot, None)
            if act is not None:
                out += self.send(replace(act, action_id=new_id()), connected=True)
        return out


# -------------------------------------------------------------------------------------- reactions
def on_done(core: MissionCore, ev: ActionDone) -> None:
    """An autopilot action finished; a started mission gets its first item checked again; one
    refused because the autopilot changed mode on its own stands the daemon down."""
    if ev.autopilot_mode:
        if core.ledger.inflight.pop(ev.action_id, None) is not None:
            stand_down(core, ev.autopilot_mode)
        return
    done = core.ledger.done(ev, core.now_ns, core.cfg.autopilot_retry_s)
    if not isinstance(done, (UploadMission, EnsureMission)) or not done.start or done.mission is not core.mission:
        return
    v, n = core.vehicle, len(done.mission.points)
    if faults.position_stale(core):
        return                                # the pose is not the aircraft's: keep the core's choice
    k = first_item(v.pose, done.mission.points, done.current_seq)
    if k > done.current_seq and not (v.mission_total == n and v.mission_current_seq >= k):
        log.info("the aircraft passed mission items during the upload: current item %d -> %d", done.current_seq, k,
                 extra={"event": "first_item_moved", "from": done.current_seq, "to": k})
        core.current_seq = k
        core.touch()
        core.send(SetCurrentItem(core.new_id(), k))
