"""The sans-I/O AutopilotCore against PX4 rules: parameters taking effect, failsafes driven by
parameters and injected faults, MISSION_CURRENT states, commands, takeoff, dataman restore.
No socket and no thread: messages, wall time and simulation time are handed in."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sil_testkit import HOME, START, core_for, wire
from shared.geo import LocalFrame
from shared.sil import FlightMode
from shared.sil.mavlink import mavlink2 as M

FRAME = LocalFrame(*HOME)


def lla(x: float, y: float, alt: float) -> tuple[float, float, float]:
    lat, lon, a = FRAME.lla_from_map(np.array([[x, y, alt]]))
    return float(lat[0]), float(lon[0]), float(a[0])


def fly(core, seconds: float, wall: list[float], step: float = 0.25,
        gcs_heartbeats: bool = False) -> None:
    """Advance `seconds` of simulation; wall time runs at the same rate (wall[0] updated)."""
    for _ in range(int(seconds / step)):
        wall[0] += step
        if gcs_heartbeats:
            core.handle(wire(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, 8, 0, 0, 4, 3)), wall[0])
        core.poll(wall[0])
        core.advance(step)


def command(core, cmd: int, *p: float, wall: float = 0.0):
    p = list(p) + [0.0] * (7 - len(p))
    core.take_outbox()
    core.handle(wire(M.MAVLink_command_long_message(1, 1, cmd, 0, *p)), wall)
    acks = [m for m in core.take_outbox() if m.get_type() == "COMMAND_ACK"]
    return acks[0].result if acks else None


def upload(core, points, wall: float = 0.0, current: int = 0) -> None:
    core.handle(wire(M.MAVLink_mission_count_message(1, 1, len(points), 0)), wall)
    for i, (x, y, alt) in enumerate(points):
        lat, lon, a = lla(x, y, alt)
        core.handle(wire(M.MAVLink_mission_item_int_message(
            1, 1, i, M.MAV_FRAME_GLOBAL_INT, 16, int(i == current), 1, 0, 0, 0, math.nan,
            int(round(lat * 1e7)), int(round(lon * 1e7)), a, 0)), wall)
    assert [r for r in core.take_records() if r["event"] == "mission_uploaded"]


def events(core, kind: str) -> list[dict]:
    return [r for r in core.take_records() if r["event"] == kind]


def test_parameters_take_effect_in_the_navigator():
    core = core_for(params=(("NAV_LOITER_RAD", -700.0),))
    assert core.nav.hold_orbit.radius_m == 700.0 and not core.nav.hold_orbit.clockwise
    core.handle(wire(M.MAVLink_param_set_message(1, 1, b"NAV_ACC_RAD", 180.0,
                                                 M.MAV_PARAM_TYPE_REAL32)), 0.0)
    assert core.nav.acceptance_m == 180.0
    core.handle(wire(M.MAVLink_param_set_message(1, 1, b"FW_AIRSPD_TRIM", 25.0,
                                                 M.MAV_PARAM_TYPE_REAL32)), 0.0)
    assert core.vehicle.airspeed_cmd_mps == 25.0
    assert core.nav.r_min_m == pytest.approx(25.0 ** 2 / (9.80665 * math.tan(math.pi / 30)))
    assert command(core, M.MAV_CMD_DO_CHANGE_SPEED, 0, 60.0) == M.MAV_RESULT_ACCEPTED
    assert core.vehicle.airspeed_cmd_mps == pytest.approx(27.5)         # FW_AIRSPD_MAX clamp
    assert command(core, M.MAV_CMD_DO_CHANGE_SPEED, 0, -1.0) == M.MAV_RESULT_ACCEPTED
    assert core.vehicle.airspeed_cmd_mps == 25.0                        # back to the trim


def test_datalink_loss_hold_clears_when_the_link_returns_and_mission_is_exempt():
    """NAV_DLL_ACT 1 (Hold): ClearCondition::WhenConditionClears -> back to the mode before.
    COM_DLL_EXCEPT bit 0: no failsafe in Mission."""
    core = core_for(params=(("NAV_DLL_ACT", 1), ("COM_DL_LOSS_T", 2)))
    wall = [0.0]
    upload(core, [(0.0, 20000.0, 900.0), (0.0, 40000.0, 900.0)])
    assert command(core, M.MAV_CMD_MISSION_START, 0, 1) == M.MAV_RESULT_ACCEPTED
    fly(core, 3.0, wall, gcs_heartbeats=True)
    fly(core, 3.0, wall)                                               # silence > 2 s
    assert core.nav.mode is FlightMode.LOITER
    assert core.heartbeat().system_status == M.MAV_STATE_CRITICAL
    fly(core, 2.0, wall, gcs_heartbeats=True)
    assert core.nav.mode is FlightMode.MISSION and core.failsafe.active is None
    ev = [r["event"] for r in core.take_records()]
    assert ev.count("datalink_lost") == 1 and "datalink_regained" in ev

    exempt = core_for(params=(("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 2), ("COM_DLL_EXCEPT", 1)))
    wall = [0.0]
    upload(exempt, [(0.0, 20000.0, 900.0)])
    command(exempt, M.MAV_CMD_MISSION_START, 0, 0)
    fly(exempt, 3.0, wall, gcs_heartbeats=True)
    fly(exempt, 5.0, wall)
    assert exempt.nav.mode is FlightMode.MISSION and exempt.failsafe.datalink_lost


def test_injected_datalink_loss_without_gcs_then_user_takeover():
    """The `datalink-loss` fault with no GCS ever seen; COM_FAIL_ACT_T in Hold, then RTL; a
    mode command by the companion ends the failsafe (user takeover)."""
    core = core_for(params=(("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 1), ("COM_FAIL_ACT_T", 4.0)))
    wall = [10.0]
    fly(core, 1.0, wall)
    assert core.failsafe.active is None                                  # no GCS seen: no loss
    core.failsafe.set_datalink_deaf(True, wall[0])
    fly(core, 1.5, wall)
    assert core.nav.mode is FlightMode.LOITER and core.failsafe.active is not None
    fly(core, 4.0, wall)
    assert core.nav.mode is FlightMode.RTL
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 3) == M.MAV_RESULT_ACCEPTED  # Hold
    assert core.failsafe.active is None and core.nav.mode is FlightMode.LOITER
    fly(core, 5.0, wall)
    assert core.nav.mode is FlightMode.LOITER                          # fired once only
    assert [e["by"] for e in events(core, "failsafe_cleared")] == ["user"]


@pytest.mark.parametrize("action, mode", [(2, FlightMode.LOITER), (3, FlightMode.RTL),
                                          (5, FlightMode.LAND)])
def test_geofence_actions(action, mode):
    core = core_for(params=(("GF_ACTION", action), ("COM_FAIL_ACT_T", 0.0),
                            ("GF_MAX_HOR_DIST", 1000.0)))
    wall = [0.0]
    upload(core, [(0.0, 10000.0, 900.0)])
    command(core, M.MAV_CMD_MISSION_START, 0, 0)
    fly(core, 70.0, wall)                                               # 1.5 km north
    assert core.nav.mode is mode
    assert [e["what"] for e in events(core, "geofence_breach")] == ["max distance"]


def test_forced_breach_and_terminate_action():
    core = core_for(params=(("GF_ACTION", 4),))
    core.failsafe.set_forced_breach(True)
    fly(core, 1.0, [0.0])
    assert core.vehicle.terminated and not core.armed
    hb = core.heartbeat()
    assert hb.system_status == M.MAV_STATE_FLIGHT_TERMINATION and hb.custom_mode == 1 << 16
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 3) == M.MAV_RESULT_TEMPORARILY_REJECTED


def test_mission_current_states_and_reached_repeats():
    core = core_for(speed=50.0)
    wall = [0.0]

    def current():
        return core.mission_current()
    assert (current().total, current().mission_state) == (65535, M.MISSION_STATE_UNKNOWN)
    upload(core, [(0.0, 3000.0, 900.0), (0.0, 6000.0, 900.0)])
    assert current().mission_state == M.MISSION_STATE_NOT_STARTED
    command(core, M.MAV_CMD_MISSION_START, 0, 0)
    fly(core, 200.0, wall)
    assert current().seq == 1 and current().mission_state == M.MISSION_STATE_ACTIVE
    command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 3)
    assert current().mission_state == M.MISSION_STATE_PAUSED
    command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 4)
    repeats = 0
    for _ in range(400):
        wall[0] += 0.25
        core.advance(0.25)
        core.take_outbox()
        repeats += sum(m.get_type() == "MISSION_ITEM_REACHED" and m.seq == 1
                       for m in core.telemetry(wall[0]))
    assert current().mission_state == M.MISSION_STATE_COMPLETE
    assert repeats == 10


def test_takeoff_in_the_air_climbs_then_holds_never_down():
    core = core_for()
    assert command(core, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan,
                   START[2] + 30.0) == M.MAV_RESULT_ACCEPTED
    assert core.nav.mode is FlightMode.TAKEOFF
    fly(core, 300.0, [0.0])
    assert core.nav.mode is FlightMode.LOITER
    assert core.vehicle.pos_m[2] == pytest.approx(START[2] + 30.0, abs=11.0)
    core.take_outbox()
    assert command(core, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan,
                   100.0) == M.MAV_RESULT_ACCEPTED
    assert core.nav._takeoff.center_m[2] >= START[2]                 # "Already higher ..."


def test_set_mode_answers():
    core = core_for()
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 4) == M.MAV_RESULT_TEMPORARILY_REJECTED
    upload(core, [(0.0, 3000.0, 900.0)])
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 0) == M.MAV_RESULT_ACCEPTED  # sub 0
    assert core.nav.mode is FlightMode.MISSION
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 8) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 4, 42) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(core, M.MAV_CMD_DO_SET_MODE, 1, 9, 0) == M.MAV_RESULT_ACCEPTED  # no state
    assert core.nav.mode is FlightMode.MISSION
    assert command(core, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, 0.5) == M.MAV_RESULT_DENIED
    assert command(core, M.MAV_CMD_DO_SET_MISSION_CURRENT, 5, 0) == M.MAV_RESULT_FAILED
    assert command(core, M.MAV_CMD_DO_LAND_START) == 6                 # CANCELLED: none
    assert command(core, M.MAV_CMD_DO_MOUNT_CONTROL) is None           # no gimbal: no ACK


def test_dataman_restores_lists_and_current_item():
    core = core_for()
    upload(core, [(0.0, 3000.0 * (i + 1), 900.0) for i in range(4)], current=2)
    lat, lon, _ = lla(0.0, 0.0, 0.0)
    core.handle(wire(M.MAVLink_mission_count_message(1, 1, 1, 1)), 0.0)
    core.handle(wire(M.MAVLink_mission_item_int_message(
        1, 1, 0, 5, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0, 1, 9000.0, 0, 0, 0,
        int(lat * 1e7), int(lon * 1e7), 0.0, 1)), 0.0)
    assert core.dataman_dirty and core.nav.current_seq == 2
    state = core.dataman_state()
    restarted = core_for(start_lat_deg=lla(0, 5000, 0)[0])
    restarted._restore(state)
    assert len(restarted.nav.items) == 4 and restarted.nav.current_seq == 2
    assert len(restarted.failsafe.fence.areas) == 1
    assert restarted.nav.mode is FlightMode.LOITER


def test_message_interval_applies_to_the_link_it_came_in_on():
    """PX4 keeps stream rates per MAVLink instance: the companion computer slowing its position
    stream leaves the ground station's link at the default rate."""
    core = core_for()
    core.take_outbox()
    msg = wire(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                              M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 1e6, 0, 0, 0, 0, 0))
    core.handle(msg, 0.0, link=0)
    assert [m.result for m in core.take_outbox() if m.get_type() == "COMMAND_ACK"] == [M.MAV_RESULT_ACCEPTED]
    assert [r for r in core.take_records() if r["event"] == "message_interval"] == [
        {"t_sim_s": 0.0, "event": "message_interval", "link": 0, "stream": "GLOBAL_POSITION_INT", "interval_us": 1000000}]
    counts = {0: 0, 1: 0}
    wall = [0.0]
    for _ in range(100):                     # 10 s at 0.1 s steps
        wall[0] += 0.1
        core.advance(0.1)
        for link in counts:
            counts[link] += sum(m.get_type() == "GLOBAL_POSITION_INT" for m in core.telemetry(wall[0], link))
    assert 9 <= counts[0] <= 11 and 95 <= counts[1] <= 101, counts
