"""MAVSDK discovers the SIL as a PX4 fixed wing and receives every telemetry stream."""

from __future__ import annotations

import asyncio
import math

from sil_testkit import HOME, START, first, mavsdk_client


async def test_discovery_and_every_stream(make_sil, udp_port):
    from mavsdk.asyncio.plugins.telemetry import FixType, FlightMode, LandedState

    make_sil(udp_port, speed=5.0)
    async with mavsdk_client(udp_port) as c:
        assert await c.system.is_connected()
        pos = await first(c.tel.subscribe_position())
        assert abs(pos.latitude_deg - START[0]) < 0.02 and abs(pos.longitude_deg - START[1]) < 0.03
        assert abs(pos.absolute_altitude_m - START[2]) < 5.0
        assert abs(pos.relative_altitude_m - (START[2] - HOME[2])) < 5.0
        assert await first(c.tel.subscribe_flight_mode()) == FlightMode.HOLD
        assert await first(c.tel.subscribe_armed()) is True
        assert await first(c.tel.subscribe_in_air()) is True
        assert await first(c.tel.subscribe_landed_state()) == LandedState.IN_AIR
        att = await first(c.tel.subscribe_attitude_euler())
        assert math.isfinite(att.roll_deg) and abs(att.roll_deg) <= 6.01  # roll limit pi/30
        vel = await first(c.tel.subscribe_velocity_ned())
        assert 15.0 < math.hypot(vel.north_m_s, vel.east_m_s) < 30.0
        fw = await first(c.tel.subscribe_fixedwing_metrics())
        assert abs(fw.airspeed_m_s - 22.0) < 0.5
        bat = await first(c.tel.subscribe_battery())
        assert 0.9 < bat.remaining_percent <= 100.0 and 22.0 < bat.voltage_v < 25.3
        gps = await first(c.tel.subscribe_gps_info())
        assert gps.fix_type == FixType.FIX_3D and gps.num_satellites > 0
        raw = await first(c.tel.subscribe_raw_gps())
        assert abs(raw.latitude_deg - pos.latitude_deg) < 0.01
        home = await first(c.tel.subscribe_home(), timeout_s=8.0)
        assert abs(home.latitude_deg - HOME[0]) < 1e-6 and abs(home.absolute_altitude_m - HOME[2]) < 0.01
        health = await first(c.tel.subscribe_health(), pred=lambda h: h.is_home_position_ok)
        assert health.is_global_position_ok and health.is_gyrometer_calibration_ok
        heading = await first(c.tel.subscribe_heading())
        assert 0.0 <= heading.heading_deg < 360.0
        # STATUSTEXT: a mode change is announced
        texts = c.tel.subscribe_status_text()
        waiter = asyncio.ensure_future(first(texts, pred=lambda t: "AUTO.RTL" in t.text))
        await asyncio.sleep(0.1)
        await c.act.return_to_launch()
        assert "AUTO.RTL" in (await waiter).text
