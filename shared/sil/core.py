"""The SIL autopilot without I/O: MAVLink messages and time in, MAVLink messages and records out.

`AutopilotCore` composes PX4's micro-services as the SIL implements them: the mission protocol
(`protocol.MissionProtocol`), the parameter protocol (`params.ParamProtocol`), the navigator
(`mission.Navigator`), the failsafes (`failsafe.FailsafeMonitor`), the commands
(`commands.run_command`) and the plant (`vehicle.Vehicle`, i.e. `shared.flight.sim.FlightSim`).
The owner (`sil.runner.SilAutopilot`) feeds it decoded messages with `handle(msg, wall_s, link)`,
calls `poll(wall_s)`, advances simulation time with `advance(dt_s)`, asks for due telemetry with
`telemetry(wall_s, link)` per link and drains `take_outbox()` / `take_records()`. Nothing here reads a clock,
a file or a socket: the map (`Environment`), the UTC at start and the dataman contents are
handed in.

Time bases: `t_s` (simulation seconds since boot; MAVLink `time_boot_ms`), `wall_s` (monotonic
seconds; mission-protocol timeouts, GCS heartbeat silence, the wall-rate caps of telemetry).

Messages handled besides the mission and parameter protocols and the commands:
HEARTBEAT of type MAV_TYPE_GCS (the datalink-loss failsafe's input), TIMESYNC (a request,
tc1 = 0, is answered with tc1 = our boot time in ns and the request's ts1:
src/modules/mavlink/mavlink_timesync.cpp), PING (a request, target 0/0, is echoed to its
sender: MavlinkReceiver::handle_message_ping), SET_MODE (as DO_SET_MODE, no ACK).

PX4 behaviours kept here (mavlink_mission.cpp `send`): MISSION_CURRENT at 1 Hz and on every
change, with total = 65535 when there is no mission and PX4's mission_state
(`get_mission_state`: UNKNOWN without a valid mission, NOT_STARTED until an item is reached,
COMPLETE when finished, ACTIVE in Mission mode, PAUSED in Hold); MISSION_ITEM_REACHED once when
an item is reached and then again with each 1 Hz MISSION_CURRENT, 10 more times.

Dataman (PX4's mission storage, src/modules/dataman): `dataman_state()` is what a restart keeps
(the three lists and the current item); `dataman_dirty` tells the owner to store it.

Threading: not thread safe; one owner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from shared.flight.params import TWIN_STRATOS, G_MPS2, AircraftParams
from shared.flight.energy import power_required_w
from shared.sil import telemetry as tm
from shared.sil.config import SilConfig
from shared.sil.errors import SilError
from shared.sil.failsafe import NEEDS_POSITION, FailsafeMonitor, FailsafeOutput
from shared.sil.geofence import Geofence
from shared.sil.items import MissionItem, MissionType
from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M
from shared.sil.mission import NavEvent, Navigator, feasibility, nav_items_from_mission
from shared.sil.modes import AUTO_BASE_FLAGS, PX4_MAIN_MANUAL, FlightMode
from shared.sil.params import ParamProtocol, ParamStore, airframe_defaults
from shared.sil.protocol import MissionProtocol, MissionStore

UINT16_MAX = 65535
REACHED_REPEATS = 10        # "send the reached message another 10 times" (mavlink_mission.cpp)


@dataclass(frozen=True)
class Environment:
    """Map frame, terrain and wind of a run (from a map bundle or passed in)."""

    frame: Any
    terrain: Any
    wind: Any


class AutopilotCore:
    """A PX4-like fixed-wing autopilot around `FlightSim` (see the module docstring).

    `dataman`: a `dataman_state()` of an earlier run to start from (a restart), or None.
    `utc_start_s`: UTC (Unix seconds) at simulation time 0, the GPS time SYSTEM_TIME reports.
    """

    def __init__(self, config: SilConfig, env: Environment, aircraft: AircraftParams = TWIN_STRATOS,
                 *, dataman: dict[str, Any] | None = None,
                 utc_start_s: float = math.nan) -> None:
        self.config = config
        self.env = env
        self.aircraft = aircraft
        self.sysid, self.compid = config.sysid, config.compid
        self.utc_start_s = float(utc_start_s)
        self.home_m = self._to_map(config.home_lat_deg, config.home_lon_deg,
                                   config.home_alt_amsl_m)
        self.home_lla = (config.home_lat_deg, config.home_lon_deg, config.home_alt_amsl_m)
        start_m = self._to_map(config.start_lat_deg, config.start_lon_deg,
                               config.start_alt_amsl_m)
        self.params = ParamStore(airframe_defaults(aircraft), dict(config.params))
        self.param_protocol = ParamProtocol(self.params, sysid=self.sysid, compid=self.compid)
        trim = self._clamp_airspeed(self.params["FW_AIRSPD_TRIM"])
        from shared.sil.vehicle import Battery, Vehicle
        self.vehicle = Vehicle(start_m, math.radians(config.start_heading_deg),
                               params=replace(aircraft, va_cmd_mps=trim), wind=env.wind,
                               terrain=env.terrain, battery=Battery(config.battery_capacity_wh),
                               dt_s=config.dt_s)
        elev = self.vehicle.terrain_elevation_m(start_m)
        if math.isfinite(elev) and start_m[2] <= elev:
            raise SilError(f"start altitude {config.start_alt_amsl_m!r} m AMSL is not above the "
                           f"terrain ({elev:.1f} m) at the start position")
        self.store = MissionStore()
        self.protocol = MissionProtocol(self.store, sysid=self.sysid, compid=self.compid,
                                        max_items=config.max_items,
                                        current_seq=self._download_current_seq)
        self.nav = Navigator(home_m=self.home_m, r_min_m=self.vehicle.params.r_min_m,
                             va_mps=trim, descent_gamma_rad=aircraft.gamma_min_rad,
                             ground_alt_m=self._ground_alt_m)
        self.failsafe = FailsafeMonitor(self.params)
        self._apply_params()
        self.params.on_change = self._param_changed
        self.nav.set_mode(FlightMode.LOITER, start_m)
        self._stream_rates_hz = tm.default_rates_hz(config.telemetry_rate_hz)
        self._max_wall_rate_hz = config.max_wall_rate_hz
        self._schedulers: dict[int, tm.TelemetryScheduler] = {}
        self.rx_link = 0                    # the link the message being handled came in on
        self.t_s = 0.0
        self.wall_s = 0.0
        self.heartbeat_due = False
        self.armed = True
        self.mission_started = False
        self.parked = bool(config.park_until_mission)      # held at the start pose (SilConfig)
        self.frozen: tm.Snapshot | None = None
        self.gps_lost_at: tm.Snapshot | None = None
        self.dataman_dirty = False
        self._outbox: list[MAVLinkMessage] = []
        self._records: list[dict[str, Any]] = []
        self._battery_warned = 1.0
        self._reached_repeats: dict[int, int] = {}     # per link: MISSION_ITEM_REACHED repeats sent
        self.drop_item_reached = False     # fault: no MISSION_ITEM_REACHED leaves (a lossy downlink)
        self._p_max_w = float(power_required_w(aircraft.va_cmd_mps, config.start_alt_amsl_m,
                                               aircraft.gamma_max_rad, aircraft))
        self._snapshot = self._make_snapshot()
        self.record("started", mode=self.nav.mode.value, lat_deg=config.start_lat_deg,
                    lon_deg=config.start_lon_deg, alt_amsl_m=config.start_alt_amsl_m)
        if dataman:
            self._restore(dataman)

    # -- frames --------------------------------------------------------------------------------
    def _to_map(self, lat: float, lon: float, alt: float) -> np.ndarray:
        return np.asarray(self.env.frame.map_from_lla(lat, lon, alt), dtype=float).reshape(3)

    def _to_lla(self, pos_m: np.ndarray) -> tuple[float, float, float]:
        lat, lon, alt = self.env.frame.lla_from_map(np.asarray(pos_m, dtype=float).reshape(1, 3))
        return float(lat[0]), float(lon[0]), float(alt[0])

    def _ground_alt_m(self, pos_m: np.ndarray) -> float:
        return self.vehicle.terrain_elevation_m(pos_m)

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

    def send(self, msg: MAVLinkMessage) -> None:
        self._outbox.append(msg)

    # -- parameters ----------------------------------------------------------------------------
    def _clamp_airspeed(self, va_mps: float) -> float:
        lo = max(self.params["FW_AIRSPD_MIN"], 0.5)
        hi = max(self.params["FW_AIRSPD_MAX"], lo)
        return min(max(va_mps, lo), hi)

    def _apply_params(self) -> None:
        """Parameters take effect in the navigator at once (PX4 modules `updateParams()`)."""
        p, nav = self.params, self.nav
        nav.loiter_radius_m = p["NAV_LOITER_RAD"]
        nav.acceptance_m = max(p["NAV_ACC_RAD"], self.vehicle.params.l1_m, 0.1)
        nav.alt_acceptance_m = max(p["NAV_FW_ALT_RAD"], 0.05)
        nav.rtl_return_alt_m = p["RTL_RETURN_ALT"]
        nav.rtl_descend_alt_m = p["RTL_DESCEND_ALT"]
        nav.takeoff_alt_m = p["MIS_TAKEOFF_ALT"]
        nav.land_slope_rad = math.radians(p["FW_LND_ANG"])

    def _param_changed(self, name: str, value: float) -> None:
        self.record("param_set", name=name, value=value)
        self._apply_params()
        if name == "FW_AIRSPD_TRIM":
            self.set_airspeed(math.nan)

    def set_airspeed(self, va_mps: float) -> None:
        """Cruise airspeed (NaN: FW_AIRSPD_TRIM), clamped to [FW_AIRSPD_MIN, FW_AIRSPD_MAX]."""
        target = self.params["FW_AIRSPD_TRIM"] if not math.isfinite(va_mps) else va_mps
        v = self._clamp_airspeed(target)
        if abs(v - self.vehicle.airspeed_cmd_mps) < 1e-9:
            return
        self.vehicle.set_airspeed(v)
        self.nav.va_mps = v
        self.nav.r_min_m = self.vehicle.params.r_min_m
        self.record("speed_changed", airspeed_mps=v)

    # -- simulation ----------------------------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        """Fly `dt_s` of simulation time (one guidance step)."""
        if self.vehicle.stopped or self.parked:
            self.t_s += dt_s
            self._snapshot = self._make_snapshot()
            return
        pos = self.vehicle.pos_m
        self.nav.course_rad = float(self.vehicle.state.chi_rad)
        self._apply_nav_events(self.nav.update(pos, self.t_s))
        if not self.vehicle.stopped:
            self.vehicle.fly(self.nav.guidance(self.vehicle.pos_m), dt_s)
        self.t_s += dt_s
        if self.vehicle.landed and not self.nav.landed:
            self._apply_nav_events(self.nav.touched_down())
        if self.vehicle.crashed:
            self._on_crash()
        elif not self.vehicle.stopped:
            self._apply_failsafe(self.failsafe.step(self.t_s, self.wall_s, self.nav.mode,
                                                    self.vehicle.pos_m, self.home_m))
        self._check_battery()
        self._snapshot = self._make_snapshot()

    def _on_crash(self) -> None:
        p = self._snapshot_lla()
        self.armed = False
        self.statustext(M.MAV_SEVERITY_EMERGENCY, "CRASH: terrain impact")
        self.record("crash", lat_deg=p[0], lon_deg=p[1], alt_amsl_m=p[2],
                    terrain_elevation_m=self.vehicle.crash_elevation_m, mode=self.nav.mode.value)

    def terminate(self, reason: str) -> None:
        """Flight termination (PX4 NAVIGATION_STATE_TERMINATION): the flight ends here."""
        if self.vehicle.stopped:
            return
        self.vehicle.terminate()
        self.armed = False
        self.heartbeat_due = True
        self.statustext(M.MAV_SEVERITY_EMERGENCY, "Flight termination active")
        self.record("terminated", reason=reason)

    def _check_battery(self) -> None:
        frac = self.vehicle.battery.remaining_frac
        for level in (0.2, 0.1, 0.0):
            if frac <= level < self._battery_warned:
                self._battery_warned = level
                self.statustext(M.MAV_SEVERITY_WARNING if level > 0 else M.MAV_SEVERITY_CRITICAL,
                                f"battery {int(level * 100)}% remaining")
                self.record("battery_low", remaining_frac=frac)

    def _apply_failsafe(self, outputs: list[FailsafeOutput]) -> None:
        for o in outputs:
            if o.kind == "record":
                fields = dict(o.fields)
                self.record(fields.pop("event"), **fields)
            elif o.kind == "text":
                self.statustext(o.severity, o.text)
            elif o.kind == "terminate":
                self.terminate("failsafe")
            elif o.kind == "mode" and o.mode is not None:
                try:
                    self.set_mode(o.mode)
                except SilError as exc:
                    self.statustext(M.MAV_SEVERITY_CRITICAL, f"failsafe mode denied: {exc}")

    def _apply_nav_events(self, events: list[NavEvent]) -> None:
        for ev in events:
            if ev.kind == "item_reached":
                if not self.drop_item_reached:
                    self._outbox.append(M.MAVLink_mission_item_reached_message(ev.seq))
                self._reached_repeats.clear()
                self.record("item_reached", seq=ev.seq)
            elif ev.kind == "current_changed":
                self.dataman_dirty = True
                self._outbox.append(self.mission_current())
            elif ev.kind == "mission_finished":
                self.statustext(M.MAV_SEVERITY_INFO, ev.text)
                self.record("mission_finished", seq=ev.seq)
                self._outbox.append(self.mission_current())
            elif ev.kind == "mode_changed":
                self.heartbeat_due = True   # tell the client at once, not at the next 1 Hz beat
                self.statustext(M.MAV_SEVERITY_INFO, f"mode {self.nav.mode.value}")
                self.record("mode_changed", mode=self.nav.mode.value)
            elif ev.kind == "rtl_home":
                self.statustext(M.MAV_SEVERITY_INFO, ev.text)
                self.record("rtl_home")
            elif ev.kind == "landed":
                self.vehicle.touch_down()
                self.statustext(M.MAV_SEVERITY_INFO, "Landing detected")
                self.record("landed", seq=ev.seq)
                self.armed = False               # PX4 disarms after landing (COM_DISARM_LAND)
                self.heartbeat_due = True
                self.nav.note_disarmed()
                self.record("disarmed")
            elif ev.kind == "speed":
                self.set_airspeed(ev.value)
            elif ev.kind == "home":
                if ev.lla is not None:
                    self.set_home(*ev.lla)
                elif ev.pos_m is not None:
                    self.set_home(*self._to_lla(ev.pos_m))
            elif ev.kind == "text":
                self.statustext(ev.seq, ev.text)

    def set_home(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> None:
        """New home (DO_SET_HOME): RTL and relative altitudes follow it."""
        self.home_lla = (float(lat_deg), float(lon_deg), float(alt_amsl_m))
        self.home_m = self._to_map(lat_deg, lon_deg, alt_amsl_m)
        self.nav.home_m = self.home_m
        self.record("home_set", lat_deg=lat_deg, lon_deg=lon_deg, alt_amsl_m=alt_amsl_m)
        self._outbox.append(self.home_position())

    def set_mode(self, mode: FlightMode, hold_center_m: np.ndarray | None = None,
                 hold_radius_m: float = 0.0, hold_clockwise: bool | None = None,
                 target_alt_m: float | None = None) -> None:
        """Switch mode (raises SilError if impossible, e.g. MISSION without a valid mission)."""
        if self.vehicle.stopped:
            raise SilError(f"mode {mode.value} impossible: the aircraft is not flying")
        before = self.nav.mode
        self._apply_nav_events(self.nav.set_mode(mode, self.vehicle.pos_m, hold_center_m,
                                                 hold_radius_m, hold_clockwise, target_alt_m))
        if mode is FlightMode.MISSION and (before is not FlightMode.MISSION
                                           or not self.mission_started):
            self.mission_started = True
            self.parked = False
            self.record("mission_started", seq=self.nav.current_seq,
                        count=len(self.nav.items))
        if mode is FlightMode.MISSION:
            self._outbox.append(self.mission_current())

    def user_mode(self, mode: FlightMode, **kw: Any) -> int:
        """A mode change a client asked for: the MAV_RESULT (user takeover ends a failsafe)."""
        if self.vehicle.stopped:
            return int(M.MAV_RESULT_TEMPORARILY_REJECTED)
        if not self.failsafe.allows_mode_change():
            return int(M.MAV_RESULT_TEMPORARILY_REJECTED)
        try:
            if mode in NEEDS_POSITION and not self.failsafe.position_valid:
                raise SilError(f"mode {mode.value} needs a global position (GPS lost)")
            self.set_mode(mode, **kw)
        except SilError as exc:
            self.statustext(M.MAV_SEVERITY_CRITICAL, f"Switching to {mode.value} is currently "
                                                     "not possible")
            self.record("mode_denied", mode=mode.value, reason=str(exc))
            return int(M.MAV_RESULT_TEMPORARILY_REJECTED)
        self._apply_failsafe(self.failsafe.user_mode_change())
        return int(M.MAV_RESULT_ACCEPTED)

    # -- mission lists -------------------------------------------------------------------------
    def _download_current_seq(self) -> int:
        return self.nav.current_seq if self.nav.items else -1

    def _install_mission(self, current_seq: int) -> None:
        items = self.store.get(MissionType.MISSION)
        nav_items = nav_items_from_mission(items, self.home_lla[2], self._to_map)
        self._apply_nav_events(self.nav.set_items(nav_items, self.vehicle.pos_m, current_seq,
                                                  feasibility(items)))
        self._reached_repeats = dict.fromkeys(self._schedulers, REACHED_REPEATS)
        self._reached_repeats[-1] = REACHED_REPEATS       # and links not heard of yet
        if not items:
            self.mission_started = False
        self.dataman_dirty = True
        self._outbox.append(self.mission_current())

    def _install_fence(self) -> None:
        self.failsafe.fence = Geofence.from_items(self.store.get(MissionType.FENCE), self._to_map)
        self.dataman_dirty = True

    def set_current(self, seq: int) -> bool:
        if not self.nav.set_current(int(seq), self.vehicle.pos_m):
            return False
        self.record("current_set", seq=int(seq))
        self.dataman_dirty = True
        self._outbox.append(self.mission_current())
        return True

    def _protocol_events(self) -> None:
        for ev in self.protocol.pop_events():
            name = MissionType(ev.mission_type).name.lower()
            if ev.kind in ("uploaded", "unchanged"):
                changed = ev.kind == "uploaded"
                self.record("mission_uploaded", mission_type=name, count=ev.count,
                            current_seq=ev.current_seq, changed=changed)
                if not changed:
                    continue
                if ev.mission_type == MissionType.MISSION:
                    self._install_mission(ev.current_seq)
                elif ev.mission_type == MissionType.FENCE:
                    self._install_fence()
                else:
                    self.dataman_dirty = True
            elif ev.kind == "cleared":
                self.record("mission_cleared", mission_type=name)
                if ev.mission_type == MissionType.MISSION:
                    self._install_mission(-1)
                elif ev.mission_type == MissionType.FENCE:
                    self._install_fence()
                else:
                    self.dataman_dirty = True
            elif ev.kind == "set_current":
                if not self.set_current(ev.current_seq):
                    self.statustext(M.MAV_SEVERITY_WARNING,
                                    f"mission item {ev.current_seq} cannot be set")
            elif ev.kind == "final_ack_dropped":
                self.record("final_ack_dropped", mission_type=name, count=ev.count)
            else:
                self.record("mission_upload_failed", mission_type=name, count=ev.count,
                            result=int(ev.result), reason=ev.kind)

    # -- dataman -------------------------------------------------------------------------------
    def dataman_state(self) -> dict[str, Any]:
        """The lists and the current item, as PX4's dataman keeps them across a restart."""
        self.dataman_dirty = False
        lists = {t.name.lower(): [_item_dict(it) for it in self.store.get(t)] for t in MissionType}
        return {"version": 1, **lists, "current_seq": int(self.nav.current_seq)}

    def _restore(self, state: dict[str, Any]) -> None:
        try:
            lists = {t: [MissionItem(**d) for d in state.get(t.name.lower(), [])]
                     for t in MissionType}
            current = int(state.get("current_seq", 0))
        except (TypeError, ValueError) as exc:
            raise SilError(f"dataman state is malformed: {exc}") from None
        for t, items in lists.items():
            self.store.replace(t, items)
        self._install_fence()
        self._install_mission(current if lists[MissionType.MISSION] else -1)
        self.record("dataman_restored", mission=len(lists[MissionType.MISSION]),
                    fence=len(lists[MissionType.FENCE]), rally=len(lists[MissionType.RALLY]),
                    current_seq=self.nav.current_seq)

    # -- telemetry -----------------------------------------------------------------------------
    def _snapshot_lla(self) -> tuple[float, float, float]:
        return self._to_lla(self.vehicle.pos_m)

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
        rel = v.pos_m - self.home_m
        wind = v.sim.wind_enu_mps
        return tm.Snapshot(
            t_s=self.t_s, lat_deg=lat, lon_deg=lon, alt_amsl_m=alt,
            alt_rel_home_m=alt - self.home_lla[2],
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
            gps_ok=True, in_air=flying,
            local_ned_m=(float(rel[1]), float(rel[0]), float(-rel[2])),
            wind_ned_mps=(float(wind[1]), float(wind[0]), float(-wind[2])),
            terrain_alt_m=v.terrain_elevation_m(),
            utc_s=self.utc_start_s + self.t_s)

    def reported_snapshot(self) -> tm.Snapshot:
        """What telemetry reports: frozen values, or the last GPS position during GPS loss."""
        if self.frozen is not None:
            return self.frozen
        s = self._snapshot
        g = self.gps_lost_at
        if g is not None:
            s = replace(s, lat_deg=g.lat_deg, lon_deg=g.lon_deg, alt_amsl_m=g.alt_amsl_m,
                        alt_rel_home_m=g.alt_rel_home_m, vel_ned_mps=g.vel_ned_mps,
                        groundspeed_mps=g.groundspeed_mps, course_rad=g.course_rad, gps_ok=False,
                        local_ned_m=g.local_ned_m)
        return s

    def set_frozen(self, frozen: bool) -> None:
        self.frozen = self._snapshot if frozen else None
        self.record("telemetry_frozen" if frozen else "telemetry_unfrozen")

    def set_drop_item_reached(self, drop: bool) -> None:
        """Fault: every MISSION_ITEM_REACHED (and its repeats) is lost on the way out."""
        self.drop_item_reached = drop
        self.record("item_reached_dropping" if drop else "item_reached_restored")

    def set_gps_lost(self, lost: bool) -> None:
        self.gps_lost_at = self._snapshot if lost else None
        self.failsafe.set_gps_lost(lost, self.t_s)
        self.record("gps_lost" if lost else "gps_restored")
        if lost:
            self.statustext(M.MAV_SEVERITY_CRITICAL, "GPS fix lost")

    def heartbeat(self) -> MAVLinkMessage:
        """HEARTBEAT as PX4 builds it (mavlink_messages.cpp get_mavlink_navigation_mode /
        get_mavlink_mode_state)."""
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (M.MAV_MODE_FLAG_SAFETY_ARMED
                                                      if self.armed else 0)
        if self.vehicle.terminated:
            base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
            custom = PX4_MAIN_MANUAL << 16
            status = M.MAV_STATE_FLIGHT_TERMINATION
        else:
            base |= AUTO_BASE_FLAGS
            custom = self.nav.mode.custom_mode
            status = (M.MAV_STATE_EMERGENCY if self.crashed else
                      M.MAV_STATE_STANDBY if not self.armed else
                      M.MAV_STATE_CRITICAL if self.failsafe.active is not None else
                      M.MAV_STATE_ACTIVE)
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_PX4, base,
                                           custom, status, 3)

    @property
    def scheduler(self) -> tm.TelemetryScheduler:
        """The stream rates of the link the message being handled came in on (`rx_link`)."""
        return self.scheduler_of(self.rx_link)

    def scheduler_of(self, link: int) -> tm.TelemetryScheduler:
        """Link ``link``'s stream rates. PX4 runs one MAVLink instance per link, each with its own
        rates (src/modules/mavlink/mavlink_main.cpp), so SET_MESSAGE_INTERVAL from the companion
        computer leaves the ground station's link as it was."""
        sch = self._schedulers.get(link)
        if sch is None:
            sch = self._schedulers[link] = tm.TelemetryScheduler(self._stream_rates_hz, self._max_wall_rate_hz)
        return sch

    def telemetry(self, wall_s: float, link: int = 0) -> list[MAVLinkMessage]:
        """The streams due now on link ``link`` (simulation-time intervals, wall-time caps)."""
        names = self.scheduler_of(link).due(self.t_s, wall_s)
        if not names:
            return []
        s = self.reported_snapshot()
        out = [self.stream_message(n, s) for n in names]
        sent = self._reached_repeats.get(link, self._reached_repeats.get(-1, 0))
        if "MISSION_CURRENT" in names and self.nav.items and self.nav.seq_reached >= 0 \
                and sent < REACHED_REPEATS and not self.drop_item_reached:
            self._reached_repeats[link] = sent + 1
            out.append(M.MAVLink_mission_item_reached_message(self.nav.seq_reached))
        return out

    def stream_message(self, name: str, s: tm.Snapshot | None = None) -> MAVLinkMessage:
        s = s or self.reported_snapshot()
        builder = _STREAMS.get(name)
        if builder is not None:
            return builder(s)
        if name == "SYS_STATUS":
            return tm.sys_status(s, self.crashed)
        if name == "HOME_POSITION":
            return self.home_position()
        if name == "MISSION_CURRENT":
            return self.mission_current()
        raise SilError(f"unknown telemetry stream {name!r}")

    def home_position(self) -> MAVLinkMessage:
        h = self.home_m
        return tm.home_position(*self.home_lla, (float(h[0]), float(h[1]),
                                                 -(float(h[2]) - float(self.env.frame.alt0_m))),
                                self.t_s)

    def mission_current(self) -> MAVLinkMessage:
        """MISSION_CURRENT as MavlinkMissionManager::send_mission_current builds it."""
        nav = self.nav
        n = len(nav.items)
        if n == 0 or not nav.valid:
            state = M.MISSION_STATE_UNKNOWN
        elif nav.finished:
            state = M.MISSION_STATE_COMPLETE
        elif nav.seq_reached < 0:
            state = M.MISSION_STATE_NOT_STARTED
        elif nav.mode is FlightMode.MISSION:
            state = M.MISSION_STATE_ACTIVE
        elif nav.mode is FlightMode.LOITER:
            state = M.MISSION_STATE_PAUSED
        else:
            state = M.MISSION_STATE_UNKNOWN
        return M.MAVLink_mission_current_message(max(nav.current_seq, 0) if n else 0,
                                                 n if n else UINT16_MAX, state, 0)

    # -- inputs --------------------------------------------------------------------------------
    def handle(self, msg: Any, wall_s: float, link: int = 0) -> None:
        """Consume one decoded message that came in on link ``link``; replies go to the outbox."""
        self.wall_s = wall_s
        self.rx_link = link
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        if kind.startswith("MISSION_"):
            self._outbox += self.protocol.handle(msg, wall_s)
            self._protocol_events()
        elif kind.startswith("PARAM_"):
            self._outbox += self.param_protocol.handle(msg)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            from shared.sil.commands import handle_command
            handle_command(self, msg)
        elif kind == "HEARTBEAT":
            if msg.type == M.MAV_TYPE_GCS and msg.get_srcSystem() != self.sysid:
                self.failsafe.gcs_heartbeat(wall_s)
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:            # a request; tc1 0 would read as one, so at least 1 ns
                self._outbox.append(M.MAVLink_timesync_message(max(int(self.t_s * 1e9), 1),
                                                               msg.ts1))
        elif kind == "PING":
            if msg.target_system == 0 and msg.target_component == 0:
                self._outbox.append(M.MAVLink_ping_message(msg.time_usec, msg.seq,
                                                           msg.get_srcSystem(),
                                                           msg.get_srcComponent()))
        elif kind == "SET_MODE":
            from shared.sil.commands import set_mode_result
            if msg.target_system == self.sysid:
                set_mode_result(self, float(msg.base_mode), float((msg.custom_mode >> 16) & 0xFF),
                                float((msg.custom_mode >> 24) & 0xFF))

    def poll(self, wall_s: float) -> None:
        self.wall_s = wall_s
        self._outbox += self.protocol.poll(wall_s)
        self._protocol_events()

    def autopilot_version(self) -> MAVLinkMessage:
        """AUTOPILOT_VERSION with the fields PX4 fills (Mavlink::send_autopilot_capabilities):
        the capabilities the SIL implements, firmware 1.15.0 official for flight stack and
        middleware, board / vendor / product 0 as in SITL, a fixed custom version and uid."""
        caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | M.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION)
        custom = list(b"5354524154")[:8]
        return M.MAVLink_autopilot_version_message(
            caps, FLIGHT_SW_VERSION, FLIGHT_SW_VERSION, 0, 0, custom, custom, [0] * 8, 0, 0,
            0x5354524154530001, [0] * 18)


FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255   # "1.15.0 official" (px4_firmware_version)

_STREAMS = {
    "GLOBAL_POSITION_INT": tm.global_position_int, "ATTITUDE": tm.attitude,
    "ATTITUDE_QUATERNION": tm.attitude_quaternion, "VFR_HUD": tm.vfr_hud,
    "BATTERY_STATUS": tm.battery_status, "EXTENDED_SYS_STATE": tm.extended_sys_state,
    "GPS_RAW_INT": tm.gps_raw_int, "LOCAL_POSITION_NED": tm.local_position_ned,
    "ALTITUDE": tm.altitude, "WIND_COV": tm.wind_cov, "SYSTEM_TIME": tm.system_time,
}


def _item_dict(it: MissionItem) -> dict[str, Any]:
    return {"seq": it.seq, "frame": it.frame, "command": it.command, "current": it.current,
            "autocontinue": it.autocontinue, "param1": it.param1, "param2": it.param2,
            "param3": it.param3, "param4": it.param4, "x": it.x, "y": it.y, "z": it.z,
            "mission_type": it.mission_type}
