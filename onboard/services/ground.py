"""`GroundService`: requests from the GCS -> verified messages -> the mission core / map service.

Two lanes, each its own task (`onboard.core.intake.Lane`): the *small* lane (heartbeats,
commands, liveliness events) and the *bulk* lane (plans, map chunks), so a large plan being
verified never delays a command or a heartbeat. Requests arrive already admitted by the link's
`IntakeGate` (size limit per key, lane budget); here each is verified (`shared.plan.Verifier`:
signature over the raw bytes before the body is decoded), bulk ones in a worker thread so the
event loop (status, watchdog) never waits for them, and the gate is told whether it verified (a
failed request costs its lane more budget than a good one).

A rejected request is answered at once with the verifier's reason and changes nothing. An
accepted one refreshes the link lease (`LinkEvent.MESSAGE`; a ``leaving`` heartbeat sends
`LinkEvent.LEAVING`) and the replay table (persisted: at once for requests, throttled for
heartbeats). Plans are checked against the autopilot's mission capacity, then decided by the
mission core (``ask``); the acceptance of a plan or a command is sent only once what the core
decided and the replay table are on disk (``durable``: the persist service's flush; a failed write
is logged and retried, the reply still sent), so a daemon killed right after acknowledging a
request restarts with it. A refusal changed nothing to keep and is sent at once (its replay table
write is started, not awaited), so a flood of refused requests costs no fsync wait. Map chunks are written to the store (in a thread) and, when complete and
hashed, the bundle is activated by the `MapService` before the last reply (``complete: true``).
GCS liveliness becomes `LinkEvent.TOKEN_UP` / ``TOKEN_DOWN`` (ignored by a monitor that requires
signed heartbeats).

Error handling: every request's handling is contained: any exception becomes a rejection with its
reason (logged with the traceback), so no message can stop the daemon. Rejections are logged one
by one up to ``log_burst`` per ``log_period_s``, then summarised (a flood cannot flood the journal).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections import Counter
from collections.abc import Awaitable, Callable
from typing import Any

from shared.maps import MapError
from shared.plan import Command, Heartbeat, MapChunk, MapTransferBegin, Plan, Reply, Verdict, Verifier
from shared.plan.codec import encode
from onboard.adapters.ground import GcsPresence, GroundLink, GroundLinkEvent, GroundRequest
from onboard.adapters.store import FileMapStore, StoreError
from onboard.core import CommandReceived, LinkEvent, PlanReceived
from onboard.core.checker import mission_capacity_problem
from onboard.core.intake import Lane
from onboard.errors import StratosError
from onboard.services.maps import MapService

log = logging.getLogger(__name__)

_KINDS = {"plan": ("plan",), "cmd": ("command",), "map": ("map_begin", "map_chunk"), "heartbeat": ("heartbeat",)}
_INLINE_BYTES = 64 * 1024          # verified on the event loop below this size, in a thread above


class _RejectLog:
    """At most ``burst`` rejection records per ``period_s``; the rest are counted and summarised."""

    def __init__(self, burst: int, period_s: float) -> None:
        self.burst, self.period_s = burst, period_s
        self._t0 = time.monotonic()
        self._n = 0
        self._suppressed: Counter[str] = Counter()

    def __call__(self, key: str, reason: str) -> None:
        now = time.monotonic()
        if now - self._t0 >= self.period_s:
            if self._suppressed:
                log.warning("%d more requests rejected in %.0f s", sum(self._suppressed.values()), self.period_s,
                            extra={"event": "requests_rejected", "by_code": dict(self._suppressed)})
            self._t0, self._n = now, 0
            self._suppressed.clear()
        self._n += 1
        if self._n <= self.burst:
            log.warning("rejected %s request: %s", key, reason,
                        extra={"event": "request_rejected", "key": key, "reason": reason})
        else:
            self._suppressed[reason.split(":", 1)[0]] += 1


class GroundService:
    def __init__(self, link: GroundLink, verifier: Verifier, store: FileMapStore, maps: MapService, *,
                 post_link: Callable[[LinkEvent], None], ask: Callable[[Any], Awaitable[Reply]],
                 save_replay: Callable[..., None], mission_capacity: Callable[[], int | None] = lambda: None,
                 durable: Callable[[], Awaitable[None]] | None = None,
                 housekeeping_s: float = 10.0, log_burst: int = 20, log_period_s: float = 10.0) -> None:
        self.link = link
        self.verifier = verifier
        self.store = store
        self.maps = maps
        self._post_link = post_link
        self._ask = ask
        self._save_replay = save_replay
        self._capacity = mission_capacity
        self._durable = durable
        self._housekeeping_s = housekeeping_s
        self._log_rejected = _RejectLog(log_burst, log_period_s)
        self._bulk_verify = asyncio.Lock()
        self.requests = 0
        self.rejected = 0
        self.heartbeats = 0
        link.gate.prefilter = verifier.prefilter       # malformed / unknown-key small requests: refused on arrival

    async def run(self) -> None:
        async with asyncio.TaskGroup() as tg:
            tg.create_task(self._lane(Lane.SMALL), name="ground-small")
            tg.create_task(self._lane(Lane.BULK), name="ground-bulk")
            tg.create_task(self._housekeeping(), name="ground-housekeeping")

    async def _lane(self, lane: Lane) -> None:
        while True:
            item = await self.link.recv(lane)
            if isinstance(item, GroundLinkEvent):
                self._post_link(LinkEvent.TOKEN_UP if item.presence is GcsPresence.UP else LinkEvent.TOKEN_DOWN)
                continue
            reply = await self._contained(item)
            if reply is not None and not item.responded:
                item.respond(encode(reply))
            await asyncio.sleep(0)           # one request at a time: let status / watchdog run between

    async def _housekeeping(self) -> None:
        """Expire idle map transfers; log what the intake gate shed since the last time (if anything)."""
        last: dict[str, int] = {}
        while True:
            await asyncio.sleep(self._housekeeping_s)
            try:
                await asyncio.to_thread(self.store.expire_transfers)
            except OSError as exc:
                log.error("transfer clean-up failed: %s", exc, extra={"event": "housekeeping_failed"})
            counts = self.link.gate.shed_counts
            delta = {k: v - last.get(k, 0) for k, v in counts.items() if v - last.get(k, 0)}
            last = counts
            if delta:
                log.warning("intake shed %d requests before verification", sum(delta.values()),
                            extra={"event": "intake_shed", "by_reason": delta})

    async def _contained(self, req: GroundRequest) -> Reply | None:
        try:
            return await self._handle(req)
        except Exception as exc:     # never let one request end the daemon; report it
            log.exception("handling a %s request failed", req.kind, extra={"event": "request_failed", "key": req.kind})
            return Reply.reject(f"internal error handling {req.kind}: {type(exc).__name__}: {exc}")

    async def _verify(self, req: GroundRequest) -> Verdict:
        limit = self.link.gate.limits.max_bytes.get(req.kind, 0)
        kinds = _KINDS.get(req.kind, ())
        verified = False
        try:
            if len(req.payload) > _INLINE_BYTES:
                async with self._bulk_verify:     # one at a time: a 12 MB envelope's copies are ~36 MB
                    verdict = await asyncio.to_thread(self.verifier.verify, req.payload, kinds, limit)
            else:
                verdict = self.verifier.verify(req.payload, kinds, limit)
            verified = verdict.accepted
            return verdict
        finally:
            self.link.gate.release(req, verified)

    async def _handle(self, req: GroundRequest) -> Reply | None:
        self.requests += 1
        verdict = await self._verify(req)
        if not verdict.accepted or verdict.message is None:
            self.rejected += 1
            self._log_rejected(req.kind, verdict.reason)
            return Reply.reject(verdict.reason) if req.kind != "heartbeat" else None
        msg = verdict.message
        payload = msg.payload
        if isinstance(payload, Heartbeat):
            self.heartbeats += 1
            self._post_link(LinkEvent.LEAVING if payload.leaving else LinkEvent.MESSAGE)
            self._save_replay(self.verifier.last_seq, self.verifier.floor_unix_ns, urgent=False)
            return None
        self._post_link(LinkEvent.MESSAGE)
        self._save_replay(self.verifier.last_seq, self.verifier.floor_unix_ns, urgent=True)
        try:
            if isinstance(payload, Plan):
                problem = mission_capacity_problem(len(payload.local_path), self._capacity())
                reply = Reply.reject(problem, plan_id=payload.plan_id) if problem else \
                    await self._ask(PlanReceived(payload))
            elif isinstance(payload, Command):
                reply = await self._ask(CommandReceived(payload))
            elif isinstance(payload, MapTransferBegin):
                reply = await self._map_begin(payload, msg.key_id)
            elif isinstance(payload, MapChunk):
                reply = await self._map_chunk(payload)
            else:
                reply = Reply.reject(f"body.kind: {msg.kind!r} is not accepted on {req.kind}")
        except (StoreError, MapError) as exc:
            reply = Reply.reject(str(exc))
        if self._durable is not None and reply.accepted and isinstance(payload, (Plan, Command)):
            await self._durable()                # acknowledged only once it survives a crash
        log.info("%s %s: %s", msg.kind, "accepted" if reply.accepted else "rejected", reply.reason,
                 extra={"event": "request", "kind": msg.kind, "accepted": reply.accepted, "reason": reply.reason,
                        "key_id": msg.key_id, "seq": msg.seq})
        return reply

    async def _map_begin(self, b: MapTransferBegin, owner: str) -> Reply:
        cur = self.maps.bundle
        if cur is not None and cur.bundle_id == b.bundle_id:
            return Reply.ok("map already active", complete=True, missing=[], bundle_id=b.bundle_id)
        tp = await asyncio.to_thread(self.store.begin_transfer, b, owner)
        if tp.complete:
            return await self._complete(b)
        return Reply.ok("transfer open", complete=False, missing=tp.missing(), received_bytes=tp.received_bytes)

    async def _map_chunk(self, c: MapChunk) -> Reply:
        tp = await asyncio.to_thread(self.store.write_chunk, c)
        if tp.complete:
            return await self._complete(tp.begin)
        return Reply.ok("chunk stored", complete=False, received=len(tp.received),
                        received_bytes=tp.received_bytes, n_chunks=tp.begin.n_chunks)

    async def _complete(self, b: MapTransferBegin) -> Reply:
        part = await asyncio.to_thread(self.store.finish_transfer, b.transfer_id)
        try:
            bundle = await self.maps.activate(part, expect_bundle_id=b.bundle_id)
        except (MapError, OSError, StratosError) as exc:     # StoreError, PlannerError
            await asyncio.to_thread(self.store.abort_transfer, b.transfer_id)
            return Reply.reject(f"map bundle {b.bundle_id!r} unusable: {exc}")
        await asyncio.to_thread(self.store.abort_transfer, b.transfer_id)   # drop the bookkeeping
        return Reply.ok("map installed", complete=True, missing=[], bundle_id=bundle.bundle_id)
