"""The ground station's side of the Zenoh link to one vehicle (key expressions: `shared.plan.keys`).

`ZenohUplink` opens a peer-mode session that connects to the vehicle's listen endpoint(s), signs
every request with the ground-station key (`shared.plan.Signer`) and waits for the vehicle's
`Reply`. It can also hold the ground link: declaring the GCS liveliness token is what tells the
vehicle the ground station is there; closing the session (or the process stopping) is how an
operator "loses the link" on purpose.

Threading / blocking: every method blocks the calling thread (Zenoh ``get`` waits for the reply up
to ``timeout_s``); status and mission callbacks run on a Zenoh thread and must not block. Not for use from an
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

from shared.plan import Command, MapChunk, MapTransferBegin, Plan, Reply, Signer, Status
from shared.plan.keys import (DEFAULT_CHUNK_SIZE, command_key, gcs_alive_key, map_key, mission_key, plan_key,
                              status_key)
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
    """Signed requests to one vehicle and, optionally, the GCS liveliness token."""

    def __init__(self, cfg: UplinkConfig, signer: Signer | None) -> None:
        self.cfg = cfg
        self._signer = signer
        self._session = zenoh.open(zenoh.Config.from_json5(json.dumps(zenoh_peer_config(cfg))))
        self._token: Any = None
        self._subscriber: Any = None
        self._mission_subscriber: Any = None
        self._status_callbacks: list[Callable[[Status], None]] = []
        self._mission_callbacks: list[Callable[[MissionReport], None]] = []
        self._closed = False
        self._lock = threading.Lock()
        self.latest_status: Status | None = None
        self.latest_mission: MissionReport | None = None

    # ------------------------------------------------------------------ resource handling
    def close(self) -> None:
        """Undeclare the token and subscriber and close the session (idempotent)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        for obj in (self._token, self._subscriber, self._mission_subscriber):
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

    def hold_link(self) -> None:
        """Declare the GCS liveliness token: the vehicle sees the ground station as present."""
        self._check_open()
        if self._token is None:
            self._token = self._session.liveliness().declare_token(gcs_alive_key(self.cfg.vehicle_id))

    def release_link(self) -> None:
        """Undeclare the liveliness token (the vehicle sees the link as lost after its grace time)."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None

    def on_status(self, callback: Callable[[Status], None] | None = None) -> None:
        """Subscribe to the vehicle's status; ``latest_status`` always holds the newest one and
        every ``callback`` given (one per call) gets each status."""
        self._check_open()
        if callback is not None:
            self._status_callbacks.append(callback)

        def handle(sample: Any) -> None:
            try:
                status = Status.from_dict(json.loads(sample.payload.to_bytes()))
            except (ValueError, TypeError) as exc:
                log.warning("bad status from vehicle: %s", exc)
                return
            self.latest_status = status
            for cb in list(self._status_callbacks):
                cb(status)

        if self._subscriber is None:
            self._subscriber = self._session.declare_subscriber(status_key(self.cfg.vehicle_id), handle)

    def on_mission(self, callback: Callable[[MissionReport], None] | None = None) -> None:
        """Subscribe to the vehicle's mission reports (the points it flies, sent when the mission
        changes and every few seconds); ``latest_mission`` holds the newest one."""
        self._check_open()
        if callback is not None:
            self._mission_callbacks.append(callback)

        def handle(sample: Any) -> None:
            data = sample.payload.to_bytes()
            if len(data) > MAX_MISSION_REPORT_BYTES:
                log.warning("mission report of %d bytes from vehicle dropped unread", len(data))
                return
            try:
                report = MissionReport.from_dict(json.loads(data))
            except (ValueError, TypeError) as exc:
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
        if self._signer is None:
            raise UplinkError("no signing key: requests to the vehicle must be signed")
        wire = self._signer.sign(payload)
        replies = self._session.get(key, payload=wire, timeout=self.cfg.timeout_s)
        for reply in replies:
            if reply.ok is None:
                raise UplinkError(f"{key}: the vehicle answered with an error: {reply.err.payload.to_string()}")
            try:
                return Reply.from_dict(json.loads(reply.ok.payload.to_bytes()))
            except (ValueError, TypeError) as exc:
                raise UplinkError(f"{key}: malformed reply from the vehicle ({exc})") from None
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
