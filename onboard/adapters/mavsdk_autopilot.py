"""`MavsdkAutopilot`: the autopilot role over MAVSDK 4 (native ctypes binding), see `autopilot.Autopilot`.

Connection: one `Mavsdk` instance (component type COMPANION_COMPUTER) with ``add_any_connection``
(e.g. ``udpin://0.0.0.0:14540``); ``first_autopilot`` is retried until a PX4-like system answers.
MAVSDK marks the system disconnected 3 s after the last HEARTBEAT and reconnects the same
`System` on the next one, so the telemetry subscriptions are made once and survive reconnection;
``is_connected_state`` drives ``vehicle.connected``.

Missions: MISSION_ITEM_INT NAV_WAYPOINT (16), frame MAV_FRAME_GLOBAL_INT (5, altitude AMSL — the
SIL accepts it, `shared.sil.protocol.GLOBAL_FRAMES`), current=1 on the first item, autocontinue.
The current item is the one the core chose, always set explicitly after an upload
(MISSION_SET_CURRENT: PX4 keeps the old index when an identical mission is uploaded again, and a
finished mission flies again only once its current item is set) and before a start
(``start_mission(seq)``); ``set_current_item`` later. ``start_mission`` is PX4's
DO_SET_MODE(AUTO, MISSION); ``hold`` is DO_SET_MODE(AUTO, LOITER), with an altitude it is
``goto_location`` (DO_REPOSITION) at the current position. A mode change is not made when the
autopilot switched mode on its own since the core decided (``expect_mode``, `ModeTakenError`).

Upload verification (as a PX4 user must, mavlink.io mission protocol: the final MISSION_ACK may
be lost, and MAVSDK then reports a failure although the autopilot stored the list): a failed
transfer is followed by a download; when its items equal what was sent (command, frame, degE7
positions, float32 altitudes: `mission_checksum`, a CRC-32 of them), the upload counts as done,
else it fails and the core retries it. A refusal for lack of room (MAV_MISSION_NO_SPACE) is not
retried as such: it sets ``mission_capacity`` to one item less, which plans are checked against.

Mission completion: from MAVSDK's progress (the last item reached; PX4 repeats
MISSION_ITEM_REACHED) and from MISSION_CURRENT's ``mission_state`` COMPLETE (streamed at 1 Hz,
through the MavlinkDirect plugin, its JSON bounded like SYSTEM_TIME's below), so one lost message never leaves the mission unfinished. A
COMPLETE counts only after the autopilot reported this mission unfinished once (not the state of
the mission an upload replaced).

Parameters (``read_params`` / ``set_params``, MAVSDK's param plugin, float first, int32 when the
autopilot says the type is wrong), STATUSTEXT to the operator (``send_status_text``,
ServerUtility: from this companion computer's component; PX4 forwards it to the ground
station), and for fault detection: the GPS fix (GPS_RAW_INT fix type >= 3D), the autopilot's
clock (ATTITUDE time_boot_ms: frozen telemetry repeats it), the battery (remaining fraction) and
the autopilot's own warnings (STATUSTEXT of severity WARNING or worse, e.g. "Geofence breached").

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

Telemetry rates: with ``stream_rate_hz`` > 0 the adapter asks the autopilot (MAVSDK
``set_rate_*``, i.e. MAV_CMD_SET_MESSAGE_INTERVAL) for the rates of the streams it reads
(`stream_rates_hz`) at each connection and after a reboot. PX4 keeps them per MAVLink instance,
so the ground station's link keeps its rates; in PX4's onboard mode the companion link otherwise
streams GLOBAL_POSITION_INT at 50 Hz and ATTITUDE at 100 Hz, each a MAVSDK callback here.

Resource handling: ``run()`` owns the MAVSDK instance; cancelling it closes the subscriptions,
destroys the plugins and the instance. ``close()`` is idempotent.
Blocking: MAVSDK calls run in its executor threads (the asyncio wrapper); nothing blocks the loop.
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import struct
import time
import zlib
from collections.abc import AsyncIterator, Callable, Sequence
from dataclasses import replace
from typing import Any

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError
from mavsdk.asyncio.plugins.action import ActionAsync, ActionError
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync, MissionRawError, MissionRawResult
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.server_utility import ServerUtilityAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.param import ParamError, ParamResult
from mavsdk.plugins.server_utility import StatusTextType

from shared.plan import GeoPoint, Pose
from onboard.adapters.autopilot import AutopilotError, check_mode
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
_ERRORS = (ActionError, MissionRawError, MavsdkError)   # every plugin's error is a MavsdkError
#: how long ``ensure_mission`` waits for the autopilot's first mission progress report (s)
PROGRESS_WAIT_S = 2.5
#: a boot time this far below the last one is a reboot (UDP may reorder a few milliseconds)
BOOT_BACKSTEP_MS = 1000
#: the longest SYSTEM_TIME as MAVSDK's JSON that is parsed (it is about 90 characters)
MAX_FIELDS_JSON = 1024
_ABSOLUTE_FRAMES = (0, MAV_FRAME_GLOBAL_INT)       # MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT: altitude AMSL


def mission_items(points: Sequence[GeoPoint], current_seq: int = 0) -> list[Any]:
    """MISSION_ITEM_INT list: NAV_WAYPOINT in GLOBAL_INT (AMSL), current=1 on item ``current_seq``
    (PX4 starts a changed mission there)."""
    cur = min(max(current_seq, 0), max(len(points) - 1, 0))
    return [MissionItem(seq=i, frame=MAV_FRAME_GLOBAL_INT, command=MAV_CMD_NAV_WAYPOINT, current=int(i == cur),
                        autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=float("nan"),
                        x=int(round(p.lat_deg * 1e7)), y=int(round(p.lon_deg * 1e7)), z=float(p.alt_amsl_m),
                        mission_type=0)
            for i, p in enumerate(points)]


def mission_checksum(items: Sequence[Any]) -> int:
    """CRC-32 of the items' command, frame, autocontinue, degE7 position and float32 altitude, in
    order: what an autopilot that stored the list gives back when it is downloaded."""
    crc = 0
    for it in items:
        crc = zlib.crc32(struct.pack("<HBBiif", int(it.command), int(it.frame), int(it.autocontinue), int(it.x),
                                     int(it.y), float(it.z)), crc)
    return crc


def same_mission(items: Sequence[Any], points: Sequence[GeoPoint]) -> bool:
    """True when downloaded items are exactly ``points`` as waypoints (degE7 positions, AMSL)."""
    return len(items) == len(points) and mission_checksum(items) == mission_checksum(mission_items(points))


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


def fields_of(fields_json: Any) -> dict[str, Any] | None:
    """A MAVLink message's fields from MAVSDK's MavlinkDirect JSON; None when it is not a string of
    at most `MAX_FIELDS_JSON` characters holding a JSON object (checked before it is parsed)."""
    if not isinstance(fields_json, str) or len(fields_json) > MAX_FIELDS_JSON:
        return None
    try:
        f = json.loads(fields_json)
    except (ValueError, RecursionError):
        return None
    return f if isinstance(f, dict) else None


def _uint_field(f: dict[str, Any] | None, name: str, hi: int) -> int | None:
    v = None if f is None else f.get(name)
    return v if isinstance(v, int) and not isinstance(v, bool) and 0 <= v < hi else None


def boot_ms_of(fields_json: str) -> int | None:
    """``time_boot_ms`` of a SYSTEM_TIME given as MAVSDK's JSON, None if absent or too long."""
    return _uint_field(fields_of(fields_json), "time_boot_ms", 2**32)


