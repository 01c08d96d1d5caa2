"""MAVSDK 4's mission transfers against the SIL: back-to-back uploads on a clean link, and the
injected loss of a final MISSION_ACK (the hook the daemon's lost-ACK tests use)."""

from __future__ import annotations

import math

import pytest

from conformance_kit import START, connect, running_sil

pytestmark = pytest.mark.timeout(120)


def _items(n: int, shift_m: float = 0.0) -> list:
    from mavsdk.plugins.mission_raw import MissionItem
    lat0 = START[0] + shift_m / 111_195.0
    return [MissionItem(i, 6, 16, int(i == 0), 1, 0.0, 0.0, 0.0, math.nan,
                        int(round((lat0 + 0.01 * (i + 1)) * 1e7)), int(round(START[1] * 1e7)),
                        80.0, 0) for i in range(n)]


async def test_30_back_to_back_uploads_on_a_clean_link(udp_port):
    """Issue 16 item 1: with one final ACK per transfer no upload fails (with three copies,
    1-7 of 30 failed with PROTOCOL_ERROR: the leftover copies answered the next transfer)."""
    failures = []
    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            for k in range(30):
                try:
                    await drone.mission_raw.upload_mission(_items(20, shift_m=10.0 * k))
                except Exception as exc:          # noqa: BLE001 - counted, reported below
                    failures.append((k, repr(exc)))
    assert failures == []
    assert len(sil.events("mission_uploaded")) == 30


async def test_lost_final_ack_fails_the_upload_but_the_mission_is_stored(udp_port):
    """Hook `drop-final-ack`: exactly the final MISSION_ACK of the next upload is lost. MAVSDK
    does not repeat its last item, so the upload fails on its side while the vehicle stored
    the mission: a download shows it (what the daemon must do, issue 16 "What to build" 3)."""
    from mavsdk.plugins.mission_raw import MissionRawError

    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            items = _items(5)
            sil.apply_fault("drop-final-ack")
            sil.wait_for_event("fault", 2.0, lambda e: e["kind"] == "drop-final-ack")
            with pytest.raises(MissionRawError):
                await drone.mission_raw.upload_mission(items)
            back = await drone.mission_raw.download_mission()
            assert [(i.x, i.y) for i in back] == [(i.x, i.y) for i in items]
            await drone.mission_raw.upload_mission(_items(5, shift_m=500.0))   # next one fine
    assert [e["event"] for e in sil.events() if e["event"] in (
        "final_ack_dropped", "mission_uploaded")] == ["mission_uploaded", "final_ack_dropped",
                                                      "mission_uploaded"]
