"""Telemetry: a snapshot of the vehicle, the MAVLink messages built from it, and their schedule.

`Snapshot` holds everything the telemetry streams report, in SI units. The message builders are
pure functions of a snapshot. `TelemetryScheduler` decides which streams are due: intervals are
in *simulation* time (10 Hz at x50 speed would be 500 messages per second of wall time), capped
at `max_wall_rate_hz` per stream in *wall* time (default 50 Hz) so fast-forwarded runs do not
flood the client; set the cap to 0 to disable it. Messages of a capped stream are simply sent
less often (each carries the newest state), never queued.

Threading: not thread safe; one owner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.sil.errors import SilError
from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M

UINT16_MAX = 65535
INT16_MAX = 32767

#: The sensor bits SYS_STATUS reports present/enabled/healthy (GPS cleared on GPS loss).
SENSORS = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | M.MAV_SYS_STATUS_SENSOR_3D_MAG | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | M.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS
           | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
           | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
           | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
           | M.MAV_SYS_STATUS_AHRS | M.MAV_SYS_STATUS_SENSOR_BATTERY
           | M.MAV_SYS_STATUS_PREARM_CHECK)


@dataclass(frozen=True)
class Snapshot:
    """What telemetry reports at one instant. Angles rad (heading cw from north), speeds m/s."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    alt_rel_home_m: float
    vel_ned_mps: tuple[float, float, float]
    heading_rad: float
    course_rad: float
    roll_rad: float
    pitch_rad: float
    roll_rate_rad_s: float
    yaw_rate_rad_s: float
    airspeed_mps: float
    groundspeed_mps: float
    throttle_pct: int
    battery_voltage_v: float
    battery_cell_voltage_v: float
    battery_cells: int
    battery_current_a: float
    battery_consumed_mah: float
    battery_consumed_wh: float
    battery_remaining_frac: float
    battery_time_remaining_s: float
    gps_ok: bool
    in_air: bool
    local_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    terrain_alt_m: float = math.nan
    utc_s: float = math.nan


def _e7(deg: float) -> int:
    return int(round(deg * 1e7))


def _cdeg(rad: float) -> int:
    return int(round(math.degrees(rad) % 360.0 * 100.0)) % 36000


def _time_boot_ms(t_s: float) -> int:
    return int(t_s * 1000.0) & 0xFFFFFFFF


def global_position_int(s: Snapshot) -> MAVLinkMessage:
    vn, ve, vd = s.vel_ned_mps
    return M.MAVLink_global_position_int_message(
        _time_boot_ms(s.t_s), _e7(s.lat_deg), _e7(s.lon_deg), int(round(s.alt_amsl_m * 1000)),
        int(round(s.alt_rel_home_m * 1000)), int(round(vn * 100)), int(round(ve * 100)),
        int(round(vd * 100)), _cdeg(s.heading_rad))


def attitude(s: Snapshot) -> MAVLinkMessage:
    yaw = math.atan2(math.sin(s.heading_rad), math.cos(s.heading_rad))
    return M.MAVLink_attitude_message(_time_boot_ms(s.t_s), s.roll_rad, s.pitch_rad, yaw,
                                      s.roll_rate_rad_s, 0.0, s.yaw_rate_rad_s)


def attitude_quaternion(s: Snapshot) -> MAVLinkMessage:
    """ATTITUDE_QUATERNION: q = (w, x, y, z) of the ZYX Euler angles (roll, pitch, heading)."""
    cr, sr = math.cos(0.5 * s.roll_rad), math.sin(0.5 * s.roll_rad)
    cp, sp = math.cos(0.5 * s.pitch_rad), math.sin(0.5 * s.pitch_rad)
    cy, sy = math.cos(0.5 * s.heading_rad), math.sin(0.5 * s.heading_rad)
    q = (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
         cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)
    return M.MAVLink_attitude_quaternion_message(_time_boot_ms(s.t_s), *q, s.roll_rate_rad_s, 0.0,
                                                 s.yaw_rate_rad_s, [0.0, 0.0, 0.0, 0.0])


