"""The autopilot's connection, its restarts, and a core that lost its own state (issue 15 rows 7, 9).

Reactions (called by `MissionCore.step`), applying the pure decisions of `onboard.core.recovery`:

- ``on_vehicle`` (every telemetry, the core's one telemetry path): the mode watch
  (`autopilot_events`: a mode change the daemon did not ask for stands it down) and the faults
  (`faults`: GPS, frozen telemetry) see it first. Then a connection, a reconnection, or a restart
  of the autopilot (``VehicleState.autopilot_restarts`` grew: its boot time went back, which a
  reboot shorter than MAVSDK's 3 s disconnect timeout shows only that way) *ensures* the core's
  mission (`recovery.resume_after_reconnect`: kept when the autopilot still has it, else uploaded
  again, started again at the first item still ahead in the states that fly it), sends what the
  ledger deferred and reads the autopilot's parameters again (`autopilot_params`). A restart is
  a reconnection for the mode watch too: the mode the autopilot boots in is not a decision of
  its own (only a mode the daemon never commands stands it down), and a naive RTL or a hold is
  commanded again; a stand-down just before the restart was seen (the boot mode's HEARTBEAT came
  before the boot time) is undone (`autopilot_events.undo_for_restart`). A disconnection or restart defers what was in flight (`ledger`).
- ``lost`` / ``on_done`` / ``on_tick``: a core started without a usable state (state file
  corrupt, unusable, or missing from a folder used before) *adopts* the autopilot's truth:
  once the autopilot is connected and reports a position and a flight mode (MAVSDK's first
  connected report may have neither: adopting then would take "UNKNOWN" for the truth), it
  downloads the mission on board (`DownloadMission`) and takes the state
  `recovery.adopt_autopilot_truth` gives with the telemetry of that moment; a failed download is
  asked again after ``autopilot_retry_s``. An adoption on the ground (IDLE) keeps watching:
  while the core is still IDLE with no plan, a change of the in-air flag or the flight mode asks
  again, so an aircraft is never left IDLE in the air (a late in-air report included). A plan or
  a mission the core got meanwhile wins. The adopted mode is the one the mode watch expects
  (a later change by the autopilot stands the daemon down). An adopted state that returns home
  on link loss does so at once when the link is already LOST.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

from onboard.core.link import LinkState
from onboard.core.mission import autopilot_events, autopilot_params, faults
from onboard.core.recovery import AutopilotTruth, adopt_autopilot_truth, resume_after_reconnect
from onboard.core.mission.model import (ActionDone, AutopilotAction, DownloadMission, EnsureMission, MissionState,
                                        NaiveRtl, VehicleState)
from onboard.core.mission.status import status_of
from onboard.core.mission.transitions import RTH_ON_LINK_LOSS, StateMachine

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

S = MissionState


@dataclass
class Adopter:
    """Whether the core waits to adopt the autopilot's truth, and the download asked for it."""

    wanted: bool = False
    asked_id: int | None = None          # the DownloadMission in flight
    retry_at_ns: int | None = None       # after a failed download
    seen: tuple[bool, str] | None = None  # (in_air, flight_mode) of the last adoption


def lost(core: MissionCore, why: str) -> MissionCore:
    """A fresh ``core`` made to adopt the autopilot's truth at its first connection."""
    core.adopter.wanted = True
    core.machine = StateMachine(S.IDLE, f"state {why}: asking the autopilot what it flies")
    core.status = status_of(core)
    log.error("mission state %s; adopting the autopilot's truth when it connects", why,
              extra={"event": "state_lost", "why": why})
    return core


def _adopting(core: MissionCore) -> bool:
    return core.adopter.wanted and core.state is S.IDLE and core.plan is None and core.mission is None


