"""`ZenohGroundLink`: the ground link over Zenoh (peer mode, no router), see `ground.GroundLink`.

- Queryables on ``stratos/<vid>/{plan,map,cmd}``; each query is first judged by the link's
  `IntakeGate` from its key and size alone (``len`` of the payload, nothing copied): too large or
  over budget, it is answered at once on the Zenoh thread; else it becomes a `GroundRequest` whose
  ``respond`` calls ``query.reply`` and then drops the query (finalises it).
- A subscriber on ``stratos/<vid>/gcs/heartbeat`` takes the ground station's signed heartbeats
  (same gate, no reply).
- A liveliness subscriber (with history) on ``stratos/<vid>/gcs/alive`` gives UP/DOWN events; the
  daemon declares its own token ``stratos/<vid>/onboard/alive``.
- Status is put on ``stratos/<vid>/status`` with congestion control DROP and priority
  INTERACTIVE_HIGH (never blocks the event loop; a stale status is worth nothing); the mission
  report on ``stratos/<vid>/mission`` with DROP and priority DATA (it is published again
  periodically, so a dropped sample is replaced).

Threading: Zenoh runs callbacks on its own threads; they only copy the bytes and hand them to the
event loop with ``loop.call_soon_threadsafe`` (never block there: a slow callback stalls the
transport and fakes liveliness DELETEs). ``zenoh.open`` and ``close`` run in a worker thread.
Measured on this machine (see /work/shared/notes/zenoh.md): lease 1000 ms detects a silent loss in
about 1 s; a clean GCS close in a few ms.
"""

from __future__ import annotations

import asyncio
import json
import logging
from typing import Any

import zenoh

from shared.plan import keys
from onboard.adapters.ground import (DROPPED_REPLY, GcsPresence, GroundLinkEvent, GroundRequest, IntakeGate,
                                     LaneBuffers, LinkClosedError, refusal)
from onboard.config import ZenohConfig
from onboard.core.intake import IntakeLimits, Lane

log = logging.getLogger(__name__)


#: Zenoh's framing around a request's payload (key expression, attachment, headers), generously.
ZENOH_OVERHEAD_BYTES = 64 * 1024