def local_position_ned(s: Snapshot) -> MAVLinkMessage:
    """LOCAL_POSITION_NED relative to home (PX4's local origin is where the estimator started)."""
    x, y, z = s.local_ned_m
    return M.MAVLink_local_position_ned_message(_time_boot_ms(s.t_s), x, y, z, *s.vel_ned_mps)


def altitude(s: Snapshot) -> MAVLinkMessage:
    """ALTITUDE: AMSL (also the monotonic baro altitude), local (-z), above home, above terrain
    (NaN without terrain), no range sensor (bottom clearance NaN)."""
    return M.MAVLink_altitude_message(int(s.t_s * 1e6), s.alt_amsl_m, s.alt_amsl_m,
                                      -s.local_ned_m[2], s.alt_rel_home_m,
                                      s.alt_amsl_m - s.terrain_alt_m, math.nan)


def wind_cov(s: Snapshot) -> MAVLinkMessage:
    """WIND_COV from the plant's wind (PX4's wind_cov stream: north, east, down; variances 0)."""
    n, e, d = s.wind_ned_mps
    return M.MAVLink_wind_cov_message(int(s.t_s * 1e6), n, e, d, 0.0, 0.0, s.alt_amsl_m, 0.0, 0.0)


def system_time(s: Snapshot) -> MAVLinkMessage:
    """SYSTEM_TIME: UTC from GPS time (0 until known) and the boot time."""
    utc_us = int(s.utc_s * 1e6) if math.isfinite(s.utc_s) else 0
    return M.MAVLink_system_time_message(utc_us, _time_boot_ms(s.t_s))


def vfr_hud(s: Snapshot) -> MAVLinkMessage:
    return M.MAVLink_vfr_hud_message(s.airspeed_mps, s.groundspeed_mps,
                                     int(round(math.degrees(s.heading_rad))) % 360,
                                     s.throttle_pct, s.alt_amsl_m, -s.vel_ned_mps[2])


def sys_status(s: Snapshot, crashed: bool) -> MAVLinkMessage:
    health = SENSORS
    if not s.gps_ok:
        health &= ~M.MAV_SYS_STATUS_SENSOR_GPS
    if s.battery_remaining_frac <= 0.0:
        health &= ~M.MAV_SYS_STATUS_SENSOR_BATTERY
    if crashed:
        health &= ~(M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_PREARM_CHECK)
    return M.MAVLink_sys_status_message(
        SENSORS, SENSORS, health, 100, int(round(s.battery_voltage_v * 1000)),
        int(round(s.battery_current_a * 100)), int(round(s.battery_remaining_frac * 100)),
        0, 0, 0, 0, 0, 0, 0, 0, 0)


def battery_status(s: Snapshot) -> MAVLinkMessage:
    cells = [int(round(s.battery_cell_voltage_v * 1000))] * min(s.battery_cells, 10)
    cells += [UINT16_MAX] * (10 - len(cells))
    frac = s.battery_remaining_frac
    charge = (M.MAV_BATTERY_CHARGE_STATE_OK if frac > 0.2 else
              M.MAV_BATTERY_CHARGE_STATE_LOW if frac > 0.1 else
              M.MAV_BATTERY_CHARGE_STATE_CRITICAL if frac > 0.05 else
              M.MAV_BATTERY_CHARGE_STATE_EMERGENCY if frac > 0.0 else
              M.MAV_BATTERY_CHARGE_STATE_FAILED)
    t_rem = s.battery_time_remaining_s
    t_rem_i = int(min(t_rem, 2**31 - 1)) if math.isfinite(t_rem) else 0
    return M.MAVLink_battery_status_message(
        0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LION, INT16_MAX, cells,
        int(round(s.battery_current_a * 100)), int(round(s.battery_consumed_mah)),
        int(round(s.battery_consumed_wh * 36.0)), int(round(frac * 100)), t_rem_i, charge,
        [0, 0, 0, 0], 0, 0)


