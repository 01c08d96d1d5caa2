"""One contract suite over FakeAutopilot and MavsdkAutopilot (against the SIL autopilot on UDP)."""

from __future__ import annotations

import asyncio
import contextlib

import pytest

from shared.plan import GeoPoint, Pose
from onboard.adapters.autopilot import AutopilotError, FakeAutopilot

LAT, LON, ALT = 49.7, 19.2, 900.0


def route(n: int = 4, spacing_deg: float = 0.02) -> list[GeoPoint]:
    return [GeoPoint(LAT, LON + (i + 1) * spacing_deg, ALT + 10 * i) for i in range(n)]   # straight ahead, items km apart (R_min 469 m)


@contextlib.asynccontextmanager
async def running(ap):
    task = asyncio.ensure_future(ap.run())
    try:
        yield ap
    finally:
        await ap.close()
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


async def until(pred, timeout_s: float = 20.0, what: str = "") -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while not pred():
        if loop.time() > end:
            raise AssertionError(f"timed out waiting for {what}")
        await asyncio.sleep(0.05)


@pytest.fixture(params=["fake", "mavsdk"])
async def autopilot(request, udp_port):
    if request.param == "fake":
        ap = FakeAutopilot(Pose(LAT, LON, ALT, 90.0, 22.0), time_scale=100.0)
        async with running(ap):
            yield ap, None
        return
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                 home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON, start_alt_amsl_m=ALT,
                                 start_heading_deg=90, speed=50, heartbeat_hz=5)).start()
    try:
        ap = MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)
        async with running(ap):
            yield ap, sil
    finally:
        await asyncio.to_thread(sil.close)


async def test_connects_with_pose(autopilot) -> None:
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection and pose")
    p = ap.vehicle.pose
    assert abs(p.lat_deg - LAT) < 0.01 and abs(p.alt_amsl_m - ALT) < 50


async def test_upload_start_progress_and_ensure(autopilot) -> None:
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    pts = route()
    await ap.upload_mission(pts, start=True)
    await until(lambda: ap.vehicle.flight_mode == "MISSION" and ap.vehicle.mission_total == 4, what="mission mode")
    await until(lambda: ap.vehicle.mission_current_seq >= 1, timeout_s=30, what="first item reached")
    assert await ap.ensure_mission(pts, ap.vehicle.mission_current_seq, start=True) is True
    other = route(3, 0.015)
    assert await ap.ensure_mission(other, 0, start=True) is False
    await until(lambda: ap.vehicle.mission_total == 3, what="replaced mission")


async def test_ensure_after_restart_keeps_the_autopilots_progress(udp_port) -> None:
    """A daemon restarted mid-mission with a stale saved seq must not send the aircraft back to a
    waypoint it already passed: ensure_mission waits for the autopilot's MISSION_CURRENT first."""
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                 home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON, start_alt_amsl_m=ALT,
                                 start_heading_deg=90, speed=50, heartbeat_hz=5)).start()
    pts = route(8, 0.01)
    try:
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)) as ap:
            await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
            await ap.upload_mission(pts, start=True)
            await until(lambda: ap.vehicle.mission_current_seq >= 2, timeout_s=30, what="item 2 current")
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)) as ap2:
            await until(lambda: ap2.vehicle.connected, what="reconnection")
            assert await ap2.ensure_mission(pts, 1, start=True) is True      # saved seq 1 < the autopilot's
            assert ap2.vehicle.mission_current_seq >= 2
        # only the upload set its item (always explicitly); the ensure did not send it back
        assert {e["seq"] for e in sil.events("current_set")} == {0}, sil.events("current_set")
    finally:
        await asyncio.to_thread(sil.close)


async def test_upload_starts_at_the_item_it_is_given(udp_port) -> None:
    """The adapter carries out the core's choice of the first item (`goals.first_item`: here the
    aircraft has passed the path's first 3 points) and chooses nothing itself: item 0 is never
    flown to."""
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                 home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON, start_alt_amsl_m=ALT,
                                 start_heading_deg=90, speed=10, heartbeat_hz=5,
                                 park_until_mission=True)).start()     # held at LAT, LON heading east
    pts = [GeoPoint(LAT, LON + (k - 3) * 0.002, ALT) for k in range(20)]   # 3 points behind, ~145 m apart
    try:
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)) as ap:
            await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
            await ap.upload_mission(pts, start=True, current_seq=3)
            await until(lambda: ap.vehicle.flight_mode == "MISSION", what="mission")
            await ap.set_current_item(5)
            await until(lambda: ap.vehicle.mission_current_seq == 5, what="item 5 current")
        # MAVSDK may resend the set-current when the autopilot's answer is slow (seen under
        # load: [3, 3]); every request must be one the caller made
        sets = [e["seq"] for e in sil.events("current_set")]
        assert sets and set(sets) == {3, 5} and sets.index(5) > sets.index(3), sets
        assert 0 not in [e["seq"] for e in sil.events("item_reached")]
    finally:
        await asyncio.to_thread(sil.close)


