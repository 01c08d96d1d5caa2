"""`PersistService.flush`: what was given before the call is on disk when it returns, whoever
started the write in progress; a failed write is logged, kept and written by the next flush."""

from __future__ import annotations

import asyncio
import threading
import time

from onboard.services.persist import PersistService


class SlowStore:
    """Records what is written; each state write takes ``delay_s``; ``fail`` OSErrors to raise."""

    def __init__(self, delay_s: float = 0.1, fail: int = 0) -> None:
        self.delay_s, self.fail = delay_s, fail
        self.states: list[dict] = []
        self.replays: list[tuple] = []
        self._lock = threading.Lock()

    def save_state(self, snapshot: dict) -> None:
        time.sleep(self.delay_s)
        with self._lock:
            if self.fail:
                self.fail -= 1
                raise OSError(28, "No space left on device")
            self.states.append(snapshot)

    def save_replay(self, table: dict, floor_unix_ns: int | None = None) -> None:
        self.replays.append((table, floor_unix_ns))


async def test_concurrent_flushes_return_only_once_their_state_is_written() -> None:
    store = SlowStore()
    p = PersistService(store)  # type: ignore[arg-type]
    p.save_state({"state": "IDLE"})
    first = asyncio.ensure_future(p.flush())           # writing IDLE
    await asyncio.sleep(0.02)
    p.save_replay({"k/cmd": 1})
    p.save_state({"state": "READY"})

    async def acked() -> list[dict]:
        await p.flush()
        return list(store.states)
    seen = await asyncio.gather(acked(), acked(), acked())
    await first
    assert all(s[-1] == {"state": "READY"} for s in seen), seen
    assert store.replays[-1] == ({"k/cmd": 1}, None)


async def test_a_failed_write_is_kept_and_written_by_the_next_flush(caplog) -> None:
    store = SlowStore(delay_s=0.0, fail=1)
    p = PersistService(store)  # type: ignore[arg-type]
    p.save_state({"state": "HOLD"})
    await p.flush()                                    # returns: the write failed, logged
    assert store.states == [] and p.failures == 1
    assert any(getattr(r, "event", "") == "persist_failed" for r in caplog.records)
    await p.flush()
    assert store.states == [{"state": "HOLD"}]
