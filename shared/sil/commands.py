"""COMMAND_LONG / COMMAND_INT as PX4 answers them (sans-I/O; acts on an `AutopilotCore`).

Each command is answered with one COMMAND_ACK addressed to its sender, with the result PX4's
handler gives; commands PX4 passes to modules this vehicle does not run get no ACK at all.
Sources: Commander::handle_command (src/modules/commander/Commander.cpp), the navigator's
command loop (src/modules/navigator/navigator_main.cpp) and
MavlinkReceiver::handle_message_command_both (src/modules/mavlink/mavlink_receiver.cpp).

| command | answer |
|---|---|
| COMPONENT_ARM_DISARM 400 | arm: ACCEPTED (TEMPORARILY_REJECTED after a crash); disarm in the air: TEMPORARILY_REJECTED "Disarming denied: not landed", forced (param2 21196): ACCEPTED, the flight ends |
| DO_SET_MODE 176 | AUTO Takeoff / Hold / Mission / RTL / Land: ACCEPTED or TEMPORARILY_REJECTED (Mission without a valid mission); AUTO sub-mode 0 = Mission; Follow Target, Precision Land, VTOL Takeoff, Manual, Altitude, Position, Acro, Stabilized, Offboard: TEMPORARILY_REJECTED (no RC, no offboard stream, not a multicopter / VTOL); unknown AUTO sub-mode: TEMPORARILY_REJECTED "Unsupported auto mode"; anything else ACCEPTED without a change |
| NAV_RETURN_TO_LAUNCH 20, NAV_LAND 21, NAV_TAKEOFF 22 (param7 altitude AMSL) | RTL / Land / Takeoff: ACCEPTED or TEMPORARILY_REJECTED |
| MISSION_START 300 | param1 in [-1, count): Mission from item param1 (>= 0): ACCEPTED; no valid mission or param1 out of range: DENIED |
| DO_SET_MISSION_CURRENT 224 | param1 >= -1 and param2 0 or 1: ACCEPTED, or FAILED (out of range); else DENIED |
| DO_REPOSITION 192 | without MAV_DO_REPOSITION_FLAGS_CHANGE_MODE in param2 (or with other bits): UNSUPPORTED, the point applied only if already in Hold; with it: Hold at the point (x / y or current, z AMSL whatever the frame, as PX4 copies z to param7; param3 > 0 loiter radius): ACCEPTED |
| DO_ORBIT 34 | a fixed wing orbits in Hold: centre x / y (or here), z (or current), radius |param1| (NaN: NAV_LOITER_RAD), counter-clockwise when param1 < 0: ACCEPTED |
| DO_CHANGE_SPEED 178 | param2 > 0: cruise airspeed param2, else FW_AIRSPD_TRIM (clamped to FW_AIRSPD_MIN / MAX): ACCEPTED |
| DO_CHANGE_ALTITUDE 186 | Hold at the current setpoint at altitude param1: ACCEPTED |
| DO_SET_HOME 179 | param1 = 1: here; else param5 / 6 / 7 (all finite, else DENIED): ACCEPTED |
| DO_LAND_START 189 | Mission from the DO_LAND_START item: ACCEPTED; no such item: CANCELLED |
| DO_FLIGHTTERMINATION 185 | param1 > 0.5 armed: ACCEPTED, the flight ends; else DENIED |
| DO_GO_AROUND 191, DO_SET_ROI* / NAV_ROI | ACCEPTED (nothing to do for this aircraft) |
| REQUEST_MESSAGE 512, REQUEST_AUTOPILOT_CAPABILITIES 520, GET_HOME_POSITION 410 | the message and ACCEPTED; a message the SIL does not produce (also PROTOCOL_VERSION, REQUEST_PROTOCOL_VERSION 519: not in this MAVLink dialect): DENIED |
| SET_MESSAGE_INTERVAL 511 | ACCEPTED (for the link it came in on, as PX4's per-instance rates; record ``message_interval``), or FAILED for a message the SIL does not stream |
| GET_MESSAGE_INTERVAL 510 | MESSAGE_INTERVAL (-1 disabled, 0 not available) and ACCEPTED |
| camera, mount, gimbal, gripper, winch, actuator, VTOL transition, logging, ... (Commander's "handled by other parts of the system") | no ACK |
| DO_PAUSE_CONTINUE 193 and everything else | UNSUPPORTED (Commander's default case) |
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M
from shared.sil.modes import (PX4_MAIN_AUTO, UNAVAILABLE_AUTO_MODES, UNAVAILABLE_MAIN_MODES,
                              FlightMode)
from shared.sil.telemetry import STREAM_NAMES

if TYPE_CHECKING:
    from shared.sil.core import AutopilotCore

INT32_MAX = 2**31 - 1
FORCE_MAGIC = 21196

#: Commands Commander leaves to modules this vehicle does not run (no ACK).
_NO_ACK = frozenset({
    M.MAV_CMD_START_RX_PAIR, M.MAV_CMD_DO_MOUNT_CONTROL, M.MAV_CMD_DO_MOUNT_CONFIGURE,
    M.MAV_CMD_DO_MOUNT_CONTROL_QUAT, M.MAV_CMD_PREFLIGHT_SET_SENSOR_OFFSETS,
    M.MAV_CMD_PREFLIGHT_UAVCAN, M.MAV_CMD_PAYLOAD_PREPARE_DEPLOY,
    M.MAV_CMD_PAYLOAD_CONTROL_DEPLOY, M.MAV_CMD_DO_VTOL_TRANSITION,
    M.MAV_CMD_DO_TRIGGER_CONTROL, M.MAV_CMD_DO_DIGICAM_CONTROL, M.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
    260, M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, M.MAV_CMD_SET_CAMERA_MODE, 531, 532,
    M.MAV_CMD_LOGGING_START, M.MAV_CMD_LOGGING_STOP, M.MAV_CMD_NAV_DELAY,
    M.MAV_CMD_INJECT_FAILURE, 48000, 1000, 1001,       # 48000 SET_GPS_GLOBAL_ORIGIN
    M.MAV_CMD_CONFIGURE_ACTUATOR, 187, M.MAV_CMD_DO_WINCH, M.MAV_CMD_DO_GRIPPER})
_ROI = frozenset({M.MAV_CMD_DO_SET_ROI, M.MAV_CMD_NAV_ROI, M.MAV_CMD_DO_SET_ROI_LOCATION,
                  M.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET, M.MAV_CMD_DO_SET_ROI_NONE})

ACCEPTED = int(M.MAV_RESULT_ACCEPTED)
TEMP_REJECTED = int(M.MAV_RESULT_TEMPORARILY_REJECTED)
DENIED = int(M.MAV_RESULT_DENIED)
UNSUPPORTED = int(M.MAV_RESULT_UNSUPPORTED)
FAILED = int(M.MAV_RESULT_FAILED)
CANCELLED = 6                    # MAV_RESULT_CANCELLED (newer than this pymavlink dialect)


def handle_command(core: AutopilotCore, msg: Any) -> None:
    """Run one COMMAND_LONG / COMMAND_INT addressed to us; queue its COMMAND_ACK."""
    ts, tc = getattr(msg, "target_system", 0), getattr(msg, "target_component", 0)
    if ts not in (0, core.sysid) or tc not in (0, core.compid):
        return
    result = run_command(core, msg, _params(msg))
    if result is not None:
        core.send(M.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(),
                                                msg.get_srcComponent()))


def _params(msg: Any) -> tuple[float, float, float, float, float, float, float]:
    """param1..7 as PX4's vehicle_command holds them (COMMAND_INT x / y degE7 -> degrees,
    INT32_MAX -> NaN; z copied to param7 whatever the frame)."""
    p = (msg.param1, msg.param2, msg.param3, msg.param4)
    if msg.get_type() == "COMMAND_INT":
        if msg.x == INT32_MAX and msg.y == INT32_MAX:
            lat = lon = math.nan
        else:
            lat, lon = msg.x * 1e-7, msg.y * 1e-7
        return (*p, lat, lon, msg.z)
    return (*p, msg.param5, msg.param6, msg.param7)


def run_command(core: AutopilotCore, msg: Any,
                p: tuple[float, float, float, float, float, float, float]) -> int | None:
    """The MAV_RESULT of one command (None: PX4 sends no ACK). See the module table."""
    cmd = msg.command
    if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
        return _arm_disarm(core, p)
    if cmd == M.MAV_CMD_DO_SET_MODE:
        return set_mode_result(core, p[0], p[1], p[2])
    if cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        r = core.user_mode(FlightMode.RTL)
        if r == ACCEPTED:
            core.statustext(M.MAV_SEVERITY_INFO, "Returning to launch")
        return r
    if cmd == M.MAV_CMD_NAV_LAND:
        r = core.user_mode(FlightMode.LAND)
        if r == ACCEPTED:
            core.statustext(M.MAV_SEVERITY_INFO, "Landing at current position")
        return r
    if cmd == M.MAV_CMD_NAV_TAKEOFF:
        return core.user_mode(FlightMode.TAKEOFF,
                              target_alt_m=p[6] if math.isfinite(p[6]) else None)
    if cmd == M.MAV_CMD_MISSION_START:
        return _mission_start(core, p[0])
    if cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:
        return _set_mission_current(core, p[0], p[1])
    if cmd == M.MAV_CMD_DO_REPOSITION:
        return _reposition(core, p)
    if cmd == M.MAV_CMD_DO_ORBIT:
        return _orbit(core, p)
    if cmd == M.MAV_CMD_DO_CHANGE_SPEED:
        core.set_airspeed(p[1] if p[1] > 0.0 else math.nan)
        return ACCEPTED
    if cmd == M.MAV_CMD_DO_CHANGE_ALTITUDE:
        return _hold_at(core, None, p[0] if math.isfinite(p[0]) else None)
    if cmd == M.MAV_CMD_DO_SET_HOME:
        return _set_home(core, p)
    if cmd == M.MAV_CMD_DO_LAND_START:
        return _land_start(core)
    if cmd == M.MAV_CMD_DO_FLIGHTTERMINATION:
        if p[0] > 0.5 and core.armed and not core.vehicle.stopped:
            core.terminate("command")
            return ACCEPTED
        return DENIED
    if cmd == M.MAV_CMD_DO_GO_AROUND or cmd in _ROI:
        return ACCEPTED
    if cmd in (M.MAV_CMD_REQUEST_MESSAGE, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
               M.MAV_CMD_REQUEST_PROTOCOL_VERSION, M.MAV_CMD_GET_HOME_POSITION):
        msg_id = {M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                  M.MAV_CMD_REQUEST_PROTOCOL_VERSION: 300,          # PROTOCOL_VERSION
                  M.MAV_CMD_GET_HOME_POSITION: M.MAVLINK_MSG_ID_HOME_POSITION}.get(cmd, int(p[0]))
        reply = requested_message(core, msg_id)
        if reply is None:
            return DENIED
        core.send(reply)
        return ACCEPTED
    if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
        if not core.scheduler.set_interval_us(int(p[0]), p[1]):
            return FAILED
        core.record("message_interval", link=core.rx_link, stream=STREAM_NAMES[int(p[0])],
                    interval_us=core.scheduler.interval_us(int(p[0])))
        return ACCEPTED
    if cmd == M.MAV_CMD_GET_MESSAGE_INTERVAL:
        known = int(p[0]) in STREAM_NAMES
        core.send(M.MAVLink_message_interval_message(
            int(p[0]), core.scheduler.interval_us(int(p[0])) if known else 0))
        return ACCEPTED
    if cmd in _NO_ACK:
        return None
    return UNSUPPORTED


def set_mode_result(core: AutopilotCore, base: float, main: float, sub: float) -> int:
    """DO_SET_MODE (and the SET_MODE message) as Commander decodes it."""
    base_i, main_i, sub_i = int(base), int(main), int(sub)
    if base_i & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        if main_i == PX4_MAIN_AUTO:
            mode = FlightMode.from_px4(main_i, sub_i)
            if mode is not None:
                return core.user_mode(mode)
            if sub_i not in UNAVAILABLE_AUTO_MODES:
                core.statustext(M.MAV_SEVERITY_CRITICAL, "Unsupported auto mode")
            return TEMP_REJECTED
        if main_i in UNAVAILABLE_MAIN_MODES:
            core.statustext(M.MAV_SEVERITY_CRITICAL, "Switching to this mode is currently "
                                                     "not possible")
            return TEMP_REJECTED
        return ACCEPTED                                 # no nav state: nothing changes
    if base_i & M.MAV_MODE_FLAG_AUTO_ENABLED:
        return core.user_mode(FlightMode.MISSION)
    if base_i & M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED:
        return TEMP_REJECTED
    return ACCEPTED


def _arm_disarm(core: AutopilotCore, p: tuple[float, ...]) -> int:
    action = round(p[0]) if math.isfinite(p[0]) else -1
    forced = math.isfinite(p[1]) and round(p[1]) == FORCE_MAGIC
    if action == 1:
        if core.vehicle.crashed or core.vehicle.terminated:
            core.statustext(M.MAV_SEVERITY_CRITICAL, "Arming denied")
            return TEMP_REJECTED
        if not core.armed:
            core.armed = True
            core.heartbeat_due = True
            core.record("armed")
            core.statustext(M.MAV_SEVERITY_INFO, "Armed by external command")
        return ACCEPTED
    if action == 0:
        if not core.armed:
            return ACCEPTED
        if not core.vehicle.stopped:
            if not forced:
                core.statustext(M.MAV_SEVERITY_CRITICAL, "Disarming denied: not landed")
                return TEMP_REJECTED
            core.terminate("forced disarm in the air")
        core.armed = False
        core.heartbeat_due = True
        core.nav.note_disarmed()
        core.record("disarmed")
        core.statustext(M.MAV_SEVERITY_INFO, "Disarmed by external command")
        return ACCEPTED
    core.statustext(M.MAV_SEVERITY_CRITICAL, f"Unsupported ARM_DISARM param: {p[0]:.3f}")
    return UNSUPPORTED


def _mission_start(core: AutopilotCore, first: float) -> int:
    n = len(core.nav.items)
    if n == 0 or not core.nav.valid:
        core.statustext(M.MAV_SEVERITY_CRITICAL, "Mission start denied! No valid mission")
        return DENIED
    if not (math.isfinite(first) and -1 <= first < n):
        return DENIED
    if first >= 0:
        core.set_current(int(first))
    return core.user_mode(FlightMode.MISSION)


def _set_mission_current(core: AutopilotCore, seq: float, reset_jumps: float) -> int:
    if not (math.isfinite(seq) and seq >= -1 and math.isfinite(reset_jumps)
            and reset_jumps in (0.0, 1.0)):
        return DENIED
    if seq == -1:
        return ACCEPTED if core.nav.items else FAILED
    return ACCEPTED if core.set_current(int(seq)) else FAILED


def _point(core: AutopilotCore, p: tuple[float, ...]) -> np.ndarray:
    """The map-frame point of param5 / 6 / 7 (current position / altitude where NaN)."""
    s = core.snapshot
    lat = p[4] if math.isfinite(p[4]) and math.isfinite(p[5]) else s.lat_deg
    lon = p[5] if math.isfinite(p[4]) and math.isfinite(p[5]) else s.lon_deg
    alt = p[6] if math.isfinite(p[6]) else s.alt_amsl_m
    return core._to_map(lat, lon, alt)


def _fence_allows(core: AutopilotCore, point_m: np.ndarray, what: str) -> bool:
    p = core.params
    if core.failsafe.fence.breach(point_m, core.home_m, p["GF_MAX_HOR_DIST"],
                                  p["GF_MAX_VER_DIST"]) is None:
        return True
    core.statustext(M.MAV_SEVERITY_CRITICAL, f"{what} is outside geofence")
    return False


def _reposition(core: AutopilotCore, p: tuple[float, ...]) -> int:
    flags = int(p[1]) if math.isfinite(p[1]) else 0
    in_hold = core.nav.mode is FlightMode.LOITER
    if flags & 1 == 0 or flags & ~1:
        if in_hold and not core.vehicle.stopped:       # navigator applies it in Hold only
            _apply_reposition(core, p)
        return UNSUPPORTED
    target = _point(core, p)
    if not _fence_allows(core, target, "Reposition"):
        return core.user_mode(FlightMode.LOITER)       # Hold here; the point is not applied
    result = core.user_mode(FlightMode.LOITER, hold_center_m=target,
                            hold_radius_m=_reposition_radius(p))
    if result == ACCEPTED:
        _record_point(core, "reposition", target)
    return result


def _reposition_radius(p: tuple[float, ...]) -> float:
    return p[2] if math.isfinite(p[2]) and p[2] > 0.0 else 0.0


def _apply_reposition(core: AutopilotCore, p: tuple[float, ...]) -> None:
    target = _point(core, p)
    if _fence_allows(core, target, "Reposition"):
        core.set_mode(FlightMode.LOITER, hold_center_m=target, hold_radius_m=_reposition_radius(p))
        _record_point(core, "reposition", target)


def _record_point(core: AutopilotCore, event: str, point_m: np.ndarray, **fields: Any) -> None:
    lat, lon, alt = core._to_lla(point_m)
    core.record(event, lat_deg=lat, lon_deg=lon, alt_amsl_m=alt, **fields)


def _orbit(core: AutopilotCore, p: tuple[float, ...]) -> int:
    target = _point(core, p)
    if not _fence_allows(core, target, "Orbit"):
        return core.user_mode(FlightMode.LOITER)
    r = p[0]
    radius = abs(r) if math.isfinite(r) else 0.0
    result = core.user_mode(FlightMode.LOITER, hold_center_m=target, hold_radius_m=radius,
                            hold_clockwise=(r >= 0.0) if math.isfinite(r) else None)
    if result == ACCEPTED:
        _record_point(core, "orbit", target, radius_m=radius)
    return result


def _hold_at(core: AutopilotCore, center_m: np.ndarray | None, alt_m: float | None) -> int:
    hold = core.nav.hold_orbit if core.nav.mode is FlightMode.LOITER else None
    c = np.array(hold.center_m if hold is not None else core.vehicle.pos_m, dtype=float) \
        if center_m is None else np.array(center_m, dtype=float)
    if alt_m is not None:
        c[2] = alt_m
    return core.user_mode(FlightMode.LOITER, hold_center_m=c,
                          hold_radius_m=hold.radius_m if hold is not None else 0.0)


def _set_home(core: AutopilotCore, p: tuple[float, ...]) -> int:
    if p[0] > 0.5:
        core.set_home(*core._to_lla(core.vehicle.pos_m))
        return ACCEPTED
    if not all(math.isfinite(v) for v in p[4:7]):
        return DENIED
    core.set_home(p[4], p[5], p[6])
    return ACCEPTED


def _land_start(core: AutopilotCore) -> int:
    for it in core.nav.items:
        if it.command == M.MAV_CMD_DO_LAND_START:
            return _mission_start(core, float(it.seq))
    return CANCELLED


def requested_message(core: AutopilotCore, msg_id: int) -> MAVLinkMessage | None:
    """The message REQUEST_MESSAGE asks for, or None if the SIL does not produce it."""
    if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
        return core.autopilot_version()
    if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
        return core.heartbeat()
    name = STREAM_NAMES.get(msg_id)
    return core.stream_message(name) if name is not None else None
