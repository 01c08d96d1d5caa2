"""`MavsdkAutopilot`: the autopilot role over MAVSDK 4 (native ctypes binding), see `autopilot.Autopilot`.

Connection: one `Mavsdk` instance (component type COMPANION_COMPUTER) with ``add_any_connection``
(e.g. ``udpin://0.0.0.0:14540``); ``first_autopilot`` is retried until a PX4-like system answers.
MAVSDK marks the system disconnected 3 s after the last HEARTBEAT and reconnects the same
`System` on the next one, so the telemetry subscriptions are made once and survive reconnection;
``is_connected_state`` drives ``vehicle.connected``.

Missions: MISSION_ITEM_INT NAV_WAYPOINT (16), frame MAV_FRAME_GLOBAL_INT (5, altitude AMSL — the
SIL accepts it, `shared.sil.protocol.GLOBAL_FRAMES`), current=1 on the first item, autocontinue.
The current item is the one the core chose (``current_seq``, `MISSION_SET_CURRENT` after the
upload; ``set_current_item`` later). ``start_mission`` is PX4's DO_SET_MODE(AUTO, MISSION);
``hold`` is DO_SET_MODE(AUTO, LOITER),
with an altitude it is ``goto_location`` (DO_REPOSITION) at the current position.

Restarts: MAVLink SYSTEM_TIME's ``time_boot_ms`` (read through MAVSDK's MavlinkDirect plugin,
the JSON it gives bounded to `MAX_FIELDS_JSON` characters before it is parsed) going back by more
than `BOOT_BACKSTEP_MS` is a reboot of the autopilot: ``vehicle.autopilot_restarts`` counts them.
A reboot shorter than MAVSDK's 3 s heartbeat timeout (a SIL, a watchdog reset) leaves the
connection up, so this is the only sign of it; the 32-bit millisecond wrap after 49.7 days is
not one. An autopilot that sends no SYSTEM_TIME leaves the count at 0 (a long reboot is still a
reconnection).

Time: ``utc_sample`` is the autopilot's UTC (MAVLink SYSTEM_TIME.time_unix_usec, its GPS time,
through MAVSDK's ``subscribe_unix_epoch_time``) with the monotonic time it arrived, for
`onboard.adapters.system_clock.TrustedClock`. An autopilot that sends no SYSTEM_TIME, or zero
(no GPS fix yet), leaves it None; the daemon then falls back (its own clock if synchronised,
else sequence numbers only) and says so in its status (``time_source``).

Resource handling: ``run()`` owns the MAVSDK instance; cancelling it closes the subscriptions,
destroys the plugins and the instance. ``close()`` is idempotent.
Blocking: MAVSDK calls run in its executor threads (the asyncio wrapper); nothing blocks the loop.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import time
from collections.abc import AsyncIterator, Callable, Sequence
from dataclasses import replace
from typing import Any

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError
from mavsdk.asyncio.plugins.action import ActionAsync, ActionError
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync, MissionRawError
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from shared.plan import GeoPoint, Pose
from onboard.adapters.autopilot import AutopilotError
from onboard.core.mission.model import VehicleState

log = logging.getLogger(__name__)
_mavsdk_log = logging.getLogger("mavsdk")
_LEVELS = {0: logging.DEBUG, 1: logging.INFO, 2: logging.WARNING, 3: logging.ERROR}


def _route_mavsdk_log(level: Any, message: str, file: str | None, line: int) -> bool:
    """MAVSDK's own log lines into Python logging (JSON), instead of coloured text on stdout.

    Called on MAVSDK's thread; logging is thread safe and this only formats one record."""
    _mavsdk_log.log(_LEVELS.get(int(level), logging.INFO), "%s", message,
                    extra={"event": "mavsdk_log", "src": f"{file}:{line}" if file else None})
    return True

MAV_FRAME_GLOBAL_INT = 5
MAV_CMD_NAV_WAYPOINT = 16
_ERRORS = (ActionError, MissionRawError, MavsdkError)
#: how long ``ensure_mission`` waits for the autopilot's first mission progress report (s)
PROGRESS_WAIT_S = 2.5
#: a boot time this far below the last one is a reboot (UDP may reorder a few milliseconds)
BOOT_BACKSTEP_MS = 1000
#: the longest SYSTEM_TIME as MAVSDK's JSON that is parsed (it is about 90 characters)
MAX_FIELDS_JSON = 1024
_ABSOLUTE_FRAMES = (0, MAV_FRAME_GLOBAL_INT)       # MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT: altitude AMSL


