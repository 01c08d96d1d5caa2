"""The sans-I/O mission protocol against PX4's MavlinkMissionManager rules (mavlink_mission.cpp)."""

from __future__ import annotations

import random

import pytest

from sil_testkit import wire
from shared.sil.mavlink import mavlink2 as M
from shared.sil.protocol import MissionProtocol, MissionStore, MissionType

GCS = (255, 190)
OTHER = (254, 1)


def item(seq, lat=49.7, lon=19.2, alt=500.0, command=16, frame=6, mtype=0, current=None,
         src=GCS, target=(1, 1), **p):
    q = {"param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0, **p}
    cur = int(seq == 0) if current is None else current
    return wire(M.MAVLink_mission_item_int_message(
        *target, seq, frame, command, cur, 1, q["param1"], q["param2"], q["param3"],
        q["param4"], int(lat * 1e7), int(lon * 1e7), alt, mtype), src)


def count(n, mtype=0, src=GCS, target=(1, 1)):
    return wire(M.MAVLink_mission_count_message(*target, n, mtype), src)


def kinds(msgs):
    return [m.get_type() for m in msgs]


def upload(proto, items, mtype=0, t=0.0):
    """Answer requests until the one ACK; returns its result (the ACK must be the only reply)."""
    out = proto.handle(count(len(items), mtype), t)
    while out and out[-1].get_type() == "MISSION_REQUEST_INT":
        assert kinds(out) == ["MISSION_REQUEST_INT"]
        out = proto.handle(items[out[-1].seq], t)
    acks = [m for m in out if m.get_type() == "MISSION_ACK"]
    assert len(acks) == 1, kinds(out)
    return acks[0].type


def download(proto, mtype=0, t=1.0):
    out = proto.handle(wire(M.MAVLink_mission_request_list_message(1, 1, mtype)), t)
    n = out[0].count
    got = [proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, s, mtype)), t)[0]
           for s in range(n)]
    assert proto.handle(wire(M.MAVLink_mission_ack_message(1, 1, 0, mtype)), t) == []
    return got


def test_upload_download_roundtrip_with_one_final_ack_and_actual_current_flag():
    store = MissionStore()
    current = {"seq": 3}
    proto = MissionProtocol(store, current_seq=lambda: current["seq"])
    items = [item(i, 49.7 + i * 1e-3) for i in range(5)]          # item 0 flagged current
    assert upload(proto, items) == M.MAV_MISSION_ACCEPTED
    ev = proto.pop_events()
    assert [e.kind for e in ev] == ["uploaded"] and ev[0].current_seq == 0
    got = download(proto)
    assert [g.x for g in got] == [i.x for i in items] and got[0].target_system == 255
    # the flag is the navigator's current item, not the uploader's (PX4 send_mission_item)
    assert [g.current for g in got] == [0, 0, 0, 1, 0]
    legacy_list = proto.handle(wire(M.MAVLink_mission_request_list_message(1, 1, 0)), 2.0)
    assert legacy_list[0].count == 5
    legacy = proto.handle(wire(M.MAVLink_mission_request_message(1, 1, 0, 0)), 2.0)[0]
    assert legacy.get_type() == "MISSION_ITEM" and abs(legacy.x - items[0].x * 1e-7) < 1e-6


def test_duplicate_last_item_after_the_ack_is_acked_again_other_items_get_error():
    proto = MissionProtocol(MissionStore())
    assert upload(proto, [item(0), item(1, 49.71)]) == M.MAV_MISSION_ACCEPTED
    again = proto.handle(item(1, 49.71), 0.5)                     # the sender missed our ACK
    assert kinds(again) == ["MISSION_ACK"] and again[0].type == M.MAV_MISSION_ACCEPTED
    stray = proto.handle(item(0), 0.6)
    assert kinds(stray) == ["STATUSTEXT", "MISSION_ACK"] and stray[1].type == M.MAV_MISSION_ERROR


def test_rerequests_every_quarter_second_and_gives_up_silently_after_5_s():
    store = MissionStore()
    proto = MissionProtocol(store)
    assert upload(proto, [item(0, 49.6)]) == M.MAV_MISSION_ACCEPTED
    proto.pop_events()
    assert proto.handle(count(2), 10.0)[0].seq == 0
    assert proto.poll(10.2) == []
    t, requests = 10.0, 0
    while t < 14.9:                                                # 4.9 s of silence
        t += 0.05
        out = proto.poll(t)
        requests += sum(m.get_type() == "MISSION_REQUEST_INT" for m in out)
        assert "MISSION_ACK" not in kinds(out)
    assert 17 <= requests <= 20 and proto.upload_in_progress       # ~every 0.25 s, no cancel
    proto.handle(item(0, 49.8), 15.0)                              # an answer resets the clock
    t = 15.0
    while t < 20.05:
        t += 0.05
        out = proto.poll(t)
        if "STATUSTEXT" in kinds(out):
            break
    assert 19.9 < t <= 20.1 and "MISSION_ACK" not in kinds(out)
    assert out[-1].text.rstrip("\x00") == "Operation timeout"
    assert [e.kind for e in proto.pop_events()] == ["upload_timeout"]
    assert not proto.upload_in_progress and store.get(0)[0].x == int(49.6e7)