def rebooted(last_ms: int | None, ms: int) -> bool:
    """True when the boot time ``ms`` after ``last_ms`` went back (a reboot), not when it wrapped."""
    if last_ms is None or ms + BOOT_BACKSTEP_MS > last_ms:
        return False
    return not (last_ms > 2**32 - 60_000 and ms < 60_000)


_MODES = {"HOLD": "HOLD", "MISSION": "MISSION", "RETURN_TO_LAUNCH": "RETURN_TO_LAUNCH"}
#: MAVLink MISSION_STATE (MISSION_CURRENT.mission_state)
MISSION_NOT_STARTED, MISSION_ACTIVE, MISSION_PAUSED, MISSION_COMPLETE = 2, 3, 4, 5
_WARNINGS = frozenset({"WARNING", "ERROR", "CRITICAL", "ALERT", "EMERGENCY"})


def stream_rates_hz(position_hz: float) -> dict[str, float]:
    """The telemetry rates the daemon asks of the autopilot, by MAVSDK stream (``set_rate_<name>``):
    position (GLOBAL_POSITION_INT, also heading and ground velocity) at ``position_hz``, the
    attitude (ATTITUDE: only its clock is read) at most 2 Hz, the GPS fix (GPS_RAW_INT) at most
    1 Hz. ``position_hz`` 0: none (the autopilot's own rates)."""
    if position_hz <= 0.0:
        return {}
    return {"position": position_hz, "attitude_euler": min(position_hz, 2.0), "gps_info": min(position_hz, 1.0)}


