"""`FileMapStore`: the daemon's on-disk cache of map bundles, transfers in progress and state.

Layout under ``root``::

    state.json                 mission snapshot (plan, mission, progress, map version)
    replay.json                highest accepted signature sequence number per key
    maps/<bundle_id>.bundle    received map bundles; maps/current.json names the active one
    transfers/<id>.part        map transfer being received (written at chunk offsets)
    transfers/<id>.json        its `MapTransferBegin` and the chunk indices already durable

Every JSON file is written atomically (temp file in the same folder, fsync, rename, fsync of the
folder), so a SIGKILL or power loss leaves either the old or the new content. A chunk is fsynced
before its index is recorded, so a resumed transfer never trusts bytes that were not written.
An unreadable JSON file is renamed ``*.corrupt`` and reported as absent (the latest valid state
is loaded, never a half-written one).

Blocking: every method does file I/O and may fsync; services call them via ``asyncio.to_thread``.
Threading: one caller at a time (the services serialise access).
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
from pathlib import Path
from typing import Any

from shared.files import atomic_write, fsync_dir
from shared.plan import MapChunk, MapTransferBegin
from onboard.core.transfer import TransferProgress, chunk_problem

log = logging.getLogger(__name__)

_SAFE = re.compile(r"^[A-Za-z0-9_.:\-]{1,128}$")


class StoreError(ValueError):
    """A rejected store operation (the message names the field and value)."""


class FileMapStore:
    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.maps_dir = self.root / "maps"
        self.transfers_dir = self.root / "transfers"
        for d in (self.root, self.maps_dir, self.transfers_dir):
            d.mkdir(parents=True, exist_ok=True)
        for stale in list(self.root.glob(".*.tmp")) + list(self.maps_dir.glob(".*.tmp")) + \
                list(self.transfers_dir.glob(".*.tmp")):
            stale.unlink(missing_ok=True)
        self._transfers: dict[str, TransferProgress] = {}

    # ------------------------------------------------------------------------------- JSON files
    def _write_json(self, path: Path, obj: Any) -> None:
        atomic_write(path, json.dumps(obj, separators=(",", ":"), allow_nan=False).encode("utf-8"))

    def _read_json(self, path: Path) -> Any | None:
        try:
            return json.loads(path.read_bytes())
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            bad = path.with_name(path.name + ".corrupt")
            log.error("%s unreadable (%s); moved to %s", path, exc, bad.name,
                      extra={"event": "store_corrupt", "path": str(path), "error": str(exc)})
            try:
                os.replace(path, bad)
            except OSError:
                pass
            return None

    def save_state(self, snapshot: dict[str, Any]) -> None:
        self._write_json(self.root / "state.json", {"format": "stratos-onboard-state", "version": 1,
                                                    "snapshot": snapshot})

    def load_state(self) -> dict[str, Any] | None:
        d = self._read_json(self.root / "state.json")
        if not isinstance(d, dict) or d.get("format") != "stratos-onboard-state" or "snapshot" not in d:
            return None
        snap: dict[str, Any] = d["snapshot"]
        return snap

    def save_replay(self, table: dict[str, int]) -> None:
        self._write_json(self.root / "replay.json", table)

    def load_replay(self) -> dict[str, int]:
        d = self._read_json(self.root / "replay.json")
        if not isinstance(d, dict):
            return {}
        return {str(k): int(v) for k, v in d.items() if isinstance(v, int)}

    # ---------------------------------------------------------------------------------- bundles
    def bundle_path(self, bundle_id: str) -> Path:
        if not _SAFE.match(bundle_id):
            raise StoreError(f"bundle_id: {bundle_id!r} is not a safe file name")
        return self.maps_dir / f"{bundle_id}.bundle"

    def current_bundle(self) -> tuple[Path, str, str] | None:
        """(path, bundle_id, checksum) of the active bundle, if any and present on disk."""
        d = self._read_json(self.maps_dir / "current.json")
        if not isinstance(d, dict):
            return None
        try:
            p = self.bundle_path(str(d["bundle_id"]))
        except (KeyError, StoreError):
            return None
        return (p, str(d["bundle_id"]), str(d.get("checksum", ""))) if p.is_file() else None

    def set_current_bundle(self, bundle_id: str, checksum: str) -> None:
        p = self.bundle_path(bundle_id)
        if not p.is_file():
            raise StoreError(f"bundle_id: {bundle_id!r} is not in the cache")
        self._write_json(self.maps_dir / "current.json", {"bundle_id": bundle_id, "checksum": checksum})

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
        return self.transfers_dir / f"{tid}.part"

    def begin_transfer(self, begin: MapTransferBegin) -> TransferProgress:
        """Start or resume a transfer; a different announcement under the same id restarts it."""
        tp = self._transfers.get(begin.transfer_id)
        if tp is None:
            meta = self._read_json(self._meta_path(begin.transfer_id))
            if isinstance(meta, dict) and meta.get("begin") == begin.to_dict() and self._part_path(begin.transfer_id).is_file():
                tp = TransferProgress(begin, {int(i) for i in meta.get("received", [])
                                              if isinstance(i, int) and 0 <= i < begin.n_chunks})
        if tp is None or tp.begin != begin:
            self.abort_transfer(begin.transfer_id)
            with open(self._part_path(begin.transfer_id), "wb") as f:
                f.truncate(begin.total_size)
            tp = TransferProgress(begin)
            self._write_json(self._meta_path(begin.transfer_id), {"begin": begin.to_dict(), "received": []})
        self._transfers[begin.transfer_id] = tp
        return tp

    def write_chunk(self, chunk: MapChunk) -> TransferProgress:
        tp = self._transfers.get(chunk.transfer_id)
        if tp is None:
            raise StoreError(f"map_chunk.transfer_id: {chunk.transfer_id!r} was not begun (send map_begin first)")
        problem = chunk_problem(tp.begin, chunk)
        if problem is not None:
            raise StoreError(problem)
        if chunk.index in tp.received:
            return tp
        fd = os.open(self._part_path(chunk.transfer_id), os.O_WRONLY)
        try:
            os.pwrite(fd, chunk.data, chunk.offset)
            os.fsync(fd)
        finally:
            os.close(fd)
        tp.received.add(chunk.index)
        self._write_json(self._meta_path(chunk.transfer_id),
                         {"begin": tp.begin.to_dict(), "received": sorted(tp.received)})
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