def zenoh_config(cfg: ZenohConfig, mode: str = "peer", max_message_bytes: int | None = None) -> zenoh.Config:
    """The Zenoh session config: peer, no multicast/gossip scouting, short lease, fast reconnect.
    ``max_message_bytes``: Zenoh drops any larger message it receives before it reaches Python
    (``transport.link.rx.max_message_size``; the session stays open, later messages arrive), so
    an oversized flood costs neither memory nor a callback here."""
    conf: dict[str, Any] = {
        "mode": mode,
        "listen": {"endpoints": list(cfg.listen)},
        "connect": {"endpoints": list(cfg.connect),
                    "retry": {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {
            "shared_memory": {"enabled": False},
            "link": {"tx": {"lease": cfg.lease_ms, "keep_alive": 4},
                     "tcp": {"so_sndbuf": 65536},
                     **({"rx": {"max_message_size": int(max_message_bytes)}} if max_message_bytes else {})},
            "unicast": {"open_timeout": 1000, "accept_timeout": 1000},
        },
    }
    if cfg.tls is not None:
        tls: dict[str, Any] = {"root_ca_certificate": str(cfg.tls.root_ca),
                               "listen_certificate": str(cfg.tls.certificate),
                               "listen_private_key": str(cfg.tls.private_key),
                               "enable_mtls": cfg.tls.mtls}
        if cfg.tls.mtls:
            tls.update(connect_certificate=str(cfg.tls.certificate), connect_private_key=str(cfg.tls.private_key))
        conf["transport"]["link"]["tls"] = tls
    return zenoh.Config.from_json5(json.dumps(conf))


class ZenohGroundLink:
    def __init__(self, vehicle_id: str, cfg: ZenohConfig, limits: IntakeLimits | None = None) -> None:
        self.vehicle_id = vehicle_id
        self._cfg = cfg
        self.gate = IntakeGate(limits)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._lanes = LaneBuffers(self.gate)
        self._session: Any = None
        self._decls: list[Any] = []
        self._publisher: Any = None
        self._mission_publisher: Any = None
        self._pending: set[GroundRequest] = set()
        self._closed = False

    async def open(self) -> None:
        if self._closed:
            raise LinkClosedError("zenoh ground link is closed")
        self._loop = asyncio.get_running_loop()
        conf = zenoh_config(self._cfg, max_message_bytes=max(self.gate.limits.max_bytes.values()) + ZENOH_OVERHEAD_BYTES)
        self._session = await asyncio.to_thread(zenoh.open, conf)
        s, vid = self._session, self.vehicle_id
        for kind, key in (("plan", keys.plan_key(vid)), ("map", keys.map_key(vid)), ("cmd", keys.command_key(vid))):
            self._decls.append(s.declare_queryable(key, self._query_callback(kind)))
        self._decls.append(s.declare_subscriber(keys.heartbeat_key(vid), self._on_heartbeat))
        self._decls.append(s.liveliness().declare_subscriber(keys.gcs_alive_key(vid), self._on_liveliness,
                                                             history=True))
        self._decls.append(s.liveliness().declare_token(keys.onboard_alive_key(vid)))
        self._publisher = s.declare_publisher(keys.status_key(vid),
                                              congestion_control=zenoh.CongestionControl.DROP,
                                              priority=zenoh.Priority.INTERACTIVE_HIGH)
        self._mission_publisher = s.declare_publisher(keys.mission_key(vid),
                                                      congestion_control=zenoh.CongestionControl.DROP,
                                                      priority=zenoh.Priority.DATA)
        log.info("zenoh ground link open on %s", ",".join(self._cfg.listen),
                 extra={"event": "zenoh_open", "listen": list(self._cfg.listen), "zid": str(s.info.zid())})

    # ---- Zenoh threads: judge by size and budget, copy, hand over; never block.
    def _query_callback(self, kind: str):  # type: ignore[no-untyped-def]
        def on_query(query: Any) -> None:
            payload = query.payload
            key = str(query.key_expr)

            def reply(out: bytes, q: Any = query, k: str = key) -> None:
                try:
                    q.reply(k, out)
                    q.drop()
                except Exception as exc:   # the GCS may have timed out / gone
                    log.warning("zenoh reply on %s failed: %s", k, exc, extra={"event": "zenoh_reply_failed"})

            admission = self.gate.admit(kind, len(payload) if payload is not None else 0)
            if not admission.ok or admission.lane is None:
                reply(refusal(admission.reason))
                return
            data = payload.to_bytes() if payload is not None else b""
            req = GroundRequest(kind, data, reply, lane=admission.lane)
            reason = self.gate.refuse_early(req)
            if reason is not None:
                reply(refusal(reason))
                return
            self._hand_over(req)
        return on_query

    def _on_heartbeat(self, sample: Any) -> None:
        admission = self.gate.admit("heartbeat", len(sample.payload))
        if admission.ok and admission.lane is not None:
            req = GroundRequest("heartbeat", sample.payload.to_bytes(), None, lane=admission.lane)
            if self.gate.refuse_early(req) is None:
                self._hand_over(req)

    def _on_liveliness(self, sample: Any) -> None:
        up = sample.kind == zenoh.SampleKind.PUT
        self._hand_over(GroundLinkEvent(GcsPresence.UP if up else GcsPresence.DOWN))

    def _hand_over(self, item: GroundRequest | GroundLinkEvent) -> None:
        loop = self._loop
        if loop is None or self._closed:
            return
        try:
            loop.call_soon_threadsafe(self._enqueue, item)
        except RuntimeError:       # loop closed during shutdown
            pass

    def _enqueue(self, item: GroundRequest | GroundLinkEvent) -> None:
        if self._closed:
            if isinstance(item, GroundRequest):
                item.respond(DROPPED_REPLY)
            return
        if isinstance(item, GroundRequest) and item._reply is not None:
            self._pending.add(item)
            inner = item._reply

            def reply(out: bytes, r: GroundRequest = item) -> None:
                self._pending.discard(r)
                inner(out)
            item._reply = reply
        self._lanes.put(item, item.lane if isinstance(item, GroundRequest) else Lane.SMALL)

    # ---- event loop side
    async def recv(self, lane: Lane = Lane.SMALL) -> GroundRequest | GroundLinkEvent:
        if self._closed:
            raise LinkClosedError("zenoh ground link is closed")
        return await self._lanes.get(lane)

    def publish_status(self, data: bytes) -> None:
        if self._closed or self._publisher is None:
            raise LinkClosedError("zenoh ground link is closed")
        self._publisher.put(data)

    def publish_mission(self, data: bytes) -> None:
        if self._closed or self._mission_publisher is None:
            raise LinkClosedError("zenoh ground link is closed")
        self._mission_publisher.put(data)

    async def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for r in list(self._pending):
            if not r.responded:
                r.respond(DROPPED_REPLY)
        self._pending.clear()
        for item in self._lanes.drain():
            if isinstance(item, GroundRequest) and not item.responded:
                item.respond(DROPPED_REPLY)
        session, self._session = self._session, None
        if session is not None:
            for d in reversed(self._decls):
                try:
                    d.undeclare()
                except Exception:
                    pass
            self._decls.clear()
            await asyncio.to_thread(session.close)
        log.info("zenoh ground link closed", extra={"event": "zenoh_closed"})
