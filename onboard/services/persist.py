"""`PersistService`: writes the latest mission snapshot and replay table off the event loop.

Latest-wins: if snapshots arrive faster than the disk (fsync) takes, intermediate ones are skipped;
the last one is always written. A replay table changed by a request is written at once (before
the next request could be replayed after a crash); one changed only by heartbeats is written at
most every ``heartbeat_persist_s`` (restored with that margin, see `HEARTBEAT_MARGIN_US`), so a
4 Hz heartbeat does not fsync the companion computer's SD card four times a second. ``flush()``
returns once what was given before it is on disk (at shutdown, and before a request is
acknowledged). A failed write (full disk, read-only folder) is logged and retried with the next
change; it never stops the daemon.
"""

from __future__ import annotations

import asyncio
import logging
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from onboard.adapters.store import FileMapStore, StoreError

log = logging.getLogger(__name__)

HEARTBEAT_PERSIST_S = 2.0
HEARTBEAT_MARGIN_US = int(HEARTBEAT_PERSIST_S * 1e6)
"""Added to a restored heartbeat sequence: heartbeats accepted after the last write (at most
``HEARTBEAT_PERSIST_S`` of them, with a `shared.plan.Signer`'s microsecond clock sequence) stay refused."""


def restore_heartbeat_margin(table: dict[str, int], margin_us: int = HEARTBEAT_MARGIN_US) -> dict[str, int]:
    """The table with every heartbeat slot (``key/heartbeat``) raised by ``margin_us``."""
    return {k: v + margin_us if k.endswith("/heartbeat") else v for k, v in table.items()}


class PersistService:
    def __init__(self, store: FileMapStore, heartbeat_persist_s: float = HEARTBEAT_PERSIST_S) -> None:
        self.store = store
        self._state: dict[str, Any] | None = None
        self._replay: tuple[dict[str, int], int | None] | None = None
        self._replay_urgent = False
        self._wake = asyncio.Event()
        self._inflight: asyncio.Task[None] | None = None
        self._given = 0                 # generation of the latest save_* call
        self._settled = 0               # every generation up to this one is written, or its write failed
        self._heartbeat_persist_s = heartbeat_persist_s
        # its own thread: a reply waits for these writes, so they must not queue behind the bulk
        # lane's verifications in the default executor (a flood of forged plans)
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="persist")
        self.writes = 0
        self.failures = 0

    def save_state(self, snapshot: dict[str, Any]) -> None:
        self._state = snapshot
        self._given += 1
        self._wake.set()

    def save_replay(self, table: dict[str, int], floor_unix_ns: int | None = None, urgent: bool = True) -> None:
        self._replay = (table, floor_unix_ns)
        self._given += 1
        if urgent:
            self._replay_urgent = True
            self._wake.set()

    async def run(self) -> None:
        while True:
            try:
                async with asyncio.timeout(self._heartbeat_persist_s):
                    await self._wake.wait()
            except TimeoutError:
                pass
            self._wake.clear()
            await self.flush()

    async def flush(self) -> None:
        """Return once everything given before the call is written (or its write failed: logged,
        kept for the next attempt). Concurrent callers share the write in progress and the next
        one; a write already running finishes even if the caller is cancelled (shielded; it takes
        milliseconds), so shutdown never leaves an older file behind."""
        target = self._given
        while self._settled < target:
            if self._inflight is None:
                self._inflight = asyncio.ensure_future(self._write_pending())
            await asyncio.shield(self._inflight)

    async def _write_pending(self) -> None:
        """Write what is pending in a thread; settle its generations before finishing, so a
        flush that sees this task done also sees them settled."""
        state, self._state = self._state, None
        replay, self._replay = self._replay, None
        self._replay_urgent = False
        gen = self._given
        try:
            await asyncio.get_running_loop().run_in_executor(self._executor, self._write, state, replay)
        except (OSError, StoreError) as exc:
            self.failures += 1
            if state is not None and self._state is None:
                self._state = state              # kept for the next attempt (the run loop's, at the latest)
            if replay is not None and self._replay is None:
                self._replay = replay
            self._given += 1
            log.error("persisting state failed: %s", exc, extra={"event": "persist_failed", "error": str(exc)})
        finally:
            self._settled = max(self._settled, gen)
            self._inflight = None

    def _write(self, state: dict[str, Any] | None, replay: tuple[dict[str, int], int | None] | None) -> None:
        if state is not None:
            self.store.save_state(state)
            self.writes += 1
        if replay is not None:
            self.store.save_replay(*replay)