@pytest.mark.parametrize("bad, code", [
    (dict(frame=1), M.MAV_MISSION_UNSUPPORTED_FRAME),               # MAV_FRAME_LOCAL_NED
    (dict(frame=10), M.MAV_MISSION_UNSUPPORTED_FRAME),              # terrain-relative
    (dict(command=18, param1=2.0), M.MAV_MISSION_UNSUPPORTED),      # LOITER_TURNS: not in PX4
    (dict(command=85, frame=2), M.MAV_MISSION_UNSUPPORTED),         # VTOL_LAND without position
    (dict(command=201, param1=4.0), M.MAV_MISSION_INVALID_PARAM1),  # DO_SET_ROI, ROI_TARGET
    (dict(command=5001, frame=5, param1=4.0), M.MAV_MISSION_ERROR),  # fence vertex in a mission
])
def test_items_px4_rejects_keep_the_old_mission(bad, code):
    store = MissionStore()
    proto = MissionProtocol(store)
    old = [item(0), item(1, 49.71)]
    assert upload(proto, old) == M.MAV_MISSION_ACCEPTED
    assert upload(proto, [item(0, 49.8), item(1, **bad), item(2)]) == code
    assert [i.x for i in store.get(0)] == [old[0].x, old[1].x]
    assert proto.pop_events()[-1].kind == "upload_failed"


def test_items_px4_accepts():
    """Speed, delay, camera, jump and RTL items in MAV_FRAME_MISSION, VTOL takeoff, and a
    position out of range (PX4 checks ranges only in the navigator's feasibility check)."""
    items = [item(0), item(1, command=178, frame=2, param2=25.0), item(2, command=93, frame=2,
                                                                      param1=30.0),
             item(3, command=2000, frame=2), item(4, command=177, frame=2, param1=1.0,
                                                 param2=1.0),
             item(5, command=84), item(6, lat=95.0), item(7, command=20, frame=2)]
    proto = MissionProtocol(MissionStore())
    assert upload(proto, items) == M.MAV_MISSION_ACCEPTED


def test_float_item_with_an_int_frame_is_unsupported():
    proto = MissionProtocol(MissionStore())
    proto.handle(count(1), 0.0)
    flt = wire(M.MAVLink_mission_item_message(1, 1, 0, M.MAV_FRAME_GLOBAL_INT, 16, 1, 1, 0, 0, 0,
                                              0, 49.7, 19.2, 500.0, 0))
    out = proto.handle(flt, 0.0)
    assert out[-1].get_type() == "MISSION_ACK" and out[-1].type == M.MAV_MISSION_UNSUPPORTED_FRAME


def test_identical_reupload_changes_nothing_not_even_the_current_flag():
    store = MissionStore()
    proto = MissionProtocol(store)
    items = [item(i, 49.7 + i * 1e-3) for i in range(3)]
    assert upload(proto, items) == M.MAV_MISSION_ACCEPTED
    proto.pop_events()
    flagged_2 = [item(i, 49.7 + i * 1e-3, current=int(i == 2)) for i in range(3)]
    assert upload(proto, flagged_2) == M.MAV_MISSION_ACCEPTED
    ev = proto.pop_events()
    assert [e.kind for e in ev] == ["unchanged"]
    moved = [item(i, 49.7 + i * 1e-3 + (1e-3 if i == 2 else 0.0), current=0) for i in range(3)]
    assert upload(proto, moved) == M.MAV_MISSION_ACCEPTED
    ev = proto.pop_events()
    assert [e.kind for e in ev] == ["uploaded"] and ev[0].current_seq == -1   # none flagged


def test_count_repeated_busy_and_other_partner():
    proto = MissionProtocol(MissionStore())
    assert kinds(proto.handle(count(2), 0.0)) == ["MISSION_REQUEST_INT"]
    again = proto.handle(count(2), 0.1)                            # our request was lost
    assert kinds(again) == ["MISSION_REQUEST_INT"] and again[0].seq == 0
    other = proto.handle(count(1, src=OTHER), 0.1)
    assert kinds(other) == ["MISSION_ACK"] and other[0].type == M.MAV_MISSION_ERROR
    assert other[0].target_system == OTHER[0]
    proto.handle(item(0), 0.2)
    busy = proto.handle(count(2), 0.3)
    assert kinds(busy) == ["STATUSTEXT", "MISSION_ACK"] and busy[1].type == M.MAV_MISSION_ERROR
    assert proto.upload_in_progress
    assert kinds(proto.handle(wire(M.MAVLink_mission_request_list_message(1, 1, 0)), 0.3)) == [
        "STATUSTEXT"]                                              # download ignored, busy


