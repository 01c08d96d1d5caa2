"""PX4 flight modes as MAVLink HEARTBEAT `custom_mode` and `base_mode` values.

PX4 packs the mode as ``custom_mode = (main << 16) | (sub << 24)`` (px4_custom_mode.h). The SIL
flies the AUTO modes Takeoff, Hold (LOITER), Mission, RTL and Land, and the failsafe mode
Descend (NAVIGATION_STATE_DESCEND), which PX4 reports as AUTO.LAND
(src/modules/commander/px4_custom_mode.h `get_px4_custom_mode`); a client cannot ask for it. `base_mode` follows
`get_mavlink_navigation_mode` (src/modules/mavlink/mavlink_messages.cpp): CUSTOM_MODE_ENABLED,
SAFETY_ARMED when armed, and AUTO_ENABLED | STABILIZE_ENABLED | GUIDED_ENABLED in the AUTO
modes. Flight termination reports MANUAL with MANUAL_INPUT_ENABLED, as PX4 does.
"""

from __future__ import annotations

from enum import Enum

from shared.sil.mavlink import mavlink2 as M

PX4_MAIN_MANUAL = 1
PX4_MAIN_ALTCTL = 2
PX4_MAIN_POSCTL = 3
PX4_MAIN_AUTO = 4
PX4_MAIN_ACRO = 5
PX4_MAIN_OFFBOARD = 6
PX4_MAIN_STABILIZED = 7
PX4_AUTO_TAKEOFF = 2
PX4_AUTO_LOITER = 3
PX4_AUTO_MISSION = 4
PX4_AUTO_RTL = 5
PX4_AUTO_LAND = 6
PX4_AUTO_FOLLOW_TARGET = 8
PX4_AUTO_PRECLAND = 9
PX4_AUTO_VTOL_TAKEOFF = 10

#: PX4 modes this fixed wing cannot enter in flight without an RC link or an offboard stream
#: (commander's mode requirements reject them: TEMPORARILY_REJECTED).
UNAVAILABLE_MAIN_MODES = frozenset({PX4_MAIN_MANUAL, PX4_MAIN_ALTCTL, PX4_MAIN_POSCTL,
                                    PX4_MAIN_ACRO, PX4_MAIN_OFFBOARD, PX4_MAIN_STABILIZED})
#: AUTO sub-modes that exist in PX4 but not for a plain fixed wing (multicopter / VTOL only).
UNAVAILABLE_AUTO_MODES = frozenset({PX4_AUTO_FOLLOW_TARGET, PX4_AUTO_PRECLAND,
                                    PX4_AUTO_VTOL_TAKEOFF})

AUTO_BASE_FLAGS = (M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
                   | M.MAV_MODE_FLAG_GUIDED_ENABLED)


class FlightMode(Enum):
    """The flight modes of the SIL (PX4 names)."""

    TAKEOFF = "AUTO.TAKEOFF"
    LOITER = "AUTO.LOITER"
    MISSION = "AUTO.MISSION"
    RTL = "AUTO.RTL"
    LAND = "AUTO.LAND"
    DESCEND = "DESCEND"           # failsafe only; on the wire AUTO.LAND

    @property
    def px4_main_sub(self) -> tuple[int, int]:
        return (PX4_MAIN_AUTO, _SUB[self])

    @property
    def custom_mode(self) -> int:
        main, sub = self.px4_main_sub
        return (main << 16) | (sub << 24)

    @classmethod
    def from_px4(cls, main: int, sub: int) -> FlightMode | None:
        """The mode for PX4 (main, sub), or None if the SIL does not fly it. AUTO with sub-mode
        0 means Mission, as in Commander::handle_command."""
        if main != PX4_MAIN_AUTO:
            return None
        if sub == 0:
            return cls.MISSION
        for mode, s in _SUB.items():
            if s == sub:
                return mode
        return None

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> FlightMode | None:
        return cls.from_px4((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


_SUB = {FlightMode.TAKEOFF: PX4_AUTO_TAKEOFF, FlightMode.LOITER: PX4_AUTO_LOITER,
        FlightMode.MISSION: PX4_AUTO_MISSION, FlightMode.RTL: PX4_AUTO_RTL,
        FlightMode.LAND: PX4_AUTO_LAND, FlightMode.DESCEND: PX4_AUTO_LAND}
