"""The SIL's second MAVLink link with PX4's forwarding, the GPS-loss failsafe (Descend) and the
battery-drain fault: sans-I/O rules first, then MAVSDK clients on both links of a running SIL."""

from __future__ import annotations

import asyncio
import contextlib
import math

import pytest

from sil_testkit import core_for, first, mavsdk_client, wire
from test_core_px4 import command, events, fly, upload
from shared.sil import FlightMode
from shared.sil.mavlink import mavlink2 as M
from shared.sil.routing import Router

COMPANION, GCS = (1, 195), (245, 190)


def test_forwarding_follows_px4_forward_message():
    r = Router(2, sysid=1, compid=1)
    text = wire(M.MAVLink_statustext_message(4, b"stratos: RTH", 0, 0), COMPANION)
    r.heard(0, text)
    assert r.forward_to(0, text) == []                      # nobody heard on the GCS link yet
    hb = wire(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, 8, 0, 0, 4, 3), GCS)
    r.heard(1, hb)
    assert r.forward_to(0, text) == [1]                     # broadcast: a component was seen
    assert r.forward_to(1, hb) == [0]                       # MAV_HB_FORW_EN 1 (PX4 default)
    assert Router(2, 1, 1, forward_heartbeats=False).forward_to(1, hb) == []
    to_us = wire(M.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0), GCS)
    assert r.forward_to(1, to_us) == []                     # only for the autopilot: kept
    to_cc = wire(M.MAVLink_command_long_message(1, 195, 400, 0, 1, 0, 0, 0, 0, 0, 0), GCS)
    assert r.forward_to(1, to_cc) == [0]                    # for the companion: passed on
    to_other = wire(M.MAVLink_command_long_message(7, 0, 400, 0, 1, 0, 0, 0, 0, 0, 0), GCS)
    assert r.forward_to(1, to_other) == []                  # system 7 never seen on link 0
    assert Router(2, 1, 1, forwarding=(False, True)).forward_to(1, text) == []
    ack = M.MAVLink_mission_ack_message(245, 190, 0, 0)
    assert r.links_for(ack) == [1]                          # a reply goes where its peer is
    assert r.links_for(M.MAVLink_mission_ack_message(1, 195, 0, 0)) == [0]
    assert r.links_for(M.MAVLink_heartbeat_message(1, 12, 0, 0, 4, 3)) == [0, 1]


def test_gps_loss_descends_then_flies_the_mission_again():
    """COM_POS_FS_DELAY after the fix is lost, a mode needing a position cannot run: Descend
    (AUTO.LAND on the wire) at 0.5 m/s, mode commands needing a position refused; the GPS back,
    the failsafe clears and Mission resumes."""
    core = core_for(params=(("COM_POS_FS_DELAY", 2),))
    wall = [0.0]
    upload(core, [(0.0, 30000.0, 900.0), (0.0, 60000.0, 900.0)])
    assert command(core, M.MAV_CMD_MISSION_START, 0, 0) == M.MAV_RESULT_ACCEPTED
    fly(core, 5.0, wall)
    core.set_gps_lost(True)
    fly(core, 1.0, wall)
    assert core.nav.mode is FlightMode.MISSION                       # within the delay
    fly(core, 2.0, wall)
    assert core.nav.mode is FlightMode.DESCEND
    assert core.heartbeat().custom_mode == FlightMode.LAND.custom_mode
    alt0 = core.vehicle.pos_m[2]
    fly(core, 100.0, wall)
    assert core.vehicle.pos_m[2] == pytest.approx(alt0 - 50.0, abs=12.0)
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 3) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert events(core, "mode_denied")[0]["reason"].endswith("(GPS lost)")
    core.set_gps_lost(False)
    fly(core, 0.5, wall)
    assert core.nav.mode is FlightMode.MISSION and core.failsafe.active is None
    ev = [r["event"] for r in core.take_records()]
    assert "position_valid" in ev and "failsafe_cleared" in ev


def test_battery_drain_fault_multiplies_the_consumption():
    core, drained = core_for(), core_for()
    drained.vehicle.battery.drain_factor = 20.0
    fly(core, 60.0, [0.0])
    fly(drained, 60.0, [0.0])
    used, used20 = core.vehicle.battery.used_wh, drained.vehicle.battery.used_wh
    assert used > 0 and used20 == pytest.approx(20.0 * used, rel=0.02)
    assert drained.snapshot.battery_current_a == pytest.approx(20.0 * core.snapshot.battery_current_a, rel=0.02)


@contextlib.asynccontextmanager
async def companion(port: int):
    """MAVSDK as the onboard daemon connects: a companion computer (1, 195) on link 0."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.server_utility import ServerUtilityAsync
    async with Mavsdk(Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)) as m:
        await m.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await m.first_autopilot(timeout_s=10)
        assert system is not None
        su = ServerUtilityAsync(system)
        try:
            yield su
        finally:
            su.destroy()


async def test_companion_statustext_reaches_a_gcs_on_the_second_link(make_sil, udp_port):
    """What the companion sends is forwarded to the ground station's link, as PX4 forwards
    between its MAVLink instances; the ground station flies the vehicle over its own link, and
    its silence is PX4's datalink loss."""
    from mavsdk.plugins.server_utility import StatusTextType
    from mavsdk.asyncio.plugins.telemetry import FlightMode as MavsdkMode

    from gcs.mission_runner.run import free_port
    gcs_port = free_port()
    sil = make_sil(udp_port, gcs_link=f"udpout:127.0.0.1:{gcs_port}", speed=10.0,
                   params=(("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 2), ("COM_FAIL_ACT_T", 0.0)))
    async with companion(udp_port) as su:
        async with mavsdk_client(gcs_port) as gcs:
            texts = gcs.tel.subscribe_status_text()
            waiter = asyncio.ensure_future(first(texts, 10.0, lambda t: t.text.startswith("stratos:")))
            await asyncio.sleep(1.5)                          # the GCS's heartbeats are heard first
            await su.send_status_text(StatusTextType.WARNING, "stratos: RTH planning (GCS link lost)")
            got = await waiter
            assert (got.text, got.type.name) == ("stratos: RTH planning (GCS link lost)", "WARNING")
            await gcs.act.hold()                              # the COMMAND_ACK comes back on link 1
            assert await first(gcs.tel.subscribe_flight_mode(), pred=lambda m: m == MavsdkMode.HOLD)
        # the ground station is gone: PX4's datalink-loss failsafe (NAV_DLL_ACT 2: RTL)
        ev = await sil.wait_for_event_async("failsafe", 15.0)
        assert ev["reason"] == "datalink"
        await sil.wait_for_event_async("mode_changed", 10.0, lambda e: e["mode"] == "AUTO.RTL")
    assert math.isfinite(sil.t_sim_s)
