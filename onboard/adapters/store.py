"""`FileMapStore`: the daemon's on-disk cache of map bundles, transfers in progress and state.

Layout under ``root``::

    .initialised               written at the first start: a used folder without replay table lost it
    state.json                 mission snapshot (plan, mission, progress, map version)
    replay.json                highest accepted signature sequence number per key (and a mirror,
    replay.mirror.json         written second: the table is lost only if both are unreadable)
    maps/<bundle_id>.bundle    received map bundles; maps/current.json names the active one
    transfers/<id>.part        map transfer being received (written at chunk offsets)
    transfers/<id>.json        its `MapTransferBegin`, owner and the chunk indices already durable

Every JSON file is a document ``{"format", "version": 2, "sha256", <content>}`` written
atomically (temp file in the same folder, fsync, rename, fsync of the folder), so a SIGKILL or
power loss leaves either the old or the new content; ``sha256`` is the SHA-256 of the canonical
JSON of the content, so bit rot or a hand edit is detected, not trusted. Reading never raises on
bad content: the file goes through the bounded JSON reader (`shared.bounded`: size, depth,
numbers, duplicate keys), and an unreadable, mis-formatted or mis-checksummed file is renamed
``*.corrupt``, logged and reported as such (`LoadStatus`). Version-1 files of the previous
daemon (no checksum) are still read.

A chunk is fsynced before its index is recorded, so a resumed transfer never trusts bytes that
were not written. Transfers obey `onboard.core.transfer.TransferLimits`: one in flight per
signing key, sizes capped (and the free disk space checked before a ``.part`` file is made),
and a transfer idle for ``timeout_s`` is deleted (`expire_transfers`; at start-up the partial
files left by an earlier run are aged by their modification time, orphans removed). A transfer
that cannot be written (a full or read-only file system) is a `StoreError` naming the field and
the cause, like any other refusal.

Blocking: every method does file I/O and may fsync; services call them via ``asyncio.to_thread``.
Threading: one caller at a time (the services serialise access).
"""

from __future__ import annotations

import contextlib
import enum
import hashlib
import json
import logging
import os
import re
import shutil
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shared.bounded import BoundedInputError, JsonLimits, load_json
from shared.files import atomic_write, fsync_dir
from shared.plan import MapChunk, MapTransferBegin, PlanError, canonical_json
from onboard.core.transfer import TransferLimits, TransferProgress, admit, chunk_problem, expired
from onboard.errors import StoreError

log = logging.getLogger(__name__)

_SAFE = re.compile(r"^[A-Za-z0-9_.:\-]{1,128}$")
_STATE_LIMITS = JsonLimits(max_bytes=64 * 1024 * 1024, max_depth=16, max_nodes=4_000_000)
_SMALL_LIMITS = JsonLimits(max_bytes=4 * 1024 * 1024, max_depth=8, max_nodes=200_000)
_DOC_VERSION = 2
#: the free space a new ``.part`` file must leave on the cache's file system
DISK_RESERVE_BYTES = 64 * 1024 * 1024


class LoadStatus(enum.Enum):
    OK = "ok"
    MISSING = "missing"
    CORRUPT = "corrupt"


@dataclass(frozen=True)
class ReplayRecord:
    """The persisted replay table: ``last_seq`` per slot, the lock-out floor, and whether it was lost."""

    last_seq: dict[str, int] = field(default_factory=dict)
    floor_unix_ns: int | None = None
    status: LoadStatus = LoadStatus.MISSING


def _digest(content: Any) -> str:
    return hashlib.sha256(canonical_json(content)).hexdigest()


def _int_table(d: Any) -> dict[str, int] | None:
    if not isinstance(d, dict):
        return None
    out: dict[str, int] = {}
    for k, v in d.items():
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            return None
        out[str(k)] = v
    return out