def mission_items(points: Sequence[GeoPoint]) -> list[Any]:
    """MISSION_ITEM_INT list: NAV_WAYPOINT in GLOBAL_INT (AMSL), current=1 on item 0."""
    return [MissionItem(seq=i, frame=MAV_FRAME_GLOBAL_INT, command=MAV_CMD_NAV_WAYPOINT, current=int(i == 0),
                        autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=float("nan"),
                        x=int(round(p.lat_deg * 1e7)), y=int(round(p.lon_deg * 1e7)), z=float(p.alt_amsl_m),
                        mission_type=0)
            for i, p in enumerate(points)]


def same_mission(items: Sequence[Any], points: Sequence[GeoPoint], alt_tol_m: float = 0.05) -> bool:
    """True when downloaded items are exactly ``points`` as waypoints (degE7 positions, AMSL)."""
    if len(items) != len(points):
        return False
    for it, p in zip(items, points):
        if it.command != MAV_CMD_NAV_WAYPOINT or it.frame != MAV_FRAME_GLOBAL_INT:
            return False
        if it.x != int(round(p.lat_deg * 1e7)) or it.y != int(round(p.lon_deg * 1e7)):
            return False
        if abs(float(it.z) - p.alt_amsl_m) > alt_tol_m:
            return False
    return True


def mission_points(items: Sequence[Any]) -> list[GeoPoint] | None:
    """The positions of downloaded items when all are absolute global NAV_WAYPOINTs, else None."""
    out: list[GeoPoint] = []
    for it in items:
        if it.command != MAV_CMD_NAV_WAYPOINT or it.frame not in _ABSOLUTE_FRAMES:
            return None
        try:
            out.append(GeoPoint(it.x / 1e7, it.y / 1e7, float(it.z)))
        except (ValueError, TypeError):
            return None
    return out


def boot_ms_of(fields_json: str) -> int | None:
    """``time_boot_ms`` of a SYSTEM_TIME given as MAVSDK's JSON, None if absent or too long."""
    if len(fields_json) > MAX_FIELDS_JSON:
        return None
    try:
        ms = json.loads(fields_json).get("time_boot_ms")
    except (ValueError, AttributeError):
        return None
    return ms if isinstance(ms, int) and not isinstance(ms, bool) and 0 <= ms < 2**32 else None


def rebooted(last_ms: int | None, ms: int) -> bool:
    """True when the boot time ``ms`` after ``last_ms`` went back (a reboot), not when it wrapped."""
    if last_ms is None or ms + BOOT_BACKSTEP_MS > last_ms:
        return False
    return not (last_ms > 2**32 - 60_000 and ms < 60_000)


_MODES = {"HOLD": "HOLD", "MISSION": "MISSION", "RETURN_TO_LAUNCH": "RETURN_TO_LAUNCH"}


