"""Mission items as PX4 stores them: the three lists, the item record, PX4's acceptance rules.

`MissionItem` is one stored item in MISSION_ITEM_INT form. `item_result(item, int_mode)` is the
MAV_MISSION_RESULT PX4 answers for it on upload, following
`MavlinkMissionManager::parse_mavlink_mission_item` (src/modules/mavlink/mavlink_mission.cpp):

- Global frames (GLOBAL, GLOBAL_RELATIVE_ALT; their INT twins only when the item came as
  MISSION_ITEM_INT) carry the positional commands PX4 parses: NAV_WAYPOINT, NAV_LOITER_UNLIM,
  NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF, NAV_LOITER_TO_ALT, NAV_ROI / DO_SET_ROI (param1
  MAV_ROI_LOCATION or MAV_ROI_NONE, else MAV_MISSION_INVALID_PARAM1), DO_SET_ROI_LOCATION,
  NAV_VTOL_TAKEOFF / NAV_VTOL_LAND, CONDITION_GATE and the fence and rally commands; anything
  else MAV_MISSION_UNSUPPORTED. NAV_LOITER_TURNS is not among them: PX4 rejects it.
- MAV_FRAME_MISSION carries the commands without a position: DO_JUMP, NAV_ROI / DO_SET_ROI
  (modes NONE, WPNEXT, WPINDEX), DO_WINCH, DO_GRIPPER, DO_CHANGE_SPEED, DO_SET_HOME,
  DO_LAND_START, the camera, video, gimbal and mount commands, DO_VTOL_TRANSITION, NAV_DELAY,
  NAV_RETURN_TO_LAUNCH, CONDITION_DELAY, CONDITION_DISTANCE, DO_SET_ACTUATOR.
- Any other frame: MAV_MISSION_UNSUPPORTED_FRAME.

PX4 checks no coordinate ranges on upload (its navigator's feasibility check does, later:
`shared.sil.mission.feasibility`). The extra upload check PX4 makes on fence lists (a polygon
vertex with fewer than 3 vertices fails the transfer with MAV_MISSION_ERROR) is `fence_ok`.
`mission_crc32` is the checksum PX4 compares to tell an identical re-upload
(`crc32_for_mission_item`: frame, command, autocontinue and the seven parameters, not `current`).
"""

from __future__ import annotations

import math
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: the three separately stored lists."""

    MISSION = M.MAV_MISSION_TYPE_MISSION
    FENCE = M.MAV_MISSION_TYPE_FENCE
    RALLY = M.MAV_MISSION_TYPE_RALLY


MISSION_TYPE_ALL = M.MAV_MISSION_TYPE_ALL

_FLOAT_GLOBAL = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT})
_INT_GLOBAL = frozenset({M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
#: Frames with latitude/longitude in x/y (float degrees in MISSION_ITEM, degE7 in MISSION_ITEM_INT).
GLOBAL_FRAMES = _FLOAT_GLOBAL | _INT_GLOBAL
#: Frames whose z is relative to the home altitude.
RELATIVE_ALT_FRAMES = frozenset({M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})

FENCE_POLYGON_COMMANDS = frozenset({M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                    M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION})
FENCE_CIRCLE_COMMANDS = frozenset({M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                   M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION})
FENCE_COMMANDS = FENCE_POLYGON_COMMANDS | FENCE_CIRCLE_COMMANDS | {
    M.MAV_CMD_NAV_FENCE_RETURN_POINT}
RALLY_COMMANDS = frozenset({M.MAV_CMD_NAV_RALLY_POINT})

#: Positional commands PX4 parses in a global frame (besides ROI, fence and rally commands).
NAV_POSITION_COMMANDS = frozenset({
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
    M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LOITER_TO_ALT,
    M.MAV_CMD_DO_SET_ROI_LOCATION, M.MAV_CMD_NAV_VTOL_TAKEOFF, M.MAV_CMD_NAV_VTOL_LAND,
    4501})                                                    # MAV_CMD_CONDITION_GATE
_ROI_COMMANDS = frozenset({M.MAV_CMD_NAV_ROI, M.MAV_CMD_DO_SET_ROI})
#: Commands PX4 parses in MAV_FRAME_MISSION (no position).
MISSION_FRAME_COMMANDS = frozenset({
    M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_WINCH, M.MAV_CMD_DO_GRIPPER, M.MAV_CMD_DO_CHANGE_SPEED,
    M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_DO_LAND_START, M.MAV_CMD_DO_TRIGGER_CONTROL,
    M.MAV_CMD_DO_DIGICAM_CONTROL, M.MAV_CMD_DO_MOUNT_CONFIGURE, M.MAV_CMD_DO_MOUNT_CONTROL,
    1000, 532, 1001,                 # DO_GIMBAL_MANAGER_PITCHYAW, SET_CAMERA_FOCUS, ..._CONFIGURE
    M.MAV_CMD_IMAGE_START_CAPTURE, M.MAV_CMD_IMAGE_STOP_CAPTURE,
    M.MAV_CMD_VIDEO_START_CAPTURE, M.MAV_CMD_VIDEO_STOP_CAPTURE, M.MAV_CMD_DO_CONTROL_VIDEO,
    M.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 260, M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,  # 260 OBLIQUE_SURVEY
    M.MAV_CMD_SET_CAMERA_MODE, 534,                                              # 534 SET_CAMERA_SOURCE
    M.MAV_CMD_DO_VTOL_TRANSITION, M.MAV_CMD_NAV_DELAY, M.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    M.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET, M.MAV_CMD_DO_SET_ROI_NONE, M.MAV_CMD_CONDITION_DELAY,
    M.MAV_CMD_CONDITION_DISTANCE, 187})                                          # DO_SET_ACTUATOR


@dataclass(frozen=True)
class MissionItem:
    """One stored mission item, in MISSION_ITEM_INT form (x/y degE7 in global frames)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MissionType.MISSION

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7

    @property
    def positional(self) -> bool:
        """True when x/y are a latitude / longitude (a global frame)."""
        return self.frame in GLOBAL_FRAMES

    @classmethod
    def from_msg(cls, msg: Any) -> MissionItem:
        """From a decoded MISSION_ITEM_INT or (legacy, float) MISSION_ITEM."""
        x, y = msg.x, msg.y
        frame = msg.frame
        if msg.get_type() == "MISSION_ITEM":
            if frame in GLOBAL_FRAMES:
                x, y = _deg_to_e7(msg.x), _deg_to_e7(msg.y)
            else:
                x, y = _float_to_int(msg.x), _float_to_int(msg.y)
        # Store float-frame global items in their INT twin, as PX4's downloads in int mode do
        # (format_mavlink_mission_item).
        if frame == M.MAV_FRAME_GLOBAL:
            frame = M.MAV_FRAME_GLOBAL_INT
        elif frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        return cls(seq=msg.seq, frame=frame, command=msg.command, current=msg.current,
                   autocontinue=msg.autocontinue, param1=msg.param1, param2=msg.param2,
                   param3=msg.param3, param4=msg.param4, x=int(x), y=int(y), z=msg.z,
                   mission_type=getattr(msg, "mission_type", 0))

    def to_item_int(self, target: tuple[int, int], current: int) -> MAVLinkMessage:
        return M.MAVLink_mission_item_int_message(
            target[0], target[1], self.seq, self.frame, self.command, current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x,
            self.y, self.z, self.mission_type)

    def to_item(self, target: tuple[int, int], current: int) -> MAVLinkMessage:
        """Legacy float MISSION_ITEM (lat/lon in degrees, INT frames mapped to float frames)."""
        frame = self.frame
        if frame == M.MAV_FRAME_GLOBAL_INT:
            frame = M.MAV_FRAME_GLOBAL
        elif frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
            frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT
        scale = 1e-7 if self.positional else 1.0
        return M.MAVLink_mission_item_message(
            target[0], target[1], self.seq, frame, self.command, current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x * scale, self.y * scale,
            self.z, self.mission_type)


