"""Autopilot faults and the energy reserve: detection, the configured behaviour, the report (issue 21.3).

=====================  ==================================================  =====================================
fault                  detected when                                       behaviour (``FaultPolicy``)
=====================  ==================================================  =====================================
GPS loss               the autopilot reports no 3D fix (GPS_RAW_INT)       no plan and no upload on the stale
                                                                           position until the fix is back; the
                                                                           autopilot's own failsafe flies (PX4:
                                                                           Descend, a stand-down); ``gps_loss:
                                                                           hold`` also commands Hold
frozen telemetry       the autopilot's time_boot_ms has not advanced for   the same wait; ``frozen: hold`` also
                       ``frozen_after_s`` while it is connected            commands Hold (the autopilot still
                                                                           takes commands)
energy reserve         battery left < the energy of the return home        ``energy: rth``: return home now
                       (eq. (5.5) along the straight line home x           (``warn``: only tell the operator);
                       ``detour_factor``) + ``reserve_wh``                 a plan or goal that would leave less
                                                                           is refused
=====================  ==================================================  =====================================

Each onset and recovery is a status reason and an operator notice. While a position fault is
active a running plan is cancelled and asked again once the fault clears (`position_stale` is
what `MissionCore.plan_to` consults), so nothing is planned from, or uploaded on, a position
that is no longer the aircraft's. The energy of a path is `shared.flight.energy.eee_wh`
(eqs. (5.5), (4.12)-(4.13)) on its points in a local east-north frame at their altitudes AMSL,
in still air; the battery's energy is the autopilot's remaining fraction x ``capacity_wh``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from shared.flight.energy import eee_wh
from shared.plan import GeoPoint, Pose, Waypoint
from onboard.core.mission.geometry import R_EARTH_M
from onboard.core.mission.model import HoldPosition, MissionState, VehicleState

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

S = MissionState

ACTIONS = ("wait", "hold")
ENERGY_ACTIONS = ("rth", "warn")
#: the states that return home early when the energy reserve is reached
ENERGY_RETURNS = frozenset({S.MISSION, S.REPLANNING, S.GOTO, S.HOLD, S.COMPLETE})


@dataclass(frozen=True)
class FaultPolicy:
    """What the daemon does on each autopilot fault. Invalid values raise `ValueError` naming the field."""

    gps_loss: str = "wait"              # wait | hold
    frozen: str = "wait"                # wait | hold
    frozen_after_s: float = 3.0         # frozen telemetry detected after this (0: off)
    capacity_wh: float = 0.0            # the battery's energy when full (0: no energy checks)
    reserve_wh: float = 30.0            # energy left on arrival home, at least
    detour_factor: float = 1.3          # the return home is this much longer than the straight line
    energy: str = "rth"                 # rth | warn
    check_period_s: float = 1.0         # how often the reserve is computed

    def __post_init__(self) -> None:
        for name, allowed in (("gps_loss", ACTIONS), ("frozen", ACTIONS), ("energy", ENERGY_ACTIONS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"faults.{name}: {getattr(self, name)!r} is not one of {', '.join(allowed)}")
        for name in ("frozen_after_s", "capacity_wh", "reserve_wh"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"faults.{name}: must be >= 0, got {v!r}")
        if not (isinstance(self.detour_factor, (int, float)) and 1.0 <= self.detour_factor <= 10.0):
            raise ValueError(f"faults.detour_factor: must be in [1, 10], got {self.detour_factor!r}")
        if not (isinstance(self.check_period_s, (int, float)) and self.check_period_s > 0):
            raise ValueError(f"faults.check_period_s: must be > 0, got {self.check_period_s!r}")


def local_m(points: Sequence[GeoPoint | Pose | Waypoint]) -> np.ndarray:
    """Points as east / north metres from the first one (small-distance), z = altitude AMSL."""
    lat = np.array([p.lat_deg for p in points], dtype=float)
    lon = np.array([p.lon_deg for p in points], dtype=float)
    alt = np.array([p.alt_amsl_m for p in points], dtype=float)
    k = math.cos(math.radians(float(lat[0])))
    return np.column_stack((np.radians(lon - lon[0]) * R_EARTH_M * k, np.radians(lat - lat[0]) * R_EARTH_M, alt))


def path_energy_wh(points: Sequence[GeoPoint | Pose | Waypoint]) -> float:
    """The estimated energy expenditure of flying ``points`` (eq. (5.5), still air), Wh."""
    if len(points) < 2:
        return 0.0
    return eee_wh(local_m(points))


class FaultState:
    """The faults seen so far and their onsets. Not thread safe (one owner)."""

    def __init__(self, policy: FaultPolicy) -> None:
        self.policy = policy
        self.gps_lost = False
        self.frozen = False
        self.energy_low = False
        self._tick_ns = -1                   # when the autopilot's time last advanced (our clock)
        self._t_ms = -1
        self._next_check_ns = 0

    def active_reason(self) -> str:
        """The position faults active now, as a status phrase ("" for none)."""
        return ", ".join(r for r, on in (("GPS lost", self.gps_lost), ("telemetry frozen", self.frozen)) if on)


def with_faults(core: MissionCore, reason: str) -> str:
    """The status reason with the active faults in front (what the operator reads)."""
    fs, parts = core.faults, []
    if fs.gps_lost:
        parts.append("GPS lost: no plan or upload on the stale position")
    if fs.frozen:
        parts.append(f"telemetry frozen for > {fs.policy.frozen_after_s:g} s: no plan or upload on it")
    return "; ".join(parts + [reason]) if parts else reason


def position_stale(core: MissionCore) -> bool:
    """True while the reported position is not the aircraft's (GPS lost, telemetry frozen)."""
    return core.faults.gps_lost or core.faults.frozen


