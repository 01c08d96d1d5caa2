"""The SIL seen by a ground station written from the MAVLink specs (spec_client.SpecClient).

Each test follows one service of mavlink.io step by step; where PX4 chooses among what the spec
allows, the assertion is PX4's choice (cited). The divergences of issue 16 from PX4 each have a
test here or in test_mavsdk_examples.py / test_mavsdk_uploads.py.
"""

from __future__ import annotations

import contextlib
import math
import struct
import time

import pytest

from conformance_kit import HOME, START, running_sil
from spec_client import M, SpecClient, item

pytestmark = pytest.mark.timeout(120)


@contextlib.contextmanager
def session(port: int, **sil_overrides):
    with running_sil(port, **sil_overrides) as sil:
        gcs = SpecClient(port)
        try:
            gcs.wait_vehicle()
            yield sil, gcs
        finally:
            gcs.close()


def north(i: int, step_m: float = 2000.0) -> tuple[float, float]:
    """A point i x step_m north of the start."""
    return START[0] + i * step_m / 111_195.0, START[1]


def mission(n: int, step_m: float = 2000.0, current: int | None = None) -> list:
    return [item(i, *north(i + 1, step_m), 60.0,
                 current=(int(i == 0) if current is None else int(i == current)))
            for i in range(n)]


def text(m) -> str:
    t = m.text
    return (t.decode(errors="replace") if isinstance(t, bytes) else t).rstrip("\x00")


# -- mission protocol ----------------------------------------------------------------------------

def test_upload_has_one_final_ack_and_download_flags_the_actual_current_item(udp_port):
    """Issue 16 items 1 and 6: PX4 sends one MISSION_ACK per transfer, and a download flags
    the item the vehicle is on, not the one the uploader flagged (send_mission_item)."""
    with session(udp_port) as (sil, gcs):
        ack = gcs.upload(mission(3))
        assert ack.type == M.MAV_MISSION_ACCEPTED and ack.target_system == 255
        assert gcs.collect("MISSION_ACK", 1.0) == []                  # no second copy
        assert gcs.set_current(2).seq == 2
        assert [m.current for m in gcs.download()] == [0, 0, 1]


def test_a_failed_upload_keeps_the_old_mission(udp_port):
    with session(udp_port) as (sil, gcs):
        good = mission(3)
        assert gcs.upload(good).type == M.MAV_MISSION_ACCEPTED
        bad = mission(3)
        bad[1] = item(1, *north(2), 60.0, command=M.MAV_CMD_NAV_LOITER_TURNS, param1=2.0)
        assert gcs.upload(bad).type == M.MAV_MISSION_UNSUPPORTED        # PX4 has no LOITER_TURNS
        assert [m.x for m in gcs.download()] == [m.x for m in good]


def test_vehicle_rerequests_every_quarter_second_and_abandons_after_5_s(udp_port):
    """Issue 16 item 1: PX4 re-requests a missing item every 0.25 s and abandons a transfer
    only after 5 s of silence, without an ACK (MAVLINK_MISSION_*_TIMEOUT_DEFAULT); the old SIL
    cancelled after ~2 s."""
    with session(udp_port) as (sil, gcs):
        ignored: list[float] = []

        def drop_first_two(req) -> bool:
            if req.seq == 1 and len(ignored) < 2:
                ignored.append(time.monotonic())
                return False
            return True
        assert gcs.upload(mission(3), on_request=drop_first_two).type == M.MAV_MISSION_ACCEPTED
        assert 0.2 < ignored[1] - ignored[0] < 0.6
        gcs.forget()
        gcs.send(M.MAVLink_mission_count_message(1, 1, 2, 0))             # then silence
        t0 = time.monotonic()
        requests = gcs.collect("MISSION_REQUEST_INT", 4.0)
        assert len(requests) >= 10 and all(r.seq == 0 for r in requests)
        assert gcs.take("MISSION_ACK") is None                             # no cancel before 5 s
        gave_up = gcs.recv("STATUSTEXT", 3.0, lambda m: "Operation timeout" in text(m))
        assert 4.9 < time.monotonic() - t0 < 6.5 and gave_up is not None
        assert gcs.take("MISSION_ACK") is None
        assert gcs.upload(mission(2)).type == M.MAV_MISSION_ACCEPTED


