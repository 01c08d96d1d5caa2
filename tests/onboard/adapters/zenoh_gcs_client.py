"""A minimal GCS-side Zenoh client for tests (the real one is H7's gcs/adapters)."""

from __future__ import annotations

import asyncio
import json

import zenoh

from shared.plan import keys


def gcs_config(connect: str, lease_ms: int = 1000) -> zenoh.Config:
    return zenoh.Config.from_json5(json.dumps({
        "mode": "peer", "listen": {"endpoints": []},
        "connect": {"endpoints": [connect], "retry": {"period_init_ms": 100, "period_max_ms": 500,
                                                      "period_increase_factor": 1.5}},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"shared_memory": {"enabled": False}, "link": {"tx": {"lease": lease_ms, "keep_alive": 4}},
                      "unicast": {"open_timeout": 1000, "accept_timeout": 1000}}}))


class ZenohGcs:
    """Same methods as `LoopbackGcs`: request(kind, payload), set_alive(bool), next_status(), close()."""

    def __init__(self, vehicle_id: str, connect: str) -> None:
        self.vid = vehicle_id
        self.session = zenoh.open(gcs_config(connect))
        self._token = None
        self._status: asyncio.Queue[bytes] | None = None
        self._sub = None

    async def request(self, kind: str, payload: bytes, timeout_s: float = 5.0) -> bytes:
        key = {"plan": keys.plan_key, "map": keys.map_key, "cmd": keys.command_key}[kind](self.vid)
        deadline = asyncio.get_running_loop().time() + timeout_s

        def get() -> bytes | None:
            for reply in self.session.get(key, payload=payload, timeout=timeout_s):
                if reply.ok is not None:
                    return reply.ok.payload.to_bytes()
            return None
        while True:   # the daemon's queryable may not be known yet right after connecting
            out = await asyncio.to_thread(get)
            if out is not None:
                return out
            if asyncio.get_running_loop().time() > deadline:
                raise TimeoutError(f"no reply on {key}")
            await asyncio.sleep(0.1)

    async def heartbeat(self, wire: bytes) -> None:
        """Put one (signed) heartbeat envelope on ``gcs/heartbeat`` (no reply)."""
        await asyncio.to_thread(self.session.put, keys.heartbeat_key(self.vid), wire)

    async def set_alive(self, alive: bool) -> None:
        if alive and self._token is None:
            self._token = self.session.liveliness().declare_token(keys.gcs_alive_key(self.vid))
        elif not alive and self._token is not None:
            self._token.undeclare()
            self._token = None

    async def next_status(self, timeout_s: float = 5.0) -> bytes:
        if self._status is None:
            loop = asyncio.get_running_loop()
            q: asyncio.Queue[bytes] = asyncio.Queue()
            self._status = q
            self._sub = self.session.declare_subscriber(
                keys.status_key(self.vid),
                lambda s: loop.call_soon_threadsafe(q.put_nowait, s.payload.to_bytes()))
        return await asyncio.wait_for(self._status.get(), timeout_s)

    async def close(self) -> None:
        if self.session is not None:
            s, self.session = self.session, None
            await asyncio.to_thread(s.close)
