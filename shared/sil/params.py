"""PX4's parameter protocol and the fixed-wing parameter subset the SIL's navigator and plant use.

`PARAMETERS` lists each parameter with its PX4 type, PX4 default and the PX4 file that defines
it. `airframe_defaults(aircraft)` is the SIL's airframe file (as PX4's
ROMFS/px4fmu_common/init.d/airframes/* override the module defaults): the values a Twin Stratos
configuration would set, derived from `shared.flight.params.AircraftParams` so the plant limits
live in one profile. `ParamStore` holds the values; a start-up override (`--param NAME=VALUE`)
goes through `ParamStore.set` like a PARAM_SET does.

The protocol (`ParamProtocol`) follows `MavlinkParametersManager`
(src/modules/mavlink/mavlink_parameters.cpp) and https://mavlink.io/en/services/parameter.html:

- PARAM_REQUEST_LIST (target our system and our component or 0): the hash `_HASH_CHECK`
  (param_index -1 i.e. 65535, MAV_PARAM_TYPE_UINT32) first, then every parameter in index
  order (parameters are indexed alphabetically, as PX4 orders them), each PARAM_VALUE carrying
  param_count and param_index.
- PARAM_REQUEST_READ by name (param_index -1) or by index; unknown: PARAM_ERROR
  MAV_PARAM_ERROR_DOES_NOT_EXIST.
- PARAM_SET: `_HASH_CHECK` (a GCS that has the hash cached) is not answered; an unknown name
  -> PARAM_ERROR MAV_PARAM_ERROR_DOES_NOT_EXIST; a param_type other
  than the parameter's (MAV_PARAM_TYPE_INT32 for int32, MAV_PARAM_TYPE_REAL32 for float) is
  ignored without an answer, as PX4 does; otherwise the value is set (PX4 does not enforce the
  metadata's min / max) and echoed in a PARAM_VALUE.
- Encoding: int32 values travel bytewise in the float field (PX4 reports
  MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), floats as floats.

Threading: not thread safe; one owner.
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from shared.flight.params import AircraftParams
from shared.sil.errors import SilError
from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M

INT32 = M.MAV_PARAM_TYPE_INT32
REAL32 = M.MAV_PARAM_TYPE_REAL32


@dataclass(frozen=True)
class ParamDef:
    """One parameter: PX4 name, MAVLink type, PX4 default, defining file, what the SIL does."""

    name: str
    param_type: int
    px4_default: float
    source: str
    use: str


_PERF = "src/modules/fw_pos_control/performance_model/performance_model_params.c"

PARAMETERS: tuple[ParamDef, ...] = (
    ParamDef("COM_DLL_EXCEPT", INT32, 0, "src/modules/commander/commander_params.yaml",
             "modes exempt from the datalink-loss failsafe (bit 0 Mission, bit 1 Hold/RTL/Land)"),
    ParamDef("COM_DL_LOSS_T", INT32, 10, "src/modules/commander/commander_params.yaml",
             "GCS heartbeat silence (s) that counts as datalink loss"),
    ParamDef("COM_POS_FS_DELAY", INT32, 1, "src/modules/commander/commander_params.yaml",
             "GPS silence (s) after which the global position counts as invalid"),
    ParamDef("COM_FAIL_ACT_T", REAL32, 5.0, "src/modules/commander/commander_params.yaml",
             "hold this long (s) before a failsafe action starts"),
    ParamDef("FW_AIRSPD_MAX", REAL32, 20.0, _PERF,
             "upper bound of DO_CHANGE_SPEED (m/s)"),
    ParamDef("FW_AIRSPD_MIN", REAL32, 10.0, _PERF,
             "lower bound of DO_CHANGE_SPEED (m/s)"),
    ParamDef("FW_AIRSPD_TRIM", REAL32, 15.0, _PERF,
             "cruise airspeed the plant flies (m/s)"),
    ParamDef("GF_ACTION", INT32, 2, "src/modules/navigator/geofence_params.yaml",
             "geofence breach action: 0 none, 1 warning, 2 Hold, 3 RTL, 4 terminate, 5 Land"),
    ParamDef("FW_LND_ANG", REAL32, 5.0, "src/modules/fw_pos_control/fw_path_navigation_params.c",
             "landing glide slope (deg): a NAV_LAND item is flown at the leg's altitude until "
             "this slope from the land point is met, then down it"),
    ParamDef("GF_MAX_HOR_DIST", REAL32, 0.0, "src/modules/navigator/geofence_params.yaml",
             "horizontal distance from home that breaches the fence (m, 0 off)"),
    ParamDef("GF_MAX_VER_DIST", REAL32, 0.0, "src/modules/navigator/geofence_params.yaml",
             "height above home that breaches the fence (m, 0 off)"),
    ParamDef("MAV_HB_FORW_EN", INT32, 1, "src/modules/mavlink/mavlink_params.c",
             "forward HEARTBEATs between the MAVLink links (other messages are forwarded anyway)"),
    ParamDef("MIS_TAKEOFF_ALT", REAL32, 2.5, "src/modules/navigator/mission_params.yaml",
             "NAV_TAKEOFF climb without an altitude (m above the current altitude)"),
    ParamDef("NAV_ACC_RAD", REAL32, 10.0, "src/modules/navigator/navigator_params.yaml",
             "waypoint acceptance radius (m; the L1 distance when that is larger, as PX4's "
             "fixed-wing controller reports its own)"),
    ParamDef("NAV_DLL_ACT", INT32, 0, "src/modules/commander/commander_params.yaml",
             "datalink-loss action: 0 off, 1 Hold, 2 RTL, 3 Land, 5 terminate, 6 disarm"),
    ParamDef("NAV_FW_ALT_RAD", REAL32, 10.0, "src/modules/navigator/navigator_params.yaml",
             "altitude acceptance of takeoff and loiter-to-altitude (m)"),
    ParamDef("NAV_LOITER_RAD", REAL32, 80.0, "src/modules/navigator/navigator_params.yaml",
             "default loiter radius (m; sign: direction, + clockwise; at least the plant's "
             "minimum turn radius)"),
    ParamDef("RTL_DESCEND_ALT", REAL32, 30.0, "src/modules/navigator/rtl_params.yaml",
             "loiter height above home at the end of RTL (m)"),
    ParamDef("RTL_RETURN_ALT", REAL32, 60.0, "src/modules/navigator/rtl_params.yaml",
             "RTL cruise height above home (m; RTL flies at max(current, home + this))"),
)
_BY_NAME = {p.name: p for p in PARAMETERS}
NAMES: tuple[str, ...] = tuple(sorted(_BY_NAME))
HASH_PARAM = "_HASH_CHECK"


def airframe_defaults(aircraft: AircraftParams) -> dict[str, float]:
    """The Twin Stratos airframe file: PX4 defaults a configuration for this aircraft changes.

    Airspeeds from the aircraft profile (trim = va_cmd, min = v_min, max = 1.25 x trim: Tab. 5.1
    gives no maximum); loiter radius 500 m (the plant's minimum turn radius is ~469 m, PX4's
    80 m default cannot be flown); RTL at 150 m above home and no descent at home (a HALE
    aircraft loiters over home at its return height)."""
    return {"FW_AIRSPD_TRIM": aircraft.va_cmd_mps, "FW_AIRSPD_MIN": aircraft.v_min_mps,
            "FW_AIRSPD_MAX": round(1.25 * aircraft.va_cmd_mps, 1), "NAV_LOITER_RAD": 500.0,
            "NAV_ACC_RAD": 50.0, "RTL_RETURN_ALT": 150.0, "RTL_DESCEND_ALT": 150.0}


def param_def(name: str) -> ParamDef:
    d = _BY_NAME.get(name)
    if d is None:
        raise SilError(f"unknown parameter {name!r} (known: {', '.join(NAMES)})")
    return d


def parse_assignment(text: str) -> tuple[str, float]:
    """'NAME=VALUE' (the CLI's --param) -> (name, value) checked against the parameter's type."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep:
        raise SilError(f"--param must be NAME=VALUE, got {text!r}")
    d = param_def(name)
    try:
        v = float(value)
    except ValueError:
        raise SilError(f"--param {name} must be a number, got {value.strip()!r}") from None
    return name, _checked(d, v)


def _checked(d: ParamDef, value: float) -> float:
    if not math.isfinite(value):
        raise SilError(f"parameter {d.name} must be finite, got {value!r}")
    if d.param_type == INT32:
        if not float(value).is_integer() or not -2**31 <= value < 2**31:
            raise SilError(f"parameter {d.name} is an int32, got {value!r}")
        return float(int(value))
    return float(struct.unpack("<f", struct.pack("<f", value))[0])   # float32 as PX4 stores it


class ParamStore:
    """Current values (defaults <- airframe <- overrides). `on_change(name, value)` is called
    after every change."""

    def __init__(self, airframe: Mapping[str, float] | None = None,
                 overrides: Mapping[str, float] | None = None) -> None:
        self._values = {p.name: float(p.px4_default) for p in PARAMETERS}
        self.on_change: Callable[[str, float], None] = lambda name, value: None
        for src in (airframe or {}, overrides or {}):
            for name, value in src.items():
                self._values[name] = _checked(param_def(name), float(value))

    def __getitem__(self, name: str) -> float:
        return self._values[param_def(name).name]

    def int(self, name: str) -> int:
        return int(self[name])

    def set(self, name: str, value: float) -> float:
        """Set one parameter (SilError for an unknown name or a non-int for an int32)."""
        v = _checked(param_def(name), float(value))
        self._values[name] = v
        self.on_change(name, v)
        return v

    def values(self) -> dict[str, float]:
        return dict(self._values)


def _wire_value(d: ParamDef, value: float) -> float:
    if d.param_type == INT32:
        return float(struct.unpack("<f", struct.pack("<i", int(value)))[0])
    return value


def _decode(param_type: int, wire: float) -> float:
    if param_type == INT32:
        return float(struct.unpack("<i", struct.pack("<f", wire))[0])
    return float(wire)


def _name(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0][:16]


class ParamProtocol:
    """The parameter micro-service of one vehicle (sans-I/O, see the module docstring)."""

    def __init__(self, store: ParamStore, *, sysid: int = 1, compid: int = 1) -> None:
        self.store = store
        self.sysid, self.compid = int(sysid), int(compid)

    def handle(self, msg: Any) -> list[MAVLinkMessage]:
        kind = msg.get_type()
        if kind not in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            return []
        if msg.target_system != self.sysid or msg.target_component not in (self.compid, 0):
            return []
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind == "PARAM_REQUEST_LIST":
            return [self._hash()] + [self.value_message(n) for n in NAMES]
        name = _name(msg.param_id)
        if kind == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                if msg.param_index >= len(NAMES):
                    return [self._error(sender, "", msg.param_index)]
                return [self.value_message(NAMES[msg.param_index])]
            if name == HASH_PARAM:
                return [self._hash()]
            if name not in _BY_NAME:
                return [self._error(sender, name, -1)]
            return [self.value_message(name)]
        if name == HASH_PARAM:
            return []                                   # "we're being told to stop sending"
        if name not in _BY_NAME:
            return [self._error(sender, name, -1)]
        d = _BY_NAME[name]
        if msg.param_type != d.param_type:
            return []                                   # PX4: "param types mismatch", no answer
        try:
            self.store.set(name, _decode(d.param_type, msg.param_value))
        except SilError:
            return [self._error(sender, name, -1, M.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE)]
        return [self.value_message(name)]

    def value_message(self, name: str) -> MAVLinkMessage:
        d = _BY_NAME[name]
        return M.MAVLink_param_value_message(name.encode(), _wire_value(d, self.store[name]),
                                             d.param_type, len(NAMES), NAMES.index(name))

    def _hash(self) -> MAVLinkMessage:
        h = zlib.crc32(repr(sorted(self.store.values().items())).encode())
        wire = struct.unpack("<f", struct.pack("<I", h))[0]
        return M.MAVLink_param_value_message(HASH_PARAM.encode(), wire, M.MAV_PARAM_TYPE_UINT32,
                                             len(NAMES), 65535)

    def _error(self, to: tuple[int, int], name: str, index: int,
               error: int = M.MAV_PARAM_ERROR_DOES_NOT_EXIST) -> MAVLinkMessage:
        return M.MAVLink_param_error_message(to[0], to[1], name.encode(), index, error)