def test_clear_all_and_mission_current_without_a_mission(udp_port):
    """Issue 16 item 6: MISSION_CURRENT.total is 65535 without a mission (send_mission_current)
    and mission_state is PX4's (UNKNOWN without a valid mission)."""
    with session(udp_port) as (sil, gcs):
        cur = gcs.recv("MISSION_CURRENT", 3.0)
        assert cur.total == 65535 and cur.mission_state == M.MISSION_STATE_UNKNOWN
        assert gcs.upload(mission(2)).type == M.MAV_MISSION_ACCEPTED
        cur = gcs.recv("MISSION_CURRENT", 3.0, lambda m: m.total == 2)
        assert cur.mission_state == M.MISSION_STATE_NOT_STARTED
        assert gcs.clear().type == M.MAV_MISSION_ACCEPTED
        assert gcs.download() == []
        gcs.forget()
        assert gcs.recv("MISSION_CURRENT", 3.0).total == 65535


def test_fence_and_rally_lists(udp_port):
    lat, lon = HOME[0], HOME[1]
    d = 0.05
    fence = [item(i, la, lo, 0.0, command=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, frame=5,
                  mission_type=1, current=0, param1=4.0)
             for i, (la, lo) in enumerate([(lat - d, lon - d), (lat + d, lon - d),
                                           (lat + d, lon + d), (lat - d, lon + d)])]
    fence.append(item(4, lat + 0.02, lon, 0.0, command=M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
                      frame=5, mission_type=1, current=0, param1=300.0))
    rally = [item(i, lat + 0.01 * i, lon, 120.0, command=M.MAV_CMD_NAV_RALLY_POINT,
                  mission_type=2, current=0) for i in range(2)]
    with session(udp_port) as (sil, gcs):
        assert gcs.upload(fence, mission_type=1).type == M.MAV_MISSION_ACCEPTED
        assert gcs.upload(rally, mission_type=2).type == M.MAV_MISSION_ACCEPTED
        assert [(m.command, m.x) for m in gcs.download(1)] == [(f.command, f.x) for f in fence]
        assert [m.x for m in gcs.download(2)] == [r.x for r in rally]
        assert gcs.download(0) == []
        assert gcs.clear(1).mission_type == 1
        assert gcs.download(1) == [] and len(gcs.download(2)) == 2
        bad = fence[:2]
        bad = [item(i, lat, lon + 0.01 * i, 0.0, command=5001, frame=5, mission_type=1,
                    current=0, param1=2.0) for i in range(2)]
        assert gcs.upload(bad, mission_type=1).type == M.MAV_MISSION_ERROR   # < 3 vertices


# -- command protocol ----------------------------------------------------------------------------

