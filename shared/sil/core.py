"""The SIL autopilot without I/O: MAVLink messages and time in, MAVLink messages and records out.

`AutopilotCore` composes the mission protocol (`protocol.MissionProtocol`), the flight logic
(`mission.Navigator`) and the plant (`vehicle.Vehicle`, i.e. `shared.flight.sim.FlightSim`).
The owner (`runner.SilAutopilot`) feeds it decoded messages with `handle(msg, wall_s)`, advances
simulation time with `advance(dt_s)`, asks for due telemetry with `telemetry(wall_s)` and drains
`take_outbox()` / `take_records()`.

Time bases: `t_s` (simulation seconds since boot; MAVLink `time_boot_ms`), `wall_s` (monotonic
seconds; mission-protocol retries and the wall-rate caps of telemetry).

Commands (COMMAND_LONG / COMMAND_INT, each answered by COMMAND_ACK addressed to the sender):
COMPONENT_ARM_DISARM 400 (disarm only on the ground), DO_SET_MODE 176 (PX4 AUTO LOITER /
MISSION / RTL), DO_REPOSITION 192 (loiter at the point), NAV_RETURN_TO_LAUNCH 20,
MISSION_START 300, DO_SET_MISSION_CURRENT 224, REQUEST_MESSAGE 512, SET_MESSAGE_INTERVAL 511,
GET_MESSAGE_INTERVAL 510, REQUEST_AUTOPILOT_CAPABILITIES 520, GET_HOME_POSITION 410; anything else
MAV_RESULT_UNSUPPORTED. Fence and rally lists are stored and served but not enforced.

Threading: not thread safe; one owner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from shared.flight.energy import power_required_w
from shared.flight.params import TWIN_STRATOS, G_MPS2, AircraftParams
from shared.sil.config import SilConfig
from shared.sil.errors import SilError
from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M
from shared.sil.mission import Navigator, NavEvent, nav_items_from_mission
from shared.sil.modes import FlightMode
from shared.sil.protocol import MissionProtocol, MissionStore, MissionType
from shared.sil import telemetry as tm
from shared.sil.vehicle import Battery, Vehicle

_INT32_MAX = 2**31 - 1
_FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255   # reports "1.15.0 official"


@dataclass(frozen=True)
class Environment:
    """Map frame, terrain and wind of a run (from a map bundle or passed in)."""

    frame: Any
    terrain: Any
    wind: Any


def load_environment(config: SilConfig) -> Environment:
    """Frame / terrain / wind: from `config.map_path` (a MapBundle) overridden by the objects in
    the config; without a bundle the frame is a `LocalFrame` at home."""
    frame, terrain, wind = None, None, None
    if config.map_path is not None:
        from shared.maps.bundle import MapBundle
        try:
            bundle = MapBundle.load(config.map_path)
        except ValueError as exc:
            raise SilError(f"map bundle {str(config.map_path)!r} cannot be loaded: {exc}") \
                from exc
        frame, terrain, wind = bundle.frame, bundle.terrain, bundle.wind
    frame = config.frame if config.frame is not None else frame
    terrain = config.terrain if config.terrain is not None else terrain
    wind = config.wind if config.wind is not None else wind
    if frame is None:
        from shared.geo import LocalFrame
        frame = LocalFrame(config.home_lat_deg, config.home_lon_deg, config.home_alt_amsl_m)
    return Environment(frame, terrain, wind)


class AutopilotCore:
    """A PX4-like fixed-wing autopilot around `FlightSim` (see the module docstring)."""

    def __init__(self, config: SilConfig, env: Environment | None = None,
                 params: AircraftParams = TWIN_STRATOS) -> None:
        self.config = config
        self.env = env or load_environment(config)
        self.params = params
        self.sysid, self.compid = config.sysid, config.compid
        frame = self.env.frame
        self.home_m = self._to_map(config.home_lat_deg, config.home_lon_deg,
                                   config.home_alt_amsl_m)
        start_m = self._to_map(config.start_lat_deg, config.start_lon_deg,
                               config.start_alt_amsl_m)
        self.vehicle = Vehicle(start_m, math.radians(config.start_heading_deg), params=params,
                               wind=self.env.wind, terrain=self.env.terrain,
                               battery=Battery(config.battery_capacity_wh), dt_s=config.dt_s)
        elev = self.vehicle.terrain_elevation_m(start_m)
        if math.isfinite(elev) and start_m[2] <= elev:
            raise SilError(f"start altitude {config.start_alt_amsl_m!r} m AMSL is not above the "
                           f"terrain ({elev:.1f} m) at the start position")
        self.store = MissionStore()
        self.protocol = MissionProtocol(self.store, max_items=config.max_items,
                                        retry_timeout_s=config.retry_timeout_s,
                                        max_retries=config.max_retries)
        self.nav = Navigator(home_m=self.home_m, r_min_m=params.r_min_m, va_mps=params.va_cmd_mps,
                             loiter_radius_m=config.loiter_radius_m,
                             acceptance_m=config.acceptance_m, rtl_alt_m=config.rtl_alt_m)
        self.nav.set_mode(FlightMode.LOITER, start_m)
        self.scheduler = tm.TelemetryScheduler(tm.default_rates_hz(config.telemetry_rate_hz),
                                               config.max_wall_rate_hz)
        self.t_s = 0.0
        self.heartbeat_due = False
        self.armed = True
        self.mission_started = False
        self.parked = bool(config.park_until_mission)      # held at the start pose (SilConfig)
        self.frozen: tm.Snapshot | None = None
        self.gps_lost_at: tm.Snapshot | None = None
        self._outbox: list[MAVLinkMessage] = []
        self._records: list[dict[str, Any]] = []
        self._battery_warned = 1.0
        lat, lon, alt = frame.lla_from_map(self.home_m.reshape(1, 3))
        self.home_lla = (float(lat[0]), float(lon[0]), float(alt[0]))
        self._p_max_w = float(power_required_w(params.va_cmd_mps, config.start_alt_amsl_m,
                                               params.gamma_max_rad, params))
        self._snapshot = self._make_snapshot()
        self.record("started", mode=self.nav.mode.value, lat_deg=config.start_lat_deg,
                    lon_deg=config.start_lon_deg, alt_amsl_m=config.start_alt_amsl_m)

    # -- frames --------------------------------------------------------------------------------
    def _to_map(self, lat: float, lon: float, alt: float) -> np.ndarray:
        return np.asarray(self.env.frame.map_from_lla(lat, lon, alt), dtype=float).reshape(3)

    # -- state ---------------------------------------------------------------------------------
    @property
    def crashed(self) -> bool:
        return self.vehicle.crashed

    @property
    def landed(self) -> bool:
        return self.vehicle.landed

    @property
    def snapshot(self) -> tm.Snapshot:
        """The true state now (not affected by frozen telemetry / GPS loss)."""
        return self._snapshot

    def take_outbox(self) -> list[MAVLinkMessage]:
        out, self._outbox = self._outbox, []
        return out

    def take_records(self) -> list[dict[str, Any]]:
        out, self._records = self._records, []
        return out

    def record(self, event: str, **fields: Any) -> None:
        self._records.append({"t_sim_s": round(self.t_s, 3), "event": event, **fields})

    def statustext(self, severity: int, text: str) -> None:
        self._outbox.append(M.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0))

    # -- simulation ----------------------------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        """Fly `dt_s` of simulation time (one guidance step)."""
        if self.vehicle.stopped or self.parked:
            self.t_s += dt_s
            self._snapshot = self._make_snapshot()
            return
        pos = self.vehicle.pos_m
        self._apply_nav_events(self.nav.update(pos, self.t_s))
        if not self.vehicle.stopped:
            self.vehicle.fly(self.nav.guidance(self.vehicle.pos_m), dt_s)
        self.t_s += dt_s
        if self.vehicle.crashed:
            self._on_crash()
        self._check_battery()
        self._snapshot = self._make_snapshot()

    def _on_crash(self) -> None:
        p = self._snapshot_lla()
        self.armed = False
        self.statustext(M.MAV_SEVERITY_EMERGENCY, "CRASH: terrain impact")
        self.record("crash", lat_deg=p[0], lon_deg=p[1], alt_amsl_m=p[2],
                    terrain_elevation_m=self.vehicle.crash_elevation_m, mode=self.nav.mode.value)

    def _check_battery(self) -> None:
        frac = self.vehicle.battery.remaining_frac
        for level in (0.2, 0.1, 0.0):
            if frac <= level < self._battery_warned:
                self._battery_warned = level
                self.statustext(M.MAV_SEVERITY_WARNING if level > 0 else M.MAV_SEVERITY_CRITICAL,
                                f"battery {int(level * 100)}% remaining")
                self.record("battery_low", remaining_frac=frac)

    def _apply_nav_events(self, events: list[NavEvent]) -> None:
        for ev in events:
            if ev.kind == "item_reached":
                self._outbox.append(M.MAVLink_mission_item_reached_message(ev.seq))
                self.record("item_reached", seq=ev.seq)
            elif ev.kind == "current_changed":
                self._outbox.append(self._mission_current())
            elif ev.kind == "mission_finished":
                self.statustext(M.MAV_SEVERITY_INFO, "mission finished, loitering")
                self.record("mission_finished", seq=ev.seq)
                self._outbox.append(self._mission_current())
            elif ev.kind == "mode_changed":
                self._announce_mode()
            elif ev.kind == "rtl_home":
                self.statustext(M.MAV_SEVERITY_INFO, ev.text)
                self.record("rtl_home")
            elif ev.kind == "landed":
                self.vehicle.touch_down()
                self.armed = False
                self.statustext(M.MAV_SEVERITY_INFO, "landed")
                self.record("landed", seq=ev.seq)

    def _announce_mode(self) -> None:
        self.heartbeat_due = True    # tell the client at once, not at the next 1 Hz beat
        self.statustext(M.MAV_SEVERITY_INFO, f"mode {self.nav.mode.value}")
        self.record("mode_changed", mode=self.nav.mode.value)

    def set_mode(self, mode: FlightMode, hold_center_m: np.ndarray | None = None,
                 hold_radius_m: float = 0.0) -> None:
        """Switch mode (raises SilError if impossible, e.g. MISSION without items)."""
        if self.vehicle.stopped:
            raise SilError(f"mode {mode.value} impossible: the aircraft is on the ground")
        before = self.nav.mode
        self._apply_nav_events(self.nav.set_mode(mode, self.vehicle.pos_m, hold_center_m,
                                                 hold_radius_m))
        if mode is FlightMode.MISSION and (before is not FlightMode.MISSION
                                           or not self.mission_started):
            self.mission_started = True
            self.parked = False
            self.record("mission_started", seq=self.nav.current_seq,
                        count=len(self.nav.items))
            self._outbox.append(self._mission_current())

    # -- telemetry -----------------------------------------------------------------------------
    def _snapshot_lla(self) -> tuple[float, float, float]:
        lat, lon, alt = self.env.frame.lla_from_map(self.vehicle.pos_m.reshape(1, 3))
        return float(lat[0]), float(lon[0]), float(alt[0])

    def _make_snapshot(self) -> tm.Snapshot:
        v = self.vehicle
        s = v.state
        lat, lon, alt = self._snapshot_lla()
        vel = v.ground_velocity_enu_mps()
        chi = float(s.chi_rad)
        psi = float(getattr(s, "psi_rad", math.nan))
        psi = chi if not math.isfinite(psi) else psi
        flying = not v.stopped
        va = float(s.va_mps) if flying else 0.0
        phi = float(s.phi_rad) if flying else 0.0
        b = v.battery
        power = b.power_w if flying else 0.0
        return tm.Snapshot(
            t_s=self.t_s, lat_deg=lat, lon_deg=lon, alt_amsl_m=alt,
            alt_rel_home_m=alt - self.config.home_alt_amsl_m,
            vel_ned_mps=(float(vel[1]), float(vel[0]), float(-vel[2])),
            heading_rad=psi, course_rad=chi, roll_rad=phi,
            pitch_rad=float(s.gamma_rad) if flying else 0.0,
            roll_rate_rad_s=float(s.p_rad_s) if flying else 0.0,
            yaw_rate_rad_s=G_MPS2 * math.tan(phi) / va if flying else 0.0,   # coordinated turn
            airspeed_mps=va, groundspeed_mps=float(np.hypot(vel[0], vel[1])),
            throttle_pct=int(max(0.0, min(100.0, 100.0 * power / self._p_max_w))),
            battery_voltage_v=b.voltage_v, battery_cell_voltage_v=b.cell_voltage_v,
            battery_cells=b.cells, battery_current_a=b.current_a if flying else 0.0,
            battery_consumed_mah=b.consumed_mah, battery_consumed_wh=b.used_wh,
            battery_remaining_frac=b.remaining_frac,
            battery_time_remaining_s=(b.capacity_wh - b.used_wh) / power * 3600.0
            if power > 0 else math.inf,
            gps_ok=True, in_air=flying)

    def reported_snapshot(self) -> tm.Snapshot:
        """What telemetry reports: frozen values, or the last GPS position during GPS loss."""
        if self.frozen is not None:
            return self.frozen
        s = self._snapshot
        g = self.gps_lost_at
        if g is not None:
            from dataclasses import replace
            s = replace(s, lat_deg=g.lat_deg, lon_deg=g.lon_deg, alt_amsl_m=g.alt_amsl_m,
                        alt_rel_home_m=g.alt_rel_home_m, vel_ned_mps=g.vel_ned_mps,
                        groundspeed_mps=g.groundspeed_mps, course_rad=g.course_rad, gps_ok=False)
        return s

    def set_frozen(self, frozen: bool) -> None:
        self.frozen = self._snapshot if frozen else None
        self.record("telemetry_frozen" if frozen else "telemetry_unfrozen")

    def set_gps_lost(self, lost: bool) -> None:
        self.gps_lost_at = self._snapshot if lost else None
        self.record("gps_lost" if lost else "gps_restored")
        if lost:
            self.statustext(M.MAV_SEVERITY_CRITICAL, "GPS fix lost")

    def heartbeat(self) -> MAVLinkMessage:
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (M.MAV_MODE_FLAG_SAFETY_ARMED
                                                      if self.armed else 0)
        status = (M.MAV_STATE_EMERGENCY if self.crashed else
                  M.MAV_STATE_STANDBY if self.landed else M.MAV_STATE_ACTIVE)
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_PX4, base,
                                           self.nav.mode.custom_mode, status, 3)

    def telemetry(self, wall_s: float) -> list[MAVLinkMessage]:
        """The streams due now (simulation-time intervals, wall-time caps)."""
        names = self.scheduler.due(self.t_s, wall_s)
        if not names:
            return []
        s = self.reported_snapshot()
        return [self.stream_message(n, s) for n in names]

    def stream_message(self, name: str, s: tm.Snapshot | None = None) -> MAVLinkMessage:
        s = s or self.reported_snapshot()
        if name == "GLOBAL_POSITION_INT":
            return tm.global_position_int(s)
        if name == "ATTITUDE":
            return tm.attitude(s)
        if name == "VFR_HUD":
            return tm.vfr_hud(s)
        if name == "SYS_STATUS":
            return tm.sys_status(s, self.crashed)
        if name == "BATTERY_STATUS":
            return tm.battery_status(s)
        if name == "EXTENDED_SYS_STATE":
            return tm.extended_sys_state(s)
        if name == "HOME_POSITION":
            return self._home_position()
        if name == "GPS_RAW_INT":
            return tm.gps_raw_int(s)
        if name == "MISSION_CURRENT":
            return self._mission_current()
        raise SilError(f"unknown telemetry stream {name!r}")

    def _home_position(self) -> MAVLinkMessage:
        h = self.home_m
        return tm.home_position(*self.home_lla, (float(h[0]), float(h[1]),
                                                 -(float(h[2]) - float(self.env.frame.alt0_m))),
                                self.t_s)

    def _mission_current(self) -> MAVLinkMessage:
        n = len(self.nav.items)
        if n == 0:
            state = M.MISSION_STATE_NO_MISSION
        elif self.nav.finished:
            state = M.MISSION_STATE_COMPLETE
        elif self.nav.mode is FlightMode.MISSION:
            state = M.MISSION_STATE_ACTIVE
        elif self.mission_started:
            state = M.MISSION_STATE_PAUSED
        else:
            state = M.MISSION_STATE_NOT_STARTED
        return M.MAVLink_mission_current_message(
            self.nav.current_seq if n else 0, n, state,
            1 if self.nav.mode is FlightMode.MISSION else 2)

    def autopilot_version(self) -> MAVLinkMessage:
        caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
        return M.MAVLink_autopilot_version_message(
            caps, _FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
            0x5354524154530001, [0] * 18)

    # -- inputs --------------------------------------------------------------------------------
    def addressed_to_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid)

    def handle(self, msg: Any, wall_s: float) -> None:
        """Consume one decoded message; replies go to the outbox."""
        kind = msg.get_type()
        if kind == "BAD_DATA" or not self.addressed_to_us(msg):
            return
        if kind.startswith("MISSION_") and kind not in ("MISSION_SET_CURRENT",):
            self._outbox += self.protocol.handle(msg, wall_s)
            self._protocol_events()
        elif kind == "MISSION_SET_CURRENT":
            self._set_current(msg.seq)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(msg)

    def poll(self, wall_s: float) -> None:
        self._outbox += self.protocol.poll(wall_s)
        self._protocol_events()

    def _protocol_events(self) -> None:
        for ev in self.protocol.pop_events():
            name = MissionType(ev.mission_type).name.lower()
            if ev.kind == "uploaded":
                self.record("mission_uploaded", mission_type=name, count=ev.count)
                if ev.mission_type == MissionType.MISSION:
                    self._install_mission()
                    self.statustext(M.MAV_SEVERITY_INFO, f"mission uploaded: {ev.count} items")
            elif ev.kind == "cleared":
                self.record("mission_cleared", mission_type=name)
                if ev.mission_type == MissionType.MISSION:
                    self._install_mission()
            else:
                self.record("mission_upload_failed", mission_type=name, count=ev.count,
                            result=int(ev.result), reason=ev.kind)
                self.statustext(M.MAV_SEVERITY_WARNING, f"mission upload failed ({ev.result})")

    def _install_mission(self) -> None:
        items = nav_items_from_mission(self.store.get(MissionType.MISSION),
                                       self.config.home_alt_amsl_m, self._to_map)
        self._apply_nav_events(self.nav.set_items(items, self.vehicle.pos_m))
        if not items:
            self.mission_started = False

    def _set_current(self, seq: int) -> bool:
        if not self.nav.set_current(int(seq), self.vehicle.pos_m):
            self.statustext(M.MAV_SEVERITY_WARNING, f"mission item {seq} does not exist")
            return False
        self.record("current_set", seq=int(seq))
        self._outbox.append(self._mission_current())
        return True

    # -- commands ------------------------------------------------------------------------------
    def _command(self, msg: Any) -> None:
        cmd = msg.command
        result = self._run_command(msg)
        self._outbox.append(M.MAVLink_command_ack_message(
            cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _run_command(self, msg: Any) -> int:
        cmd = msg.command
        p = (msg.param1, msg.param2, msg.param3, msg.param4)
        if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] >= 0.5:
                if self.crashed:
                    return int(M.MAV_RESULT_DENIED)
                self._set_armed(True)
                return int(M.MAV_RESULT_ACCEPTED)
            if not self.vehicle.stopped:
                self.statustext(M.MAV_SEVERITY_WARNING, "disarm denied: in air")
                return int(M.MAV_RESULT_DENIED)
            self._set_armed(False)
            return int(M.MAV_RESULT_ACCEPTED)
        if cmd == M.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return int(M.MAV_RESULT_UNSUPPORTED)
            mode = FlightMode.from_px4(int(p[1]), int(p[2]))
            if mode is None:
                self.statustext(M.MAV_SEVERITY_WARNING,
                                f"mode {int(p[1])}/{int(p[2])} not supported")
                return int(M.MAV_RESULT_UNSUPPORTED)
            return self._try_mode(mode)
        if cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self._try_mode(FlightMode.RTL)
        if cmd == M.MAV_CMD_MISSION_START:
            first = int(p[0])
            if self.nav.items and 0 < first < len(self.nav.items):
                self.nav.set_current(first, self.vehicle.pos_m)
            return self._try_mode(FlightMode.MISSION)
        if cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            return int(M.MAV_RESULT_ACCEPTED if self._set_current(int(p[0])) else M.MAV_RESULT_DENIED)
        if cmd == M.MAV_CMD_DO_REPOSITION:
            return self._reposition(msg)
        if cmd == M.MAV_CMD_REQUEST_MESSAGE:
            reply = self._requested_message(int(p[0]))
            if reply is None:
                return int(M.MAV_RESULT_UNSUPPORTED)
            self._outbox.append(reply)
            return int(M.MAV_RESULT_ACCEPTED)
        if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            ok = self.scheduler.set_interval_us(int(p[0]), p[1])
            return int(M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_UNSUPPORTED)
        if cmd == M.MAV_CMD_GET_MESSAGE_INTERVAL:
            if int(p[0]) not in tm.STREAM_NAMES:
                return int(M.MAV_RESULT_UNSUPPORTED)
            self._outbox.append(M.MAVLink_message_interval_message(
                int(p[0]), self.scheduler.interval_us(int(p[0]))))
            return int(M.MAV_RESULT_ACCEPTED)
        if cmd == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._outbox.append(self.autopilot_version())
            return int(M.MAV_RESULT_ACCEPTED)
        if cmd == M.MAV_CMD_GET_HOME_POSITION:
            self._outbox.append(self._home_position())
            return int(M.MAV_RESULT_ACCEPTED)
        return int(M.MAV_RESULT_UNSUPPORTED)

    def _set_armed(self, armed: bool) -> None:
        if armed != self.armed:
            self.armed = armed
            self.heartbeat_due = True
            self.record("armed" if armed else "disarmed")
            self.statustext(M.MAV_SEVERITY_INFO, "armed" if armed else "disarmed")

    def _try_mode(self, mode: FlightMode) -> int:
        if self.vehicle.stopped:
            return int(M.MAV_RESULT_TEMPORARILY_REJECTED)
        try:
            self.set_mode(mode)
        except SilError as exc:
            self.statustext(M.MAV_SEVERITY_WARNING, f"mode denied: {exc}")
            return int(M.MAV_RESULT_DENIED)
        return int(M.MAV_RESULT_ACCEPTED)

    def _reposition(self, msg: Any) -> int:
        if self.vehicle.stopped:
            return int(M.MAV_RESULT_TEMPORARILY_REJECTED)
        cur = self._snapshot
        if msg.get_type() == "COMMAND_INT":
            frame = msg.frame
            lat = cur.lat_deg if msg.x == _INT32_MAX else msg.x * 1e-7
            lon = cur.lon_deg if msg.y == _INT32_MAX else msg.y * 1e-7
            z = msg.z
        else:
            frame = M.MAV_FRAME_GLOBAL
            lat = msg.param5 if math.isfinite(msg.param5) else cur.lat_deg
            lon = msg.param6 if math.isfinite(msg.param6) else cur.lon_deg
            z = msg.param7
        if frame not in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT,
                         M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
            return int(M.MAV_RESULT_UNSUPPORTED)
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            return int(M.MAV_RESULT_DENIED)
        if not math.isfinite(z):
            alt = cur.alt_amsl_m
        elif frame in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
            alt = z + self.config.home_alt_amsl_m
        else:
            alt = z
        radius = msg.param3 if math.isfinite(msg.param3) else 0.0
        self.set_mode(FlightMode.LOITER, hold_center_m=self._to_map(lat, lon, alt),
                      hold_radius_m=radius)
        self.record("reposition", lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)
        return int(M.MAV_RESULT_ACCEPTED)

    def _requested_message(self, msg_id: int) -> MAVLinkMessage | None:
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return self.autopilot_version()
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            return self.heartbeat()
        name = tm.STREAM_NAMES.get(msg_id)
        return self.stream_message(name) if name is not None else None
