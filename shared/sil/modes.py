"""PX4 flight modes as MAVLink HEARTBEAT `custom_mode` values.

PX4 packs the mode as ``custom_mode = (main << 16) | (sub << 24)`` (px4_custom_mode.h).
Only the AUTO modes this SIL flies are representable; anything else is rejected by DO_SET_MODE.
"""

from __future__ import annotations

from enum import Enum

PX4_MAIN_AUTO = 4
PX4_AUTO_LOITER = 3
PX4_AUTO_MISSION = 4
PX4_AUTO_RTL = 5


class FlightMode(Enum):
    """The flight modes of the SIL (PX4 names)."""

    LOITER = "AUTO.LOITER"
    MISSION = "AUTO.MISSION"
    RTL = "AUTO.RTL"

    @property
    def px4_main_sub(self) -> tuple[int, int]:
        return (PX4_MAIN_AUTO, _SUB[self])

    @property
    def custom_mode(self) -> int:
        main, sub = self.px4_main_sub
        return (main << 16) | (sub << 24)

    @classmethod
    def from_px4(cls, main: int, sub: int) -> FlightMode | None:
        """The mode for PX4 (main, sub), or None if the SIL does not fly it."""
        if main != PX4_MAIN_AUTO:
            return None
        for mode, s in _SUB.items():
            if s == sub:
                return mode
        return None

    @classmethod
    def from_custom_mode(cls, custom_mode: int) -> FlightMode | None:
        return cls.from_px4((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)


_SUB = {FlightMode.LOITER: PX4_AUTO_LOITER, FlightMode.MISSION: PX4_AUTO_MISSION,
        FlightMode.RTL: PX4_AUTO_RTL}