async def test_download_mission(autopilot) -> None:
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    assert await ap.download_mission() == []
    pts = route()
    await ap.upload_mission(pts, start=False)
    got = await ap.download_mission()
    assert len(got) == len(pts)
    assert all(abs(a.lat_deg - b.lat_deg) < 1e-7 and abs(a.lon_deg - b.lon_deg) < 1e-7
               and abs(a.alt_amsl_m - b.alt_amsl_m) < 0.01 for a, b in zip(got, pts))


async def test_mission_finished_when_every_item_reached_is_lost(autopilot) -> None:
    """No MISSION_ITEM_REACHED reaches the adapter (nor PX4's repeats): the finished mission is
    still seen, from MISSION_CURRENT's mission_state COMPLETE."""
    ap, sil = autopilot
    if sil is None:
        pytest.skip("a MAVLink fault: the SIL only")
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    sil.apply_fault("drop-item-reached")
    await ap.upload_mission(route(3), start=True)
    await until(lambda: ap.vehicle.mission_finished, timeout_s=40, what="the finished mission")
    assert ap.vehicle.mission_current_seq == 2 and sil.events("mission_finished")
    assert sil.events("item_reached_dropping") and ap.vehicle.flight_mode == "MISSION"


async def test_set_current_item(autopilot) -> None:
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    await ap.upload_mission(route(), start=True)
    await until(lambda: ap.vehicle.flight_mode == "MISSION" and ap.vehicle.mission_total == 4, what="mission")
    await ap.set_current_item(2)
    await until(lambda: ap.vehicle.mission_current_seq == 2, what="item 2 current")


async def test_hold_and_rtl(autopilot) -> None:
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    await ap.upload_mission(route(), start=True)
    await until(lambda: ap.vehicle.flight_mode == "MISSION", what="mission")
    await ap.hold(None)
    await until(lambda: ap.vehicle.flight_mode == "HOLD", what="hold")
    await ap.start_mission()
    await until(lambda: ap.vehicle.flight_mode == "MISSION", what="resume")
    await ap.return_to_launch()
    await until(lambda: ap.vehicle.flight_mode == "RETURN_TO_LAUNCH", what="rtl")


async def test_expect_mode_allows_the_adapters_own_change_not_yet_seen_by_the_core(autopilot) -> None:
    """hold then resume in quick succession: the core decided the start while it still saw
    MISSION, the autopilot is in HOLD by the adapter's own hold: not a foreign mode change."""
    ap, _ = autopilot
    await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
    await ap.upload_mission(route(), start=True)
    await until(lambda: ap.vehicle.flight_mode == "MISSION", what="mission")
    await ap.hold(None, expect_mode="MISSION")
    await until(lambda: ap.vehicle.flight_mode == "HOLD", what="hold")
    await ap.start_mission(1, expect_mode="MISSION")
    await until(lambda: ap.vehicle.flight_mode == "MISSION", what="resume")


async def test_expect_mode_refuses_over_a_mode_the_autopilot_chose() -> None:
    """PX4 switched to RTL on its own (a failsafe): a start decided on MISSION is refused
    with the autopilot's mode, and the mode is left alone."""
    from onboard.adapters.autopilot import ModeTakenError
    ap = FakeAutopilot(Pose(LAT, LON, ALT, 90.0, 22.0), time_scale=100.0)
    async with running(ap):
        await ap.upload_mission(route(), start=True)
        ap.switch_mode("RETURN_TO_LAUNCH")
        with pytest.raises(ModeTakenError, match="RETURN_TO_LAUNCH on its own") as exc:
            await ap.start_mission(1, expect_mode="MISSION")
        assert exc.value.mode == "RETURN_TO_LAUNCH" == ap.vehicle.flight_mode


async def test_not_connected_raises() -> None:
    ap = FakeAutopilot(Pose(LAT, LON, ALT, 0.0), connected=False)
    with pytest.raises(AutopilotError, match="not connected"):
        await ap.upload_mission(route(), start=True)
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    m = MavsdkAutopilot("udpin://127.0.0.1:9")
    with pytest.raises(AutopilotError, match="upload_mission: autopilot not connected"):
        await m.upload_mission(route(), start=True)
    await m.close()
    await m.close()


def test_downloaded_items_that_are_not_absolute_waypoints_are_none() -> None:
    import copy
    from onboard.adapters.mavsdk_autopilot import mission_items, mission_points

    def replace(item, **kw):
        c = copy.copy(item)
        for k, v in kw.items():
            setattr(c, k, v)
        return c
    items = mission_items(route(3))
    got = mission_points(items)
    assert mission_points([]) == [] and len(got) == 3
    assert all(abs(a.lon_deg - b.lon_deg) < 1e-7 and a.alt_amsl_m == b.alt_amsl_m for a, b in zip(got, route(3)))
    assert mission_points([*items[:2], replace(items[2], command=178)]) is None        # DO_CHANGE_SPEED
    assert mission_points([*items[:2], replace(items[2], frame=6)]) is None            # relative altitude
    assert mission_points([*items[:2], replace(items[2], x=95 * 10**7)]) is None       # latitude 95