def test_commands_as_px4_answers(udp_port):
    """Issue 16 item 6: the answers of Commander / navigator (shared/sil/commands.py)."""
    with session(udp_port) as (sil, gcs):
        hb = gcs.recv("HEARTBEAT", 3.0)
        flags = M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED | \
            M.MAV_MODE_FLAG_STABILIZE_ENABLED | M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | \
            M.MAV_MODE_FLAG_SAFETY_ARMED
        assert hb.base_mode == flags                                       # base_mode AUTO bits
        assert gcs.command_long(31010).result == M.MAV_RESULT_UNSUPPORTED
        assert gcs.command_int(31010, 0, (0, 0, 0, 0), 0, 0, 0).result == M.MAV_RESULT_UNSUPPORTED
        assert gcs.command_long(M.MAV_CMD_DO_PAUSE_CONTINUE, 0).result == M.MAV_RESULT_UNSUPPORTED
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 7, 0).result == \
            M.MAV_RESULT_TEMPORARILY_REJECTED                              # Stabilized: no RC
        assert gcs.command_long(M.MAV_CMD_DO_CHANGE_SPEED, 0, 26.0, -1).result == 0
        hud = gcs.recv("VFR_HUD", 3.0, lambda m: m.airspeed > 25.0)
        assert hud.airspeed == pytest.approx(26.0, abs=0.1)
        assert gcs.command_long(M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, HOME[0] + 0.01, HOME[1],
                                HOME[2] + 10.0).result == 0
        home = gcs.recv("HOME_POSITION", 3.0, lambda m: m.latitude > int(HOME[0] * 1e7) + 50000)
        assert home.altitude == int(round((HOME[2] + 10.0) * 1000))
        assert gcs.command_long(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan,
                                START[2] + 40.0).result == 0
        gcs.recv("HEARTBEAT", 3.0, lambda h: h.custom_mode == (4 << 16) | (2 << 24))  # Takeoff
        gcs.recv("HEARTBEAT", 30.0, lambda h: h.custom_mode == (4 << 16) | (3 << 24))  # then Hold
        assert gcs.upload(mission(3)).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 2).result == 0
        # DO_REPOSITION without MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: UNSUPPORTED, no mode change
        lat, lon = north(1, 800.0)
        r = gcs.command_int(M.MAV_CMD_DO_REPOSITION, M.MAV_FRAME_GLOBAL, (-1, 0, 0, math.nan),
                            int(lat * 1e7), int(lon * 1e7), START[2])
        assert r.result == M.MAV_RESULT_UNSUPPORTED
        gcs.forget()
        assert gcs.recv("HEARTBEAT", 3.0).custom_mode == (4 << 16) | (4 << 24)   # still Mission
        r = gcs.command_int(M.MAV_CMD_DO_ORBIT, M.MAV_FRAME_GLOBAL, (-600.0, 0, 0, math.nan),
                            int(lat * 1e7), int(lon * 1e7), START[2])
        assert r.result == 0
        gcs.recv("HEARTBEAT", 3.0, lambda h: h.custom_mode == (4 << 16) | (3 << 24))
        assert sil.events("orbit")[-1]["radius_m"] == 600.0
        assert gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == \
            M.MAV_RESULT_TEMPORARILY_REJECTED                              # in the air
        assert gcs.command_long(M.MAV_CMD_NAV_LAND).result == 0
        gcs.recv("HEARTBEAT", 3.0, lambda h: h.custom_mode == (4 << 16) | (6 << 24))  # Land
        sil.wait_for_event("landed", 60.0)
        assert gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == 0   # landed


# -- parameter protocol --------------------------------------------------------------------------

def test_parameter_protocol(udp_port):
    """Issue 16 item 5: list with param_count / param_index, read by name and index, set with
    PX4's types (int32 bytewise), a wrong type ignored, an unknown name a PARAM_ERROR."""
    from shared.sil.params import NAMES
    with session(udp_port, params=(("NAV_LOITER_RAD", 650.0),)) as (sil, gcs):
        params = gcs.param_list()
        assert sorted(params) == sorted(NAMES)
        assert sorted(m.param_index for m in params.values()) == list(range(len(NAMES)))
        assert params["NAV_LOITER_RAD"].param_type == M.MAV_PARAM_TYPE_REAL32
        assert params["NAV_LOITER_RAD"].param_value == 650.0              # the --param override
        dll = params["NAV_DLL_ACT"]
        assert dll.param_type == M.MAV_PARAM_TYPE_INT32
        assert struct.unpack("<i", struct.pack("<f", dll.param_value))[0] == 0
        by_index = gcs.request(M.MAVLink_param_request_read_message(1, 1, b"", 3), "PARAM_VALUE",
                               lambda m: m.param_index == 3)
        assert by_index.param_id == sorted(NAMES)[3]
        wire_2 = struct.unpack("<f", struct.pack("<i", 2))[0]
        got = gcs.param_set("NAV_DLL_ACT", wire_2, M.MAV_PARAM_TYPE_INT32)
        assert struct.unpack("<i", struct.pack("<f", got.param_value))[0] == 2
        assert gcs.param_set("RTL_RETURN_ALT", 220.0, M.MAV_PARAM_TYPE_REAL32).param_value == 220.0
        gcs.forget()
        gcs.send(M.MAVLink_param_set_message(1, 1, b"RTL_RETURN_ALT", 99.0,
                                             M.MAV_PARAM_TYPE_INT32))    # wrong type
        assert gcs.collect("PARAM_VALUE", 1.0) == []
        assert gcs.param_read("RTL_RETURN_ALT").param_value == 220.0
        gcs.send(M.MAVLink_param_request_read_message(1, 1, b"NO_SUCH_PARAM", -1))
        err = gcs.recv("PARAM_ERROR", 2.0)
        assert err.error == M.MAV_PARAM_ERROR_DOES_NOT_EXIST
    assert [e["name"] for e in sil.events("param_set")] == ["NAV_DLL_ACT", "RTL_RETURN_ALT"]


