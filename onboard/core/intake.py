"""Admission of ground requests before any work is done on them (sans-I/O): size, lanes, budgets.

Every request is judged on arrival by `Intake.admit` from its key and size alone (the bytes are
not even copied yet), in this order:

1. **size**: more than the key's limit (`IntakeLimits.max_bytes`, `shared.plan.keys.MAX_REQUEST_BYTES`
   by default) is refused as ``too_large``;
2. **lane**: heartbeats and commands travel in the *small* lane, plans and map chunks in the
   *bulk* lane; each lane has its own queue and worker, so a plan being verified never delays a
   command, and a lane with ``max_pending`` requests waiting sheds new ones (``busy``);
3. **budget**: a token bucket per lane over bytes (bulk) or messages (small) bounds the
   verification work a flood can cause; over budget the request is shed (``busy``).

After verification `Intake.settle` settles the bill: a request that verified is refunded (the
ground station's own traffic costs nothing in the long run), one that failed (unsigned, unknown
key, bad signature, malformed) is charged ``failure_cost`` times over, so unsigned and forged
traffic exhausts the budget first and is the first to be shed, while the budget left for genuine
traffic refills at the lane's rate.

Times are seconds of a monotonic clock, injected. Not thread safe (used from the event loop;
the Zenoh callbacks hand over to it).
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field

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
    small_per_s: float = 2000.0                       # commands + heartbeats per second
    small_burst: float = 500.0
    max_pending: Mapping[Lane, int] = field(default_factory=lambda: {Lane.SMALL: 256, Lane.BULK: 3})
    failure_cost: float = 4.0                         # a failed request is charged this many times

    def __post_init__(self) -> None:
        for k in LANE_OF:
            v = self.max_bytes.get(k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 64:
                raise ValueError(f"max_bytes.{k}: expected an integer >= 64, got {v!r}")
        for name in ("bulk_bytes_per_s", "bulk_burst_bytes", "small_per_s", "small_burst"):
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
        self._buckets = {Lane.SMALL: TokenBucket(limits.small_per_s, limits.small_burst, now_s),
                         Lane.BULK: TokenBucket(limits.bulk_bytes_per_s, limits.bulk_burst_bytes, now_s)}
        self.shed_counts: dict[Shed, int] = {s: 0 for s in Shed}

    @staticmethod
    def _cost(lane: Lane, size: int) -> float:
        return 1.0 if lane is Lane.SMALL else float(size)

    def _shed(self, shed: Shed, reason: str, lane: Lane | None = None) -> Admission:
        self.shed_counts[shed] += 1
        return Admission(False, lane, shed, f"{shed.value}: {reason}")

    def admit(self, key: str, size: int, pending: int, now_s: float) -> Admission:
        """Whether a request of ``size`` bytes on ``key`` may be queued (``pending`` already wait)."""
        lane = LANE_OF.get(key)
        if lane is None:
            return self._shed(Shed.UNKNOWN_KEY, f"key {key!r:.40} takes no requests")
        limit = self.limits.max_bytes[key]
        if size > limit:
            return self._shed(Shed.TOO_LARGE, f"{size} bytes on {key}, more than its limit of {limit}", lane)
        if pending >= self.limits.max_pending[lane]:
            return self._shed(Shed.BUSY, f"{pending} {lane.value} requests already waiting; retry", lane)
        if not self._buckets[lane].take(self._cost(lane, size), now_s):
            return self._shed(Shed.BUSY, f"the {lane.value} lane's verification budget is spent "
                                         "(mostly by refused requests); retry", lane)
        return Admission(True, lane)

    def settle(self, key: str, size: int, verified: bool, now_s: float) -> None:
        """Refund a request that verified; charge one that did not ``failure_cost - 1`` more times."""
        lane = LANE_OF.get(key)
        if lane is None:
            return
        cost = self._cost(lane, size)
        if verified:
            self._buckets[lane].refund(cost, now_s)
        else:
            self._buckets[lane].charge(cost * (self.limits.failure_cost - 1.0), now_s)
