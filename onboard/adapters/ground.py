"""The ground-link role: requests from the GCS in, replies and status out, GCS presence.

`GroundLink` is what the services use; `ZenohGroundLink` (``zenoh_link.py``) is the real adapter
and `LoopbackGroundLink` below is the in-process fake with the same contract (one contract test
suite runs over both). Payloads are bytes: verification and decoding happen in the services.

Contract:

- Every arriving request passes the link's `IntakeGate` first (`onboard.core.intake`): one over
  its key's size limit or over its lane's budget is answered at once with a refusal (its bytes
  are not even copied) and never reaches the services.
- ``await open()`` starts receiving; ``await recv(lane)`` returns the next admitted request of
  that lane in arrival order: `Lane.SMALL` (commands, heartbeats, and the `GroundLinkEvent`s of
  the GCS liveliness token), `Lane.BULK` (plans, map chunks). The service must call
  ``gate.release(request, verified)`` once it has verified a request.
- ``request.respond(data)`` sends the reply exactly once (a second call raises); heartbeats have
  no reply (``respond`` is a no-op); if the service never responds the request is answered
  ``{"accepted": false, "reason": "dropped"}`` on close.
- ``publish_status(data)`` / ``publish_mission(data)`` never block (a slow link drops samples,
  never requests).
- ``await close()`` is idempotent; after it ``recv`` and the publishers raise `LinkClosedError`.
"""

from __future__ import annotations

import asyncio
import enum
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from onboard.core.intake import Admission, Intake, IntakeLimits, Lane, LaneQueue
from onboard.errors import LinkClosedError

REQUEST_KINDS = ("plan", "map", "cmd")


class GcsPresence(enum.Enum):
    UP = "up"
    DOWN = "down"


@dataclass(frozen=True)
class GroundLinkEvent:
    presence: GcsPresence


@dataclass(eq=False)
class GroundRequest:
    kind: str                                   # "plan" | "map" | "cmd" | "heartbeat"
    payload: bytes
    _reply: Callable[[bytes], None] | None = field(repr=False)
    _done: bool = False
    lane: Lane = Lane.SMALL

    @property
    def responded(self) -> bool:
        return self._done

    def respond(self, data: bytes) -> None:
        if self._done:
            raise RuntimeError("request already responded")
        self._done = True
        if self._reply is not None:
            self._reply(data)


DROPPED_REPLY = json.dumps({"accepted": False, "reason": "dropped: daemon shutting down", "detail": {}}).encode()


def refusal(reason: str) -> bytes:
    """The reply bytes of a request refused before it was read (`shared.plan.Reply` JSON)."""
    return json.dumps({"accepted": False, "reason": reason, "detail": {}}).encode()


class IntakeGate:
    """`onboard.core.intake.Intake` made safe for the transport threads, plus the small lane's prefilter.

    ``admit`` is called on the thread the request arrives on (before its bytes are copied);
    ``prefilter`` (set by the service: `shared.plan.Verifier.prefilter`) then refuses small-lane
    envelopes that are malformed or name an unknown key before they are queued; ``release`` is
    called by the service once a request is verified (or refused by verification).
    """

    def __init__(self, limits: IntakeLimits | None = None, clock_s: Callable[[], float] = time.monotonic) -> None:
        self.limits = limits or IntakeLimits()
        self._clock = clock_s
        self._intake = Intake(self.limits, clock_s())
        self._lock = threading.Lock()
        self._bulk_pending = 0
        self.prefilter: Callable[[bytes], str | None] | None = None
        self.prefiltered = 0

    def admit(self, kind: str, size: int) -> Admission:
        with self._lock:
            a = self._intake.admit(kind, size, self._bulk_pending, self._clock())
            if a.ok and a.lane is Lane.BULK:
                self._bulk_pending += 1
            return a

    def refuse_early(self, req: GroundRequest) -> str | None:
        """The prefilter's reason to refuse a small-lane request before queueing it, or None."""
        if req.lane is not Lane.SMALL or self.prefilter is None:
            return None
        reason = self.prefilter(req.payload)
        if reason is not None:
            with self._lock:
                self.prefiltered += 1
        return reason

    def release(self, req: GroundRequest, verified: bool) -> None:
        with self._lock:
            if req.lane is Lane.BULK:
                self._bulk_pending = max(0, self._bulk_pending - 1)
            self._intake.settle(req.kind, len(req.payload), verified, self._clock())

    def evicted(self) -> None:
        with self._lock:
            self._intake.evicted()

    @property
    def shed_counts(self) -> dict[str, int]:
        with self._lock:
            return {**{k.value: v for k, v in self._intake.shed_counts.items()}, "prefiltered": self.prefiltered}