def _deg_to_e7(v: float) -> int:
    if not math.isfinite(v):
        return 2**31 - 1  # INT32_MAX: out of range, caught by the feasibility check
    return int(round(v * 1e7))


def _float_to_int(v: float) -> int:
    return int(round(v)) if math.isfinite(v) else 0


def item_result(msg: Any, item: MissionItem) -> int:
    """MAV_MISSION_RESULT of PX4's parse_mavlink_mission_item for `item` (decoded from `msg`)."""
    int_mode = msg.get_type() == "MISSION_ITEM_INT"
    frame = msg.frame
    cmd = item.command
    if frame in _FLOAT_GLOBAL or (int_mode and frame in _INT_GLOBAL):
        if cmd in _ROI_COMMANDS:
            ok = int(item.param1) in (M.MAV_ROI_LOCATION, M.MAV_ROI_NONE)
            return int(M.MAV_MISSION_ACCEPTED if ok else M.MAV_MISSION_INVALID_PARAM1)
        if cmd in NAV_POSITION_COMMANDS or cmd in FENCE_COMMANDS or cmd in RALLY_COMMANDS:
            return int(M.MAV_MISSION_ACCEPTED)
        return int(M.MAV_MISSION_UNSUPPORTED)
    if frame == M.MAV_FRAME_MISSION:
        if cmd in _ROI_COMMANDS:
            ok = int(item.param1) in (M.MAV_ROI_NONE, M.MAV_ROI_WPNEXT, M.MAV_ROI_WPINDEX)
            return int(M.MAV_MISSION_ACCEPTED if ok else M.MAV_MISSION_INVALID_PARAM1)
        return int(M.MAV_MISSION_ACCEPTED if cmd in MISSION_FRAME_COMMANDS
                   else M.MAV_MISSION_UNSUPPORTED)
    return int(M.MAV_MISSION_UNSUPPORTED_FRAME)


def fits_list(item: MissionItem) -> bool:
    """PX4's per-list hardening (handle_mission_item_both): no fence or rally command in the
    mission list, and a fence polygon vertex needs a vertex count (param1) of at least 3."""
    if item.mission_type == MissionType.MISSION:
        return item.command not in FENCE_POLYGON_COMMANDS | FENCE_CIRCLE_COMMANDS | RALLY_COMMANDS
    if item.mission_type == MissionType.FENCE and item.command in FENCE_POLYGON_COMMANDS:
        return int(item.param1 + 0.5) >= 3
    return True


_CRC_ITEM = struct.Struct("<BHB4fiif")


def mission_crc32(items: Sequence[MissionItem]) -> int:
    """The checksum PX4 keeps per list (crc32_for_mission_item chained over the items)."""
    crc = 0
    for it in items:
        crc = zlib.crc32(_CRC_ITEM.pack(it.frame & 0xFF, it.command & 0xFFFF,
                                        it.autocontinue & 0xFF, it.param1, it.param2,
                                        it.param3, it.param4, it.x, it.y, it.z), crc)
    return crc
