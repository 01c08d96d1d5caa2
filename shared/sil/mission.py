"""Flight logic of the SIL autopilot: modes, mission progress and guidance (sans-I/O).

`Navigator` is a pure state machine: it is told the aircraft position (map frame, metres, z AMSL)
and the simulation time, and answers with the `Guidance` the plant should fly next plus
`NavEvent`s (item reached, current item changed, mode changed, landed). It never steps the plant.

Documented choices (simplifications of PX4's fixed-wing navigator):

- NAV_WAYPOINT / NAV_TAKEOFF: an L1 line from where the leg began (the previous waypoint, or the
  position when the item became current) to the waypoint; the altitude command is the waypoint's.
  Reached when the *horizontal* distance is within the acceptance radius (param2 if > 0, else
  `acceptance_m`) or the aircraft has passed the plane through the waypoint normal to the leg
  (so a waypoint inside the turn circle never causes endless orbiting). Altitude is not part of
  acceptance: with a 15 deg climb limit the aircraft may arrive below the waypoint.
- Loiters (LOITER_UNLIM 17, LOITER_TURNS 18, LOITER_TIME 19, DO_REPOSITION, hold, RTL at home):
  orbit of radius |param3| (clockwise if param3 >= 0), `loiter_radius_m` when 0, and never less
  than the plant's minimum turn radius `r_min_m`. The loiter counts as reached when the aircraft
  is within `acceptance_m` (or 10 % of R) of the circle; LOITER_TIME / LOITER_TURNS then wait
  param1 s / param1 turns (2 pi R / v_a each) before the item completes. LOITER_UNLIM never
  completes (it is reported reached on arrival, as PX4 does).
- NAV_LAND (21), simplified: a line to the land point at its altitude; on reaching it
  horizontally the aircraft is touched down there (event "landed") and the flight ends.
- NAV_RETURN_TO_LAUNCH (20) in a mission switches to AUTO.RTL; DO_LAND_START (189) is a marker.
- After the last item the aircraft orbits the last positional item (mission stays AUTO.MISSION,
  reported finished).
- AUTO.RTL: a straight line at a fixed altitude max(current, home + rtl_alt_m) to home, then an
  orbit at home, entered when the aircraft reaches the loiter circle. Like a real autopilot's naive RTL it ignores terrain and no-fly zones.
- AUTO.LOITER: orbit centred on the position where hold began (or the DO_REPOSITION point).

Threading: not thread safe; one owner. Units: metres, seconds, radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from shared.flight.guidance import leg_passed
from shared.sil.errors import SilError
from shared.sil.mavlink import mavlink2 as M
from shared.sil.modes import FlightMode
from shared.sil.protocol import MARKER_COMMANDS, RELATIVE_ALT_FRAMES, MissionItem


@dataclass(frozen=True)
class LineGuidance:
    """Follow the line p_from -> p_to (map frame, m), altitude command p_to[2]."""

    p_from_m: np.ndarray
    p_to_m: np.ndarray


@dataclass(frozen=True)
class OrbitGuidance:
    """Orbit `center_m` (map frame, z = altitude command) at `radius_m`."""

    center_m: np.ndarray
    radius_m: float
    clockwise: bool


Guidance = LineGuidance | OrbitGuidance


@dataclass(frozen=True)
class NavEvent:
    """kind: "item_reached" (seq), "current_changed" (seq), "mission_finished", "mode_changed"
    (mode), "rtl_home", "landed"."""

    kind: str
    seq: int = -1
    mode: FlightMode | None = None
    text: str = ""


@dataclass(frozen=True)
class NavItem:
    """A mission item resolved into the map frame (pos_m None for markers)."""

    seq: int
    command: int
    pos_m: np.ndarray | None
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0


def nav_items_from_mission(items: Sequence[MissionItem], home_alt_amsl_m: float,
                           map_from_lla: Callable[[float, float, float], np.ndarray]
                           ) -> list[NavItem]:
    """Resolve stored items to the map frame (relative-altitude frames add the home altitude)."""
    out = []
    for it in items:
        pos = None
        if it.command not in MARKER_COMMANDS:
            alt = it.z + (home_alt_amsl_m if it.frame in RELATIVE_ALT_FRAMES else 0.0)
            pos = np.asarray(map_from_lla(it.lat_deg, it.lon_deg, alt), dtype=float).reshape(3)
        out.append(NavItem(it.seq, it.command, pos, it.param1, it.param2, it.param3))
    return out


@dataclass
class _Leg:
    from_m: np.ndarray
    phase: str = "approach"     # approach | loiter
    loiter_start_s: float = 0.0


@dataclass
class Navigator:
    """Mode logic and mission progress of one aircraft (see the module docstring)."""

    home_m: np.ndarray
    r_min_m: float
    va_mps: float
    loiter_radius_m: float = 500.0
    acceptance_m: float = 50.0
    rtl_alt_m: float = 150.0
    mode: FlightMode = FlightMode.LOITER
    items: list[NavItem] = field(default_factory=list)
    current_seq: int = 0
    finished: bool = False
    landed: bool = False
    _leg: _Leg | None = None
    _hold: OrbitGuidance | None = None
    _rtl_target: np.ndarray | None = None
    _rtl_from: np.ndarray | None = None
    _rtl_home: bool = False

    def __post_init__(self) -> None:
        self.home_m = np.asarray(self.home_m, dtype=float).reshape(3)
        for name in ("r_min_m", "va_mps", "loiter_radius_m", "acceptance_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise SilError(f"Navigator.{name} must be a finite number > 0, got {v!r}")
        if not math.isfinite(self.rtl_alt_m):
            raise SilError(f"Navigator.rtl_alt_m must be finite, got {self.rtl_alt_m!r}")

    # -- commands ------------------------------------------------------------------------------
    def set_items(self, items: list[NavItem], pos_m: np.ndarray) -> list[NavEvent]:
        """A new mission replaced the old: progress restarts at item 0."""
        self.items = list(items)
        self.current_seq = 0
        self.finished = False
        self._leg = _Leg(np.array(pos_m, dtype=float))
        events = [NavEvent("current_changed", 0)]
        if self.mode is FlightMode.MISSION and not self.items:
            events += self.set_mode(FlightMode.LOITER, pos_m)
        return events

    def set_current(self, seq: int, pos_m: np.ndarray) -> bool:
        """Jump to item `seq` (False if out of range)."""
        if not 0 <= seq < len(self.items):
            return False
        self.current_seq = seq
        self.finished = False
        self._leg = _Leg(np.array(pos_m, dtype=float))
        return True

    def set_mode(self, mode: FlightMode, pos_m: np.ndarray,
                 hold_center_m: np.ndarray | None = None,
                 hold_radius_m: float = 0.0) -> list[NavEvent]:
        """Enter `mode` at position `pos_m`. Raises SilError for MISSION without items."""
        pos = np.array(pos_m, dtype=float).reshape(3)
        if mode is FlightMode.MISSION:
            if not self.items:
                raise SilError("mode AUTO.MISSION needs a mission, got 0 items")
            if self.finished:
                self.current_seq = 0
                self.finished = False
            self._leg = _Leg(pos)
        elif mode is FlightMode.LOITER:
            center = pos if hold_center_m is None else np.array(hold_center_m, dtype=float)
            self._hold = OrbitGuidance(center, self._radius(hold_radius_m), True)
        elif mode is FlightMode.RTL:
            alt = max(float(pos[2]), float(self.home_m[2]) + self.rtl_alt_m)
            self._rtl_target = np.array([self.home_m[0], self.home_m[1], alt])
            self._rtl_from = np.array([pos[0], pos[1], alt])
            self._rtl_home = False
        changed = mode is not self.mode
        self.mode = mode
        if not changed:
            return []
        return [NavEvent("mode_changed", mode=mode, text=f"mode {mode.value}")]

    # -- guidance ------------------------------------------------------------------------------
    def guidance(self, pos_m: np.ndarray) -> Guidance:
        """What the plant flies now (call `update` first to advance progress)."""
        if self.mode is FlightMode.LOITER:
            assert self._hold is not None
            return self._hold
        if self.mode is FlightMode.RTL:
            assert self._rtl_target is not None and self._rtl_from is not None
            if self._rtl_home:
                return OrbitGuidance(self._rtl_target, self._radius(0.0), True)
            return LineGuidance(self._rtl_from, self._rtl_target)
        if self.finished:
            return OrbitGuidance(self._last_position(pos_m), self._radius(0.0), True)
        item = self.items[self.current_seq]
        assert item.pos_m is not None and self._leg is not None
        if self._is_loiter(item):
            return OrbitGuidance(item.pos_m, self._radius(item.param3), item.param3 >= 0.0)
        return LineGuidance(self._leg.from_m, item.pos_m)

    def update(self, pos_m: np.ndarray, t_s: float) -> list[NavEvent]:
        """Advance progress for the aircraft at `pos_m` at simulation time `t_s`."""
        pos = np.asarray(pos_m, dtype=float).reshape(3)
        if self.landed:
            return []
        if self.mode is FlightMode.RTL:
            assert self._rtl_target is not None and self._rtl_from is not None
            # enter the home orbit on reaching its circle (not its centre: less overshoot)
            if not self._rtl_home and self._passed(pos, self._rtl_from, self._rtl_target,
                                                   max(self.acceptance_m, self._radius(0.0))):
                self._rtl_home = True
                return [NavEvent("rtl_home", text="RTL: home reached, loitering")]
            return []
        if self.mode is not FlightMode.MISSION or self.finished:
            return []
        events: list[NavEvent] = []
        for _ in range(len(self.items) + 1):    # markers may complete several items at once
            done = self._item_done(self.items[self.current_seq], pos, t_s)
            if done is None:
                break
            events += done
            if self.mode is not FlightMode.MISSION or self.finished or self.landed:
                break
        return events

    # -- internals -----------------------------------------------------------------------------
    def _item_done(self, item: NavItem, pos: np.ndarray, t_s: float) -> list[NavEvent] | None:
        assert self._leg is not None
        leg = self._leg
        if item.command in MARKER_COMMANDS:
            events = [NavEvent("item_reached", item.seq)]
            if item.command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                return events + self._advance(pos, keep_leg=True) + self.set_mode(
                    FlightMode.RTL, pos)
            return events + self._advance(pos, keep_leg=True)
        assert item.pos_m is not None
        if self._is_loiter(item):
            radius = self._radius(item.param3)
            if leg.phase == "approach":
                dist = float(np.hypot(*(pos[:2] - item.pos_m[:2])))
                if abs(dist - radius) > max(self.acceptance_m, 0.1 * radius):
                    return None
                leg.phase = "loiter"
                leg.loiter_start_s = t_s
                if item.command == M.MAV_CMD_NAV_LOITER_UNLIM:
                    return [NavEvent("item_reached", item.seq)]
            if item.command == M.MAV_CMD_NAV_LOITER_UNLIM:
                return None
            wait_s = (item.param1 if item.command == M.MAV_CMD_NAV_LOITER_TIME
                      else item.param1 * 2.0 * math.pi * radius / self.va_mps)
            if t_s - leg.loiter_start_s < wait_s:
                return None
            return [NavEvent("item_reached", item.seq)] + self._advance(item.pos_m)
        accept = item.param2 if item.param2 > 0.0 else self.acceptance_m
        if not self._passed(pos, leg.from_m, item.pos_m, accept):
            return None
        events = [NavEvent("item_reached", item.seq)]
        if item.command == M.MAV_CMD_NAV_LAND:
            self.landed = True
            return events + [NavEvent("landed", item.seq, text="landed")]
        return events + self._advance(item.pos_m)

    def _advance(self, from_m: np.ndarray, keep_leg: bool = False) -> list[NavEvent]:
        if self.current_seq + 1 >= len(self.items):
            self.finished = True
            return [NavEvent("mission_finished", self.current_seq, text="mission finished")]
        self.current_seq += 1
        assert self._leg is not None
        self._leg = _Leg(self._leg.from_m if keep_leg else np.array(from_m, dtype=float))
        return [NavEvent("current_changed", self.current_seq)]

    def _last_position(self, pos_m: np.ndarray) -> np.ndarray:
        for item in reversed(self.items):
            if item.pos_m is not None:
                return item.pos_m
        return np.asarray(pos_m, dtype=float)

    @staticmethod
    def _is_loiter(item: NavItem) -> bool:
        return item.command in (M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
                                M.MAV_CMD_NAV_LOITER_TURNS)

    def _radius(self, requested_m: float) -> float:
        r = abs(requested_m) if math.isfinite(requested_m) and requested_m != 0.0 \
            else self.loiter_radius_m
        return max(r, self.r_min_m)

    @staticmethod
    def _passed(pos: np.ndarray, from_m: np.ndarray, to_m: np.ndarray, accept_m: float) -> bool:
        """Within `accept_m` of `to_m` horizontally, or beyond the plane through it normal to the leg."""
        return leg_passed(float(pos[0]), float(pos[1]), float(from_m[0]), float(from_m[1]),
                          float(to_m[0]), float(to_m[1]), accept_m)
