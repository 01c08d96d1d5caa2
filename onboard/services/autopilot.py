"""`AutopilotService`: executes the core's autopilot actions in order and feeds telemetry back.

Actions are executed one at a time, in the order the core emitted them (a mission upload must
finish before the mode change that follows it), exactly as decided: the service chooses nothing
(not the current item, not a retry). Each result goes back to the core as `ActionDone`, preceded
by the adapter's latest `VehicleState`, so the core judges the result with the pose of that moment;
a `DownloadMission` carries the mission read (``downloaded``).
Telemetry: whenever the adapter signals ``updated`` the latest `VehicleState` is posted, at most
``max_rate_hz`` (conflating).

Error handling: an `AutopilotError` becomes ``ActionDone(ok=False, reason)`` (the core decides
about a retry); anything else is a bug and ends the task (and the daemon's task group).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from onboard.adapters.autopilot import Autopilot, AutopilotError
from shared.plan import GeoPoint
from onboard.core import (Action, ActionDone, DownloadMission, EnsureMission, Event, HoldPosition, NaiveRtl,
                          SetCurrentItem, StartMission, Telemetry, UploadMission)

log = logging.getLogger(__name__)


class AutopilotService:
    def __init__(self, autopilot: Autopilot, post: Callable[[Event], None], max_rate_hz: float = 10.0) -> None:
        self.autopilot = autopilot
        self._post = post
        self._period_s = 1.0 / max_rate_hz
        self._actions: asyncio.Queue[Action] = asyncio.Queue()
        self.executed: list[str] = []

    def submit(self, action: Action) -> None:
        self._actions.put_nowait(action)

    async def run_actions(self) -> None:
        while True:
            action = await self._actions.get()
            ok, reason, downloaded = True, "", None
            try:
                downloaded = await self._execute(action)
            except AutopilotError as exc:
                ok, reason = False, str(exc)
            name = type(action).__name__
            self.executed.append(name)
            log.info("autopilot %s %s%s", name, "done" if ok else "failed", f": {reason}" if reason else "",
                     extra={"event": "autopilot_action", "action": name, "ok": ok, "reason": reason})
            self._post(Telemetry(self.autopilot.vehicle))
            self._post(ActionDone(action.action_id, ok, reason, downloaded))  # type: ignore[union-attr]

    async def _execute(self, a: Action) -> tuple[GeoPoint, ...] | None:
        """Carry out ``a``; a download returns the mission read (() when not a list of waypoints)."""
        ap = self.autopilot
        if isinstance(a, DownloadMission):
            return tuple(await ap.download_mission() or ())
        if isinstance(a, UploadMission):
            await ap.upload_mission(a.mission.points, a.start, a.current_seq)
        elif isinstance(a, EnsureMission):
            await ap.ensure_mission(a.mission.points, a.current_seq, a.start)
        elif isinstance(a, SetCurrentItem):
            await ap.set_current_item(a.seq)
        elif isinstance(a, StartMission):
            await ap.start_mission()
        elif isinstance(a, HoldPosition):
            await ap.hold(a.alt_amsl_m)
        elif isinstance(a, NaiveRtl):
            await ap.return_to_launch()
        else:
            raise AutopilotError(f"action: {type(a).__name__} is not an autopilot action")
        return None

    async def run_telemetry(self) -> None:
        ev = self.autopilot.updated
        self._post(Telemetry(self.autopilot.vehicle))      # the initial state, even if nothing changes
        while True:
            await ev.wait()
            ev.clear()
            self._post(Telemetry(self.autopilot.vehicle))
            await asyncio.sleep(self._period_s)
