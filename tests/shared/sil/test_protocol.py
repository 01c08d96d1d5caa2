"""The sans-I/O mission protocol: transfers, retries, rejections, the three lists."""

from __future__ import annotations

import random

import pytest

from shared.sil.mavlink import mavlink2 as M, new_codec
from shared.sil.protocol import MissionProtocol, MissionStore, MissionType

GCS = (255, 190)
_codec = new_codec(*GCS)


def wire(msg):
    """Round-trip through bytes so the message carries the GCS as source."""
    data = msg.pack(_codec)
    return _codec.parse_buffer(data)[0]


def item(seq, lat=49.7, lon=19.2, alt=500.0, command=16, frame=6, mtype=0, **p):
    q = {"param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0, **p}
    return wire(M.MAVLink_mission_item_int_message(
        1, 1, seq, frame, command, int(seq == 0), 1, q["param1"], q["param2"], q["param3"],
        q["param4"], int(lat * 1e7), int(lon * 1e7), alt, mtype))


def count(n, mtype=0):
    return wire(M.MAVLink_mission_count_message(1, 1, n, mtype))


def upload(proto, items, mtype=0, t=0.0):
    out = proto.handle(count(len(items), mtype), t)
    while out and out[0].get_type() == "MISSION_REQUEST_INT":
        out = proto.handle(items[out[0].seq], t)
    assert out and out[0].get_type() == "MISSION_ACK"
    return out[0].type


def test_upload_and_download_roundtrip():
    store = MissionStore()
    proto = MissionProtocol(store)
    items = [item(i, 49.7 + i * 1e-3) for i in range(5)]
    assert upload(proto, items) == M.MAV_MISSION_ACCEPTED
    assert [e.kind for e in proto.pop_events()] == ["uploaded"]
    out = proto.handle(wire(M.MAVLink_mission_request_list_message(1, 1, 0)), 1.0)
    assert out[0].get_type() == "MISSION_COUNT" and out[0].count == 5
    got = proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 3, 0)), 1.0)[0]
    assert got.get_type() == "MISSION_ITEM_INT" and got.x == items[3].x and got.target_system == 255
    legacy = proto.handle(wire(M.MAVLink_mission_request_message(1, 1, 3, 0)), 1.0)[0]
    assert legacy.get_type() == "MISSION_ITEM" and abs(legacy.x - items[3].x * 1e-7) < 1e-6
    bad = proto.handle(wire(M.MAVLink_mission_request_int_message(1, 1, 9, 0)), 1.0)[0]
    assert bad.get_type() == "MISSION_ACK" and bad.type == M.MAV_MISSION_INVALID_SEQUENCE


def test_final_ack_is_repeated():
    proto = MissionProtocol(MissionStore(), ack_copies=3)
    proto.handle(count(1), 0.0)
    out = proto.handle(item(0), 0.0)
    assert [m.get_type() for m in out] == ["MISSION_ACK"] * 3


def test_rerequest_on_timeout_then_give_up():
    proto = MissionProtocol(MissionStore(), retry_timeout_s=0.25, max_retries=3)
    assert proto.handle(count(2), 0.0)[0].seq == 0
    assert proto.poll(0.2) == []
    again = proto.poll(0.26)
    assert again[0].get_type() == "MISSION_REQUEST_INT" and again[0].seq == 0
    proto.poll(0.6)
    proto.poll(0.9)
    out = proto.poll(1.2)                 # 4th timeout > max_retries
    assert out[0].get_type() == "MISSION_ACK"
    assert out[0].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert [e.kind for e in proto.pop_events()] == ["upload_timeout"]
    assert not proto.upload_in_progress


@pytest.mark.parametrize("bad, code", [
    (dict(frame=1), M.MAV_MISSION_UNSUPPORTED_FRAME),          # MAV_FRAME_LOCAL_NED
    (dict(frame=10), M.MAV_MISSION_UNSUPPORTED_FRAME),         # terrain-relative
    (dict(command=84), M.MAV_MISSION_UNSUPPORTED),             # VTOL takeoff
    (dict(lat=91.0), M.MAV_MISSION_INVALID_PARAM5_X),
    (dict(lon=-181.0), M.MAV_MISSION_INVALID_PARAM6_Y),
    (dict(alt=float("nan")), M.MAV_MISSION_INVALID_PARAM7),
    (dict(command=19, param1=-5.0), M.MAV_MISSION_INVALID_PARAM1),
])
def test_bad_item_rejected_and_old_mission_kept(bad, code):
    store = MissionStore()
    proto = MissionProtocol(store)
    old = [item(0), item(1, 49.71)]
    assert upload(proto, old) == M.MAV_MISSION_ACCEPTED
    new = [item(0, 49.8), item(1, **bad), item(2)]
    assert upload(proto, new) == code
    assert [i.x for i in store.get(0)] == [old[0].x, old[1].x]
    assert proto.pop_events()[-1].kind == "upload_rejected"


def test_too_many_items_no_space():
    store = MissionStore()
    proto = MissionProtocol(store, max_items=10)
    out = proto.handle(count(11), 0.0)
    assert out[0].type == M.MAV_MISSION_NO_SPACE and not proto.upload_in_progress


def test_three_lists_are_separate_and_clear():
    store = MissionStore()
    proto = MissionProtocol(store)
    assert upload(proto, [item(0), item(1)]) == M.MAV_MISSION_ACCEPTED
    fence = [item(i, command=5001, frame=5, mtype=1, param1=3.0) for i in range(3)]
    assert upload(proto, fence, mtype=1) == M.MAV_MISSION_ACCEPTED
    rally = [item(0, command=5100, frame=6, mtype=2)]
    assert upload(proto, rally, mtype=2) == M.MAV_MISSION_ACCEPTED
    # a waypoint is not a fence vertex
    assert upload(proto, [item(0, mtype=1)], mtype=1) == M.MAV_MISSION_UNSUPPORTED
    assert [len(store.get(t)) for t in MissionType] == [2, 3, 1]
    proto.handle(wire(M.MAVLink_mission_clear_all_message(1, 1, 1)), 0.0)
    assert [len(store.get(t)) for t in MissionType] == [2, 0, 1]
    proto.handle(wire(M.MAVLink_mission_clear_all_message(1, 1, M.MAV_MISSION_TYPE_ALL)), 0.0)
    assert [len(store.get(t)) for t in MissionType] == [0, 0, 0]


def test_lost_ack_answered_again_on_duplicate_last_item():
    proto = MissionProtocol(MissionStore(), ack_copies=1)
    proto.handle(count(2), 0.0)
    proto.handle(item(0), 0.0)
    assert proto.handle(item(1), 0.0)[0].type == M.MAV_MISSION_ACCEPTED
    again = proto.handle(item(1), 0.5)
    assert again[0].get_type() == "MISSION_ACK" and again[0].type == M.MAV_MISSION_ACCEPTED


def test_500_items_under_20_percent_loss_sans_io():
    """A patient simulated sender over a seeded lossy channel: every item arrives in order."""
    rng = random.Random(42)
    store = MissionStore()
    proto = MissionProtocol(store, retry_timeout_s=0.1, max_retries=50)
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
