"""`TelemetryService`: publishes the daemon `Status` at the configured rate (1-10 Hz) and keeps
systemd's STATUS= line current (sent only when it changes)."""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable

from shared.plan import Status
from shared.plan.codec import encode
from onboard.adapters.ground import GroundLink, LinkClosedError
from onboard.adapters.sdnotify import SdNotifier
from onboard.core import LinkMonitor, MissionCore

log = logging.getLogger(__name__)


def build_status(vehicle_id: str, core: MissionCore, monitor: LinkMonitor, t_unix_ns: int,
                 time_source: str = "system") -> Status:
    v = core.vehicle
    plan = core.plan
    reason = core.reason
    if not v.connected:
        reason = f"waiting for the autopilot; {reason}"
    return Status(vehicle_id=vehicle_id, t_unix_ns=t_unix_ns, state=core.state.value, reason=reason[:500],
                  pose=v.pose, flight_mode=v.flight_mode, armed=v.armed,
                  mission_current_seq=core.current_seq, mission_total=len(core.mission.points) if core.mission else 0,
                  plan_id=plan.plan_id if plan else "", plan_version=plan.version if plan else 0,
                  map_bundle_id=core.map_bundle_id, autopilot_connected=v.connected,
                  gcs_link=monitor.state.value, time_source=time_source)


class TelemetryService:
    def __init__(self, vehicle_id: str, core: MissionCore, monitor: LinkMonitor, link: GroundLink,
                 notifier: SdNotifier, rate_hz: float, clock_unix_ns: Callable[[], int] = time.time_ns,
                 time_source: Callable[[], str] = lambda: "system") -> None:
        self.vehicle_id = vehicle_id
        self.core = core
        self.monitor = monitor
        self.link = link
        self.notifier = notifier
        self.period_s = 1.0 / rate_hz
        self._clock = clock_unix_ns
        self._time_source = time_source
        self._last_line = ""
        self.published = 0

    def status_line(self, s: Status) -> str:
        ap = "autopilot ok" if s.autopilot_connected else "waiting for autopilot"
        return (f"{s.state} {ap}, gcs {s.gcs_link}, plan {s.plan_id or '-'}, map {s.map_bundle_id or '-'}, "
                f"time {s.time_source}")

    async def run(self) -> None:
        while True:
            s = build_status(self.vehicle_id, self.core, self.monitor, self._clock(), self._time_source())
            try:
                self.link.publish_status(encode(s))
                self.published += 1
            except LinkClosedError:
                return
            line = self.status_line(s)
            if line != self._last_line:
                self._last_line = line
                self.notifier.status(line)
            await asyncio.sleep(self.period_s)