def test_download_requests_must_come_in_order():
    proto = MissionProtocol(MissionStore())
    assert upload(proto, [item(i, 49.7 + i * 1e-3) for i in range(4)]) == M.MAV_MISSION_ACCEPTED
    assert proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 0, 0)), 1.0) == []
    proto.handle(wire(M.MAVLink_mission_request_list_message(1, 1, 0)), 1.0)
    assert kinds(proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 0, 0)), 1.0)) == [
        "MISSION_ITEM_INT"]
    assert kinds(proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 0, 0)), 1.0)) == [
        "MISSION_ITEM_INT"]                                       # the previous one again: ok
    skip = proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 3, 0)), 1.0)
    assert skip[0].get_type() == "MISSION_ACK" and skip[0].type == M.MAV_MISSION_ERROR
    assert proto.state == "idle"


def test_addressing_three_lists_and_clear():
    store = MissionStore()
    proto = MissionProtocol(store)
    assert proto.handle(count(1, target=(0, 0)), 0.0) == []         # target system must be ours
    assert kinds(proto.handle(count(1, target=(1, 190)), 0.0)) == ["MISSION_REQUEST_INT"]
    proto.handle(item(0, target=(1, 190)), 0.0)
    assert upload(proto, [item(0), item(1)]) == M.MAV_MISSION_ACCEPTED
    fence = [item(i, command=5001, frame=5, mtype=1, param1=3.0) for i in range(3)]
    assert upload(proto, fence, mtype=1) == M.MAV_MISSION_ACCEPTED
    rally = [item(0, command=5100, frame=6, mtype=2)]
    assert upload(proto, rally, mtype=2) == M.MAV_MISSION_ACCEPTED
    two_vertex = [item(i, command=5001, frame=5, mtype=1, param1=2.0) for i in range(2)]
    assert upload(proto, two_vertex, mtype=1) == M.MAV_MISSION_ERROR   # < 3 vertices
    assert [len(store.get(t)) for t in MissionType] == [2, 3, 1]
    ack = proto.handle(wire(M.MAVLink_mission_clear_all_message(1, 1, 1)), 0.0)
    assert kinds(ack) == ["MISSION_ACK"] and ack[0].mission_type == 1
    assert [len(store.get(t)) for t in MissionType] == [2, 0, 1]
    proto.handle(wire(M.MAVLink_mission_clear_all_message(1, 1, M.MAV_MISSION_TYPE_ALL)), 0.0)
    assert [len(store.get(t)) for t in MissionType] == [0, 0, 0]
    assert upload(proto, [item(0)]) == M.MAV_MISSION_ACCEPTED
    assert upload(proto, []) == M.MAV_MISSION_ACCEPTED and store.get(0) == ()   # COUNT 0 clears


def test_set_current_and_injected_final_ack_loss():
    store = MissionStore()
    proto = MissionProtocol(store)
    assert upload(proto, [item(i, 49.7 + i * 1e-3) for i in range(3)]) == M.MAV_MISSION_ACCEPTED
    proto.pop_events()
    assert proto.handle(wire(M.MAVLink_mission_set_current_message(1, 1, 2)), 1.0) == []
    assert [(e.kind, e.current_seq) for e in proto.pop_events()] == [("set_current", 2)]
    out = proto.handle(wire(M.MAVLink_mission_set_current_message(1, 1, 7)), 1.0)
    assert "Not in list" in out[0].text
    proto.drop_next_final_ack()
    proto.handle(count(1), 2.0)
    assert proto.handle(item(0, 49.9), 2.0) == []                 # stored, ACK lost
    assert [e.kind for e in proto.pop_events()] == ["uploaded", "final_ack_dropped"]
    assert store.get(0)[0].x == int(49.9e7)
    assert kinds(proto.handle(item(0, 49.9), 2.5)) == ["MISSION_ACK"]   # a retry gets it


def test_500_items_under_20_percent_loss_sans_io():
    """A sender that answers every request over a seeded lossy channel: every item arrives in
    order with PX4's 0.25 s re-requests."""
    rng = random.Random(42)
    store = MissionStore()
    proto = MissionProtocol(store)
    items = [item(i, 49.0 + i * 1e-4) for i in range(500)]
    t = 0.0
    inbox = [m for m in proto.handle(count(500), t) if rng.random() > 0.2]
    acked = False
    while not acked and t < 600.0:
        t += 0.01
        for m in inbox:
            if m.get_type() == "MISSION_ACK":
                acked = True
                assert m.type == M.MAV_MISSION_ACCEPTED
        replies = [items[m.seq] for m in inbox if m.get_type() == "MISSION_REQUEST_INT"]
        inbox = []
        for r in replies:
            if rng.random() > 0.2:
                inbox += [m for m in proto.handle(r, t) if rng.random() > 0.2]
        inbox += [m for m in proto.poll(t) if rng.random() > 0.2]
    assert acked and [i.seq for i in store.get(0)] == list(range(500))