def _ask_when_known(core: MissionCore) -> None:
    """Download the mission on board once the telemetry says what the autopilot does, and again
    when that changed since the last adoption (nothing while a download runs or waits to retry)."""
    ad, v = core.adopter, core.vehicle
    if (_adopting(core) and ad.asked_id is None and ad.retry_at_ns is None and v.connected
            and v.pose is not None and v.flight_mode != "UNKNOWN" and (v.in_air, v.flight_mode) != ad.seen):
        ad.asked_id = core.new_id()
        core.emit(DownloadMission(ad.asked_id))


def on_vehicle(core: MissionCore, v: VehicleState) -> None:
    """New telemetry ``v`` (becomes ``core.vehicle``): react to connection edges and restarts."""
    was, core.vehicle = core.vehicle, v
    restarted = v.autopilot_restarts > was.autopilot_restarts
    if restarted:
        core.modes.reported = "UNKNOWN"          # its boot mode is a reconnection's, not a decision
    autopilot_events.on_telemetry(core, v, was)
    faults.on_telemetry(core, v, was)
    if was.connected and (restarted or not v.connected):
        core.ledger.disconnected(core.state.value)
    if restarted:
        autopilot_events.undo_for_restart(core)
        log.warning("the autopilot restarted (%d seen); ensuring the mission in %s", v.autopilot_restarts,
                    core.state.value, extra={"event": "autopilot_restarted", "restarts": v.autopilot_restarts,
                                             "state": core.state.value, "current_seq": core.current_seq})
    if v.connected and (restarted or not was.connected):
        _connected(core, restarted)
    _ask_when_known(core)


def _connected(core: MissionCore, restarted: bool) -> None:
    first: AutopilotAction | None = None
    if not _adopting(core) and "mission" not in core.ledger.deferred:
        r = resume_after_reconnect(core.state, core.mission, core.current_seq, core.vehicle.pose)
        if r is not None:
            first = EnsureMission(core.new_id(), r.mission, r.current_seq, r.start)
    core.emit(*core.ledger.connected(first, core.state.value))
    autopilot_params.on_connected(core)
    if restarted and core.state is S.NAIVE_RTL:
        core.send(NaiveRtl(core.new_id()))
    elif restarted and core.state is S.HOLD:
        core.hold()


def on_done(core: MissionCore, ev: ActionDone) -> None:
    """The answer to the adoption's `DownloadMission` (other actions are the ledger's)."""
    ad = core.adopter
    if ev.action_id != ad.asked_id:
        return
    ad.asked_id = None
    if not ev.ok:
        ad.retry_at_ns = core.now_ns + int(core.cfg.autopilot_retry_s * 1e9)
        log.warning("mission download for the adoption failed: %s; asking again", ev.reason,
                    extra={"event": "adoption_download_failed", "reason": ev.reason})
        return
    if not _adopting(core):
        ad.wanted = False                        # a plan or a mission arrived meanwhile: it wins
        return
    v = core.vehicle
    a = adopt_autopilot_truth(AutopilotTruth(v.flight_mode, v.armed, v.in_air, v.mission_current_seq,
                                             tuple(ev.downloaded or ())))
    ad.wanted, ad.seen = a.state is S.IDLE, (v.in_air, v.flight_mode)   # on the ground: keep watching
    core.mission, core.current_seq = a.mission, a.current_seq
    core.tracker.clear()
    core.modes.expected = v.flight_mode if a.state is not S.IDLE else None
    core.go(a.state, "adopted", a.reason)
    log.warning("%s", a.reason, extra={"event": "adopted", "state": a.state.value, "current_seq": a.current_seq,
                                        "n_items": len(a.mission.points) if a.mission else 0,
                                        "flight_mode": v.flight_mode, "in_air": v.in_air})
    if core.link is LinkState.LOST and a.state in RTH_ON_LINK_LOSS:
        core.rth("link_lost")


def on_tick(core: MissionCore) -> None:
    """Ask again for a download that failed, once ``autopilot_retry_s`` passed."""
    ad = core.adopter
    if ad.retry_at_ns is not None and core.now_ns >= ad.retry_at_ns:
        ad.retry_at_ns = None
        _ask_when_known(core)
