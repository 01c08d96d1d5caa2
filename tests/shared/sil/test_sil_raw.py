"""The running SIL seen by a raw pymavlink ground station: error codes, commands, faults, crash."""

from __future__ import annotations

import asyncio
import time

import numpy as np
import pytest

from sil_testkit import HOME, item_int, mavsdk_client, first

from shared.geo import LocalFrame
from shared.maps.terrain import Terrain
from shared.sil import SilError
from shared.sil.mavlink import mavlink2 as M

FRAME = LocalFrame(*HOME)


def heartbeat(gcs):
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


def test_heartbeat_is_px4_fixed_wing_loiter(make_sil, raw_gcs, udp_port):
    make_sil(udp_port)
    raw_gcs.wait_peer()
    hb = raw_gcs.recv("HEARTBEAT")
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.type == M.MAV_TYPE_FIXED_WING
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.custom_mode == (4 << 16) | (3 << 24)          # AUTO.LOITER
    assert hb.system_status == M.MAV_STATE_ACTIVE


def test_bad_items_rejected_old_mission_kept(make_sil, raw_gcs, udp_port):
    sil = make_sil(udp_port)
    raw_gcs.wait_peer()
    good = [item_int(i, 49.70 + 0.01 * i, 19.2) for i in range(3)]
    assert raw_gcs.upload(good) == M.MAV_MISSION_ACCEPTED
    cases = [(dict(frame=M.MAV_FRAME_LOCAL_NED), M.MAV_MISSION_UNSUPPORTED_FRAME),
             (dict(command=M.MAV_CMD_NAV_LOITER_TURNS, param1=2.0), M.MAV_MISSION_UNSUPPORTED),
             (dict(command=M.MAV_CMD_DO_SET_ROI, param1=4.0), M.MAV_MISSION_INVALID_PARAM1)]
    for kw, code in cases:
        bad = [item_int(0, 49.8, 19.3), item_int(1, 49.81, 19.3, **kw)]
        assert raw_gcs.upload(bad) == code, kw
    # too many items: NO_SPACE without a single request
    raw_gcs.drain()
    raw_gcs.send(M.MAVLink_mission_count_message(1, 1, 5000, 0))
    ack = raw_gcs.recv("MISSION_ACK")
    assert ack.type == M.MAV_MISSION_NO_SPACE and ack.target_system == 255
    back = raw_gcs.download()
    assert [m.x for m in back] == [m.x for m in good]
    # records reach `events()` just after the answers leave the SIL: wait for the fourth
    sil.wait_for_event("mission_upload_failed", 2.0, lambda e: e["result"] == M.MAV_MISSION_NO_SPACE)
    assert len(sil.events("mission_upload_failed")) == 4
    # PX4 checks coordinates in the navigator, not on upload: accepted, then Mission refused
    assert raw_gcs.upload([item_int(0, 49.8, 19.3), item_int(1, 95.0, 19.3)]) == 0
    raw_gcs.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 4, 4, 0, 0,
                                                0, 0))
    assert raw_gcs.recv("COMMAND_ACK").result == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert "feasibility" in sil.wait_for_event("mode_denied", 2.0)["reason"]


def test_commands_acked_to_sender_as_px4_answers(make_sil, raw_gcs, udp_port):
    make_sil(udp_port)
    raw_gcs.wait_peer()

    def command(cmd, *p):
        p = list(p) + [0.0] * (7 - len(p))
        raw_gcs.drain()
        raw_gcs.send(M.MAVLink_command_long_message(1, 1, cmd, 0, *p))
        ack = raw_gcs.recv("COMMAND_ACK", pred=lambda a: a.command == cmd)
        assert (ack.target_system, ack.target_component) == (255, 190)
        return ack.result

    assert command(M.MAV_CMD_DO_FLIGHTTERMINATION, 0) == M.MAV_RESULT_DENIED
    assert command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert command(M.MAV_CMD_DO_SET_MODE, 1, 4, 4) == M.MAV_RESULT_TEMPORARILY_REJECTED  # no mission
    assert command(M.MAV_CMD_DO_SET_MODE, 1, 1, 0) == M.MAV_RESULT_TEMPORARILY_REJECTED  # MANUAL
    assert command(M.MAV_CMD_DO_PAUSE_CONTINUE, 0) == M.MAV_RESULT_UNSUPPORTED
    assert command(31000) == M.MAV_RESULT_UNSUPPORTED                                  # unknown
    assert command(M.MAV_CMD_NAV_RETURN_TO_LAUNCH) == M.MAV_RESULT_ACCEPTED
    hb = raw_gcs.recv("HEARTBEAT", timeout_s=3.0, pred=lambda h: h.custom_mode >> 24 == 5)
    assert hb.custom_mode == (4 << 16) | (5 << 24)
    assert hb.base_mode & M.MAV_MODE_FLAG_AUTO_ENABLED and hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
    assert command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == 0
    av = raw_gcs.recv("AUTOPILOT_VERSION", timeout_s=1.0)
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    assert command(M.MAV_CMD_REQUEST_MESSAGE, 9999) == M.MAV_RESULT_DENIED
    assert command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 500000) == 0
    assert command(M.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100000) == M.MAV_RESULT_FAILED
    assert command(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE) == 0
    assert raw_gcs.recv("MESSAGE_INTERVAL").interval_us == 500000
    # MISSION_START with a mission; MISSION_SET_CURRENT answered by MISSION_CURRENT
    assert raw_gcs.upload([item_int(i, 49.71 + 0.01 * i, 19.2) for i in range(3)]) == 0
    assert command(M.MAV_CMD_MISSION_START, 0, 2) == M.MAV_RESULT_ACCEPTED
    raw_gcs.send(M.MAVLink_mission_set_current_message(1, 1, 2))
    cur = raw_gcs.recv("MISSION_CURRENT", pred=lambda m: m.seq == 2)
    assert cur.total == 3 and cur.mission_state == M.MISSION_STATE_NOT_STARTED   # nothing reached yet


