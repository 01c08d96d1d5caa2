"""`AutopilotService`: executes the core's autopilot actions in order and feeds telemetry back.

Actions are executed one at a time, in the order the core emitted them (a mission upload must
finish before the mode change that follows it), exactly as decided: the service chooses nothing
(not the current item, not a retry). An upload with a ``first_part`` is two uploads: its first
items (flown at once), then the whole list, continued from the item the autopilot reports on
the first part. Each result goes back to the core as `ActionDone`, preceded
by the adapter's latest `VehicleState`, so the core judges the result with the pose of that moment;
a `DownloadMission` carries the mission read (``downloaded``).
Telemetry: whenever the adapter signals ``updated`` the latest `VehicleState` is posted, at most
``max_rate_hz`` (conflating). Parameters read or set come back as `AutopilotParams` before the
`ActionDone`. Operator notices (`Notify`, STATUSTEXT) go out on a queue of their own
(``run_notices``) so that a long upload never delays them; a failed one is logged and dropped.

Error handling: an `AutopilotError` becomes ``ActionDone(ok=False, reason)`` (the core decides
about a retry); a `ModeTakenError` also names the mode the autopilot switched to on its own
(``autopilot_mode``: the core stands down); anything else is a bug and ends the task (and the
daemon's task group).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from shared.plan import GeoPoint
from onboard.adapters.autopilot import Autopilot, AutopilotError, ModeTakenError
from onboard.core import (Action, ActionDone, DownloadMission, EnsureMission, Event, HoldPosition, NaiveRtl,
                          SetCurrentItem, StartMission, Telemetry, UploadMission)
from onboard.core.mission.model import AutopilotParams, Notify, ReadParams, SetParams

log = logging.getLogger(__name__)


class AutopilotService:
    def __init__(self, autopilot: Autopilot, post: Callable[[Event], None], max_rate_hz: float = 10.0) -> None:
        self.autopilot = autopilot
        self._post = post
        self._period_s = 1.0 / max_rate_hz
        self._actions: asyncio.Queue[Action] = asyncio.Queue()
        self._notices: asyncio.Queue[Notify] = asyncio.Queue(maxsize=64)
        self.executed: list[str] = []

    def submit(self, action: Action) -> None:
        if isinstance(action, Notify):
            if self._notices.full():
                log.warning("operator notice dropped (queue full): %s", action.text,
                            extra={"event": "notice_dropped", "text": action.text})
                return
            self._notices.put_nowait(action)
            return
        self._actions.put_nowait(action)

    async def run_actions(self) -> None:
        while True:
            action = await self._actions.get()
            ok, reason, mode, downloaded = True, "", "", None
            try:
                downloaded = await self._execute(action)
            except ModeTakenError as exc:
                ok, reason, mode = False, str(exc), exc.mode
            except AutopilotError as exc:
                ok, reason = False, str(exc)
            name = type(action).__name__
            self.executed.append(name)
            log.info("autopilot %s %s%s", name, "done" if ok else "failed", f": {reason}" if reason else "",
                     extra={"event": "autopilot_action", "action": name, "ok": ok, "reason": reason})
            self._post(Telemetry(self.autopilot.vehicle))
            self._post(ActionDone(action.action_id, ok, reason, mode, downloaded))  # type: ignore[union-attr]

    async def run_notices(self) -> None:
        """Send the operator notices (STATUSTEXT), in order."""
        while True:
            n = await self._notices.get()
            try:
                await self.autopilot.send_status_text(n.severity, n.text)
            except AutopilotError as exc:
                log.info("operator notice not sent (%s): %s", exc, n.text,
                         extra={"event": "notice_not_sent", "text": n.text, "error": str(exc)})

    async def _execute(self, a: Action) -> tuple[GeoPoint, ...] | None:
        """Carry out ``a``; a download returns the mission read (() when not a list of waypoints)."""
        ap = self.autopilot
        if isinstance(a, DownloadMission):
            return tuple(await ap.download_mission() or ())
        if isinstance(a, UploadMission):
            pts = a.mission.points
            if a.start and a.current_seq < a.first_part < len(pts):
                # the first part flies while the rest uploads; the whole list then continues from
                # the item the autopilot reports on the first part (the same items, same indices)
                await ap.upload_mission(pts[:a.first_part], True, a.current_seq, a.expect_mode)
                v = ap.vehicle
                seq = max(a.current_seq, v.mission_current_seq) if v.mission_total == a.first_part else a.current_seq
                await ap.upload_mission(pts, True, seq, a.expect_mode)
            else:
                await ap.upload_mission(pts, a.start, a.current_seq, a.expect_mode)
        elif isinstance(a, EnsureMission):
            await ap.ensure_mission(a.mission.points, a.current_seq, a.start)
        elif isinstance(a, SetCurrentItem):
            await ap.set_current_item(a.seq)
        elif isinstance(a, StartMission):
            await ap.start_mission(a.seq, a.expect_mode)
        elif isinstance(a, HoldPosition):
            await ap.hold(a.alt_amsl_m, a.expect_mode)
        elif isinstance(a, NaiveRtl):
            await ap.return_to_launch(a.expect_mode)
        elif isinstance(a, ReadParams):
            self._post_params(a.names, await ap.read_params(a.names))
        elif isinstance(a, SetParams):
            self._post_params([n for n, _ in a.values], await ap.set_params(a.values))
        else:
            raise AutopilotError(f"action: {type(a).__name__} is not an autopilot action")
        return None

    def _post_params(self, names: list[str] | tuple[str, ...], values: dict[str, float]) -> None:
        self._post(AutopilotParams(tuple(sorted(values.items())), tuple(n for n in names if n not in values)))

    async def run_telemetry(self) -> None:
        ev = self.autopilot.updated
        self._post(Telemetry(self.autopilot.vehicle))      # the initial state, even if nothing changes
        while True:
            await ev.wait()
            ev.clear()
            self._post(Telemetry(self.autopilot.vehicle))
            await asyncio.sleep(self._period_s)
