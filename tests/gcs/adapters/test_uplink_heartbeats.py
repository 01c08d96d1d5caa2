"""The ground station's signed heartbeats (issue 15.2): a holder sends them, a command session only
while a request is in flight, and a released link ends with a signed "leaving" one."""

from __future__ import annotations

import json
import threading
import time

import zenoh

from gcs.adapters.uplink import UplinkConfig, UplinkError, ZenohUplink
from shared.plan import Heartbeat, Signer, Verifier, generate_private_key, key_id_of
from shared.plan.keys import command_key, heartbeat_key


def _vehicle(port: int):
    """A bare vehicle-side session: records heartbeats, answers commands after 0.8 s."""
    conf = {"mode": "peer", "listen": {"endpoints": [f"tcp/127.0.0.1:{port}"]},
            "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}}}
    s = zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))
    beats: list[tuple[float, bytes]] = []
    lock = threading.Lock()

    def on_beat(sample) -> None:
        with lock:
            beats.append((time.monotonic(), sample.payload.to_bytes()))

    def on_cmd(q) -> None:
        def later() -> None:
            time.sleep(0.8)
            q.reply(q.key_expr, b'{"accepted": true, "reason": "ok", "detail": {}}')
            q.drop()
        threading.Thread(target=later, daemon=True).start()

    decls = [s.declare_subscriber(heartbeat_key("ts1"), on_beat), s.declare_queryable(command_key("ts1"), on_cmd)]
    return s, beats, decls


def test_holder_beats_command_session_only_while_busy(tcp_port) -> None:
    key = generate_private_key()
    vs, beats, decls = _vehicle(tcp_port)
    verifier = Verifier({key_id_of(key): key.public_key()}, "ts1")
    try:
        up = ZenohUplink(UplinkConfig("ts1", (f"tcp/127.0.0.1:{tcp_port}",), heartbeat_interval_s=0.05),
                         Signer(key, "ts1"))
        assert up.wait_connected(5)
        time.sleep(0.5)
        assert beats == []                                       # idle session: no presence
        from shared.plan import Command
        assert up.send_command(Command("hold")).accepted          # 0.8 s reply: heartbeats meanwhile
        n_busy = len(beats)
        assert n_busy >= 5
        time.sleep(0.3)
        assert len(beats) <= n_busy + 1
        up.hold_link()
        time.sleep(0.5)
        assert len(beats) >= n_busy + 5
        up.release_link()
        time.sleep(0.3)
        last = beats[-1][1]
        up.close()
        payloads = [verifier.verify(b, expect_kinds=("heartbeat",)) for _, b in beats]
        assert all(v.accepted for v in payloads), [v.reason for v in payloads if not v.accepted][:3]
        assert [v.message.payload for v in payloads][-1] == Heartbeat(50, leaving=True)
        assert sum(v.message.payload.leaving for v in payloads) == 1
        assert verifier.verify(last).code.value == "replayed_seq"
    finally:
        for d in decls:
            d.undeclare()
        vs.close()


def test_holding_needs_a_key(tcp_port) -> None:
    up = ZenohUplink(UplinkConfig("ts1", (f"tcp/127.0.0.1:{tcp_port}",)), None)
    try:
        try:
            up.hold_link()
        except UplinkError as exc:
            assert "signed heartbeats" in str(exc)
        else:
            raise AssertionError("hold_link without a key must fail")
    finally:
        up.close()


def test_an_oversized_request_times_out_with_the_reason(tcp_port) -> None:
    """The vehicle's Zenoh drops a message above its largest limit unread (no reply): the ground
    station says why instead of blaming reachability."""
    import pytest

    from onboard.adapters.zenoh_link import ZenohGroundLink
    from onboard.config import ZenohConfig
    from shared.plan.keys import plan_key

    async def scenario() -> str:
        link = ZenohGroundLink("ts1", ZenohConfig(listen=(f"tcp/127.0.0.1:{tcp_port}",), lease_ms=500))
        await link.open()
        try:
            up = ZenohUplink(UplinkConfig("ts1", (f"tcp/127.0.0.1:{tcp_port}",), timeout_s=1.0),
                             Signer(generate_private_key(), "ts1"))
            assert up.wait_connected(5)
            up._sign = lambda payload: bytes(14 << 20)            # a 14 MiB envelope
            with pytest.raises(UplinkError) as err:
                await asyncio.to_thread(up._request, plan_key("ts1"), None)
            up.close()
            return str(err.value)
        finally:
            await link.close()

    import asyncio
    msg = asyncio.run(scenario())
    assert "14680064 bytes, above a vehicle's default plan limit of 12582912 bytes" in msg, msg
