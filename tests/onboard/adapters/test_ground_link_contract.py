"""One contract suite over LoopbackGroundLink and ZenohGroundLink (real sessions on 127.0.0.1)."""

from __future__ import annotations

import asyncio
import json

import pytest

from onboard.adapters.ground import GcsPresence, GroundLinkEvent, GroundRequest, LinkClosedError, LoopbackGroundLink
from onboard.config import ZenohConfig
from onboard.core.intake import LANE_OF, IntakeLimits, Lane

from zenoh_gcs_client import ZenohGcs


LIMITS = IntakeLimits(max_bytes={"cmd": 4096, "heartbeat": 1024, "plan": 12 << 20, "map": 6 << 20})


@pytest.fixture(params=["loopback", "zenoh"])
async def pair(request, tcp_port):
    if request.param == "loopback":
        link = LoopbackGroundLink(LIMITS)
        await link.open()
        gcs = link.gcs_side()
    else:
        from onboard.adapters.zenoh_link import ZenohGroundLink
        link = ZenohGroundLink("ts1", ZenohConfig(listen=(f"tcp/127.0.0.1:{tcp_port}",), lease_ms=500), LIMITS)
        await link.open()
        gcs = await asyncio.to_thread(ZenohGcs, "ts1", f"tcp/127.0.0.1:{tcp_port}")
    try:
        yield link, gcs
    finally:
        await gcs.close()
        await link.close()


async def next_request(link, lane: Lane = Lane.SMALL) -> GroundRequest:
    while True:
        item = await asyncio.wait_for(link.recv(lane), 5)
        if isinstance(item, GroundRequest):
            return item


async def serve(link, n: int = 1, lane: Lane = Lane.SMALL):
    for _ in range(n):
        req = await next_request(link, lane)
        req.respond(json.dumps({"accepted": True, "reason": req.kind, "detail": {"n": len(req.payload)}}).encode())
        link.gate.release(req, True)


@pytest.mark.parametrize("kind", ["plan", "map", "cmd"])
async def test_request_reply(pair, kind) -> None:
    link, gcs = pair
    server = asyncio.ensure_future(serve(link, lane=LANE_OF[kind]))
    out = json.loads(await gcs.request(kind, b"x" * 1000))
    await server
    assert out == {"accepted": True, "reason": kind, "detail": {"n": 1000}}


async def test_large_payload(pair) -> None:
    link, gcs = pair
    server = asyncio.ensure_future(serve(link, lane=Lane.BULK))
    out = json.loads(await gcs.request("map", bytes(2 * 1024 * 1024)))
    await server
    assert out["detail"]["n"] == 2 * 1024 * 1024


@pytest.mark.parametrize("kind, size", [("cmd", 4097), ("map", (6 << 20) + 1), ("plan", (12 << 20) + 1)])
async def test_oversize_refused_at_the_gate(pair, kind, size) -> None:
    """Issue 15.1: the size limit per key comes before anything else; the request never reaches recv."""
    link, gcs = pair
    out = json.loads(await gcs.request(kind, bytes(size)))
    assert out["accepted"] is False and out["reason"].startswith(f"too_large: {size} bytes on {kind}")
    assert link.gate.shed_counts["too_large"] == 1
    with pytest.raises(TimeoutError):
        await asyncio.wait_for(link.recv(LANE_OF[kind]), 0.3)


async def test_zenoh_drops_a_message_above_every_limit_unread(tcp_port) -> None:
    """Issue 15.1/15.3: above the largest per-key limit (+ framing) Zenoh itself drops the message
    (transport.link.rx.max_message_size): no Python callback, no memory; the session stays up."""
    from onboard.adapters.zenoh_link import ZenohGroundLink
    link = ZenohGroundLink("ts1", ZenohConfig(listen=(f"tcp/127.0.0.1:{tcp_port}",), lease_ms=500), LIMITS)
    await link.open()
    gcs = await asyncio.to_thread(ZenohGcs, "ts1", f"tcp/127.0.0.1:{tcp_port}")
    try:
        with pytest.raises(TimeoutError):
            await gcs.request("plan", bytes(14 << 20), timeout_s=1.0)
        assert link.gate.shed_counts.get("too_large", 0) == 0
        server = asyncio.ensure_future(serve(link, lane=Lane.SMALL))
        out = json.loads(await gcs.request("cmd", b"x" * 100))
        await server
        assert out["accepted"] is True
    finally:
        await gcs.close()
        await link.close()


async def test_heartbeat_in_the_small_lane_without_reply(pair) -> None:
    link, gcs = pair
    for _ in range(100):                              # Zenoh: the subscriber may take a moment to match
        await gcs.heartbeat(b"beat")
        try:
            item = await asyncio.wait_for(link.recv(Lane.SMALL), 0.1)
            break
        except TimeoutError:
            continue
    assert isinstance(item, GroundRequest) and (item.kind, item.payload) == ("heartbeat", b"beat")
    item.respond(b"ignored")                          # no reply channel: a no-op


async def test_liveliness_up_down(pair) -> None:
    link, gcs = pair
    await gcs.set_alive(True)
    item = await asyncio.wait_for(link.recv(), 5)
    assert item == GroundLinkEvent(GcsPresence.UP)
    await gcs.set_alive(False)
    item = await asyncio.wait_for(link.recv(), 5)
    assert item == GroundLinkEvent(GcsPresence.DOWN)


async def test_status_published(pair) -> None:
    link, gcs = pair
    got = asyncio.ensure_future(gcs.next_status())
    for _ in range(50):
        if got.done():
            break
        link.publish_status(b'{"state":"IDLE"}')
        await asyncio.sleep(0.05)
    assert await got == b'{"state":"IDLE"}'


async def test_close_answers_pending_and_is_idempotent(pair) -> None:
    link, gcs = pair
    pending = asyncio.ensure_future(gcs.request("cmd", b"hold"))
    req = await next_request(link)
    assert req.kind == "cmd" and req.payload == b"hold"
    await link.close()
    await link.close()
    out = json.loads(await pending)
    assert out["accepted"] is False and "dropped" in out["reason"]
    with pytest.raises(LinkClosedError):
        await link.recv()
    with pytest.raises(LinkClosedError):
        link.publish_status(b"{}")
    with pytest.raises(LinkClosedError):
        link.publish_mission(b"{}")
