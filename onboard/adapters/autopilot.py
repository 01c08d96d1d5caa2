"""The autopilot role and its in-process fake.

`Autopilot` (protocol) is what the services use; `MavsdkAutopilot` (``mavsdk_autopilot.py``)
is the real adapter and `FakeAutopilot` below a kinematic stand-in with the same contract (one
contract suite runs over both, the real one against the SIL):

- ``await run()`` connects and keeps the connection (reconnecting) until cancelled; it updates
  ``vehicle`` (a `VehicleState`) and sets ``updated`` (an `asyncio.Event`) on every change.
- ``upload_mission(points, start, current_seq)`` replaces the mission with one NAV_WAYPOINT per
  point (MAV_FRAME_GLOBAL_INT = 5, altitude AMSL), sets the current item (always, explicitly:
  PX4 keeps the index of an identical mission) and, with ``start``, switches to AUTO.MISSION. A
  failed transfer (a lost final MISSION_ACK, a timeout) is verified by downloading the mission:
  the same items (positions and checksum) count as uploaded. ``ensure_mission`` keeps an
  identical mission already on the autopilot (only re-sets current item / mode) and returns
  True, else uploads and returns False.
- ``download_mission()`` reads the mission on board: its NAV_WAYPOINT positions ([] for none),
  None when it holds items that are not absolute global waypoints (not a mission the core can fly
  again as it is); a failed transfer raises.
- ``set_current_item(seq)`` makes ``seq`` the current item of the uploaded mission. The current
  item is always the caller's choice (the mission core decides it); adapters never pick one.
- ``hold(alt_amsl_m)`` loiters here (at ``alt_amsl_m`` if given); ``start_mission(seq)`` flies
  the mission from item ``seq`` (set first: PX4 does not fly a finished mission again on
  entering Mission mode); ``return_to_launch()`` is the autopilot's own RTL.
- Mode changes take ``expect_mode``: when the autopilot is in another mode than that (and than
  the target, and than the mode the adapter's own last mode change set: the core may decide
  before that one is reported), it switched on its own since the core decided, and the call
  raises `ModeTakenError` without touching the mode (None: change it whatever it is).
- ``read_params(names)`` / ``set_params(values)`` -> the values the autopilot reports (names it
  does not have are left out); ``send_status_text(severity, text)`` tells the operator
  (STATUSTEXT, MAV_SEVERITY name).
- ``vehicle`` also carries the GPS fix, the autopilot's clock (``autopilot_time_ms``), the
  battery and the autopilot's latest warning text (fault detection in `onboard.core.mission.faults`).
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
from onboard.errors import AutopilotError, ModeTakenError  # noqa: F401  (re-exported)


def check_mode(name: str, expect_mode: str | None, target: str, current: str, own: str | None) -> None:
    """Raise `ModeTakenError` when ``current`` is neither ``expect_mode`` nor ``target`` nor
    ``own`` (the mode the adapter last set itself)."""
    if expect_mode is not None and current not in (expect_mode, target, own, "UNKNOWN"):
        raise ModeTakenError(f"{name}: the autopilot switched to {current} on its own (the daemon saw "
                             f"{expect_mode}); its mode is left alone", current)


#: the Twin Stratos airframe's parameter values (`shared.sil.params.airframe_defaults`, PX4 defaults else)
AIRFRAME_PARAMS: dict[str, float] = {"NAV_LOITER_RAD": 500.0, "NAV_ACC_RAD": 50.0, "FW_AIRSPD_TRIM": 22.0,
                                     "NAV_DLL_ACT": 0.0, "COM_DLL_EXCEPT": 0.0, "COM_DL_LOSS_T": 10.0,
                                     "GF_ACTION": 2.0, "RTL_RETURN_ALT": 150.0}


class Autopilot(Protocol):
    vehicle: VehicleState
    updated: asyncio.Event
    utc_sample: tuple[int, int] | None

    async def run(self) -> None: ...
    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0,
                             expect_mode: str | None = None) -> None: ...
    async def ensure_mission(self, points: Sequence[GeoPoint], current_seq: int, start: bool) -> bool: ...
    async def download_mission(self) -> list[GeoPoint] | None: ...
    async def set_current_item(self, seq: int) -> None: ...
    async def start_mission(self, seq: int = 0, expect_mode: str | None = None) -> None: ...
    async def hold(self, alt_amsl_m: float | None, expect_mode: str | None = None) -> None: ...
    async def return_to_launch(self, expect_mode: str | None = None) -> None: ...
    async def read_params(self, names: Sequence[str]) -> dict[str, float]: ...
    async def set_params(self, values: Sequence[tuple[str, float]]) -> dict[str, float]: ...
    async def send_status_text(self, severity: str, text: str) -> None: ...
    async def close(self) -> None: ...


class FakeAutopilot:
    """A kinematic autopilot: flies straight at ``speed_mps`` towards the current item.

    ``connected`` can be toggled by tests (``set_connected``), a reboot simulated (``restart``),
    and so can what the autopilot does on its own (``switch_mode``: a failsafe or an operator;
    ``freeze``: telemetry stops moving).
    Time runs at ``time_scale`` x wall time in steps of ``1 / rate_hz`` wall seconds. A finished
    mission stays in Mission mode, loitering at its last item, as PX4's does. Every call is
    recorded in ``calls``; STATUSTEXT sent in ``texts``; parameters in ``params``.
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
        self.params: dict[str, float] = dict(AIRFRAME_PARAMS)
        self.texts: list[tuple[str, str]] = []
        self.frozen = False
        self._own_mode: str | None = None                    # the mode the last mode change set
        self._t_ms = 0.0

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
        self._t_ms, self._own_mode = 0.0, None             # a new boot: its clock starts again
        self._set(flight_mode="HOLD", mission_finished=False, autopilot_restarts=v.autopilot_restarts + 1,
                  mission_total=len(self.mission), mission_current_seq=v.mission_current_seq if keep_mission else -1)

    def switch_mode(self, mode: str) -> None:
        """The autopilot changes mode on its own (a failsafe, an operator in the ground station)."""
        self._set(flight_mode=mode)

    def freeze(self, frozen: bool = True) -> None:
        """Telemetry stops changing (the autopilot's clock too), as a hung autopilot link does."""
        self.frozen = frozen

    def _check(self, name: str, failable: bool = True) -> None:
        """Closed / disconnected raise; ``fail_next`` fails the next mission or mode call."""
        if self._closed:
            raise AutopilotError(f"{name}: autopilot closed")
        if not self.vehicle.connected:
            raise AutopilotError(f"{name}: autopilot not connected")
        if self.fail_next and failable:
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
        if v.pose is None or self.frozen:
            return
        self._t_ms += dt_s * 1000.0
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
        kw: dict[str, object] = {"pose": pose, "autopilot_time_ms": int(self._t_ms)}
        if v.flight_mode == "MISSION" and horizontal_distance_m(pose, target) <= self.acceptance_m:
            nxt = v.mission_current_seq + 1
            if nxt >= len(self.mission):
                kw.update(mission_finished=True)             # PX4: stays in Mission, loiters there
            else:
                kw.update(mission_current_seq=nxt)
        self._set(**kw)

    async def upload_mission(self, points: Sequence[GeoPoint], start: bool, current_seq: int = 0,
                             expect_mode: str | None = None) -> None:
        self._check("upload_mission")
        if not points:
            raise AutopilotError("upload_mission: empty mission")
        self.calls.append(("upload_mission", (len(points), start, current_seq)))
        self.mission = list(points)
        self._set(mission_total=len(points), mission_current_seq=current_seq, mission_finished=False)
        if start:
            check_mode("upload_mission", expect_mode, "MISSION", self.vehicle.flight_mode, self._own_mode)
            self._set(flight_mode="MISSION")
            self._own_mode = "MISSION"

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
            self._own_mode = "MISSION"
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

    async def start_mission(self, seq: int = 0, expect_mode: str | None = None) -> None:
        self._check("start_mission")
        if not self.mission:
            raise AutopilotError("start_mission: no mission uploaded")
        check_mode("start_mission", expect_mode, "MISSION", self.vehicle.flight_mode, self._own_mode)
        self.calls.append(("start_mission", seq))
        self._set(mission_current_seq=min(max(seq, 0), len(self.mission) - 1), mission_finished=False,
                  flight_mode="MISSION")
        self._own_mode = "MISSION"

    async def hold(self, alt_amsl_m: float | None, expect_mode: str | None = None) -> None:
        self._check("hold")
        check_mode("hold", expect_mode, "HOLD", self.vehicle.flight_mode, self._own_mode)
        self.calls.append(("hold", alt_amsl_m))
        p = self.vehicle.pose
        if p is not None:
            self._hold_target = GeoPoint(p.lat_deg, p.lon_deg, p.alt_amsl_m if alt_amsl_m is None else alt_amsl_m)
        self._set(flight_mode="HOLD")
        self._own_mode = "HOLD"

    async def return_to_launch(self, expect_mode: str | None = None) -> None:
        self._check("return_to_launch")
        check_mode("return_to_launch", expect_mode, "RETURN_TO_LAUNCH", self.vehicle.flight_mode, self._own_mode)
        self.calls.append(("return_to_launch", None))
        self._set(flight_mode="RETURN_TO_LAUNCH")
        self._own_mode = "RETURN_TO_LAUNCH"

    async def read_params(self, names: Sequence[str]) -> dict[str, float]:
        self._check("read_params", failable=False)
        self.calls.append(("read_params", tuple(names)))
        return {n: self.params[n] for n in names if n in self.params}

    async def set_params(self, values: Sequence[tuple[str, float]]) -> dict[str, float]:
        self._check("set_params", failable=False)
        self.calls.append(("set_params", tuple(values)))
        for name, value in values:
            self.params[name] = float(value)
        return {n: self.params[n] for n, _ in values if n in self.params}

    async def send_status_text(self, severity: str, text: str) -> None:
        self._check("send_status_text", failable=False)
        self.texts.append((severity, text))

    async def close(self) -> None:
        self._closed = True
