"""The navigator of the SIL autopilot: modes, mission progress and guidance (sans-I/O).

`Navigator` is a pure state machine in the shape of PX4's navigator (src/modules/navigator/):
told the aircraft position (map frame, metres, z AMSL) and the simulation time, it answers with
the `Guidance` the plant flies next and `NavEvent`s (item reached, current item changed, mode
changed, speed changed, landed). It never steps the plant. PX4 behaviours, by source file:

- Mission upload (mission_base.cpp `updateMavlinkMission`): the new list starts at the item the
  upload flagged current; with none flagged (-1) it keeps the old index, clamped to the new list;
  in Mission mode the aircraft turns to that item at once. The progress (`seq_reached`) resets.
- A finished mission stays finished (`_is_current_planned_mission_item_valid` false): entering
  Mission mode again loiters where the aircraft was holding ("No valid mission available,
  loitering") until the current item is set explicitly (MISSION_SET_CURRENT,
  DO_SET_MISSION_CURRENT, MISSION_START with an index) or the vehicle was disarmed while not in
  Mission mode (`checkMissionRestart`: then it restarts at item 0).
- Resume (`on_activation`): Mission mode continues at the current item.
- Items (mission_block.cpp `is_mission_item_reached_or_completed`): NAV_WAYPOINT, NAV_TAKEOFF,
  NAV_VTOL_TAKEOFF and CONDITION_GATE are flown as an L1 line from where the leg began to the
  waypoint at the waypoint's altitude, reached within the acceptance radius (param2 if > 0, else
  max(NAV_ACC_RAD, L1 distance): PX4's fixed-wing controller reports its own acceptance radius,
  used when larger) or on passing the plane through the waypoint normal to the leg. Documented
  choice: PX4 also waits for NAV_FW_ALT_RAD in altitude; the SIL does not, because the plant
  climbs at most pi/90 and a plan that respects that limit may still arrive a few metres low.
  NAV_LOITER_UNLIM (never completes; reported reached on arrival), NAV_LOITER_TIME (param1 s)
  and NAV_LOITER_TO_ALT (until within NAV_FW_ALT_RAD of the altitude) orbit the point at
  |radius| (param3, param2 for LOITER_TO_ALT; NAV_LOITER_RAD when 0; never below the plant's
  minimum turn radius), clockwise for a positive radius, arrived within the acceptance radius
  (or 10 % of R) of the circle. NAV_LAND / NAV_VTOL_LAND: a line to the land point, at the
  leg's altitude until the glide slope FW_LND_ANG from the land point is met, then down that
  slope (FixedwingPositionControl's landing approach, without the flare); reaching the land
  altitude touches down (event "landed"). NAV_DELAY and
  CONDITION_DELAY wait param1 s orbiting where the aircraft is. DO_CHANGE_SPEED sets the cruise
  airspeed (param2 > 0; else back to FW_AIRSPD_TRIM). DO_JUMP jumps to item param1 param2 times
  (mission_base.cpp `getNonJumpItem`; jumps are not reported reached). DO_SET_HOME sets home
  (param1 = 1: here; else x / y degE7, z AMSL). NAV_RETURN_TO_LAUNCH switches to RTL. Every
  other accepted item (camera, gimbal, ROI, DO_LAND_START, ...) completes at once. An item
  with autocontinue 0 is reached and then held (an orbit about it) until the current item is
  set (mission_base.cpp: "switch to next waypoint if 'autocontinue' flag set").
- After the last item the aircraft orbits the last positional item (`setEndOfMissionItems`).
- Mission feasibility (MissionFeasibility/FeasibilityChecker.cpp): a position outside
  [-90, 90] x [-180, 180] or a non-finite altitude makes the mission invalid; Mission mode is
  then refused.
- Hold (loiter.cpp): an orbit of NAV_LOITER_RAD about where Hold began, or the DO_REPOSITION /
  DO_ORBIT point.
- RTL (rtl_direct.cpp): a line at max(current, home + RTL_RETURN_ALT) to home, then an orbit at
  home at home + RTL_DESCEND_ALT, entered on reaching the circle. Like PX4's direct RTL it
  ignores terrain and no-fly zones.
- Land (land.cpp, simplified for a fixed wing): straight ahead along the current course down to
  the ground (home altitude, or the terrain when known) at the plant's descent limit; touchdown
  there.
- Descend (the failsafe without a position, FixedwingPositionControl `control_auto_descend`):
  PX4 flies an open-loop circle at the bank NAV_GPSF_R while sinking at 0.5 m/s; the SIL orbits
  where Descend began at the loiter radius (the plant cannot bank NAV_GPSF_R's 15 deg) and sinks
  at 0.5 m/s, never below the ground.
- Takeoff in the air (takeoff.cpp, fixed wing): climb orbiting the current position to the
  altitude asked for (or current + MIS_TAKEOFF_ALT; never down: "Already higher than takeoff
  altitude"), then Hold there (`mode_completed`).

Threading: not thread safe; one owner. Units: metres, seconds, radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from shared.flight.guidance import leg_passed
from shared.sil.errors import SilError
from shared.sil.items import RELATIVE_ALT_FRAMES, MissionItem
from shared.sil.mavlink import mavlink2 as M
from shared.sil.modes import FlightMode


@dataclass(frozen=True)
class LineGuidance:
    """Follow the line p_from -> p_to (map frame, m), altitude command p_to[2]; with
    `touchdown_alt_m`, the plant touches down on descending to that altitude."""

    p_from_m: np.ndarray
    p_to_m: np.ndarray
    touchdown_alt_m: float | None = None


@dataclass(frozen=True)
class OrbitGuidance:
    """Orbit `center_m` (map frame, z = altitude command) at `radius_m`."""

    center_m: np.ndarray
    radius_m: float
    clockwise: bool


Guidance = LineGuidance | OrbitGuidance


@dataclass(frozen=True)
class NavEvent:
    """kind: "item_reached" (seq), "current_changed" (seq), "mission_finished" (seq),
    "mode_changed" (mode), "rtl_home", "landed", "speed" (value m/s, NaN = trim),
    "home" (pos_m in the map frame, or lla = lat, lon deg, alt AMSL), "text" (severity in seq,
    text)."""

    kind: str
    seq: int = -1
    mode: FlightMode | None = None
    text: str = ""
    value: float = math.nan
    pos_m: np.ndarray | None = None
    lla: tuple[float, float, float] | None = None


_LINE_COMMANDS = frozenset({M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF,
                            M.MAV_CMD_NAV_VTOL_TAKEOFF, 4501})           # 4501 CONDITION_GATE
DESCEND_RATE_MPS = 0.5      # FixedwingPositionControl::control_auto_descend "Hard-code descend rate"
_LAND_COMMANDS = frozenset({M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_VTOL_LAND})
_LOITER_COMMANDS = frozenset({M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
                              M.MAV_CMD_NAV_LOITER_TO_ALT})
#: Commands whose position is a place to fly to (PX4 `mission_item_contains_position`).
POSITION_COMMANDS = _LINE_COMMANDS | _LAND_COMMANDS | _LOITER_COMMANDS
_DELAY_COMMANDS = frozenset({M.MAV_CMD_NAV_DELAY, M.MAV_CMD_CONDITION_DELAY})


@dataclass(frozen=True)
class NavItem:
    """A mission item resolved into the map frame (pos_m None for items without a place)."""

    seq: int
    command: int
    pos_m: np.ndarray | None
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    raw: MissionItem | None = None


def nav_items_from_mission(items: Sequence[MissionItem], home_alt_amsl_m: float,
                           map_from_lla: Callable[[float, float, float], np.ndarray]
                           ) -> list[NavItem]:
    """Resolve stored items to the map frame (relative-altitude frames add the home altitude)."""
    out = []
    for it in items:
        pos = None
        if it.command in POSITION_COMMANDS and it.positional and _feasible(it):
            alt = it.z + (home_alt_amsl_m if it.frame in RELATIVE_ALT_FRAMES else 0.0)
            pos = np.asarray(map_from_lla(it.lat_deg, it.lon_deg, alt), dtype=float).reshape(3)
        out.append(NavItem(it.seq, it.command, pos, it.param1, it.param2, it.param3, it))
    return out


def _feasible(it: MissionItem) -> bool:
    return -90.0 <= it.lat_deg <= 90.0 and -180.0 <= it.lon_deg <= 180.0 and math.isfinite(it.z)


def feasibility(items: Sequence[MissionItem]) -> str | None:
    """Why PX4's feasibility check would reject the mission, or None when it passes."""
    for it in items:
        if it.command in POSITION_COMMANDS and it.positional and not _feasible(it):
            return f"item {it.seq} position out of range"
    return None