class LaneBuffers:
    """The lanes' queues on the event-loop side (`onboard.core.intake.LaneQueue` + a wake-up each).

    ``put`` (event loop thread) queues a request or link event; a small-lane request dropped as
    the oldest of a full queue is answered ``busy`` at once. ``get`` waits for the next item.
    """

    def __init__(self, gate: IntakeGate) -> None:
        self.gate = gate
        self._queues = {lane: LaneQueue(lane, gate.limits.max_pending[lane]) for lane in Lane}
        self._wake = {lane: asyncio.Event() for lane in Lane}

    def put(self, item: GroundRequest | GroundLinkEvent, lane: Lane) -> None:
        dropped = self._queues[lane].push(item)
        if isinstance(dropped, GroundRequest):
            self.gate.evicted()
            if not dropped.responded:
                dropped.respond(refusal(f"busy: dropped as the oldest of {self._queues[lane].max_pending} "
                                        f"waiting {lane.value}-lane requests; retry"))
        self._wake[lane].set()

    async def get(self, lane: Lane) -> GroundRequest | GroundLinkEvent:
        q = self._queues[lane]
        while not len(q):
            self._wake[lane].clear()
            await self._wake[lane].wait()
        item: GroundRequest | GroundLinkEvent = q.pop()
        return item

    def drain(self) -> list[GroundRequest | GroundLinkEvent]:
        return [x for q in self._queues.values() for x in q.drain()]


class GroundLink(Protocol):
    gate: IntakeGate

    async def open(self) -> None: ...
    async def recv(self, lane: Lane = Lane.SMALL) -> GroundRequest | GroundLinkEvent: ...
    def publish_status(self, data: bytes) -> None: ...
    def publish_mission(self, data: bytes) -> None: ...
    async def close(self) -> None: ...


class LoopbackGroundLink:
    """In-process ground link; the test/GCS side is `LoopbackGcs` from ``gcs_side()``."""

    def __init__(self, limits: IntakeLimits | None = None) -> None:
        self.gate = IntakeGate(limits)
        self._lanes = LaneBuffers(self.gate)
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

    async def recv(self, lane: Lane = Lane.SMALL) -> GroundRequest | GroundLinkEvent:
        if self._closed:
            raise LinkClosedError("loopback ground link is closed")
        return await self._lanes.get(lane)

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
    def _inject(self, kind: str, payload: bytes, fut: asyncio.Future[bytes] | None) -> None:
        def reply(data: bytes) -> None:
            self._pending.discard(req)
            if fut is not None and not fut.done():
                fut.set_result(bytes(data))
        a = self.gate.admit(kind, len(payload))
        if not a.ok or a.lane is None:
            if fut is not None:
                fut.set_result(refusal(a.reason))
            return
        req = GroundRequest(kind, bytes(payload), reply if fut is not None else None, lane=a.lane)
        reason = self.gate.refuse_early(req)
        if reason is not None:
            req.respond(refusal(reason))
            return
        if fut is not None:
            self._pending.add(req)
        self._lanes.put(req, a.lane)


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

    async def heartbeat(self, wire: bytes) -> None:
        """Put one (signed) heartbeat envelope; it has no reply."""
        self._link._inject("heartbeat", wire, None)

    async def set_alive(self, alive: bool) -> None:
        if alive != self._link._gcs_alive:
            self._link._gcs_alive = alive
            self._link._lanes.put(GroundLinkEvent(GcsPresence.UP if alive else GcsPresence.DOWN), Lane.SMALL)

    async def next_status(self, timeout_s: float = 5.0) -> bytes:
        fut: asyncio.Future[bytes] = asyncio.get_running_loop().create_future()
        self._link._status_waiters.append(fut)
        async with asyncio.timeout(timeout_s):
            return await fut

    async def close(self) -> None:
        await self.set_alive(False)