class FileMapStore:
    def __init__(self, root: str | Path, limits: TransferLimits | None = None,
                 clock_s: Callable[[], float] = time.monotonic) -> None:
        self.root = Path(root)
        self.maps_dir = self.root / "maps"
        self.transfers_dir = self.root / "transfers"
        self.limits = limits or TransferLimits()
        self._clock_s = clock_s
        for d in (self.root, self.maps_dir, self.transfers_dir):
            d.mkdir(parents=True, exist_ok=True)
        for stale in list(self.root.glob(".*.tmp")) + list(self.maps_dir.glob(".*.tmp")) + \
                list(self.transfers_dir.glob(".*.tmp")):
            stale.unlink(missing_ok=True)
        self._transfers: dict[str, TransferProgress] = {}
        self._recover_transfers()
        marker = self.root / ".initialised"
        self.fresh = not marker.exists()          # True only the first time this folder is used
        if self.fresh:
            try:
                atomic_write(marker, b"stratos-onboard cache\n")
            except OSError as exc:
                log.error("cannot mark %s as used: %s", self.root, exc, extra={"event": "store_marker_failed"})

    # ------------------------------------------------------------------------------- JSON files
    def _save_doc(self, path: Path, fmt: str, key: str, content: Any) -> None:
        try:
            doc = {"format": fmt, "version": _DOC_VERSION, "sha256": _digest(content), key: content}
            data = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")
        except (TypeError, ValueError) as exc:           # a non-finite number or a non-JSON value
            raise StoreError(f"{path.name}: {key} cannot be written as JSON ({exc})") from None
        atomic_write(path, data)

    def _corrupt(self, path: Path, reason: str) -> None:
        bad = path.with_name(path.name + ".corrupt")
        log.error("%s unreadable (%s); moved to %s", path, reason, bad.name,
                  extra={"event": "store_corrupt", "path": str(path), "error": reason})
        try:
            os.replace(path, bad)
        except OSError:
            pass

    def _load_doc(self, path: Path, fmt: str, key: str, limits: JsonLimits,
                  legacy: Callable[[Any], Any] | None = None) -> tuple[LoadStatus, Any]:
        """(OK, content) | (MISSING, None) | (CORRUPT, None); never raises on bad content."""
        try:
            with open(path, "rb") as f:
                data = f.read(limits.max_bytes + 1)
        except FileNotFoundError:
            return LoadStatus.MISSING, None
        except OSError as exc:
            log.error("%s unreadable: %s", path, exc, extra={"event": "store_unreadable", "path": str(path)})
            return LoadStatus.CORRUPT, None
        try:
            doc = load_json(data, limits, path.name)
        except BoundedInputError as exc:
            self._corrupt(path, str(exc))
            return LoadStatus.CORRUPT, None
        if isinstance(doc, dict) and doc.get("format") == fmt and doc.get("version") == _DOC_VERSION \
                and key in doc and isinstance(doc.get("sha256"), str):
            if _digest(doc[key]) == doc["sha256"]:
                return LoadStatus.OK, doc[key]
            self._corrupt(path, f"{path.name}: sha256 does not match the content")
            return LoadStatus.CORRUPT, None
        content = legacy(doc) if legacy is not None else None
        if content is None:
            self._corrupt(path, f"{path.name}: not a {fmt} document")
            return LoadStatus.CORRUPT, None
        return LoadStatus.OK, content

    # ------------------------------------------------------------------------------ mission state
    def save_state(self, snapshot: dict[str, Any]) -> None:
        self._save_doc(self.root / "state.json", "stratos-onboard-state", "snapshot", snapshot)

    def load_state_status(self) -> tuple[LoadStatus, dict[str, Any] | None]:
        """The persisted snapshot and whether it was there, or lost to corruption."""
        def v1(d: Any) -> Any:
            ok = isinstance(d, dict) and d.get("format") == "stratos-onboard-state" and d.get("version") == 1
            return d.get("snapshot") if ok else None
        status, snap = self._load_doc(self.root / "state.json", "stratos-onboard-state", "snapshot",
                                      _STATE_LIMITS, v1)
        if status is LoadStatus.OK and not isinstance(snap, dict):
            self._corrupt(self.root / "state.json", "state.json: the snapshot is not an object")
            return LoadStatus.CORRUPT, None
        return status, snap

    def load_state(self) -> dict[str, Any] | None:
        return self.load_state_status()[1]

    # ------------------------------------------------------------------------------ replay table
    def _replay_paths(self) -> tuple[Path, Path]:
        return self.root / "replay.json", self.root / "replay.mirror.json"

    def save_replay(self, table: dict[str, int], floor_unix_ns: int | None = None) -> None:
        """Write the table to both copies (each atomic, the mirror second)."""
        content = {"last_seq": dict(table), "floor_unix_ns": floor_unix_ns}
        for p in self._replay_paths():
            self._save_doc(p, "stratos-onboard-replay", "replay", content)

    def load_replay(self) -> ReplayRecord:
        """The newest of the two copies (per slot); ``status`` CORRUPT when neither is readable but
        one existed, or when both are gone from a folder used before (the table was deleted).
        A new, empty cache folder is a first start: MISSING (nothing to protect yet)."""
        def v1(d: Any) -> Any:
            t = _int_table(d)
            return None if t is None else {"last_seq": t, "floor_unix_ns": None}
        last: dict[str, int] = {}
        floor: int | None = None
        statuses = []
        for p in self._replay_paths():
            status, content = self._load_doc(p, "stratos-onboard-replay", "replay", _SMALL_LIMITS, v1)
            table = _int_table(content.get("last_seq")) if isinstance(content, dict) else None
            f = content.get("floor_unix_ns") if isinstance(content, dict) else None
            if status is LoadStatus.OK and (table is None or (f is not None and (not isinstance(f, int)
                                                                                 or isinstance(f, bool)))):
                self._corrupt(p, f"{p.name}: malformed replay table")
                status, table = LoadStatus.CORRUPT, None
            statuses.append(status)
            if status is LoadStatus.OK and table is not None:
                for k, v in table.items():
                    last[k] = max(v, last.get(k, v))
                if f is not None:
                    floor = f if floor is None else max(floor, f)
        if LoadStatus.OK in statuses:
            return ReplayRecord(last, floor, LoadStatus.OK)
        used = not self.fresh or (self.root / "state.json").exists() or (self.root / "state.json.corrupt").exists()
        lost = LoadStatus.CORRUPT in statuses or used
        return ReplayRecord({}, None, LoadStatus.CORRUPT if lost else LoadStatus.MISSING)

    # ---------------------------------------------------------------------------------- bundles
    def bundle_path(self, bundle_id: str) -> Path:
        if not _SAFE.match(bundle_id):
            raise StoreError(f"bundle_id: {bundle_id!r} is not a safe file name")
        return self.maps_dir / f"{bundle_id}.bundle"

    def current_bundle(self) -> tuple[Path, str, str] | None:
        """(path, bundle_id, checksum) of the active bundle, if any and present on disk."""
        def v1(d: Any) -> Any:
            return d if isinstance(d, dict) and "bundle_id" in d and "format" not in d else None
        _, d = self._load_doc(self.maps_dir / "current.json", "stratos-onboard-current-map", "current",
                              _SMALL_LIMITS, v1)
        if not isinstance(d, dict) or not isinstance(d.get("bundle_id"), str):
            return None
        try:
            p = self.bundle_path(d["bundle_id"])
        except StoreError:
            return None
        return (p, d["bundle_id"], str(d.get("checksum", ""))) if p.is_file() else None

    def set_current_bundle(self, bundle_id: str, checksum: str) -> None:
        p = self.bundle_path(bundle_id)
        if not p.is_file():
            raise StoreError(f"bundle_id: {bundle_id!r} is not in the cache")
        self._save_doc(self.maps_dir / "current.json", "stratos-onboard-current-map", "current",
                       {"bundle_id": bundle_id, "checksum": checksum})

    def install_bundle_bytes(self, bundle_id: str, data: bytes) -> Path:
        """Store a bundle file under its id (atomic); does not make it current."""
        p = self.bundle_path(bundle_id)
        atomic_write(p, data)
        return p

    def install_bundle_file(self, bundle_id: str, src: Path) -> Path:
        p = self.bundle_path(bundle_id)
        os.replace(src, p)
        fsync_dir(self.maps_dir)
        return p

    # -------------------------------------------------------------------------------- transfers
    def _meta_path(self, tid: str) -> Path:
        return self.transfers_dir / f"{tid}.json"

    def _part_path(self, tid: str) -> Path:
        if not _SAFE.match(tid):
            raise StoreError(f"transfer_id: {tid!r} is not a safe file name")
        return self.transfers_dir / f"{tid}.part"

    def _save_meta(self, tp: TransferProgress) -> None:
        self._save_doc(self._meta_path(tp.begin.transfer_id), "stratos-onboard-transfer", "transfer",
                       {"begin": tp.begin.to_dict(), "owner": tp.owner, "received": sorted(tp.received)})

    def _read_meta(self, meta_path: Path) -> TransferProgress | None:
        def v1(d: Any) -> Any:
            return d if isinstance(d, dict) and "begin" in d and "format" not in d else None
        _, d = self._load_doc(meta_path, "stratos-onboard-transfer", "transfer", _SMALL_LIMITS, v1)
        if not isinstance(d, dict):
            return None
        try:
            begin = MapTransferBegin.from_dict(d.get("begin"), "begin")
        except PlanError:
            return None
        received = d.get("received", [])
        owner = d.get("owner", "")
        if not isinstance(received, list) or not isinstance(owner, str):
            return None
        idx = {i for i in received if isinstance(i, int) and not isinstance(i, bool) and 0 <= i < begin.n_chunks}
        return TransferProgress(begin, idx, owner)

    def _recover_transfers(self) -> None:
        """Keep the resumable transfers of an earlier run (aged by mtime), delete everything else."""
        now_wall, now = time.time(), self._clock_s()
        kept: set[str] = set()
        for meta in sorted(self.transfers_dir.glob("*.json")):
            tid = meta.name[:-len(".json")]
            tp = self._read_meta(meta) if _SAFE.match(tid) else None
            try:
                age_s = max(0.0, now_wall - meta.stat().st_mtime)
            except OSError:
                age_s = float("inf")
            if tp is None or tp.begin.transfer_id != tid or age_s >= self.limits.timeout_s or \
                    not self._part_path(tid).is_file():
                meta.unlink(missing_ok=True)
                continue
            tp.last_activity_s = now - age_s
            self._transfers[tid] = tp
            kept.add(tid)
        for part in self.transfers_dir.glob("*.part"):
            if part.name[:-len(".part")] not in kept:
                part.unlink(missing_ok=True)
        for left in self.transfers_dir.iterdir():
            if left.suffix not in (".json", ".part"):
                left.unlink(missing_ok=True)
        while len(self._transfers) > 0 and \
                sum(tp.begin.total_size for tp in self._transfers.values()) > self.limits.max_total_bytes:
            oldest = min(self._transfers, key=lambda t: self._transfers[t].last_activity_s)
            self.abort_transfer(oldest)

    def transfers(self) -> dict[str, TransferProgress]:
        """The transfers in flight (a copy)."""
        return dict(self._transfers)

    def expire_transfers(self) -> list[str]:
        """Delete the transfers idle for ``limits.timeout_s``; returns their ids."""
        gone = expired(self._transfers, self.limits, self._clock_s())
        for tid in gone:
            log.warning("map transfer %s expired (idle %.0f s)", tid, self.limits.timeout_s,
                        extra={"event": "transfer_expired", "transfer_id": tid})
            self.abort_transfer(tid)
        return gone

    @contextlib.contextmanager
    def _writing(self, what: str) -> Iterator[None]:
        """An `OSError` of the file system (full, read-only, gone) as a `StoreError` naming ``what``."""
        try:
            yield
        except OSError as exc:
            raise StoreError(f"{what}: the onboard cache {self.root} cannot be written "
                             f"({exc.strerror or type(exc).__name__})") from None

    def begin_transfer(self, begin: MapTransferBegin, owner: str = "") -> TransferProgress:
        """Start or resume a transfer; a different announcement under the same id restarts it."""
        with self._writing("map_begin"):
            return self._begin_transfer(begin, owner)

    def _begin_transfer(self, begin: MapTransferBegin, owner: str) -> TransferProgress:
        self.expire_transfers()
        now = self._clock_s()
        drop, problem = admit(begin, owner, self._transfers, self.limits, now)
        if problem is not None:
            raise StoreError(problem)
        for tid in drop:
            log.info("map transfer %s dropped for %s", tid, begin.transfer_id,
                     extra={"event": "transfer_replaced", "transfer_id": tid, "by": begin.transfer_id})
            self.abort_transfer(tid)
        tp = self._transfers.get(begin.transfer_id)
        if tp is None or tp.begin != begin:
            part = self._part_path(begin.transfer_id)
            self.abort_transfer(begin.transfer_id)
            free = shutil.disk_usage(self.transfers_dir).free
            if begin.total_size + DISK_RESERVE_BYTES > free:
                raise StoreError(f"map_begin.total_size: {begin.total_size} bytes do not fit the {free} bytes free "
                                 f"in {self.transfers_dir} (keeping {DISK_RESERVE_BYTES} in reserve)")
            with open(part, "wb") as f:
                f.truncate(begin.total_size)
            tp = TransferProgress(begin, owner=owner)
            self._save_meta(tp)
        tp.last_activity_s = now
        tp.owner = owner or tp.owner
        self._transfers[begin.transfer_id] = tp
        return tp

    def write_chunk(self, chunk: MapChunk) -> TransferProgress:
        with self._writing("map_chunk"):
            return self._write_chunk(chunk)

    def _write_chunk(self, chunk: MapChunk) -> TransferProgress:
        self.expire_transfers()
        tp = self._transfers.get(chunk.transfer_id)
        if tp is None:
            raise StoreError(f"map_chunk.transfer_id: {chunk.transfer_id!r} was not begun (send map_begin first)")
        problem = chunk_problem(tp.begin, chunk)
        if problem is not None:
            raise StoreError(problem)
        tp.last_activity_s = self._clock_s()
        if chunk.index in tp.received:
            return tp
        fd = os.open(self._part_path(chunk.transfer_id), os.O_WRONLY)
        try:
            os.pwrite(fd, chunk.data, chunk.offset)
            os.fsync(fd)
        finally:
            os.close(fd)
        tp.received.add(chunk.index)
        self._save_meta(tp)
        return tp

    def finish_transfer(self, transfer_id: str) -> Path:
        """Check the SHA-256 of a complete transfer; returns the verified file (to load/install)."""
        tp = self._transfers.get(transfer_id)
        if tp is None or not tp.complete:
            raise StoreError(f"transfer_id: {transfer_id!r} is not complete")
        part = self._part_path(transfer_id)
        h = hashlib.sha256()
        with open(part, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        if h.hexdigest() != tp.begin.sha256:
            self.abort_transfer(transfer_id)
            raise StoreError(f"map_begin.sha256: received data hashes to {h.hexdigest()}, "
                             f"not {tp.begin.sha256}; transfer discarded")
        return part

    def abort_transfer(self, transfer_id: str) -> None:
        self._transfers.pop(transfer_id, None)
        self._part_path(transfer_id).unlink(missing_ok=True)
        self._meta_path(transfer_id).unlink(missing_ok=True)
