"""Mission upload / download / flight and mode changes, with MAVSDK as the client."""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np
import pytest

from sil_testkit import HOME, first, mavsdk_client, waypoint_items

from shared.geo import LocalFrame

FRAME = LocalFrame(*HOME)


def lla(x_m: float, y_m: float, alt_m: float) -> tuple[float, float, float]:
    lat, lon, alt = FRAME.lla_from_map(np.array([[x_m, y_m, alt_m]]))
    return float(lat[0]), float(lon[0]), float(alt[0])


async def orbit_distances(sil, center_m, t0_s: float, t1_s: float) -> list[float]:
    """Horizontal distances of the aircraft from `center_m` sampled while t0 <= t_sim <= t1."""
    out = []
    while sil.t_sim_s <= t1_s:
        if sil.t_sim_s >= t0_s:
            s = sil.snapshot
            p = FRAME.map_from_lla(s.lat_deg, s.lon_deg, s.alt_amsl_m).reshape(3)
            out.append(float(np.hypot(*(p[:2] - center_m[:2]))))
        await asyncio.sleep(0.05)
    return out


def grid_points(n: int) -> list[tuple[float, float, float]]:
    return [lla(200.0 * (i % 25), 200.0 * (i // 25), 800.0 + (i % 7)) for i in range(n)]


def same_items(a, b) -> bool:
    keys = ("seq", "frame", "command", "current", "autocontinue", "x", "y", "mission_type")
    return all(getattr(a, k) == getattr(b, k) for k in keys) and all(
        math.isclose(getattr(a, k), getattr(b, k), abs_tol=1e-4)
        for k in ("param1", "param2", "param3", "param4", "z"))


async def test_upload_500_download_compare(make_sil, udp_port):
    sil = make_sil(udp_port)
    items = waypoint_items(grid_points(500), param2=30.0)
    async with mavsdk_client(udp_port) as c:
        t0 = time.perf_counter()
        await c.mr.upload_mission(items)
        upload_s = time.perf_counter() - t0
        back = await c.mr.download_mission()
    assert len(back) == 500
    assert all(same_items(a, b) for a, b in zip(items, back))
    assert upload_s < 2.0
    ev = sil.wait_for_event("mission_uploaded", 1.0)
    assert ev["count"] == 500 and ev["mission_type"] == "mission"


async def test_upload_under_5_percent_loss(make_sil, udp_port):
    """A lossy radio: the receiver's re-requests (PX4's, every 0.25 s) recover every loss.
    MAVSDK 4.1 gives up on its own rules (an item sent 5 times; its transfer timer) and, with
    PX4's timing, a 100-item upload at 20 % loss succeeded 1 time in 8 (10 %: 7 in 8, 5 %: 8 in
    8; measured, see bench/sil.py); the protocol itself recovers 20 % loss
    (test_protocol.test_500_items_under_20_percent_loss_sans_io)."""
    from shared.sil import LinkFaults
    from mavsdk.asyncio.plugins.mission_raw import MissionRawError
    sil = make_sil(udp_port, faults=LinkFaults(loss=0.05), seed=7)
    items = waypoint_items(grid_points(100))
    async with mavsdk_client(udp_port, timeout_s=15.0) as c:
        # a client retries once, as the onboard daemon does
        for attempt in range(2):
            try:
                await c.mr.upload_mission(items)
                break
            except MissionRawError:
                if attempt:
                    raise
        # MAVSDK's download retries on its own (slow) timer: compare without loss
        sil.set_link_faults(loss=0.0)
        back = await c.mr.download_mission()
    assert len(back) == 100 and all(same_items(a, b) for a, b in zip(items, back))
    assert sil.link_stats["dropped"]["rx"] > 0 and sil.link_stats["dropped"]["tx"] > 0


async def test_mission_flown_to_completion_x50(make_sil, udp_port):
    sil = make_sil(udp_port, speed=50.0)
    pts = [lla(2000.0, 0.0, 950.0), lla(2000.0, 2000.0, 1000.0), lla(0.0, 2000.0, 950.0)]
    items = waypoint_items(pts)
    async with mavsdk_client(udp_port) as c:
        from mavsdk.asyncio.plugins.telemetry import FlightMode
        await c.mr.upload_mission(items)
        await c.mr.start_mission()
        assert await first(c.tel.subscribe_flight_mode(), pred=lambda m: m == FlightMode.MISSION)
        progress = await first(c.mr.subscribe_mission_progress(), timeout_s=40.0,
                               pred=lambda p: p.current == p.total == 3)
        assert progress.total == 3
        for _ in range(50):
            if await c.mr.is_mission_finished():
                break
            await asyncio.sleep(0.1)
        assert await c.mr.is_mission_finished()
    reached = [e["seq"] for e in sil.events("item_reached")]
    assert reached == [0, 1, 2]
    assert sil.events("mission_started") and sil.events("mission_finished")
    # afterwards it loiters around the last waypoint (500 m orbit entered from its centre:
    # the first loop overshoots to about 1060 m, see test_navigator)
    end = FRAME.map_from_lla(*pts[-1]).reshape(3)
    t_end = sil.events("mission_finished")[0]["t_sim_s"]
    dists = await orbit_distances(sil, end, t_end, t_end + 150.0)
    assert len(dists) > 5 and max(dists) < 1150.0, dists
    assert sil.mode == "AUTO.MISSION"


async def test_mode_changes_hold_rtl_mission(make_sil, udp_port):
    from mavsdk.asyncio.plugins.telemetry import FlightMode
    sil = make_sil(udp_port, speed=5.0)
    async with mavsdk_client(udp_port) as c:
        await c.mr.upload_mission(waypoint_items([lla(3000.0, 0.0, 900.0),
                                                  lla(3000.0, 3000.0, 900.0)]))
        await c.mr.start_mission()
        await first(c.tel.subscribe_flight_mode(), pred=lambda m: m == FlightMode.MISSION)
        await c.act.return_to_launch()
        await first(c.tel.subscribe_flight_mode(),
                    pred=lambda m: m == FlightMode.RETURN_TO_LAUNCH)
        await c.act.hold()
        await first(c.tel.subscribe_flight_mode(), pred=lambda m: m == FlightMode.HOLD)
        await c.mr.start_mission()
        await first(c.tel.subscribe_flight_mode(), pred=lambda m: m == FlightMode.MISSION)
        await c.mr.set_current_mission_item(1)
        prog = await first(c.mr.subscribe_mission_progress(), pred=lambda p: p.current == 1)
        assert prog.total == 2
        # goto_location = hold + DO_REPOSITION: loiter at the given point
        tgt = lla(-1500.0, 1500.0, 1000.0)
        await c.act.goto_location(tgt[0], tgt[1], tgt[2], 0.0)
        await first(c.tel.subscribe_flight_mode(), pred=lambda m: m == FlightMode.HOLD)
    modes = [e["mode"] for e in sil.events("mode_changed")]
    assert modes == ["AUTO.MISSION", "AUTO.RTL", "AUTO.LOITER", "AUTO.MISSION", "AUTO.LOITER"]
    assert sil.events("reposition")


async def test_rtl_returns_home_and_loiters(make_sil, udp_port):
    # start 2 km north-east of home at 700 m AMSL (300 m above home): RTL climbs to max(700, 550)
    start = lla(1500.0, 1500.0, 700.0)
    sil = make_sil(udp_port, speed=100.0, start_lat_deg=start[0], start_lon_deg=start[1],
                   start_alt_amsl_m=700.0, start_heading_deg=45.0)
    async with mavsdk_client(udp_port) as c:
        await c.act.return_to_launch()
        ev = await sil.wait_for_event_async("rtl_home", 30.0)
        dists = await orbit_distances(sil, np.zeros(3), ev["t_sim_s"] + 200.0,
                                      ev["t_sim_s"] + 260.0)
        pos = await c.tel.position()
    assert len(dists) > 5 and all(400.0 < d < 600.0 for d in dists), dists
    # returned at max(current 700, home 400 + RTL_RETURN_ALT 150), loiters at home + RTL_DESCEND_ALT
    assert abs(pos.absolute_altitude_m - 550.0) < 5.0
    assert sil.mode == "AUTO.RTL"


@pytest.mark.parametrize("bad", ["not-an-item"])
async def test_mavsdk_refuses_bad_list_before_sending(make_sil, udp_port, bad):
    """MAVSDK itself rejects inconsistent lists; the SIL keeps its (empty) mission."""
    from mavsdk.asyncio.plugins.mission_raw import MissionRawError
    sil = make_sil(udp_port)
    items = waypoint_items(grid_points(3))
    items[1].current = 1    # two current items
    async with mavsdk_client(udp_port) as c:
        with pytest.raises(MissionRawError):
            await c.mr.upload_mission(items)
        assert await c.mr.download_mission() == []
    assert not sil.events("mission_uploaded")