def available_wh(core: MissionCore) -> float | None:
    """The battery's energy now (Wh), None when unknown (no capacity configured, no report)."""
    f, cap = core.vehicle.battery_frac, core.faults.policy.capacity_wh
    return None if f is None or cap <= 0 else f * cap


def return_need_wh(core: MissionCore, start: GeoPoint | Pose | Waypoint) -> float:
    """The energy of the return home from ``start``: the straight line x the detour factor."""
    return core.faults.policy.detour_factor * path_energy_wh([start, core.cfg.home])


def energy_refusal(core: MissionCore, what: str, path: Sequence[GeoPoint | Pose | Waypoint]) -> str | None:
    """Why flying ``path`` (from the aircraft) and then home would leave less than the reserve."""
    have = available_wh(core)
    if have is None or not path:
        return None
    pose = core.vehicle.pose
    legs = ([pose] if pose is not None else []) + list(path)
    need = path_energy_wh(legs) + return_need_wh(core, path[-1]) + core.faults.policy.reserve_wh
    if need <= have:
        return None
    return (f"{what}: needs {need - core.faults.policy.reserve_wh:.0f} Wh with the return home and a "
            f"{core.faults.policy.reserve_wh:.0f} Wh reserve, the battery has {have:.0f} Wh")


# -------------------------------------------------------------------------------------- reactions
def on_telemetry(core: MissionCore, v: VehicleState, was: VehicleState) -> None:
    """GPS fix lost / back, and the autopilot's clock advancing (frozen telemetry's input)."""
    fs = core.faults
    if v.connected and v.autopilot_time_ms != fs._t_ms:
        fs._t_ms, fs._tick_ns = v.autopilot_time_ms, core.now_ns
        if fs.frozen:
            _recovered(core, "frozen", "telemetry moves again")
    lost = v.connected and not v.gps_ok
    if lost and not fs.gps_lost:
        _onset(core, "gps_lost", "GPS lost", "no fix: no plan on a stale position", fs.policy.gps_loss)
    elif fs.gps_lost and v.connected and v.gps_ok:
        _recovered(core, "gps_lost", "GPS fix back")


def on_tick(core: MissionCore) -> None:
    """Frozen telemetry, then the energy reserve (every ``check_period_s``)."""
    fs, p = core.faults, core.faults.policy
    v = core.vehicle
    if (p.frozen_after_s > 0 and v.connected and not fs.frozen and fs._tick_ns >= 0
            and core.now_ns - fs._tick_ns > p.frozen_after_s * 1e9):
        _onset(core, "frozen", "telemetry frozen",
               f"no fresh autopilot data for {p.frozen_after_s:g} s: no plan or upload on it", p.frozen)
    if not v.connected:
        fs._tick_ns = -1                    # a reconnection starts the clock again
    if core.now_ns < fs._next_check_ns:
        return
    fs._next_check_ns = core.now_ns + int(p.check_period_s * 1e9)
    _check_energy(core)


def _check_energy(core: MissionCore) -> None:
    fs = core.faults
    have = available_wh(core)
    pose = core.vehicle.pose
    if have is None or pose is None or position_stale(core):
        return
    need = return_need_wh(core, pose)
    margin = have - need - fs.policy.reserve_wh
    if fs.energy_low and margin > 0.5 * fs.policy.reserve_wh:
        fs.energy_low = False                # recharged (solar) well above the reserve
    if fs.energy_low or margin >= 0 or core.state not in ENERGY_RETURNS:
        return
    fs.energy_low = True
    text = f"{have:.0f} Wh left, return home needs {need:.0f} Wh + {fs.policy.reserve_wh:.0f} Wh reserve"
    log.warning("energy reserve reached: %s", text, extra={"event": "energy_low", "available_wh": have,
                                                           "return_wh": need})
    core.notify("CRITICAL", f"energy low: {have:.0f} Wh, return {need:.0f} Wh")
    if fs.policy.energy == "rth":
        core.rth("energy")
        core.machine.reason = f"returning home early: {text}"


def on_planned_return(core: MissionCore, path: Sequence[GeoPoint]) -> None:
    """An accepted return path: tell the operator when the battery cannot fly it with the reserve."""
    have = available_wh(core)
    if have is None:
        return
    need = path_energy_wh(path)
    if have - need < core.faults.policy.reserve_wh:
        core.notify("CRITICAL", f"RTH needs {need:.0f} Wh, {have:.0f} Wh left")


def _onset(core: MissionCore, name: str, label: str, detail: str, action: str) -> None:
    setattr(core.faults, name, True)
    log.warning("autopilot fault: %s (%s)", label, detail, extra={"event": "fault", "fault": name, "action": action})
    core.notify("CRITICAL", f"{label}: {'holding' if action == 'hold' else 'planning paused'}")
    running = core.policy.running
    if running is not None:                # a plan from before the fault is not uploaded on it
        req = running.request
        core.cancel_planning()
        core.policy.defer(req, core.now_ns)
    if action == "hold" and core.state in (S.MISSION, S.REPLANNING, S.GOTO, S.RTH, S.RTH_PLANNING, S.HOME):
        core.send(HoldPosition(core.new_id(), None))
        core.go(S.HOLD, name, f"{label}: holding ({detail}); `resume` continues")


def _recovered(core: MissionCore, name: str, label: str) -> None:
    setattr(core.faults, name, False)
    log.info("autopilot fault cleared: %s", label, extra={"event": "fault_cleared", "fault": name})
    core.notify("NOTICE", label)
