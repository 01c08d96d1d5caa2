"""Admission of ground requests before any work is done on them (sans-I/O): size, lanes, budgets.

Every request is judged on arrival by `Intake.admit` from its key and size alone (the bytes are
not even copied yet), in this order:

1. **size**: more than the key's limit (`IntakeLimits.max_bytes`, `shared.plan.keys.MAX_REQUEST_BYTES`
   by default) is refused as ``too_large``;
2. **lane**: heartbeats and commands travel in the *small* lane, plans and map chunks in the
   *bulk* lane; each lane has its own queue (`LaneQueue`) and worker, so a plan being verified
   never delays a command;
3. **bulk budget**: a token bucket over bytes bounds the verification work (parse + signature
   over up to 12 MB each) that plans and map chunks can cause; over budget, or with
   ``max_pending`` bulk requests already waiting, a new one is shed (``busy``). `Intake.settle`
   refunds a bulk request that verified (the ground station's own uploads cost nothing in the
   long run) and charges one that did not ``failure_cost`` times over, so forged and unsigned
   bulk traffic exhausts the budget first.

The small lane has no rate limit to shed genuine commands with: its requests are at most a few
KB and cost one signature check (~0.1-0.2 ms); before even that, the link's prefilter refuses an
envelope that is malformed or names an unknown key (microseconds, on arrival). Its queue is
served newest first and, when ``max_pending`` are waiting, drops the *oldest*: under a flood of
forged commands a genuine one (which its sender sends only after the previous reply) is verified
next instead of behind the backlog, and stale heartbeats are the ones dropped.

Times are seconds of a monotonic clock, injected. Not thread safe (callers lock).
"""

from __future__ import annotations

import enum
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from shared.plan.keys import MAX_REQUEST_BYTES


class Lane(enum.Enum):
    SMALL = "small"      # heartbeat, cmd
    BULK = "bulk"        # plan, map


LANE_OF: dict[str, Lane] = {"heartbeat": Lane.SMALL, "cmd": Lane.SMALL, "plan": Lane.BULK, "map": Lane.BULK}


class Shed(enum.Enum):
    TOO_LARGE = "too_large"
    BUSY = "busy"
    UNKNOWN_KEY = "unknown_key"


@dataclass(frozen=True)
class IntakeLimits:
    max_bytes: Mapping[str, int] = field(default_factory=lambda: dict(MAX_REQUEST_BYTES))
    bulk_bytes_per_s: float = 32.0 * 1024 * 1024      # pre-authentication bytes of plans + map chunks
    bulk_burst_bytes: float = 48.0 * 1024 * 1024
    max_pending: Mapping[Lane, int] = field(default_factory=lambda: {Lane.SMALL: 64, Lane.BULK: 2})
    failure_cost: float = 4.0                         # a failed request is charged this many times

    def __post_init__(self) -> None:
        for k in LANE_OF:
            v = self.max_bytes.get(k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 64:
                raise ValueError(f"max_bytes.{k}: expected an integer >= 64, got {v!r}")
        for name in ("bulk_bytes_per_s", "bulk_burst_bytes"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        if self.bulk_burst_bytes < max(self.max_bytes[k] for k in ("plan", "map")):
            raise ValueError(f"bulk_burst_bytes: {self.bulk_burst_bytes!r} is below the largest bulk request "
                             "(the largest plan could never be admitted)")
        if not self.failure_cost >= 1.0:
            raise ValueError(f"failure_cost: must be >= 1, got {self.failure_cost!r}")


class TokenBucket:
    """``rate`` tokens per second up to ``burst``; ``take`` spends, ``charge`` may go into debt."""

    def __init__(self, rate_per_s: float, burst: float, now_s: float) -> None:
        self.rate, self.burst = float(rate_per_s), float(burst)
        self.level = float(burst)
        self._t = now_s

    def _refill(self, now_s: float) -> None:
        if now_s > self._t:
            self.level = min(self.burst, self.level + (now_s - self._t) * self.rate)
        self._t = max(self._t, now_s)

    def take(self, n: float, now_s: float) -> bool:
        self._refill(now_s)
        if self.level < n:
            return False
        self.level -= n
        return True

    def charge(self, n: float, now_s: float) -> None:
        self._refill(now_s)
        self.level = max(self.level - n, -self.burst)

    def refund(self, n: float, now_s: float) -> None:
        self._refill(now_s)
        self.level = min(self.burst, self.level + n)


@dataclass(frozen=True)
class Admission:
    ok: bool
    lane: Lane | None = None
    shed: Shed | None = None
    reason: str = ""


class Intake:
    def __init__(self, limits: IntakeLimits, now_s: float) -> None:
        self.limits = limits
        self._bulk = TokenBucket(limits.bulk_bytes_per_s, limits.bulk_burst_bytes, now_s)
        self.shed_counts: dict[Shed, int] = {s: 0 for s in Shed}

    def _shed(self, shed: Shed, reason: str, lane: Lane | None = None) -> Admission:
        self.shed_counts[shed] += 1
        return Admission(False, lane, shed, f"{shed.value}: {reason}")

    def admit(self, key: str, size: int, pending: int, now_s: float) -> Admission:
        """Whether a request of ``size`` bytes on ``key`` may be queued (``pending`` bulk ones wait)."""
        lane = LANE_OF.get(key)
        if lane is None:
            return self._shed(Shed.UNKNOWN_KEY, f"key {key!r:.40} takes no requests")
        limit = self.limits.max_bytes[key]
        if size > limit:
            return self._shed(Shed.TOO_LARGE, f"{size} bytes on {key}, more than its limit of {limit}", lane)
        if lane is Lane.BULK:
            if pending >= self.limits.max_pending[lane]:
                return self._shed(Shed.BUSY, f"{pending} bulk requests already waiting; retry", lane)
            if not self._bulk.take(float(size), now_s):
                return self._shed(Shed.BUSY, "the bulk lane's verification budget is spent (mostly by refused "
                                             "requests); retry", lane)
        return Admission(True, lane)

    def evicted(self) -> None:
        """Count a small-lane request dropped as the oldest of a full queue."""
        self.shed_counts[Shed.BUSY] += 1

    def settle(self, key: str, size: int, verified: bool, now_s: float) -> None:
        """Bulk: refund a request that verified; charge one that did not ``failure_cost - 1`` more times."""
        if LANE_OF.get(key) is not Lane.BULK:
            return
        if verified:
            self._bulk.refund(float(size), now_s)
        else:
            self._bulk.charge(size * (self.limits.failure_cost - 1.0), now_s)


class LaneQueue:
    """The waiting requests of one lane: bulk first-in first-out; small newest first, dropping the oldest.

    ``push`` returns the item dropped to make room (small lane), if any; ``pop`` the next to serve.
    Items are opaque (requests, link events).
    """

    def __init__(self, lane: Lane, max_pending: int) -> None:
        self.lane = lane
        self.max_pending = max_pending
        self._items: deque[Any] = deque()

    def __len__(self) -> int:
        return len(self._items)

    def push(self, item: Any) -> Any | None:
        self._items.append(item)
        if self.lane is Lane.SMALL and len(self._items) > self.max_pending:
            return self._items.popleft()
        return None

    def pop(self) -> Any:
        return self._items.pop() if self.lane is Lane.SMALL else self._items.popleft()

    def drain(self) -> list[Any]:
        out = list(self._items)
        self._items.clear()
        return out
