"""`TelemetryService`: publishes what the mission core published, to the ground and to systemd.

It reads only the frozen `MissionStatus` the core publishes after every step (through the
`MissionService` that owns the core), never the core itself:

- the daemon `Status` on the ground link at ``rate_hz`` (1-10 Hz), and at once when the state
  or the mission changes;
- the `MissionReport` (the points the autopilot flies) when the mission changes, and again every
  ``mission_period_s`` so that a ground station that joins late, or missed a sample, gets it;
- systemd's STATUS= line, sent only when it changes.

Ends when the ground link is closed (shutdown).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from typing import Protocol

from shared.plan import Status
from shared.plan.codec import encode
from shared.plan.schemas import MissionReport
from onboard.adapters.ground import GroundLink, LinkClosedError
from onboard.adapters.sdnotify import SdNotifier
from onboard.core import MissionStatus

log = logging.getLogger(__name__)


class StatusSource(Protocol):
    """Where the core's published status is read (`MissionService`)."""

    @property
    def status(self) -> MissionStatus: ...

    @property
    def changed(self) -> asyncio.Event: ...     # set when the state or the mission changed


def build_status(vehicle_id: str, s: MissionStatus, t_unix_ns: int, time_source: str = "system") -> Status:
    """The wire `Status` of a published `MissionStatus` (the reason says when the autopilot is absent;
    ``time_source`` where the daemon's UTC comes from, `onboard.core.clock.TimeSource`)."""
    v = s.vehicle
    reason = s.reason if v.connected else f"waiting for the autopilot; {s.reason}"
    kind = s.mission_kind
    return Status(vehicle_id=vehicle_id, t_unix_ns=t_unix_ns, state=s.state.value, reason=reason[:500],
                  pose=v.pose, flight_mode=v.flight_mode, armed=v.armed, mission_current_seq=s.current_seq,
                  mission_total=len(s.mission.points) if s.mission else 0, plan_id=s.plan_id,
                  plan_version=s.plan_version, map_bundle_id=s.map_bundle_id, autopilot_connected=v.connected,
                  gcs_link=s.link.value, mission_id=s.mission_id, mission_kind=kind.value if kind else "",
                  time_source=time_source)


def build_mission_report(vehicle_id: str, s: MissionStatus, t_unix_ns: int) -> MissionReport | None:
    """The `MissionReport` of the published mission (None without one), with the map that was
    active when the mission was made (the current map when that is not known, after a restore)."""
    m = s.mission
    if m is None:
        return None
    return MissionReport(vehicle_id, t_unix_ns, m.mission_id, m.kind.value, m.plan_id,
                         s.mission_map_bundle_id or s.map_bundle_id, m.points)


class TelemetryService:
    def __init__(self, vehicle_id: str, source: StatusSource, link: GroundLink, notifier: SdNotifier,
                 rate_hz: float, clock_unix_ns: Callable[[], int] = time.time_ns,
                 mission_period_s: float = 5.0, time_source: Callable[[], str] = lambda: "system") -> None:
        self.vehicle_id = vehicle_id
        self.source = source
        self.link = link
        self.notifier = notifier
        self.period_s = 1.0 / rate_hz
        self.mission_period_s = mission_period_s
        self._clock = clock_unix_ns
        self._time_source = time_source
        self._last_line = ""
        self.published = 0

    def status_line(self, s: Status) -> str:
        ap = "autopilot ok" if s.autopilot_connected else "waiting for autopilot"
        return (f"{s.state} {ap}, gcs {s.gcs_link}, plan {s.plan_id or '-'}, map {s.map_bundle_id or '-'}, "
                f"time {s.time_source}")

    async def run(self) -> None:
        loop = asyncio.get_running_loop()
        changed = self.source.changed
        mission_id, mission_due = "", loop.time()
        while True:
            changed.clear()
            ms = self.source.status
            now_unix = self._clock()
            s = build_status(self.vehicle_id, ms, now_unix, self._time_source())
            try:
                self.link.publish_status(encode(s))
                self.published += 1
                if ms.mission_id and (ms.mission_id != mission_id or loop.time() >= mission_due):
                    report = build_mission_report(self.vehicle_id, ms, now_unix)
                    if report is not None:
                        self.link.publish_mission(encode(report))
                    mission_id, mission_due = ms.mission_id, loop.time() + self.mission_period_s
            except LinkClosedError:
                return
            line = self.status_line(s)
            if line != self._last_line:
                self._last_line = line
                self.notifier.status(line)
            try:
                async with asyncio.timeout(self.period_s):
                    await changed.wait()
            except TimeoutError:
                pass
