"""`GroundService`: requests from the GCS -> verified messages -> the mission core / map service.

Every request is a signed envelope (`shared.plan.signing`); a rejected one is answered at once
with the verifier's reason and changes nothing. An accepted one refreshes the link lease
(`LinkEvent.MESSAGE`) and the replay table (persisted). Plans and commands are decided by the
mission core (``ask``); map chunks are written to the store (in a thread) and, when complete and
hashed, the bundle is activated by the `MapService` before the last reply (``complete: true``).
GCS liveliness becomes `LinkEvent.TOKEN_UP` / ``TOKEN_DOWN``.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Awaitable, Callable
from typing import Any

from shared.maps import MapError
from shared.plan import Command, MapChunk, MapTransferBegin, Plan, Reply, Verifier
from shared.plan.codec import encode
from onboard.adapters.ground import GcsPresence, GroundLink, GroundLinkEvent, GroundRequest
from onboard.adapters.store import FileMapStore, StoreError
from onboard.core import CommandReceived, LinkEvent, PlanReceived
from onboard.services.maps import MapService

log = logging.getLogger(__name__)

_KINDS = {"plan": ("plan",), "cmd": ("command",), "map": ("map_begin", "map_chunk")}


class GroundService:
    def __init__(self, link: GroundLink, verifier: Verifier, store: FileMapStore, maps: MapService, *,
                 post_link: Callable[[LinkEvent], None], ask: Callable[[Any], Awaitable[Reply]],
                 save_replay: Callable[[dict[str, int]], None]) -> None:
        self.link = link
        self.verifier = verifier
        self.store = store
        self.maps = maps
        self._post_link = post_link
        self._ask = ask
        self._save_replay = save_replay
        self.requests = 0
        self.rejected = 0

    async def run(self) -> None:
        while True:
            item = await self.link.recv()
            if isinstance(item, GroundLinkEvent):
                self._post_link(LinkEvent.TOKEN_UP if item.presence is GcsPresence.UP else LinkEvent.TOKEN_DOWN)
                continue
            reply = await self._handle(item)
            if not item.responded:
                item.respond(encode(reply))

    async def _handle(self, req: GroundRequest) -> Reply:
        self.requests += 1
        verdict = self.verifier.verify(req.payload, expect_kinds=_KINDS.get(req.kind, ()))
        if not verdict.accepted or verdict.message is None:
            self.rejected += 1
            log.warning("rejected %s request: %s", req.kind, verdict.reason,
                        extra={"event": "request_rejected", "key": req.kind, "reason": verdict.reason})
            return Reply.reject(verdict.reason)
        self._post_link(LinkEvent.MESSAGE)
        self._save_replay(self.verifier.last_seq)
        msg = verdict.message
        payload = msg.payload
        try:
            if isinstance(payload, Plan):
                reply = await self._ask(PlanReceived(payload))
            elif isinstance(payload, Command):
                reply = await self._ask(CommandReceived(payload))
            elif isinstance(payload, MapTransferBegin):
                reply = await self._map_begin(payload)
            elif isinstance(payload, MapChunk):
                reply = await self._map_chunk(payload)
            else:
                reply = Reply.reject(f"body.kind: {msg.kind!r} is not accepted on {req.kind}")
        except (StoreError, MapError) as exc:
            reply = Reply.reject(str(exc))
        except Exception as exc:     # never let one request end the daemon; report it
            log.exception("handling %s failed", msg.kind, extra={"event": "request_failed", "kind": msg.kind})
            reply = Reply.reject(f"internal error handling {msg.kind}: {type(exc).__name__}: {exc}")
        log.info("%s %s: %s", msg.kind, "accepted" if reply.accepted else "rejected", reply.reason,
                 extra={"event": "request", "kind": msg.kind, "accepted": reply.accepted, "reason": reply.reason,
                        "key_id": msg.key_id, "seq": msg.seq})
        return reply

    async def _map_begin(self, b: MapTransferBegin) -> Reply:
        cur = self.maps.bundle
        if cur is not None and cur.bundle_id == b.bundle_id:
            return Reply.ok("map already active", complete=True, missing=[], bundle_id=b.bundle_id)
        tp = await asyncio.to_thread(self.store.begin_transfer, b)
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
        except (MapError, OSError, ValueError, RuntimeError) as exc:   # incl. LppError from the planner
            await asyncio.to_thread(self.store.abort_transfer, b.transfer_id)
            return Reply.reject(f"map bundle {b.bundle_id!r} unusable: {exc}")
        await asyncio.to_thread(self.store.abort_transfer, b.transfer_id)   # drop the bookkeeping
        return Reply.ok("map installed", complete=True, missing=[], bundle_id=bundle.bundle_id)