class MavsdkAutopilot:
    def __init__(self, url: str, first_autopilot_timeout_s: float = 10.0) -> None:
        self.url = url
        self._timeout_s = first_autopilot_timeout_s
        self.vehicle = VehicleState()
        self.updated = asyncio.Event()
        self._tel: TelemetryAsync | None = None
        self._act: ActionAsync | None = None
        self._mr: MissionRawAsync | None = None
        self._system: Any = None
        self._boot_ms: int | None = None
        self._closed = False
        self._heading_deg = 0.0
        self._ground = (0.0, 0.0)
        self.utc_sample: tuple[int, int] | None = None     # (autopilot UTC ns, monotonic ns at arrival)

    def _set(self, **kw: Any) -> None:
        self.vehicle = replace(self.vehicle, **kw)
        self.updated.set()

    # ------------------------------------------------------------------------------------ run
    async def run(self) -> None:
        from mavsdk.logging import log_subscribe, log_unsubscribe
        log_subscribe(_route_mavsdk_log)
        try:
            await self._run()
        finally:
            log_unsubscribe()

    async def _run(self) -> None:
        cfg = Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
        async with Mavsdk(cfg) as mavsdk:
            await mavsdk.add_any_connection(self.url)
            log.info("mavsdk listening on %s", self.url, extra={"event": "mavsdk_connecting", "url": self.url})
            system = None
            while system is None and not self._closed:
                system = await mavsdk.first_autopilot(timeout_s=self._timeout_s)
                if system is None:
                    log.info("no autopilot on %s yet", self.url, extra={"event": "autopilot_waiting"})
            if system is None:
                return
            self._system = system
            self._tel, self._act, self._mr = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
            try:
                async with asyncio.TaskGroup() as tg:
                    tg.create_task(self._watch(system.is_connected_state(), self._on_connected))
                    tg.create_task(self._watch(self._tel.subscribe_position(), self._on_position))
                    tg.create_task(self._watch(self._tel.subscribe_heading(), self._on_heading))
                    tg.create_task(self._watch(self._tel.subscribe_velocity_ned(), self._on_velocity))
                    tg.create_task(self._watch(self._tel.subscribe_flight_mode(), self._on_mode))
                    tg.create_task(self._watch(self._tel.subscribe_armed(), lambda a: self._set(armed=bool(a))))
                    tg.create_task(self._watch(self._tel.subscribe_in_air(), lambda a: self._set(in_air=bool(a))))
                    tg.create_task(self._watch(self._mr.subscribe_mission_progress(), self._on_progress))
                    tg.create_task(self._watch_utc(self._tel))
                    tg.create_task(self._watch_boot(system))
            finally:
                for plugin in (self._tel, self._act, self._mr):
                    try:
                        plugin.destroy()
                    except Exception:
                        pass
                self._tel = self._act = self._mr = None
                self._set(connected=False)

    async def _watch(self, gen: AsyncIterator[Any], on: Callable[[Any], Any]) -> None:
        try:
            async for value in gen:
                r = on(value)
                if asyncio.iscoroutine(r):
                    await r
        finally:
            await gen.aclose()  # type: ignore[attr-defined]

    async def _watch_utc(self, tel: TelemetryAsync) -> None:
        """The autopilot's UTC, optional: a failing subscription is logged, never fatal."""
        try:
            await self._watch(tel.subscribe_unix_epoch_time(), self._on_unix_epoch)
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            log.warning("no UTC from the autopilot (%s); the daemon falls back to its own clock or none", exc,
                        extra={"event": "autopilot_utc_unavailable", "error": str(exc)})

    async def _watch_boot(self, system: Any) -> None:
        """The autopilot's boot time (restarts), optional: a failing subscription is logged, never fatal."""
        md = MavlinkDirectAsync(system)
        try:
            await self._watch(md.subscribe_message("SYSTEM_TIME"), lambda m: self._on_boot_ms(boot_ms_of(m.fields_json)))
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            log.warning("no boot time from the autopilot (%s); a reboot shows only as a reconnection", exc,
                        extra={"event": "autopilot_boot_time_unavailable", "error": str(exc)})
        finally:
            try:
                md.destroy()
            except Exception:
                pass

    def _on_boot_ms(self, ms: int | None) -> None:
        if ms is None:
            return
        if rebooted(self._boot_ms, ms):
            n = self.vehicle.autopilot_restarts + 1
            log.warning("autopilot restarted: boot time %d ms after %d ms", ms, self._boot_ms,
                        extra={"event": "autopilot_reboot", "boot_ms": ms, "last_boot_ms": self._boot_ms,
                               "restarts": n})
            self._set(autopilot_restarts=n)
        self._boot_ms = ms

    def _on_unix_epoch(self, time_us: Any) -> None:
        us = int(time_us)
        if us <= 0:
            return                          # SYSTEM_TIME without a GPS fix
        first = self.utc_sample is None
        self.utc_sample = (us * 1000, time.monotonic_ns())
        if first:
            log.info("UTC from the autopilot: %d us", us, extra={"event": "autopilot_utc", "unix_us": us})

    def _on_connected(self, connected: bool) -> None:
        if connected != self.vehicle.connected:
            log.info("autopilot %s", "connected" if connected else "disconnected",
                     extra={"event": "autopilot_link", "connected": bool(connected)})
        self._set(connected=bool(connected))

    def _on_position(self, p: Any) -> None:
        if not (math.isfinite(p.latitude_deg) and math.isfinite(p.longitude_deg) and math.isfinite(p.absolute_altitude_m)):
            return
        vn, vd = self._ground
        self._set(connected=True, pose=Pose(p.latitude_deg, p.longitude_deg, p.absolute_altitude_m,
                                            self._heading_deg % 360.0, vn, vd))

    def _on_heading(self, h: Any) -> None:
        if math.isfinite(h.heading_deg):
            self._heading_deg = float(h.heading_deg) % 360.0

    def _on_velocity(self, v: Any) -> None:
        if math.isfinite(v.north_m_s) and math.isfinite(v.east_m_s) and math.isfinite(v.down_m_s):
            self._ground = (math.hypot(v.north_m_s, v.east_m_s), -v.down_m_s)

    def _on_mode(self, mode: Any) -> None:
        self._set(flight_mode=_MODES.get(mode.name, mode.name))

    async def _on_progress(self, pr: Any) -> None:
        if getattr(self, "_uploading", False):
            return   # MAVSDK reports the replaced mission's progress against the new total meanwhile
        finished = self.vehicle.mission_finished
        v = self.vehicle
        if pr.total > 0 and pr.current >= pr.total:
            # current == total: the last item was reached (is_mission_finished() can answer false
            # then). Trusted only once the last item of this same mission was current: right after
            # an upload MAVSDK may report the old mission's state against the new total.
            finished = v.mission_total == pr.total and (finished or v.mission_current_seq >= pr.total - 1)
        elif pr.total > 0 and pr.current >= pr.total - 1 and self._mr is not None:
            try:
                finished = bool(await self._mr.is_mission_finished())
            except _ERRORS:
                pass
        elif pr.current < pr.total - 1:
            finished = False
        self._set(mission_current_seq=int(pr.current), mission_total=int(pr.total), mission_finished=finished)

    # ------------------------------------------------------------------------------- commands
    def _plugins(self, name: str) -> tuple[ActionAsync, MissionRawAsync]:
        if self._closed:
            raise AutopilotError(f"{name}: autopilot closed")
        if self._act is None or self._mr is None or not self.vehicle.connected:
            raise AutopilotError(f"{name}: autopilot not connected")
        return self._act, self._mr

    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0) -> None:
        act, mr = self._plugins("upload_mission")
        if not points:
            raise AutopilotError("upload_mission: empty mission")
        try:
            self._uploading = True
            try:
                await mr.upload_mission(mission_items(points))
            finally:
                self._uploading = False
            self._set(mission_total=len(points), mission_current_seq=0, mission_finished=False)
            if current_seq > 0:
                await mr.set_current_mission_item(current_seq)
            if start:
                await mr.start_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"upload_mission: {exc}") from None
        log.info("mission uploaded: %d items%s", len(points), ", started" if start else "",
                 extra={"event": "mission_uploaded", "n_items": len(points), "start": start,
                        "current_seq": current_seq})

    async def ensure_mission(self, points: Sequence[GeoPoint], current_seq: int, start: bool) -> bool:
        act, mr = self._plugins("ensure_mission")
        try:
            items = await mr.download_mission()
        except _ERRORS as exc:
            log.warning("mission download failed (%s); uploading", exc, extra={"event": "mission_download_failed"})
            items = []
        if not same_mission(items, points):
            await self.upload_mission(points, start, current_seq)
            return False
        try:
            # The autopilot kept flying while we were down: its MISSION_CURRENT is the truth.
            # Wait for the first progress report before comparing, or a stale restored seq
            # would send the aircraft back to a waypoint it already passed (a 360 deg turn).
            seq = await self._reported_seq(same_total=len(points))
            if seq < current_seq:
                await mr.set_current_mission_item(current_seq)
            if start and self.vehicle.flight_mode != "MISSION":
                await mr.start_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"ensure_mission: {exc}") from None
        log.info("autopilot already has the mission (%d items)", len(points),
                 extra={"event": "mission_kept", "n_items": len(points), "current_seq": current_seq,
                        "autopilot_seq": seq})
        return True

    async def _reported_seq(self, same_total: int) -> int:
        """The autopilot's current item for a mission of ``same_total`` items, -1 if it reports
        none within ``PROGRESS_WAIT_S`` (MISSION_CURRENT streams at 1 Hz)."""
        end = asyncio.get_running_loop().time() + PROGRESS_WAIT_S
        while True:
            v = self.vehicle
            if v.mission_total == same_total and v.mission_current_seq >= 0:
                return v.mission_current_seq
            left = end - asyncio.get_running_loop().time()
            if left <= 0:
                return -1
            await asyncio.sleep(min(left, 0.05))   # polled: `updated` belongs to the telemetry service

    async def download_mission(self) -> list[GeoPoint] | None:
        _, mr = self._plugins("download_mission")
        try:
            items = await mr.download_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"download_mission: {exc}") from None
        points = mission_points(items)
        log.info("mission downloaded: %d items%s", len(items), "" if points is not None else " (not all waypoints)",
                 extra={"event": "mission_downloaded", "n_items": len(items), "waypoints": points is not None})
        return points

    async def set_current_item(self, seq: int) -> None:
        _, mr = self._plugins("set_current_item")
        try:
            await mr.set_current_mission_item(seq)
        except _ERRORS as exc:
            raise AutopilotError(f"set_current_item: {exc}") from None

    async def start_mission(self) -> None:
        _, mr = self._plugins("start_mission")
        try:
            await mr.start_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"start_mission: {exc}") from None

    async def hold(self, alt_amsl_m: float | None) -> None:
        act, _ = self._plugins("hold")
        pose = self.vehicle.pose
        try:
            if alt_amsl_m is not None and pose is not None and abs(alt_amsl_m - pose.alt_amsl_m) > 5.0:
                await act.goto_location(pose.lat_deg, pose.lon_deg, float(alt_amsl_m), float("nan"))
            else:
                await act.hold()
        except _ERRORS as exc:
            raise AutopilotError(f"hold: {exc}") from None

    async def return_to_launch(self) -> None:
        act, _ = self._plugins("return_to_launch")
        try:
            await act.return_to_launch()
        except _ERRORS as exc:
            raise AutopilotError(f"return_to_launch: {exc}") from None

    async def close(self) -> None:
        self._closed = True
