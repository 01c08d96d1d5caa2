"""Telemetry scheduling: simulation-time rates, wall-time caps, SET_MESSAGE_INTERVAL."""

from __future__ import annotations

import asyncio

import pytest

from sil_testkit import mavsdk_client

from shared.sil import SilError
from shared.sil.mavlink import mavlink2 as M
from shared.sil.telemetry import TelemetryScheduler


def count_sends(sched: TelemetryScheduler, name: str, speed: float, wall_s: float,
                loop_dt_s: float = 0.001) -> int:
    n, t = 0, 0.0
    while t < wall_s:
        n += name in sched.due(t * speed, t)
        t += loop_dt_s
    return n


def test_rates_are_simulation_time():
    sched = TelemetryScheduler({"ATTITUDE": 10.0}, max_wall_rate_hz=0.0)
    assert count_sends(sched, "ATTITUDE", speed=5.0, wall_s=2.0) == pytest.approx(100, abs=2)


def test_wall_rate_cap():
    sched = TelemetryScheduler({"ATTITUDE": 10.0}, max_wall_rate_hz=50.0)
    # x50: 500 msgs per wall second wanted, 50 sent
    assert count_sends(sched, "ATTITUDE", speed=50.0, wall_s=2.0) == pytest.approx(100, abs=3)


def test_set_message_interval_semantics():
    sched = TelemetryScheduler({"ATTITUDE": 10.0, "VFR_HUD": 4.0})
    assert sched.set_interval_us(M.MAVLINK_MSG_ID_ATTITUDE, 500000)
    assert sched.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == 500000
    assert sched.set_interval_us(M.MAVLINK_MSG_ID_ATTITUDE, -1)
    assert sched.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == -1
    assert sched.set_interval_us(M.MAVLINK_MSG_ID_ATTITUDE, 0)          # back to default
    assert sched.interval_us(M.MAVLINK_MSG_ID_ATTITUDE) == 100000
    assert not sched.set_interval_us(12345, 1000)
    with pytest.raises(SilError, match="telemetry stream"):
        sched.set_rate("NOPE", 1.0)


async def test_link_cut_disconnects_mavsdk_and_restore_reconnects(make_sil, udp_port):
    sil = make_sil(udp_port, speed=10.0)
    async with mavsdk_client(udp_port) as c:
        states = c.system.is_connected_state()

        async def next_state(want: bool) -> None:
            async for s in states:
                if s is want:
                    return

        sil.apply_fault("cut")
        await asyncio.wait_for(next_state(False), 6.0)       # MAVSDK: 3 s without HEARTBEAT
        sil.apply_fault("restore")
        await asyncio.wait_for(next_state(True), 3.0)
        await states.aclose()
        assert sil.link_stats["dropped"]["tx"] > 0