def test_timesync_ping_system_time(udp_port):
    """Issue 16 item 6: TIMESYNC and PING requests are answered, SYSTEM_TIME carries GPS time."""
    with session(udp_port) as (sil, gcs):
        gcs.send(M.MAVLink_timesync_message(0, 123456789))
        ts = gcs.recv("TIMESYNC", 2.0, lambda m: m.ts1 == 123456789)
        assert ts.tc1 > 0
        gcs.send(M.MAVLink_ping_message(987654321, 7, 0, 0))
        ping = gcs.recv("PING", 2.0, lambda m: m.seq == 7)
        assert ping.time_usec == 987654321 and ping.target_system == 255
        st = gcs.recv("SYSTEM_TIME", 3.0)
        assert abs(st.time_unix_usec / 1e6 - time.time()) < 24 * 3600 * 10
        for kind in ("ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "ALTITUDE", "WIND_COV"):
            gcs.recv(kind, 3.0)


# -- mission behaviour PX4 shows in flight -------------------------------------------------------

def test_current_item_rules_on_upload(udp_port):
    """Issue 16 item 2: an identical re-upload changes nothing (the aircraft flies on); with no
    item flagged the index is kept; the flagged item becomes current (mission_base.cpp)."""
    with session(udp_port, speed=50.0) as (sil, gcs):     # 5 s of wall time per 6 km leg
        m = mission(4, step_m=6000.0)
        assert gcs.upload(m).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 3).result == 0
        gcs.recv("MISSION_ITEM_REACHED", 30.0, lambda r: r.seq == 0)
        gcs.recv("MISSION_CURRENT", 3.0, lambda c: c.seq == 1)
        assert gcs.upload(m).type == 0                                    # identical
        time.sleep(0.3)
        gcs.forget()
        assert gcs.recv("MISSION_CURRENT", 3.0).seq == 1
        assert sil.events("mission_uploaded")[-1]["changed"] is False
        moved = mission(4, step_m=6100.0, current=-1)                     # no item flagged
        assert gcs.upload(moved).type == 0
        time.sleep(0.3)
        gcs.forget()
        assert gcs.recv("MISSION_CURRENT", 3.0).seq == 1
        assert gcs.upload(mission(4, step_m=6000.0, current=3)).type == 0
        gcs.recv("MISSION_CURRENT", 3.0, lambda c: c.seq == 3)
        assert 0 not in [e["seq"] for e in sil.events("item_reached")][1:]


def test_finished_mission_is_not_restarted_by_entering_mission_mode(udp_port):
    """Issue 16 item 3: after the last item PX4 stays complete; Hold, then Mission again,
    loiters ("No valid mission available") until the current item is set."""
    with session(udp_port, speed=100.0) as (sil, gcs):
        assert gcs.upload(mission(2, step_m=1500.0)).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 1).result == 0
        gcs.recv("MISSION_ITEM_REACHED", 40.0, lambda r: r.seq == 1)
        gcs.recv("MISSION_CURRENT", 3.0, lambda c: c.mission_state == M.MISSION_STATE_COMPLETE)
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 4, 3).result == 0      # Hold
        gcs.forget()
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 4, 4).result == 0      # Mission
        gcs.recv("STATUSTEXT", 2.0, lambda t: "No valid mission" in text(t))
        t_sim = sil.t_sim_s
        while sil.t_sim_s < t_sim + 120.0:
            gcs.pump()
        cur = gcs.recv("MISSION_CURRENT", 3.0)
        assert cur.seq == 1 and cur.mission_state == M.MISSION_STATE_COMPLETE
        assert [e["seq"] for e in sil.events("item_reached")] == [0, 1]
        assert gcs.set_current(0).seq == 0                                # explicit: flies again
        gcs.recv("MISSION_ITEM_REACHED", 40.0, lambda r: r.seq == 0)


