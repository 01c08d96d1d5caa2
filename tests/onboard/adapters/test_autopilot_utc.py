"""UTC from the autopilot (issue 18.5): MavsdkAutopilot reads SYSTEM_TIME through MAVSDK and
tolerates its absence. A minimal MAVLink autopilot (pymavlink): HEARTBEAT plus, optionally,
SYSTEM_TIME; the SIL (which sends no SYSTEM_TIME) is the absent case of every other SIL test."""

from __future__ import annotations

import asyncio
import threading
import time

import pytest
from test_autopilot_contract import running

pytestmark = pytest.mark.timeout(90)


def _autopilot_peer(port: int, unix_us: list[int | None], stop: threading.Event) -> threading.Thread:
    """Sends HEARTBEAT and, while ``unix_us[0]`` is not None, SYSTEM_TIME with that UTC (0: no fix)."""
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import common as mav

    def run() -> None:
        m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1)
        t0 = time.monotonic()
        while not stop.is_set():
            m.mav.heartbeat_send(mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_PX4, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                 0, mav.MAV_STATE_ACTIVE)
            us = unix_us[0]
            if us is not None:
                m.mav.system_time_send(us + int((time.monotonic() - t0) * 1e6) if us else 0,
                                       int((time.monotonic() - t0) * 1000))
            stop.wait(0.2)
        m.close()
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def adapter(port: int):
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    return running(MavsdkAutopilot(f"udpin://127.0.0.1:{port}", first_autopilot_timeout_s=5))


async def test_system_time_becomes_the_utc_sample(udp_port) -> None:
    gps_us = (time.time_ns() - 3 * 365 * 86_400 * 10**9) // 1000        # any plausible UTC, not our clock
    stop = threading.Event()
    peer = _autopilot_peer(udp_port, [gps_us], stop)
    try:
        async with adapter(udp_port) as ap:
            end = time.monotonic() + 30
            while ap.utc_sample is None and time.monotonic() < end:
                await asyncio.sleep(0.1)
            assert ap.utc_sample is not None, "no SYSTEM_TIME through MAVSDK"
            utc_ns, at_mono = ap.utc_sample
            assert abs(utc_ns - gps_us * 1000) < 60 * 10**9 and at_mono <= time.monotonic_ns()
    finally:
        stop.set()
        peer.join(5)


async def test_no_gps_fix_leaves_none_until_a_fix(udp_port) -> None:
    stop = threading.Event()
    utc: list[int | None] = [0]                                        # SYSTEM_TIME with time_unix_usec 0
    peer = _autopilot_peer(udp_port, utc, stop)
    try:
        async with adapter(udp_port) as ap:
            await asyncio.sleep(6.0)
            assert ap.utc_sample is None
            utc[0] = time.time_ns() // 1000                           # the GPS gets its fix
            end = time.monotonic() + 30
            while ap.utc_sample is None and time.monotonic() < end:
                await asyncio.sleep(0.1)
            assert ap.utc_sample is not None
    finally:
        stop.set()
        peer.join(5)
