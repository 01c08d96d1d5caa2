"""The ground station's side of the Zenoh link to one vehicle (key expressions: `shared.plan.keys`).

`ZenohUplink` opens a peer-mode session that connects to the vehicle's listen endpoint(s), signs
every request with the ground-station key (`shared.plan.Signer`) and waits for the vehicle's
`Reply`.

Presence: the vehicle counts the ground link as up only while *signed* messages arrive: the
heartbeats (`shared.plan.Heartbeat` on ``gcs/heartbeat``, every ``heartbeat_interval_s``; see
`onboard.core.link` for why not the unauthenticated liveliness token) and the requests
themselves. Every session with a signing key sends heartbeats while one of its requests is in
flight (a command session keeps the link up while it waits for a slow reply, but an idle
session is no presence); ``hold_link`` is the explicit link holder (`stratos-gcs link`): it sends
them all the time, also declares the liveliness token (what test configurations of the vehicle
still count) and, on ``release_link`` or ``close``, sends a last ``leaving`` heartbeat, so the
vehicle starts its grace time at once. A holder stopped without a word (SIGSTOP, radio loss) is
noticed after the vehicle's heartbeat timeout.

Threading / blocking: every method blocks the calling thread (Zenoh ``get`` waits for the reply up
to ``timeout_s``); status and mission callbacks run on a Zenoh thread and must not block; heartbeats are sent
by a daemon thread of this object (the signer is shared under a lock). Not for use from an
asyncio event loop thread without an executor. ``close()`` is idempotent; a closed uplink raises
`UplinkError`.
"""

from __future__ import annotations

import hashlib
import json
import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from shared.plan import Command, Heartbeat, MapChunk, MapTransferBegin, Plan, PlanError, Reply, Signer, Status
from shared.plan.codec import decode
from shared.plan.keys import (DEFAULT_CHUNK_SIZE, MAX_REQUEST_BYTES, command_key, gcs_alive_key, heartbeat_key,
                              map_key, mission_key, plan_key, status_key)
from shared.plan.schemas import MissionReport

MAX_MISSION_REPORT_BYTES = 8 * 1024 * 1024
"""A `MissionReport` of 65,535 points is about 5.5 MB of JSON; anything larger is dropped unread."""

log = logging.getLogger(__name__)


class UplinkError(RuntimeError):
    """The vehicle did not answer (timeout, unreachable endpoint) or answered garbage."""


@dataclass(frozen=True)
class UplinkConfig:
    """How to reach the vehicle. ``connect`` are Zenoh endpoints such as ``tcp/127.0.0.1:7501``."""

    vehicle_id: str
    connect: tuple[str, ...]
    timeout_s: float = 5.0
    lease_ms: int = 1000
    heartbeat_interval_s: float = 0.25
    root_ca_certificate: str | None = None
    connect_certificate: str | None = None
    connect_private_key: str | None = None


