"""The ground-link role: requests from the GCS in, replies and status out, GCS liveliness.

`GroundLink` is what the services use; `ZenohGroundLink` (``zenoh_link.py``) is the real adapter
and `LoopbackGroundLink` below is the in-process fake with the same contract (one contract test
suite runs over both). Payloads are bytes: verification and decoding happen in the services.

Contract:

- ``await open()`` starts receiving; ``await recv()`` returns the next `GroundRequest` or
  `GroundLinkEvent` in arrival order (FIFO, unbounded but small: requests are replied to before the
  GCS sends the next chunk).
- ``request.respond(data)`` sends the reply exactly once (a second call raises); if the service
  never responds the request is answered ``{"accepted": false, "reason": "dropped"}`` on close.
- ``publish_status(data)`` / ``publish_mission(data)`` never block (a slow link drops samples,
  never requests).
- ``await close()`` is idempotent; after it ``recv`` and the publishers raise `LinkClosedError`.
"""

from __future__ import annotations

import asyncio
import enum
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

REQUEST_KINDS = ("plan", "map", "cmd")


class LinkClosedError(RuntimeError):
    """The ground link was used after ``close()``."""


class GcsPresence(enum.Enum):
    UP = "up"
    DOWN = "down"


@dataclass(frozen=True)
class GroundLinkEvent:
    presence: GcsPresence


@dataclass(eq=False)
class GroundRequest:
    kind: str                                   # "plan" | "map" | "cmd"
    payload: bytes
    _reply: Callable[[bytes], None] = field(repr=False)
    _done: bool = False

    @property
    def responded(self) -> bool:
        return self._done

    def respond(self, data: bytes) -> None:
        if self._done:
            raise RuntimeError("request already responded")
        self._done = True
        self._reply(data)


DROPPED_REPLY = json.dumps({"accepted": False, "reason": "dropped: daemon shutting down", "detail": {}}).encode()


class GroundLink(Protocol):
    async def open(self) -> None: ...
    async def recv(self) -> GroundRequest | GroundLinkEvent: ...
    def publish_status(self, data: bytes) -> None: ...
    def publish_mission(self, data: bytes) -> None: ...
    async def close(self) -> None: ...


class LoopbackGroundLink:
    """In-process ground link; the test/GCS side is `LoopbackGcs` from ``gcs_side()``."""

    def __init__(self) -> None:
        self._queue: asyncio.Queue[GroundRequest | GroundLinkEvent] = asyncio.Queue()
        self._open = False
        self._closed = False
        self._pending: set[GroundRequest] = set()
        self.statuses: list[bytes] = []
        self.missions: list[bytes] = []
        self._status_waiters: list[asyncio.Future[bytes]] = []
        self._gcs_alive = False

    async def open(self) -> None:
        if self._closed:
            raise LinkClosedError("loopback ground link is closed")
        self._open = True

    async def recv(self) -> GroundRequest | GroundLinkEvent:
        if self._closed:
            raise LinkClosedError("loopback ground link is closed")
        return await self._queue.get()

    def publish_status(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosedError("loopback ground link is closed")
        self.statuses.append(bytes(data))
        del self.statuses[:-100]
        for w in self._status_waiters:
            if not w.done():
                w.set_result(bytes(data))
        self._status_waiters.clear()

    def publish_mission(self, data: bytes) -> None:
        if self._closed:
            raise LinkClosedError("loopback ground link is closed")
        self.missions.append(bytes(data))
        del self.missions[:-20]

    async def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for r in list(self._pending):
            if not r.responded:
                r.respond(DROPPED_REPLY)
        self._pending.clear()

    def gcs_side(self) -> LoopbackGcs:
        return LoopbackGcs(self)

    # ---- GCS side
    def _inject(self, kind: str, payload: bytes, fut: asyncio.Future[bytes]) -> None:
        def reply(data: bytes) -> None:
            self._pending.discard(req)
            if not fut.done():
                fut.set_result(bytes(data))
        req = GroundRequest(kind, bytes(payload), reply)
        self._pending.add(req)
        self._queue.put_nowait(req)


class LoopbackGcs:
    """The ground station end of a `LoopbackGroundLink` (same methods as the Zenoh test client)."""

    def __init__(self, link: LoopbackGroundLink) -> None:
        self._link = link

    async def request(self, kind: str, payload: bytes, timeout_s: float = 5.0) -> bytes:
        if kind not in REQUEST_KINDS:
            raise ValueError(f"kind: {kind!r} is not one of {', '.join(REQUEST_KINDS)}")
        fut: asyncio.Future[bytes] = asyncio.get_running_loop().create_future()
        self._link._inject(kind, payload, fut)
        async with asyncio.timeout(timeout_s):
            return await fut

    async def set_alive(self, alive: bool) -> None:
        if alive != self._link._gcs_alive:
            self._link._gcs_alive = alive
            self._link._queue.put_nowait(GroundLinkEvent(GcsPresence.UP if alive else GcsPresence.DOWN))

    async def next_status(self, timeout_s: float = 5.0) -> bytes:
        fut: asyncio.Future[bytes] = asyncio.get_running_loop().create_future()
        self._link._status_waiters.append(fut)
        async with asyncio.timeout(timeout_s):
            return await fut

    async def close(self) -> None:
        await self.set_alive(False)