@dataclass
class _Leg:
    from_m: np.ndarray
    phase: str = "approach"     # approach | loiter
    loiter_start_s: float = 0.0


@dataclass
class Navigator:
    """Mode logic and mission progress of one aircraft (see the module docstring).

    `loiter_radius_m` is signed (NAV_LOITER_RAD: + clockwise); `acceptance_m` is the effective
    horizontal acceptance radius; `alt_acceptance_m` NAV_FW_ALT_RAD; `rtl_return_alt_m` /
    `rtl_descend_alt_m` above home; `takeoff_alt_m` MIS_TAKEOFF_ALT; `descent_gamma_rad` the
    plant's descent limit (negative) used by Land; `land_slope_rad` FW_LND_ANG, the glide slope of
    a land item; `ground_alt_m(pos)` the touchdown altitude.
    """

    home_m: np.ndarray
    r_min_m: float
    va_mps: float
    loiter_radius_m: float = 500.0
    acceptance_m: float = 50.0
    alt_acceptance_m: float = 10.0
    rtl_return_alt_m: float = 150.0
    rtl_descend_alt_m: float = 150.0
    takeoff_alt_m: float = 2.5
    descent_gamma_rad: float = -math.pi / 12.0
    land_slope_rad: float = math.radians(5.0)
    ground_alt_m: Callable[[np.ndarray], float] | None = None
    course_rad: float = 0.0
    mode: FlightMode = FlightMode.LOITER
    items: list[NavItem] = field(default_factory=list)
    current_seq: int = 0
    finished: bool = False
    landed: bool = False
    valid: bool = True
    seq_reached: int = -1
    _leg: _Leg | None = None
    _hold: OrbitGuidance | None = None
    _end_orbit: OrbitGuidance | None = None
    _rtl_target: np.ndarray | None = None
    _rtl_from: np.ndarray | None = None
    _rtl_home: bool = False
    _land: LineGuidance | None = None
    _takeoff: OrbitGuidance | None = None
    _descend: OrbitGuidance | None = None
    _descend_t0_s: float | None = None
    _descend_alt0_m: float = 0.0
    _jumps: dict[int, int] = field(default_factory=dict)
    _held_at: np.ndarray | None = None
    _activated: bool = False
    _disarmed_while_inactive: bool = False

    def __post_init__(self) -> None:
        self.home_m = np.asarray(self.home_m, dtype=float).reshape(3)
        for name in ("r_min_m", "va_mps", "acceptance_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise SilError(f"Navigator.{name} must be a finite number > 0, got {v!r}")
        for name in ("loiter_radius_m", "rtl_return_alt_m", "rtl_descend_alt_m"):
            if not math.isfinite(getattr(self, name)):
                raise SilError(f"Navigator.{name} must be finite, got {getattr(self, name)!r}")

    @property
    def hold_orbit(self) -> OrbitGuidance | None:
        """The Hold orbit (centre, radius, direction) of the last time Hold was entered."""
        return self._hold

    # -- commands ------------------------------------------------------------------------------
    def set_items(self, items: list[NavItem], pos_m: np.ndarray, current_seq: int = -1,
                  invalid_reason: str | None = None) -> list[NavEvent]:
        """A new mission replaced the old; `current_seq` the item flagged current or -1."""
        self.items = list(items)
        n = len(self.items)
        seq = current_seq if 0 <= current_seq < n else min(max(self.current_seq, 0),
                                                             max(n - 1, 0))
        self.current_seq = seq if n else 0
        self.finished = False
        self.seq_reached = -1
        self.valid = invalid_reason is None
        self._jumps = {}
        self._end_orbit = None
        self._held_at = None
        self._activated = self._activated and self.mode is FlightMode.MISSION
        self._leg = _Leg(np.array(pos_m, dtype=float))
        events = [NavEvent("current_changed", self.current_seq)]
        if invalid_reason is not None and n:
            events.append(NavEvent("text", M.MAV_SEVERITY_CRITICAL,
                                   text=f"Mission rejected: {invalid_reason}"))
        if self.mode is FlightMode.MISSION and (not n or not self.valid):
            events += self.set_mode(FlightMode.LOITER, pos_m)
        elif self.mode is FlightMode.MISSION:
            events += self._skip_jumps(pos_m)
        return events

    def set_current(self, seq: int, pos_m: np.ndarray) -> bool:
        """Jump to item `seq` (False if out of range or the mission is invalid)."""
        if not (0 <= seq < len(self.items)) or not self.valid:
            return False
        self.current_seq = seq
        self.finished = False
        self._end_orbit = None
        self._held_at = None
        if self.mode is FlightMode.MISSION:
            self.seq_reached = -1
        self._leg = _Leg(np.array(pos_m, dtype=float))
        return True

    def note_disarmed(self) -> None:
        """The vehicle was disarmed (`checkMissionRestart` input)."""
        if self.mode is not FlightMode.MISSION:
            self._disarmed_while_inactive = True

    def set_mode(self, mode: FlightMode, pos_m: np.ndarray,
                 hold_center_m: np.ndarray | None = None, hold_radius_m: float = 0.0,
                 hold_clockwise: bool | None = None,
                 target_alt_m: float | None = None) -> list[NavEvent]:
        """Enter `mode` at `pos_m`. Raises SilError when the mode cannot be entered (Mission
        without a valid mission). `target_alt_m`: the Takeoff altitude (AMSL)."""
        pos = np.array(pos_m, dtype=float).reshape(3)
        events: list[NavEvent] = []
        if mode is FlightMode.MISSION:
            if not self.items:
                raise SilError("mode AUTO.MISSION needs a mission, got 0 items")
            if not self.valid:
                raise SilError("mode AUTO.MISSION needs a valid mission (feasibility failed)")
            events += self._activate_mission(pos)
        elif mode is FlightMode.LOITER:
            center = pos if hold_center_m is None else np.array(hold_center_m, dtype=float)
            cw = self.loiter_radius_m >= 0.0 if hold_clockwise is None else hold_clockwise
            self._hold = OrbitGuidance(center, self._radius(hold_radius_m), cw)
        elif mode is FlightMode.RTL:
            alt = max(float(pos[2]), float(self.home_m[2]) + self.rtl_return_alt_m)
            self._rtl_target = np.array([self.home_m[0], self.home_m[1], alt])
            self._rtl_from = np.array([pos[0], pos[1], alt])
            self._rtl_home = False
        elif mode is FlightMode.LAND:
            self._land = self._land_line(pos)
        elif mode is FlightMode.DESCEND:
            self._descend = OrbitGuidance(pos, self._radius(0.0), self.loiter_radius_m >= 0.0)
            self._descend_t0_s = None
        elif mode is FlightMode.TAKEOFF:
            alt = float(pos[2]) + self.takeoff_alt_m if target_alt_m is None else target_alt_m
            if alt < float(pos[2]):
                events.append(NavEvent("text", M.MAV_SEVERITY_CRITICAL,
                                       text="Already higher than takeoff altitude"))
                alt = float(pos[2])
            self._takeoff = OrbitGuidance(np.array([pos[0], pos[1], alt]), self._radius(0.0),
                                          self.loiter_radius_m >= 0.0)
        if mode is not FlightMode.LOITER and mode is not self.mode and mode in (
                FlightMode.MISSION, FlightMode.RTL, FlightMode.LAND, FlightMode.TAKEOFF):
            events.append(NavEvent("speed", value=math.nan))   # reset_cruising_speed()
        changed = mode is not self.mode
        self.mode = mode
        if changed:
            events.insert(0, NavEvent("mode_changed", mode=mode, text=f"mode {mode.value}"))
        return events

    def _activate_mission(self, pos: np.ndarray) -> list[NavEvent]:
        events: list[NavEvent] = []
        if (self._disarmed_while_inactive and self._activated
                and self.current_seq + 1 == len(self.items)):
            self.current_seq = 0                               # checkMissionRestart
            self.finished = False
            self._jumps = {}
            events.append(NavEvent("current_changed", 0))
        self._disarmed_while_inactive = False
        self._activated = True
        self.seq_reached = -1
        self._leg = _Leg(pos)
        if self.finished:
            prev = self._hold if self.mode is FlightMode.LOITER else None
            self._end_orbit = prev or OrbitGuidance(pos, self._radius(0.0),
                                                    self.loiter_radius_m >= 0.0)
            events.append(NavEvent("text", M.MAV_SEVERITY_CRITICAL,
                                   text="No valid mission available, loitering"))
        else:
            events += self._skip_jumps(pos)
        return events

    # -- guidance ------------------------------------------------------------------------------
    def guidance(self, pos_m: np.ndarray) -> Guidance:
        """What the plant flies now (call `update` first to advance progress)."""
        if self.mode is FlightMode.LOITER:
            assert self._hold is not None
            return self._hold
        if self.mode is FlightMode.RTL:
            assert self._rtl_target is not None and self._rtl_from is not None
            if self._rtl_home:
                c = self._rtl_target.copy()
                c[2] = float(self.home_m[2]) + self.rtl_descend_alt_m
                return OrbitGuidance(c, self._radius(0.0), self.loiter_radius_m >= 0.0)
            return LineGuidance(self._rtl_from, self._rtl_target)
        if self.mode is FlightMode.LAND:
            assert self._land is not None
            return self._land
        if self.mode is FlightMode.TAKEOFF:
            assert self._takeoff is not None
            return self._takeoff
        if self.mode is FlightMode.DESCEND:
            assert self._descend is not None
            return self._descend
        if self.finished:
            if self._end_orbit is not None:
                return self._end_orbit
            return OrbitGuidance(self._last_position(pos_m), self._radius(0.0),
                                 self.loiter_radius_m >= 0.0)
        if self._held_at is not None:
            return OrbitGuidance(self._held_at, self._radius(0.0), self.loiter_radius_m >= 0.0)
        item = self.items[self.current_seq]
        assert self._leg is not None
        if item.pos_m is None:          # a delay (or a marker not yet passed): orbit here
            return OrbitGuidance(self._leg.from_m, self._radius(0.0), self.loiter_radius_m >= 0.0)
        if item.command in _LOITER_COMMANDS:
            r = item.param2 if item.command == M.MAV_CMD_NAV_LOITER_TO_ALT else item.param3
            return OrbitGuidance(item.pos_m, self._radius(r), self._clockwise(r))
        if item.command in _LAND_COMMANDS:
            land = item.pos_m
            d = math.hypot(float(pos_m[0] - land[0]), float(pos_m[1] - land[1]))
            alt = min(float(self._leg.from_m[2]), float(land[2]) + math.tan(self.land_slope_rad) * d)
            return LineGuidance(self._leg.from_m, np.array([land[0], land[1], max(alt, float(land[2]))]),
                                touchdown_alt_m=float(land[2]))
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
        if self.mode is FlightMode.DESCEND:
            self._sink(pos, t_s)
            return []
        if self.mode is FlightMode.TAKEOFF:
            assert self._takeoff is not None
            if pos[2] >= float(self._takeoff.center_m[2]) - self.alt_acceptance_m:
                hold = self._takeoff
                return self.set_mode(FlightMode.LOITER, pos, hold_center_m=hold.center_m,
                                     hold_radius_m=hold.radius_m, hold_clockwise=hold.clockwise)
            return []
        if self.mode is not FlightMode.MISSION or self.finished or self._held_at is not None:
            return []
        events: list[NavEvent] = []
        for _ in range(len(self.items) + 1):    # markers may complete several items at once
            done = self._item_done(self.items[self.current_seq], pos, t_s)
            if done is None:
                break
            events += done
            if (self.mode is not FlightMode.MISSION or self.finished or self.landed
                    or self._held_at is not None):
                break
        return events

    def touched_down(self) -> list[NavEvent]:
        """The plant touched down (Land mode or a land item): the flight is over."""
        if self.landed:
            return []
        self.landed = True
        seq = self.current_seq if self.mode is FlightMode.MISSION else -1
        events = [NavEvent("landed", seq, text="landed")]
        if self.mode is FlightMode.MISSION:
            events.insert(0, self._reached(self.items[self.current_seq].seq))
        return events

    # -- internals -----------------------------------------------------------------------------
    def _sink(self, pos: np.ndarray, t_s: float) -> None:
        """Descend: the orbit's altitude command falls at DESCEND_RATE_MPS from where it began."""
        d = self._descend
        assert d is not None
        if self._descend_t0_s is None:
            self._descend_t0_s, self._descend_alt0_m = t_s, float(pos[2])
        ground = self.ground_alt_m(pos) if self.ground_alt_m is not None else math.nan
        alt = self._descend_alt0_m - DESCEND_RATE_MPS * (t_s - self._descend_t0_s)
        if math.isfinite(ground):
            alt = max(alt, ground + 1.0)
        c = d.center_m.copy()
        c[2] = alt
        self._descend = OrbitGuidance(c, d.radius_m, d.clockwise)

    def _reached(self, seq: int) -> NavEvent:
        self.seq_reached = seq
        return NavEvent("item_reached", seq)

    def _item_done(self, item: NavItem, pos: np.ndarray, t_s: float) -> list[NavEvent] | None:
        assert self._leg is not None
        leg = self._leg
        cmd = item.command
        if item.pos_m is None:
            if cmd in _DELAY_COMMANDS:
                if leg.phase == "approach":
                    leg.phase, leg.loiter_start_s = "loiter", t_s
                if t_s - leg.loiter_start_s < max(item.param1, 0.0):
                    return None
            events = [self._reached(item.seq)] + self._do_item(item, pos)
            if cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                return events + self._advance(pos, keep_leg=True) + self.set_mode(
                    FlightMode.RTL, pos)
            return events + self._advance(pos, keep_leg=True)
        if cmd in _LOITER_COMMANDS:
            r = item.param2 if cmd == M.MAV_CMD_NAV_LOITER_TO_ALT else item.param3
            radius = self._radius(r)
            if leg.phase == "approach":
                dist = float(np.hypot(*(pos[:2] - item.pos_m[:2])))
                if abs(dist - radius) > max(self.acceptance_m, 0.1 * radius):
                    return None
                leg.phase = "loiter"
                leg.loiter_start_s = t_s
                if cmd == M.MAV_CMD_NAV_LOITER_UNLIM:
                    return [self._reached(item.seq)]
            if cmd == M.MAV_CMD_NAV_LOITER_UNLIM:
                return None
            if cmd == M.MAV_CMD_NAV_LOITER_TO_ALT:
                if abs(pos[2] - item.pos_m[2]) > self.alt_acceptance_m:
                    return None
            elif t_s - leg.loiter_start_s < item.param1:
                return None
            return [self._reached(item.seq)] + self._advance_or_hold(item)
        accept = item.param2 if (cmd in _LINE_COMMANDS and item.param2 > 0.0) else self.acceptance_m
        if not self._passed(pos, leg.from_m, item.pos_m, accept):
            return None
        if cmd in _LAND_COMMANDS:
            return self.touched_down()
        return [self._reached(item.seq)] + self._advance_or_hold(item)

    def _advance_or_hold(self, item: NavItem) -> list[NavEvent]:
        """Go on to the next item, or (autocontinue 0) hold at this one."""
        assert item.pos_m is not None
        if item.raw is not None and not item.raw.autocontinue:
            self._held_at = item.pos_m
            return []
        return self._advance(item.pos_m)

    def _do_item(self, item: NavItem, pos: np.ndarray) -> list[NavEvent]:
        """The effect of an item without a place (DO_CHANGE_SPEED, DO_SET_HOME)."""
        if item.command == M.MAV_CMD_DO_CHANGE_SPEED:
            return [NavEvent("speed", value=item.param2 if item.param2 > 0.0 else math.nan)]
        if item.command == M.MAV_CMD_DO_SET_HOME:
            raw = item.raw
            if item.param1 >= 0.5 or raw is None:
                return [NavEvent("home", pos_m=np.array(pos, dtype=float))]
            return [NavEvent("home", lla=(raw.x * 1e-7, raw.y * 1e-7, raw.z))]
        return []

    def _advance(self, from_m: np.ndarray, keep_leg: bool = False) -> list[NavEvent]:
        assert self._leg is not None
        start = self._leg.from_m if keep_leg else np.array(from_m, dtype=float)
        if self.current_seq + 1 >= len(self.items):
            return self._finish()
        self.current_seq += 1
        self._leg = _Leg(start)
        return [NavEvent("current_changed", self.current_seq)] + self._skip_jumps(start)

    def _skip_jumps(self, start: np.ndarray) -> list[NavEvent]:
        """Follow DO_JUMP items at the current index (getNonJumpItem)."""
        events: list[NavEvent] = []
        for _ in range(64):                                     # MAX_JUMP_ITERATION-like bound
            item = self.items[self.current_seq]
            if item.command != M.MAV_CMD_DO_JUMP:
                return events
            target = int(item.param1)
            done = self._jumps.get(item.seq, 0)
            if done < int(item.param2) and 0 <= target < len(self.items):
                self._jumps[item.seq] = done + 1
                self.current_seq = target
            elif self.current_seq + 1 < len(self.items):
                self.current_seq += 1
            else:
                return events + self._finish()
            self._leg = _Leg(np.array(start, dtype=float))
            events.append(NavEvent("current_changed", self.current_seq))
        return events

    def _finish(self) -> list[NavEvent]:
        self.finished = True
        self._end_orbit = None
        return [NavEvent("mission_finished", self.current_seq, text="Mission finished, loitering")]

    def _land_line(self, pos: np.ndarray) -> LineGuidance:
        ground = self.ground_alt_m(pos) if self.ground_alt_m is not None else math.nan
        if not math.isfinite(ground):
            ground = float(self.home_m[2])
        course = self.course_rad
        height = max(float(pos[2]) - ground, 0.0)
        dist = height / math.tan(-self.descent_gamma_rad) + 10.0 * self.acceptance_m
        ahead = pos[:2] + dist * np.array([math.sin(course), math.cos(course)])
        return LineGuidance(pos.copy(), np.array([ahead[0], ahead[1], ground]),
                            touchdown_alt_m=ground)

    def _last_position(self, pos_m: np.ndarray) -> np.ndarray:
        for item in reversed(self.items):
            if item.pos_m is not None:
                return item.pos_m
        return np.asarray(pos_m, dtype=float)

    def _radius(self, requested_m: float) -> float:
        r = abs(requested_m) if math.isfinite(requested_m) and requested_m != 0.0 \
            else abs(self.loiter_radius_m)
        return max(r, self.r_min_m)

    def _clockwise(self, requested_m: float) -> bool:
        if math.isfinite(requested_m) and requested_m != 0.0:
            return requested_m > 0.0
        return self.loiter_radius_m >= 0.0

    @staticmethod
    def _passed(pos: np.ndarray, from_m: np.ndarray, to_m: np.ndarray, accept_m: float) -> bool:
        """Within `accept_m` of `to_m` horizontally, or beyond the plane through it normal to the leg."""
        return leg_passed(float(pos[0]), float(pos[1]), float(from_m[0]), float(from_m[1]),
                          float(to_m[0]), float(to_m[1]), accept_m)