def zenoh_peer_config(cfg: UplinkConfig) -> dict[str, Any]:
    """The Zenoh configuration of a GCS peer: connect only, no scouting, short lease (zenoh.md)."""
    conf: dict[str, Any] = {
        "mode": "peer",
        "connect": {"endpoints": list(cfg.connect),
                    "retry": {"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}},
        "listen": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {
            "shared_memory": {"enabled": False},
            "link": {"tx": {"lease": int(cfg.lease_ms), "keep_alive": 4}},
            "unicast": {"open_timeout": 1000, "accept_timeout": 1000},
        },
    }
    if cfg.root_ca_certificate:
        tls: dict[str, Any] = {"root_ca_certificate": cfg.root_ca_certificate}
        if cfg.connect_certificate and cfg.connect_private_key:
            tls.update(enable_mtls=True, connect_certificate=cfg.connect_certificate,
                       connect_private_key=cfg.connect_private_key)
        conf["transport"]["link"]["tls"] = tls
    return conf


class ZenohUplink:
    """Signed requests to one vehicle, signed heartbeats while open, optionally the link holder."""

    def __init__(self, cfg: UplinkConfig, signer: Signer | None) -> None:
        self.cfg = cfg
        self._signer = signer
        self._sign_lock = threading.Lock()
        self._session = zenoh.open(zenoh.Config.from_json5(json.dumps(zenoh_peer_config(cfg))))
        self._token: Any = None
        self._subscriber: Any = None
        self._mission_subscriber: Any = None
        self._status_callbacks: list[Callable[[Status], None]] = []
        self._mission_callbacks: list[Callable[[MissionReport], None]] = []
        self._closed = False
        self._lock = threading.Lock()
        self._holding = False
        self._stop_beats = threading.Event()
        self._beats: threading.Thread | None = None
        self._busy = 0                     # requests in flight
        self.heartbeats_sent = 0
        self.latest_status: Status | None = None
        self.latest_mission: MissionReport | None = None
        if signer is not None:
            self._start_heartbeats()

    # ------------------------------------------------------------------ resource handling
    def close(self) -> None:
        """Stop the heartbeats (a holder sends its ``leaving`` one), undeclare, close the session (idempotent)."""
        with self._lock:
            if self._closed:
                return
        self.release_link()
        self._stop_heartbeats()
        with self._lock:
            self._closed = True
        for obj in (self._subscriber, self._mission_subscriber):
            if obj is not None:
                try:
                    obj.undeclare()
                except Exception:  # noqa: BLE001 - closing must not fail
                    pass
        self._session.close()

    def __enter__(self) -> ZenohUplink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise UplinkError("uplink is closed")

    # ------------------------------------------------------------------ link and status
    def connected_peers(self) -> int:
        """How many Zenoh peers this session is connected to (0: the vehicle is unreachable)."""
        self._check_open()
        return len(list(self._session.info.peers_zid()))

    def wait_connected(self, timeout_s: float) -> bool:
        """Wait until at least one peer is connected; False after ``timeout_s``."""
        done = threading.Event()
        deadline_steps = max(1, int(timeout_s / 0.05))
        for _ in range(deadline_steps):
            if self.connected_peers() > 0:
                return True
            done.wait(0.05)
        return self.connected_peers() > 0

    def _sign(self, payload: Any) -> bytes:
        if self._signer is None:
            raise UplinkError("no signing key: requests and heartbeats to the vehicle must be signed")
        with self._sign_lock:
            return self._signer.sign(payload)

    def _put_heartbeat(self, leaving: bool = False) -> None:
        wire = self._sign(Heartbeat(max(10, int(self.cfg.heartbeat_interval_s * 1000)), leaving=leaving))
        self._session.put(heartbeat_key(self.cfg.vehicle_id), wire, congestion_control=zenoh.CongestionControl.DROP,
                          priority=zenoh.Priority.INTERACTIVE_HIGH)
        self.heartbeats_sent += 1

    def _start_heartbeats(self) -> None:
        if self._beats is not None:
            return
        self._stop_beats.clear()

        def beat() -> None:
            while not self._stop_beats.is_set():
                try:
                    if self._holding or self._busy:
                        self._put_heartbeat()
                except Exception as exc:  # noqa: BLE001 - a closed session at exit; keep the thread quiet
                    log.debug("heartbeat not sent: %s", exc)
                self._stop_beats.wait(self.cfg.heartbeat_interval_s)

        self._beats = threading.Thread(target=beat, name="uplink-heartbeat", daemon=True)
        self._beats.start()

    def _stop_heartbeats(self) -> None:
        beats, self._beats = self._beats, None
        if beats is not None:
            self._stop_beats.set()
            beats.join(timeout=2.0)

    def hold_link(self) -> None:
        """Hold the ground link: signed heartbeats (what the vehicle trusts) plus the liveliness token."""
        self._check_open()
        if self._signer is None:
            raise UplinkError("no signing key: the vehicle counts the link as up only while signed "
                              "heartbeats arrive (give the ground-station key)")
        self._holding = True
        self._start_heartbeats()
        if self._token is None:
            self._token = self._session.liveliness().declare_token(gcs_alive_key(self.cfg.vehicle_id))

    def release_link(self) -> None:
        """Stop the heartbeats with a last ``leaving`` one and undeclare the token (the vehicle
        starts its grace time at once, then flies home)."""
        if self._holding:
            self._holding = False
            try:
                self._put_heartbeat(leaving=True)
            except Exception as exc:  # noqa: BLE001 - the vehicle then notices by timeout
                log.debug("leaving heartbeat not sent: %s", exc)
        token, self._token = self._token, None
        if token is not None:
            try:
                token.undeclare()
            except Exception:  # noqa: BLE001 - a closed session: nothing left to undeclare
                pass

    def on_status(self, callback: Callable[[Status], None] | None = None) -> None:
        """Subscribe to the vehicle's status; ``latest_status`` always holds the newest one and
        every ``callback`` given (one per call) gets each status."""
        self._check_open()
        if callback is not None:
            self._status_callbacks.append(callback)

        def handle(sample: Any) -> None:
            try:
                status: Status = decode("status", sample.payload.to_bytes())
            except (PlanError, TypeError) as exc:
                log.warning("bad status from vehicle: %s", exc)
                return
            self.latest_status = status
            for cb in list(self._status_callbacks):
                cb(status)

        if self._subscriber is None:
            self._subscriber = self._session.declare_subscriber(status_key(self.cfg.vehicle_id), handle)

    def on_mission(self, callback: Callable[[MissionReport], None] | None = None) -> None:
        """Subscribe to the vehicle's mission reports (the points it flies, sent when the mission
        changes and every few seconds); ``latest_mission`` holds the newest one. A report over
        `MAX_MISSION_REPORT_BYTES` is dropped unread; the rest go through the bounded reader."""
        self._check_open()
        if callback is not None:
            self._mission_callbacks.append(callback)

        def handle(sample: Any) -> None:
            data = sample.payload.to_bytes()
            if len(data) > MAX_MISSION_REPORT_BYTES:
                log.warning("mission report of %d bytes from vehicle dropped unread", len(data))
                return
            try:
                report: MissionReport = decode("mission", data)
            except (PlanError, TypeError) as exc:
                log.warning("bad mission report from vehicle: %s", exc)
                return
            self.latest_mission = report
            for cb in list(self._mission_callbacks):
                cb(report)

        if self._mission_subscriber is None:
            self._mission_subscriber = self._session.declare_subscriber(mission_key(self.cfg.vehicle_id), handle)

    # ------------------------------------------------------------------ requests
    def _request(self, key: str, payload: Any) -> Reply:
        self._check_open()
        wire = self._sign(payload)
        with self._lock:
            self._busy += 1
        try:
            replies = []
            for reply in self._session.get(key, payload=wire, timeout=self.cfg.timeout_s):
                replies.append(reply)
                break                     # the vehicle answers once
        finally:
            with self._lock:
                self._busy -= 1
        for reply in replies:
            if reply.ok is None:
                err = reply.err.payload.to_string()
                if err == "Timeout":                  # Zenoh's own: no queryable answered in time
                    break
                raise UplinkError(f"{key}: the vehicle answered with an error: {err}")
            try:
                out: Reply = decode("reply", reply.ok.payload.to_bytes())
                return out
            except (PlanError, TypeError) as exc:
                raise UplinkError(f"{key}: malformed reply from the vehicle ({exc})") from None
        kind = key.rsplit("/", 1)[-1]
        if len(wire) > MAX_REQUEST_BYTES.get(kind, len(wire)):
            raise UplinkError(f"{key}: no reply within {self.cfg.timeout_s:g} s: the signed request is {len(wire)} "
                              f"bytes, above a vehicle's default {kind} limit of {MAX_REQUEST_BYTES[kind]} bytes "
                              "(limits.max_request_bytes); the vehicle drops such a message unread")
        raise UplinkError(f"{key}: no reply within {self.cfg.timeout_s:g} s "
                          f"(is vehicle {self.cfg.vehicle_id!r} reachable at {', '.join(self.cfg.connect)}?)")

    def send_plan(self, plan: Plan) -> Reply:
        """Upload a plan; the vehicle checks it against its map and envelope before accepting."""
        return self._request(plan_key(self.cfg.vehicle_id), plan)

    def send_command(self, command: Command) -> Reply:
        return self._request(command_key(self.cfg.vehicle_id), command)

    def push_map(self, path: Path, *, chunk_size: int = DEFAULT_CHUNK_SIZE, bundle_id: str,
                 progress: Callable[[int, int], None] | None = None, max_rounds: int = 5) -> Reply:
        """Upload a map bundle file in chunks; resumes: only the chunks the vehicle misses are sent.

        The transfer id is derived from the file's SHA-256, so running the same push again after a
        drop continues where the vehicle stopped. ``progress(sent_bytes, total_bytes)``.
        """
        data = Path(path).read_bytes()
        sha = hashlib.sha256(data).hexdigest()
        begin = MapTransferBegin(f"t-{sha[:16]}", bundle_id, len(data), sha, chunk_size)
        key = map_key(self.cfg.vehicle_id)
        reply = Reply(False, "not started")
        for _ in range(max_rounds):
            reply = self._request(key, begin)
            if not reply.accepted:
                return reply
            missing: Sequence[int] = reply.detail.get("missing", [])
            if reply.detail.get("complete") or not missing:
                return reply
            done = begin.n_chunks - len(missing)
            if progress is not None:
                progress(min(done * chunk_size, len(data)), len(data))
            for index in missing:
                off = int(index) * chunk_size
                reply = self._request(key, MapChunk(begin.transfer_id, int(index), off, data[off:off + chunk_size]))
                if not reply.accepted:
                    return reply
                done += 1
                if progress is not None:
                    progress(min(done * chunk_size, len(data)), len(data))
                if reply.detail.get("complete"):
                    return reply
        return reply
