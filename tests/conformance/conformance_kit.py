"""Helpers of the conformance suite (imported by name): the SIL where MAVSDK-Python's examples
fly, the MAVSDK-Python `System` surface over MAVSDK 4, and simulation-time waits.

MAVSDK-Python's examples (github.com/mavlink/MAVSDK-Python, examples/) target a PX4 SITL at
Zurich (home 47.397742, 8.5455939, 488.8 m AMSL) through the gRPC `System()` API. MAVSDK 4 is a
native binding with other names; `Drone` maps the few names the examples use
(`drone.telemetry.position()` -> `TelemetryAsync.subscribe_position()`,
`drone.core.connection_state()`, ...) so each example's body can be followed step by step.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import AsyncIterator
from typing import Any

from sil import SilAutopilot, SilConfig
from sil_testkit import first  # noqa: F401  (re-exported for the tests)

HOME = (47.397742, 8.5455939, 488.8)           # the examples' plannedHomePosition
START = (47.397742, 8.5455939, 548.8, 0.0)     # a fixed wing already flying, 60 m above home


def sil_config(port: int, **overrides: Any) -> SilConfig:
    kw: dict[str, Any] = dict(link=f"udpout:127.0.0.1:{port}", home_lat_deg=HOME[0],
                              home_lon_deg=HOME[1], home_alt_amsl_m=HOME[2],
                              start_lat_deg=START[0], start_lon_deg=START[1],
                              start_alt_amsl_m=START[2], start_heading_deg=START[3], speed=50.0)
    kw.update(overrides)
    return SilConfig(**kw)


@contextlib.contextmanager
def running_sil(port: int, **overrides: Any) -> Any:
    sil = SilAutopilot(sil_config(port, **overrides)).start()
    try:
        yield sil
    finally:
        sil.close()
        assert sil.error is None, sil.error


async def sim_sleep(sil: SilAutopilot, seconds: float, timeout_s: float = 60.0) -> None:
    """The examples' `asyncio.sleep(s)`, in simulation time (the SIL runs faster than real time)."""
    end = sil.t_sim_s + seconds
    deadline = time.monotonic() + timeout_s
    while sil.t_sim_s < end:
        if time.monotonic() > deadline:
            raise TimeoutError(f"simulation did not advance {seconds} s in {timeout_s} s")
        await asyncio.sleep(0.02)


class _Subscriptions:
    """`plugin.name()` -> `plugin.subscribe_name()`; other attributes pass through."""

    def __init__(self, plugin: Any) -> None:
        self._plugin = plugin

    def __getattr__(self, name: str) -> Any:
        sub = getattr(self._plugin, f"subscribe_{name}", None)
        return sub if sub is not None else getattr(self._plugin, name)


class _ConnectionState:
    def __init__(self, connected: bool) -> None:
        self.is_connected = connected


class _Core:
    def __init__(self, system: Any) -> None:
        self._system = system

    async def connection_state(self) -> AsyncIterator[_ConnectionState]:
        """The current state first (gRPC MAVSDK replays it; MAVSDK 4 reports changes only)."""
        yield _ConnectionState(await self._system.is_connected())
        async for c in self._system.is_connected_state():
            yield _ConnectionState(bool(c))


class Drone:
    """The MAVSDK-Python `System` surface the examples use, over one MAVSDK 4 system."""

    def __init__(self, system: Any) -> None:
        from mavsdk.asyncio.plugins.action import ActionAsync
        from mavsdk.asyncio.plugins.geofence import GeofenceAsync
        from mavsdk.asyncio.plugins.mission import MissionAsync
        from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
        from mavsdk.asyncio.plugins.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

        self.system = system
        self._plugins = [TelemetryAsync(system), MissionAsync(system), MissionRawAsync(system),
                         ActionAsync(system), GeofenceAsync(system), ParamAsync(system)]
        tel, mission, mission_raw, action, geofence, param = self._plugins
        self.telemetry = _Subscriptions(tel)
        self.mission = _Subscriptions(mission)
        self.mission_raw = _Subscriptions(mission_raw)
        self.action = action
        self.geofence = geofence
        self.param = param
        self.core = _Core(system)

    def destroy(self) -> None:
        for p in self._plugins:
            with contextlib.suppress(Exception):
                p.destroy()


@contextlib.asynccontextmanager
async def connect(port: int, timeout_s: float = 10.0) -> AsyncIterator[Drone]:
    """`drone = System(); await drone.connect("udp://:PORT")` of the examples (a ground station)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=timeout_s)
        assert system is not None, "no autopilot discovered"
        drone = Drone(system)
        try:
            yield drone
        finally:
            drone.destroy()


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Equirectangular distance (m), enough for a few km."""
    k = math.pi / 180.0 * 6371000.0
    return math.hypot((lat2 - lat1) * k, (lon2 - lon1) * k * math.cos(math.radians(lat1)))