def test_faults_cut_restore_gps_freeze(make_sil, raw_gcs, udp_port):
    sil = make_sil(udp_port, speed=10.0)
    raw_gcs.wait_peer()
    raw_gcs.recv("GLOBAL_POSITION_INT")
    sil.apply_fault("cut")
    time.sleep(0.3)
    raw_gcs.drain()
    with pytest.raises(TimeoutError):
        raw_gcs.recv("HEARTBEAT", timeout_s=1.5)
    sil.apply_fault("restore")
    raw_gcs.recv("HEARTBEAT", timeout_s=2.0)
    # GPS loss: no fix, position frozen, attitude still live
    sil.apply_fault("gps-loss")
    time.sleep(0.2)
    raw_gcs.drain()
    g1 = raw_gcs.recv("GPS_RAW_INT")
    assert g1.fix_type == M.GPS_FIX_TYPE_NO_FIX and g1.satellites_visible == 0
    p1 = raw_gcs.recv("GLOBAL_POSITION_INT")
    time.sleep(0.5)
    raw_gcs.drain()
    p2 = raw_gcs.recv("GLOBAL_POSITION_INT")
    assert (p1.lat, p1.lon) == (p2.lat, p2.lon) and p2.time_boot_ms > p1.time_boot_ms
    st = raw_gcs.recv("SYS_STATUS", timeout_s=2.0)
    assert not st.onboard_control_sensors_health & M.MAV_SYS_STATUS_SENSOR_GPS
    sil.apply_fault("gps-restore")
    time.sleep(0.3)
    raw_gcs.drain()
    assert raw_gcs.recv("GPS_RAW_INT").fix_type == M.GPS_FIX_TYPE_3D_FIX
    # frozen telemetry: identical values (and timestamps) while the plant moves on
    sil.apply_fault("freeze")
    time.sleep(0.2)
    raw_gcs.drain()
    a1 = raw_gcs.recv("ATTITUDE")
    time.sleep(0.5)
    raw_gcs.drain()
    a2 = raw_gcs.recv("ATTITUDE")
    assert (a1.time_boot_ms, a1.yaw) == (a2.time_boot_ms, a2.yaw)
    sil.apply_fault("unfreeze")
    sil.wait_for_event("fault", 1.0, lambda e: e["kind"] == "unfreeze")
    kinds = [e["kind"] for e in sil.events("fault")]
    assert kinds == ["cut", "restore", "gps-loss", "gps-restore", "freeze", "unfreeze"]
    with pytest.raises(SilError, match="fault kind"):
        sil.apply_fault("explode")


def test_latency_delays_command_ack(make_sil, raw_gcs, udp_port):
    from shared.sil import LinkFaults
    make_sil(udp_port, faults=LinkFaults(latency_s=0.15))
    raw_gcs.wait_peer()
    raw_gcs.drain()
    t0 = time.monotonic()
    raw_gcs.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                                M.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0))
    raw_gcs.recv("COMMAND_ACK")
    assert time.monotonic() - t0 >= 0.3


def _ridge_terrain() -> Terrain:
    """Flat 300 m AMSL, with a 1500 m ridge from 3 km east of home."""
    x = np.arange(-10000.0, 10001.0, 250.0)
    y = np.arange(-10000.0, 10001.0, 250.0)
    elev = np.where(x[None, :] >= 3000.0, 1500.0, 300.0) * np.ones((y.size, 1))
    return Terrain(x_m=x, y_m=y, elev_m=elev.astype(np.float32), source="test ridge")


async def test_crash_into_terrain_detected(make_sil, udp_port):
    sil = make_sil(udp_port, speed=50.0, terrain=_ridge_terrain())
    async with mavsdk_client(udp_port) as c:
        lat, lon, _ = FRAME.lla_from_map(np.array([[8000.0, 0.0, 900.0]]))
        texts = c.tel.subscribe_status_text()
        waiter = asyncio.ensure_future(first(texts, timeout_s=30.0,
                                             pred=lambda t: "CRASH" in t.text))
        await asyncio.sleep(0.1)
        await c.act.goto_location(float(lat[0]), float(lon[0]), 900.0, 0.0)
        assert "terrain" in (await waiter).text
        ev = sil.wait_for_event("crash", 1.0)
        # on the ridge's flank (bilinear between 300 m and 1500 m), at or below the ground
        assert 300.0 < ev["terrain_elevation_m"] <= 1500.0
        assert ev["alt_amsl_m"] <= ev["terrain_elevation_m"] + 1e-6
        assert sil.crashed
        t_crash = sil.t_sim_s
        # heartbeats continue (still connected) and the aircraft is on the ground, stopped
        await asyncio.sleep(1.5)
        assert await c.system.is_connected()
        assert await first(c.tel.subscribe_in_air()) is False
        p1 = sil.snapshot
        await asyncio.sleep(0.3)
        assert sil.snapshot.lat_deg == p1.lat_deg and sil.t_sim_s > t_crash


def test_start_below_terrain_rejected(udp_port):
    from sil_testkit import sil_config
    from sil.runner import SilAutopilot
    cfg = sil_config(udp_port, terrain=_ridge_terrain(), start_alt_amsl_m=250.0)
    with pytest.raises(SilError, match="start altitude"):
        SilAutopilot(cfg).start()