def extended_sys_state(s: Snapshot) -> MAVLinkMessage:
    return M.MAVLink_extended_sys_state_message(
        M.MAV_VTOL_STATE_UNDEFINED,
        M.MAV_LANDED_STATE_IN_AIR if s.in_air else M.MAV_LANDED_STATE_ON_GROUND)


def home_position(lat_deg: float, lon_deg: float, alt_amsl_m: float,
                  home_map_m: tuple[float, float, float], t_s: float) -> MAVLinkMessage:
    """HOME_POSITION; x/y/z = home in local NED of the map origin (N, E, -(alt - alt0))."""
    x_e, y_n, z_d = home_map_m
    return M.MAVLink_home_position_message(
        _e7(lat_deg), _e7(lon_deg), int(round(alt_amsl_m * 1000)), y_n, x_e, z_d,
        [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(t_s * 1e6))


def gps_raw_int(s: Snapshot) -> MAVLinkMessage:
    vn, ve, _ = s.vel_ned_mps
    fix = M.GPS_FIX_TYPE_3D_FIX if s.gps_ok else M.GPS_FIX_TYPE_NO_FIX
    return M.MAVLink_gps_raw_int_message(
        int(s.t_s * 1e6), fix, _e7(s.lat_deg) if s.gps_ok else 0,
        _e7(s.lon_deg) if s.gps_ok else 0, int(round(s.alt_amsl_m * 1000)) if s.gps_ok else 0,
        80 if s.gps_ok else UINT16_MAX, 120 if s.gps_ok else UINT16_MAX,
        int(round(math.hypot(vn, ve) * 100)) if s.gps_ok else UINT16_MAX,
        _cdeg(s.course_rad) if s.gps_ok else UINT16_MAX, 14 if s.gps_ok else 0,
        int(round(s.alt_amsl_m * 1000)) if s.gps_ok else 0, 1500 if s.gps_ok else 0,
        2500 if s.gps_ok else 0, 30 if s.gps_ok else 0, 0, 0)


#: Stream name -> MAVLink message id (for SET_MESSAGE_INTERVAL / REQUEST_MESSAGE).
STREAM_IDS = {
    "GLOBAL_POSITION_INT": M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "ATTITUDE": M.MAVLINK_MSG_ID_ATTITUDE,
    "VFR_HUD": M.MAVLINK_MSG_ID_VFR_HUD,
    "SYS_STATUS": M.MAVLINK_MSG_ID_SYS_STATUS,
    "BATTERY_STATUS": M.MAVLINK_MSG_ID_BATTERY_STATUS,
    "EXTENDED_SYS_STATE": M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    "HOME_POSITION": M.MAVLINK_MSG_ID_HOME_POSITION,
    "GPS_RAW_INT": M.MAVLINK_MSG_ID_GPS_RAW_INT,
    "MISSION_CURRENT": M.MAVLINK_MSG_ID_MISSION_CURRENT,
    "ATTITUDE_QUATERNION": M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    "LOCAL_POSITION_NED": M.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    "ALTITUDE": M.MAVLINK_MSG_ID_ALTITUDE,
    "WIND_COV": M.MAVLINK_MSG_ID_WIND_COV,
    "SYSTEM_TIME": M.MAVLINK_MSG_ID_SYSTEM_TIME,
}
STREAM_NAMES = {v: k for k, v in STREAM_IDS.items()}


def default_rates_hz(fast_hz: float = 10.0) -> dict[str, float]:
    """Default stream rates (simulation time), after PX4's MAVLINK_MODE_NORMAL set
    (Mavlink::configure_streams_to_default, src/modules/mavlink/mavlink_main.cpp) with the fast
    streams (position, attitude) at `fast_hz`: VFR_HUD 4, GPS_RAW_INT 5, LOCAL_POSITION_NED 5,
    SYS_STATUS / BATTERY_STATUS / EXTENDED_SYS_STATE / ALTITUDE / SYSTEM_TIME 1, WIND_COV and
    HOME_POSITION 0.5; MISSION_CURRENT 1 (the mission manager's 1 Hz slow rate)."""
    return {"GLOBAL_POSITION_INT": fast_hz, "ATTITUDE": fast_hz, "ATTITUDE_QUATERNION": fast_hz,
            "VFR_HUD": min(fast_hz, 4.0), "GPS_RAW_INT": min(fast_hz, 5.0),
            "LOCAL_POSITION_NED": min(fast_hz, 5.0), "SYS_STATUS": 1.0, "BATTERY_STATUS": 1.0,
            "EXTENDED_SYS_STATE": 1.0, "ALTITUDE": 1.0, "SYSTEM_TIME": 1.0, "WIND_COV": 0.5,
            "MISSION_CURRENT": 1.0, "HOME_POSITION": 0.5}


class TelemetryScheduler:
    """Which streams are due (see the module docstring for the time bases)."""

    def __init__(self, rates_hz: dict[str, float], max_wall_rate_hz: float = 50.0) -> None:
        if not (math.isfinite(max_wall_rate_hz) and max_wall_rate_hz >= 0.0):
            raise SilError(f"max_wall_rate_hz must be >= 0, got {max_wall_rate_hz!r}")
        self._defaults = dict(rates_hz)
        self._interval_s: dict[str, float] = {}
        for name, hz in rates_hz.items():
            self.set_rate(name, hz)
        self._min_wall_s = 1.0 / max_wall_rate_hz if max_wall_rate_hz > 0.0 else 0.0
        self._next_sim: dict[str, float] = {}
        self._last_wall: dict[str, float] = {}

    def set_rate(self, name: str, rate_hz: float) -> None:
        """`rate_hz` <= 0 disables the stream."""
        if name not in STREAM_IDS:
            raise SilError(f"unknown telemetry stream {name!r} (known: {sorted(STREAM_IDS)})")
        if not math.isfinite(rate_hz):
            raise SilError(f"telemetry rate of {name} must be finite, got {rate_hz!r}")
        self._interval_s[name] = 1.0 / rate_hz if rate_hz > 0.0 else math.inf

    def set_interval_us(self, msg_id: int, interval_us: float) -> bool:
        """SET_MESSAGE_INTERVAL semantics: -1 disable, 0 default, else the interval (us)."""
        name = STREAM_NAMES.get(int(msg_id))
        if name is None:
            return False
        if interval_us == 0:
            self.set_rate(name, self._defaults.get(name, 1.0))
        elif interval_us < 0:
            self._interval_s[name] = math.inf
        else:
            self._interval_s[name] = interval_us * 1e-6
            self._next_sim.pop(name, None)
        return True

    def interval_us(self, msg_id: int) -> int:
        name = STREAM_NAMES.get(int(msg_id))
        if name is None:
            return 0
        iv = self._interval_s[name]
        return -1 if math.isinf(iv) else int(iv * 1e6)

    def due(self, t_sim_s: float, t_wall_s: float) -> list[str]:
        """Streams to send now; marks them sent."""
        out = []
        for name, iv in self._interval_s.items():
            if math.isinf(iv):
                continue
            nxt = self._next_sim.get(name)
            if nxt is not None and t_sim_s < nxt:
                continue
            last = self._last_wall.get(name)
            if last is not None and t_wall_s - last < self._min_wall_s:
                continue
            self._last_wall[name] = t_wall_s
            # next due one interval later; do not burst to catch up after a wall-rate cap
            self._next_sim[name] = (t_sim_s if nxt is None or t_sim_s - nxt > iv else nxt) + iv
            out.append(name)
        return out

    def next_due_sim_s(self) -> float:
        vals = [v for k, v in self._next_sim.items() if not math.isinf(self._interval_s[k])]
        return min(vals) if vals else 0.0