def test_boot_time_going_back_is_a_restart() -> None:
    from onboard.adapters.mavsdk_autopilot import MAX_FIELDS_JSON, boot_ms_of, rebooted
    assert boot_ms_of('{"message_id":2,"time_boot_ms":24199,"time_unix_usec":1}') == 24199
    for bad in ('{"time_boot_ms":-1}', '{"time_boot_ms":true}', '[1]', 'not json', '{}',
                '{"time_boot_ms":1,"x":"' + "a" * MAX_FIELDS_JSON + '"}'):
        assert boot_ms_of(bad) is None, bad
    assert rebooted(24199, 0) and rebooted(3_600_000, 2_000)
    assert not rebooted(None, 0) and not rebooted(1000, 500) and not rebooted(5000, 5000)  # first, reordered
    assert not rebooted(2**32 - 200, 300)                                                  # the 49.7-day wrap


def test_mission_items_frame_and_current() -> None:
    from onboard.adapters.mavsdk_autopilot import mission_items, same_mission
    items = mission_items(route(3))
    assert [i.current for i in items] == [1, 0, 0] and {i.frame for i in items} == {5}
    assert items[1].x == int(round(LAT * 1e7)) and items[2].z == ALT + 20
    assert same_mission(items, route(3)) and not same_mission(items, route(2))


async def test_mavsdk_reconnects_after_link_cut(udp_port) -> None:
    """MAVSDK flags the SIL disconnected 3 s after the last HEARTBEAT and reconnects the same
    System on the next one; the adapter's subscriptions survive and commands work again."""
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                 home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON, start_alt_amsl_m=ALT,
                                 start_heading_deg=90, speed=20, heartbeat_hz=5)).start()
    try:
        ap = MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)
        async with running(ap):
            await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
            sil.apply_fault("cut")
            await until(lambda: not ap.vehicle.connected, timeout_s=6, what="disconnect")
            with pytest.raises(AutopilotError, match="not connected"):
                await ap.hold(None)
            sil.apply_fault("restore")
            await until(lambda: ap.vehicle.connected, timeout_s=5, what="reconnect")
            await ap.upload_mission(route(), start=True)
            await until(lambda: ap.vehicle.flight_mode == "MISSION", what="mission after reconnect")
            assert ap.vehicle.autopilot_restarts == 0          # a link outage, not a reboot
    finally:
        await asyncio.to_thread(sil.close)


async def test_asks_the_stream_rates_it_reads_again_after_an_autopilot_restart(udp_port) -> None:
    """SET_MESSAGE_INTERVAL for position, attitude and GPS on the companion link, and again when
    the autopilot comes back from a restart (PX4 forgets the rates)."""
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot

    def sil_up() -> SilAutopilot:
        return SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                      home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON,
                                      start_alt_amsl_m=ALT, start_heading_deg=90, speed=10, heartbeat_hz=5)).start()

    def rates(sil: SilAutopilot) -> dict[str, int]:       # MAVSDK asks EXTENDED_SYS_STATE itself
        return {e["stream"]: e["interval_us"] for e in sil.events("message_interval")
                if e["link"] == 0 and e["stream"] in want}

    want = {"GLOBAL_POSITION_INT": 250_000, "ATTITUDE": 500_000, "GPS_RAW_INT": 1_000_000}
    sil = sil_up()
    try:
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", 5, stream_rate_hz=4.0)) as ap:
            await until(lambda: rates(sil) == want, what="the rates asked")
            await until(lambda: sil.t_sim_s > 20.0, what="20 s of flight")    # a boot time to go back from
            await asyncio.to_thread(sil.close)
            sil = sil_up()                              # the same port: a restarted autopilot
            await until(lambda: rates(sil) == want, timeout_s=15, what="the rates asked again")
            assert ap.vehicle.connected
    finally:
        await asyncio.to_thread(sil.close)


async def test_an_autopilot_without_room_sets_the_capacity_plans_are_checked_against(udp_port) -> None:
    """MAV_MISSION_NO_SPACE (MAVSDK: TOO_MANY_MISSION_ITEMS) names the failure and bounds the
    plans the daemon accepts from then on (the supervisor reads ``mission_capacity``)."""
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=LAT, home_lon_deg=LON - 0.01,
                                 home_alt_amsl_m=400, start_lat_deg=LAT, start_lon_deg=LON, start_alt_amsl_m=ALT,
                                 start_heading_deg=90, speed=10, heartbeat_hz=5, max_items=10)).start()
    try:
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)) as ap:
            await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
            assert ap.mission_capacity is None
            with pytest.raises(AutopilotError, match="no room for 12 items"):
                await ap.upload_mission(route(12, 0.005), start=False)
            assert ap.mission_capacity == 11
            await ap.upload_mission(route(10, 0.005), start=False)          # what fits still uploads
            assert ap.mission_capacity == 11
    finally:
        await asyncio.to_thread(sil.close)