def test_mission_item_reached_is_repeated(udp_port):
    """Issue 16 item 4: PX4 repeats the last MISSION_ITEM_REACHED with the 1 Hz MISSION_CURRENT,
    10 times more (mavlink_mission.cpp), so a lost one is recovered."""
    with session(udp_port, speed=20.0) as (sil, gcs):
        assert gcs.upload(mission(2, step_m=1200.0)).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 1).result == 0
        gcs.recv("MISSION_ITEM_REACHED", 30.0, lambda r: r.seq == 0)
        more = gcs.collect("MISSION_ITEM_REACHED", 1.5, lambda r: r.seq == 0)
        assert len(more) >= 3                                             # 20 x 1 Hz sim time


# -- failsafes -----------------------------------------------------------------------------------

def test_datalink_loss_failsafe_from_gcs_heartbeats(udp_port):
    """Issue 16 item 5: NAV_DLL_ACT = 2 (RTL): GCS heartbeats stop for COM_DL_LOSS_T -> Hold for
    COM_FAIL_ACT_T, then Return; heartbeats back: "Data link regained", Return stays
    (ClearCondition::OnModeChangeOrDisarm)."""
    params = (("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 1), ("COM_FAIL_ACT_T", 20.0))
    with session(udp_port, speed=20.0, params=params) as (sil, gcs):
        assert gcs.upload(mission(3)).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 1).result == 0
        for _ in range(3):
            gcs.heartbeat()
            gcs.collect("HEARTBEAT", 0.3)
        lost = gcs.recv("STATUSTEXT", 4.0, lambda t: "ground station lost" in text(t))
        assert lost is not None
        gcs.recv("HEARTBEAT", 3.0, lambda h: h.custom_mode == (4 << 16) | (3 << 24))   # Hold
        hb = gcs.recv("HEARTBEAT", 5.0, lambda h: h.custom_mode == (4 << 16) | (5 << 24))
        assert hb.system_status == M.MAV_STATE_CRITICAL                  # in failsafe
        gcs.heartbeat()
        gcs.recv("STATUSTEXT", 3.0, lambda t: "regained" in text(t))
        gcs.heartbeat()
        gcs.forget()
        assert gcs.recv("HEARTBEAT", 3.0).custom_mode == (4 << 16) | (5 << 24)
    ev = sil.events("failsafe")
    assert [(e["reason"], e["action"]) for e in ev] == [("datalink", "rtl")]


def test_geofence_breach_mid_mission_applies_gf_action(udp_port):
    """Issue 16 item 5: a mission that leaves the inclusion fence triggers GF_ACTION (3: RTL)."""
    lat, lon = START[0], START[1]
    r = 1500.0
    fence = [item(0, lat, lon, 0.0, command=M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, frame=5,
                  mission_type=1, current=0, param1=r)]
    with session(udp_port, speed=100.0, params=(("GF_ACTION", 3), ("COM_FAIL_ACT_T", 0.0))) \
            as (sil, gcs):
        assert gcs.upload(fence, mission_type=1).type == 0
        assert gcs.upload(mission(2, step_m=2500.0)).type == 0
        assert gcs.command_long(M.MAV_CMD_MISSION_START, 0, 1).result == 0
        gcs.recv("STATUSTEXT", 30.0, lambda t: "Geofence breached" in text(t))
        gcs.recv("HEARTBEAT", 3.0, lambda h: h.custom_mode == (4 << 16) | (5 << 24))   # RTL
    ev = sil.events("geofence_breach")[0]
    assert ev["what"] == "fence"