class MavsdkAutopilot:
    def __init__(self, url: str, first_autopilot_timeout_s: float = 10.0, stream_rate_hz: float = 0.0) -> None:
        self.url = url
        self._timeout_s = first_autopilot_timeout_s
        self._rates_hz = stream_rates_hz(stream_rate_hz)
        self._rates_task: asyncio.Task[None] | None = None
        self._link_up = True                # MAVSDK's connection state (the first is asked in run)
        self.vehicle = VehicleState()
        self.updated = asyncio.Event()
        self._tel: TelemetryAsync | None = None
        self._act: ActionAsync | None = None
        self._mr: MissionRawAsync | None = None
        self._param: ParamAsync | None = None
        self._su: ServerUtilityAsync | None = None
        self._md: MavlinkDirectAsync | None = None
        self._system: Any = None
        self._boot_ms: int | None = None
        self._closed = False
        self._heading_deg = 0.0
        self._ground = (0.0, 0.0)
        self._uploading = False
        self._complete_armed = True      # MISSION_CURRENT COMPLETE is about the mission we know
        self._param_int: dict[str, bool] = {}    # parameter name -> int32 (else float), as read
        self._own_mode: str | None = None        # the mode this adapter's last mode change set
        self.utc_sample: tuple[int, int] | None = None     # (autopilot UTC ns, monotonic ns at arrival)
        self.mission_capacity: int | None = None  # learnt from a MAV_MISSION_NO_SPACE refusal (`_no_room`)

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
            self._param, self._su, self._md = ParamAsync(system), ServerUtilityAsync(system), MavlinkDirectAsync(system)
            tel = self._tel
            self._ask_rates()
            try:
                async with asyncio.TaskGroup() as tg:
                    tg.create_task(self._watch(system.is_connected_state(), self._on_connected))
                    tg.create_task(self._watch(tel.subscribe_position(), self._on_position))
                    tg.create_task(self._watch(tel.subscribe_heading(), self._on_heading))
                    tg.create_task(self._watch(tel.subscribe_velocity_ned(), self._on_velocity))
                    tg.create_task(self._watch(tel.subscribe_flight_mode(), self._on_mode))
                    tg.create_task(self._watch(tel.subscribe_armed(), lambda a: self._set(armed=bool(a))))
                    tg.create_task(self._watch(tel.subscribe_in_air(), lambda a: self._set(in_air=bool(a))))
                    tg.create_task(self._watch(self._mr.subscribe_mission_progress(), self._on_progress))
                    tg.create_task(self._optional("UTC", tel.subscribe_unix_epoch_time(), self._on_unix_epoch))
                    tg.create_task(self._optional("GPS", tel.subscribe_gps_info(), self._on_gps))
                    tg.create_task(self._optional("attitude", tel.subscribe_attitude_euler(), self._on_attitude))
                    tg.create_task(self._optional("battery", tel.subscribe_battery(), self._on_battery))
                    tg.create_task(self._optional("STATUSTEXT", tel.subscribe_status_text(), self._on_text))
                    tg.create_task(self._optional("MISSION_CURRENT", self._md.subscribe_message("MISSION_CURRENT"),
                                                  self._on_mission_current))
                    tg.create_task(self._optional("SYSTEM_TIME", self._md.subscribe_message("SYSTEM_TIME"),
                                                  lambda m: self._on_boot_ms(boot_ms_of(m.fields_json))))
            finally:
                if self._rates_task is not None:
                    self._rates_task.cancel()
                for plugin in (self._tel, self._act, self._mr, self._param, self._su, self._md):
                    try:
                        if plugin is not None:
                            plugin.destroy()
                    except Exception:
                        pass
                self._tel = self._act = self._mr = None
                self._param = self._su = self._md = None
                self._set(connected=False)

    async def _watch(self, gen: AsyncIterator[Any], on: Callable[[Any], Any]) -> None:
        try:
            async for value in gen:
                r = on(value)
                if asyncio.iscoroutine(r):
                    await r
        finally:
            await gen.aclose()  # type: ignore[attr-defined]

    async def _optional(self, what: str, gen: AsyncIterator[Any], on: Callable[[Any], Any]) -> None:
        """A subscription the daemon can do without: a failure is logged, never fatal."""
        try:
            await self._watch(gen, on)
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            log.warning("no %s from the autopilot (%s)", what, exc,
                        extra={"event": "autopilot_stream_unavailable", "stream": what, "error": str(exc)})

    def _ask_rates(self) -> None:
        """Ask for `stream_rates_hz` (again): at the first connection, on a reconnection and after
        a reboot (PX4 forgets SET_MESSAGE_INTERVAL when it restarts)."""
        if not self._rates_hz or self._tel is None:
            return
        if self._rates_task is not None:
            self._rates_task.cancel()
        self._rates_task = asyncio.ensure_future(self._request_rates(self._tel))

    async def _request_rates(self, tel: TelemetryAsync) -> None:
        for name, hz in self._rates_hz.items():
            try:
                await getattr(tel, f"set_rate_{name}")(hz)
            except asyncio.CancelledError:
                raise
            except Exception as exc:            # an autopilot without SET_MESSAGE_INTERVAL: its own rate
                log.warning("the autopilot kept its %s rate (%s)", name, exc,
                            extra={"event": "stream_rate_refused", "stream": name, "rate_hz": hz, "error": str(exc)})
                continue
            log.info("%s stream at %g Hz", name, hz, extra={"event": "stream_rate", "stream": name, "rate_hz": hz})

    def _on_boot_ms(self, ms: int | None) -> None:
        if ms is None:
            return
        if rebooted(self._boot_ms, ms):
            n = self.vehicle.autopilot_restarts + 1
            log.warning("autopilot restarted: boot time %d ms after %d ms", ms, self._boot_ms,
                        extra={"event": "autopilot_reboot", "boot_ms": ms, "last_boot_ms": self._boot_ms,
                               "restarts": n})
            self._set(autopilot_restarts=n)
            self._ask_rates()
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
        if connected and not self._link_up:
            self._ask_rates()                   # a reconnection may be a rebooted autopilot
        self._link_up = bool(connected)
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

    def _on_gps(self, g: Any) -> None:
        ok = int(g.fix_type) >= 3                  # FixType.FIX_3D and better
        if ok != self.vehicle.gps_ok:
            log.warning("GPS fix %s (fix type %s)", "back" if ok else "lost", g.fix_type,
                        extra={"event": "autopilot_gps", "ok": ok, "fix_type": int(g.fix_type)})
            self._set(gps_ok=ok)

    def _on_attitude(self, a: Any) -> None:
        t_ms = int(a.timestamp_us) // 1000
        if t_ms != self.vehicle.autopilot_time_ms:
            self.vehicle = replace(self.vehicle, autopilot_time_ms=t_ms)     # no wake-up: it is a clock

    def _on_battery(self, b: Any) -> None:
        pct = float(b.remaining_percent)
        frac = min(max(pct / 100.0, 0.0), 1.0) if math.isfinite(pct) else None
        if frac != self.vehicle.battery_frac:
            self._set(battery_frac=frac)

    def _on_text(self, t: Any) -> None:
        if t.type.name in _WARNINGS:
            self._set(autopilot_text=str(t.text)[:200])

    def _on_mission_current(self, msg: Any) -> None:
        if self._uploading:
            return
        f = fields_of(msg.fields_json)
        state, total = _uint_field(f, "mission_state", 256), _uint_field(f, "total", 2**16)
        if state is None or total is None:
            return
        if state in (MISSION_NOT_STARTED, MISSION_ACTIVE, MISSION_PAUSED):
            self._complete_armed = True
        v = self.vehicle
        if state == MISSION_COMPLETE and self._complete_armed and 0 < total == v.mission_total and not v.mission_finished:
            log.info("mission complete (MISSION_CURRENT)", extra={"event": "mission_complete", "n_items": total})
            self._set(mission_finished=True, mission_current_seq=max(total - 1, v.mission_current_seq))

    async def _on_progress(self, pr: Any) -> None:
        if self._uploading:
            return   # MAVSDK reports the replaced mission's progress against the new total meanwhile
        finished = self.vehicle.mission_finished
        v = self.vehicle
        if pr.total > 0 and pr.current >= pr.total:
            # current == total: the last item was reached (is_mission_finished() can answer false
            # then). Trusted only once the last item of this same mission was current: right after
            # an upload MAVSDK may report the old mission's state against the new total.
            finished = v.mission_total == pr.total and (finished or v.mission_current_seq >= pr.total - 1)
        elif pr.total > 0 and pr.current >= pr.total - 1 and self._mr is not None and not finished:
            try:
                finished = bool(await self._mr.is_mission_finished())
            except _ERRORS:
                pass
        elif pr.current < pr.total - 1:
            finished = False
        self._set(mission_current_seq=min(int(pr.current), max(int(pr.total) - 1, 0)) if finished else int(pr.current),
                  mission_total=int(pr.total), mission_finished=finished)

    # ------------------------------------------------------------------------------- commands
    def _plugins(self, name: str) -> tuple[ActionAsync, MissionRawAsync]:
        if self._closed:
            raise AutopilotError(f"{name}: autopilot closed")
        if self._act is None or self._mr is None or not self.vehicle.connected:
            raise AutopilotError(f"{name}: autopilot not connected")
        return self._act, self._mr

    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0,
                             expect_mode: str | None = None) -> None:
        act, mr = self._plugins("upload_mission")
        if not points:
            raise AutopilotError("upload_mission: empty mission")
        try:
            self._uploading, self._complete_armed = True, False
            try:
                await mr.upload_mission(mission_items(points, current_seq))
            except _ERRORS as exc:
                if getattr(exc, "result", None) is MissionRawResult.TOO_MANY_MISSION_ITEMS:
                    self._no_room(len(points))
                await self._verify_upload(mr, points, exc)
            finally:
                self._uploading = False
            self._set(mission_total=len(points), mission_current_seq=current_seq, mission_finished=False)
            await mr.set_current_mission_item(current_seq)
            if start:
                check_mode("upload_mission", expect_mode, "MISSION", self.vehicle.flight_mode, self._own_mode)
                await mr.start_mission()
                self._own_mode = "MISSION"
        except _ERRORS as exc:
            raise AutopilotError(f"upload_mission: {exc}") from None
        log.info("mission uploaded: %d items%s", len(points), ", started" if start else "",
                 extra={"event": "mission_uploaded", "n_items": len(points), "start": start,
                        "current_seq": current_seq})

    def _no_room(self, n_items: int) -> None:
        """The autopilot refused ``n_items`` (MAV_MISSION_NO_SPACE): at most ``n_items - 1`` from now
        on (``mission_capacity``, which the daemon checks plans against); raises AutopilotError."""
        cap = n_items - 1 if self.mission_capacity is None else min(self.mission_capacity, n_items - 1)
        self.mission_capacity = cap
        log.warning("the autopilot has no room for %d mission items: at most %d from now on", n_items, cap,
                    extra={"event": "mission_capacity", "n_items": n_items, "capacity": cap})
        raise AutopilotError(f"upload_mission: the autopilot has no room for {n_items} items "
                             f"(MAV_MISSION_NO_SPACE); plans of more than {cap} are refused from now on")

    async def _verify_upload(self, mr: MissionRawAsync, points: Sequence[GeoPoint], failure: Exception) -> None:
        """After a failed transfer: done if the autopilot holds exactly ``points``, else raise."""
        sent = mission_checksum(mission_items(points))
        try:
            items = await mr.download_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"upload_mission: {failure}; verification download failed: {exc}") from None
        got = mission_checksum(items)
        if len(items) != len(points) or got != sent:
            log.warning("upload failed (%s); the autopilot holds another mission (%d items, crc %08x, sent %08x)",
                        failure, len(items), got, sent,
                        extra={"event": "upload_not_verified", "error": str(failure), "n_items": len(items),
                               "crc": got, "crc_sent": sent})
            raise AutopilotError(f"upload_mission: {failure}; the autopilot holds {len(items)} other items")
        log.info("upload failed (%s) but the download equals what was sent (crc %08x): uploaded", failure, sent,
                 extra={"event": "upload_verified", "error": str(failure), "n_items": len(points), "crc": sent})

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
            if seq < current_seq or (start and self.vehicle.mission_finished):
                await mr.set_current_mission_item(max(seq, current_seq))   # a finished one flies again
            if start and self.vehicle.flight_mode != "MISSION":
                await mr.start_mission()
                self._own_mode = "MISSION"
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

    async def start_mission(self, seq: int = 0, expect_mode: str | None = None) -> None:
        _, mr = self._plugins("start_mission")
        check_mode("start_mission", expect_mode, "MISSION", self.vehicle.flight_mode, self._own_mode)
        try:
            await mr.set_current_mission_item(seq)
            await mr.start_mission()
        except _ERRORS as exc:
            raise AutopilotError(f"start_mission: {exc}") from None
        self._own_mode = "MISSION"

    async def hold(self, alt_amsl_m: float | None, expect_mode: str | None = None) -> None:
        act, _ = self._plugins("hold")
        check_mode("hold", expect_mode, "HOLD", self.vehicle.flight_mode, self._own_mode)
        pose = self.vehicle.pose
        try:
            if alt_amsl_m is not None and pose is not None and abs(alt_amsl_m - pose.alt_amsl_m) > 5.0:
                await act.goto_location(pose.lat_deg, pose.lon_deg, float(alt_amsl_m), float("nan"))
            else:
                await act.hold()
        except _ERRORS as exc:
            raise AutopilotError(f"hold: {exc}") from None
        self._own_mode = "HOLD"

    async def return_to_launch(self, expect_mode: str | None = None) -> None:
        act, _ = self._plugins("return_to_launch")
        check_mode("return_to_launch", expect_mode, "RETURN_TO_LAUNCH", self.vehicle.flight_mode, self._own_mode)
        try:
            await act.return_to_launch()
        except _ERRORS as exc:
            raise AutopilotError(f"return_to_launch: {exc}") from None
        self._own_mode = "RETURN_TO_LAUNCH"

    # ---------------------------------------------------------------------- params and texts
    def _param_plugin(self, name: str) -> ParamAsync:
        self._plugins(name)
        if self._param is None:
            raise AutopilotError(f"{name}: autopilot not connected")
        return self._param

    async def _get_param(self, pa: ParamAsync, name: str) -> float | None:
        """One parameter's value (float, else int32; the type is remembered for setting it),
        None when the autopilot does not have it."""
        try:
            v = float(await pa.get_param_float(name))
            self._param_int[name] = False
            return v
        except ParamError as exc:
            if exc.result != ParamResult.WRONG_TYPE:
                if exc.result == ParamResult.DOES_NOT_EXIST:
                    return None
                raise AutopilotError(f"read_params: {name}: {exc}") from None
        try:
            v = float(await pa.get_param_int(name))
            self._param_int[name] = True
            return v
        except ParamError as exc:
            raise AutopilotError(f"read_params: {name}: {exc}") from None

    async def read_params(self, names: Sequence[str]) -> dict[str, float]:
        pa = self._param_plugin("read_params")
        out: dict[str, float] = {}
        for name in names:
            v = await self._get_param(pa, name)
            if v is not None:
                out[name] = v
        return out

    async def set_params(self, values: Sequence[tuple[str, float]]) -> dict[str, float]:
        pa = self._param_plugin("set_params")
        for name, value in values:
            if name not in self._param_int and await self._get_param(pa, name) is None:
                raise AutopilotError(f"set_params: the autopilot has no parameter {name}")
            try:
                if self._param_int[name]:       # PX4 ignores a PARAM_SET of the wrong type
                    await pa.set_param_int(name, int(value))
                else:
                    await pa.set_param_float(name, float(value))
            except ParamError as exc:
                raise AutopilotError(f"set_params: {name} = {value:g}: {exc}") from None
            log.info("autopilot parameter %s set to %g", name, value,
                     extra={"event": "autopilot_param_set", "param": name, "value": value})
        return await self.read_params([n for n, _ in values])

    async def send_status_text(self, severity: str, text: str) -> None:
        self._plugins("send_status_text")
        su = self._su
        if su is None:
            raise AutopilotError("send_status_text: autopilot not connected")
        try:
            await su.send_status_text(StatusTextType[severity], text)
        except (_ERRORS + (KeyError,)) as exc:
            raise AutopilotError(f"send_status_text: {exc}") from None

    async def close(self) -> None:
        self._closed = True
