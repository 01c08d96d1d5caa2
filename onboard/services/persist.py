"""`PersistService`: writes the latest mission snapshot and replay table off the event loop.

Latest-wins: if snapshots arrive faster than the disk (fsync) takes, intermediate ones are skipped;
the last one is always written. ``flush()`` writes what is pending (used at shutdown).
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any

from onboard.adapters.store import FileMapStore

log = logging.getLogger(__name__)


class PersistService:
    def __init__(self, store: FileMapStore) -> None:
        self.store = store
        self._state: dict[str, Any] | None = None
        self._replay: dict[str, int] | None = None
        self._wake = asyncio.Event()
        self._inflight: asyncio.Future[None] | None = None
        self.writes = 0

    def save_state(self, snapshot: dict[str, Any]) -> None:
        self._state = snapshot
        self._wake.set()

    def save_replay(self, table: dict[str, int]) -> None:
        self._replay = table
        self._wake.set()

    async def run(self) -> None:
        while True:
            await self._wake.wait()
            self._wake.clear()
            await self.flush()

    async def flush(self) -> None:
        """Write what is pending. A write already running finishes even if the caller is cancelled
        (shielded; it takes milliseconds), so shutdown never leaves an older file behind."""
        if self._inflight is not None:
            await asyncio.shield(self._inflight)
        state, self._state = self._state, None
        replay, self._replay = self._replay, None
        if state is None and replay is None:
            return
        self._inflight = asyncio.get_running_loop().run_in_executor(None, self._write, state, replay)
        try:
            await asyncio.shield(self._inflight)
        finally:
            if self._inflight.done():
                self._inflight = None

    def _write(self, state: dict[str, Any] | None, replay: dict[str, int] | None) -> None:
        try:
            if state is not None:
                self.store.save_state(state)
                self.writes += 1
            if replay is not None:
                self.store.save_replay(replay)
        except OSError as exc:
            log.error("persisting state failed: %s", exc, extra={"event": "persist_failed", "error": str(exc)})
