"""The autopilot role and its in-process fake.

`Autopilot` (protocol) is what the services use; `MavsdkAutopilot` (``mavsdk_autopilot.py``)
is the real adapter and `FakeAutopilot` below a kinematic stand-in with the same contract (one
contract suite runs over both, the real one against the SIL):

- ``await run()`` connects and keeps the connection (reconnecting) until cancelled; it updates
  ``vehicle`` (a `VehicleState`) and sets ``updated`` (an `asyncio.Event`) on every change.
- ``upload_mission(points, start, current_seq)`` replaces the mission with one NAV_WAYPOINT per
  point (MAV_FRAME_GLOBAL_INT = 5, altitude AMSL), sets the current item and, with ``start``,
  switches to AUTO.MISSION. ``ensure_mission`` keeps an identical mission already on the
  autopilot (only re-sets current item / mode) and returns True, else uploads and returns False.
- ``download_mission()`` reads the mission on board: its NAV_WAYPOINT positions ([] for none),
  None when it holds items that are not absolute global waypoints (not a mission the core can fly
  again as it is); a failed transfer raises.
- ``set_current_item(seq)`` makes ``seq`` the current item of the uploaded mission. The current
  item is always the caller's choice (the mission core decides it); adapters never pick one.
- ``hold(alt_amsl_m)`` loiters here (at ``alt_amsl_m`` if given); ``start_mission()`` continues
  the mission; ``return_to_launch()`` is the autopilot's own RTL.
- Failures raise `AutopilotError` with the reason. Calls while disconnected raise at once.
- ``utc_sample`` (optional): the autopilot's UTC in ns (GPS time) and the monotonic ns it arrived
  at, or None when the autopilot gives none.
- ``vehicle.autopilot_restarts`` counts the reboots of the autopilot the adapter saw (its boot
  time went back), also those too short for the connection to drop.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Protocol

from shared.plan import GeoPoint, Pose
from onboard.core.mission.geometry import R_EARTH_M, horizontal_distance_m
from onboard.core.mission.model import VehicleState


class AutopilotError(RuntimeError):
    """An autopilot request failed (timeout, rejected, not connected); the message says why."""


class Autopilot(Protocol):
    vehicle: VehicleState
    updated: asyncio.Event
    utc_sample: tuple[int, int] | None

    async def run(self) -> None: ...
    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0) -> None: ...
    async def ensure_mission(self, points: Sequence[GeoPoint], current_seq: int, start: bool) -> bool: ...
    async def download_mission(self) -> list[GeoPoint] | None: ...
    async def set_current_item(self, seq: int) -> None: ...
    async def start_mission(self) -> None: ...
    async def hold(self, alt_amsl_m: float | None) -> None: ...
    async def return_to_launch(self) -> None: ...
    async def close(self) -> None: ...


class FakeAutopilot:
    """A kinematic autopilot: flies straight at ``speed_mps`` towards the current item.

    ``connected`` can be toggled by tests (``set_connected``), a reboot simulated (``restart``).
    Time runs at ``time_scale`` x wall time in steps of ``1 / rate_hz`` wall seconds. Every call
    is recorded in ``calls``.
    """

    def __init__(self, pose: Pose, home: GeoPoint | None = None, speed_mps: float = 22.0, rate_hz: float = 20.0,
                 time_scale: float = 1.0, acceptance_m: float = 30.0, connected: bool = True) -> None:
        self.vehicle = VehicleState(connected=connected, pose=pose, flight_mode="HOLD", armed=True, in_air=True)
        self.updated = asyncio.Event()
        self.home = home or GeoPoint(pose.lat_deg, pose.lon_deg, pose.alt_amsl_m)
        self.speed_mps = speed_mps
        self.rate_hz = rate_hz
        self.time_scale = time_scale
        self.acceptance_m = acceptance_m
        self.mission: list[GeoPoint] = []
        self.calls: list[tuple[str, object]] = []
        self._hold_target: GeoPoint | None = None
        self._closed = False
        self.fail_next: str | None = None
        self.utc_sample: tuple[int, int] | None = None       # tests set a GPS time here

    def set_connected(self, connected: bool) -> None:
        self.vehicle = replace(self.vehicle, connected=connected)
        self.updated.set()

    def restart(self, keep_mission: bool) -> None:
        """A reboot in flight, as `sil.SilProcess.restart`: back at once, loitering here, with the
        mission and its current item (``keep_mission``: PX4's dataman) or without any mission."""
        v = self.vehicle
        p = v.pose
        self._hold_target = GeoPoint(p.lat_deg, p.lon_deg, p.alt_amsl_m) if p is not None else None
        if not keep_mission:
            self.mission = []
        self._set(flight_mode="HOLD", mission_finished=False, autopilot_restarts=v.autopilot_restarts + 1,
                  mission_total=len(self.mission), mission_current_seq=v.mission_current_seq if keep_mission else -1)

    def _check(self, name: str) -> None:
        if self._closed:
            raise AutopilotError(f"{name}: autopilot closed")
        if not self.vehicle.connected:
            raise AutopilotError(f"{name}: autopilot not connected")
        if self.fail_next:
            reason, self.fail_next = self.fail_next, None
            raise AutopilotError(f"{name}: {reason}")

    def _set(self, **kw: object) -> None:
        self.vehicle = replace(self.vehicle, **kw)  # type: ignore[arg-type]
        self.updated.set()

    async def run(self) -> None:
        dt = 1.0 / self.rate_hz
        while not self._closed:
            await asyncio.sleep(dt)
            self._advance(dt * self.time_scale)

    def _advance(self, dt_s: float) -> None:
        v = self.vehicle
        if v.pose is None:
            return
        target: GeoPoint | None = None
        if v.flight_mode == "MISSION" and 0 <= v.mission_current_seq < len(self.mission):
            target = self.mission[v.mission_current_seq]
        elif v.flight_mode == "HOLD":
            target = self._hold_target
        elif v.flight_mode == "RETURN_TO_LAUNCH":
            target = self.home
        if target is None:
            return
        p = v.pose
        d = horizontal_distance_m(p, target)
        step = self.speed_mps * dt_s
        if d > 1e-6:
            f = min(1.0, step / d)
            k = math.cos(math.radians(p.lat_deg))
            dn = math.radians(target.lat_deg - p.lat_deg) * R_EARTH_M
            de = math.radians(target.lon_deg - p.lon_deg) * R_EARTH_M * k
            heading = math.degrees(math.atan2(de, dn)) % 360.0
            pose = Pose(p.lat_deg + (target.lat_deg - p.lat_deg) * f, p.lon_deg + (target.lon_deg - p.lon_deg) * f,
                        p.alt_amsl_m + (target.alt_amsl_m - p.alt_amsl_m) * f, heading, self.speed_mps, 0.0)
        else:
            pose = p
        kw: dict[str, object] = {"pose": pose}
        if v.flight_mode == "MISSION" and horizontal_distance_m(pose, target) <= self.acceptance_m:
            nxt = v.mission_current_seq + 1
            if nxt >= len(self.mission):
                kw.update(mission_finished=True, flight_mode="HOLD")
                self._hold_target = self.mission[-1]
            else:
                kw.update(mission_current_seq=nxt)
        self._set(**kw)

    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0) -> None:
        self._check("upload_mission")
        if not points:
            raise AutopilotError("upload_mission: empty mission")
        self.calls.append(("upload_mission", (len(points), start, current_seq)))
        self.mission = list(points)
        kw: dict[str, object] = {"mission_total": len(points), "mission_current_seq": current_seq,
                                 "mission_finished": False}
        if start:
            kw["flight_mode"] = "MISSION"
        self._set(**kw)

    async def ensure_mission(self, points: Sequence[GeoPoint], current_seq: int, start: bool) -> bool:
        self._check("ensure_mission")
        same = self.mission == list(points)
        self.calls.append(("ensure_mission", (len(points), current_seq, start, same)))
        if not same:
            await self.upload_mission(points, start, current_seq)
            return False
        if self.vehicle.mission_current_seq != current_seq and self.vehicle.mission_current_seq < current_seq:
            self._set(mission_current_seq=current_seq)
        if start and self.vehicle.flight_mode != "MISSION":
            self._set(flight_mode="MISSION")
        return True

    async def download_mission(self) -> list[GeoPoint] | None:
        self._check("download_mission")
        self.calls.append(("download_mission", len(self.mission)))
        return list(self.mission)

    async def set_current_item(self, seq: int) -> None:
        self._check("set_current_item")
        if not 0 <= seq < len(self.mission):
            raise AutopilotError(f"set_current_item: seq {seq} outside the mission of {len(self.mission)} items")
        self.calls.append(("set_current_item", seq))
        self._set(mission_current_seq=seq, mission_finished=False)

    async def start_mission(self) -> None:
        self._check("start_mission")
        if not self.mission:
            raise AutopilotError("start_mission: no mission uploaded")
        self.calls.append(("start_mission", None))
        self._set(flight_mode="MISSION")

    async def hold(self, alt_amsl_m: float | None) -> None:
        self._check("hold")
        self.calls.append(("hold", alt_amsl_m))
        p = self.vehicle.pose
        if p is not None:
            self._hold_target = GeoPoint(p.lat_deg, p.lon_deg, p.alt_amsl_m if alt_amsl_m is None else alt_amsl_m)
        self._set(flight_mode="HOLD")

    async def return_to_launch(self) -> None:
        self._check("return_to_launch")
        self.calls.append(("return_to_launch", None))
        self._set(flight_mode="RETURN_TO_LAUNCH")

    async def close(self) -> None:
        self._closed = True
