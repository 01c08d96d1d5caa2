"""Map-bundle transfer bookkeeping (sans-I/O): which chunks are valid, which are still missing,
and which transfers may be in flight at all.

A transfer is announced by a `MapTransferBegin` (total size, SHA-256, chunk size) and then filled
chunk by chunk in any order; chunk ``i`` covers bytes ``[i * chunk_size, min((i+1) * chunk_size,
total_size))``. Re-sending a chunk is harmless (idempotent), so an interrupted upload resumes by
asking `missing()` and sending only those.

Resource limits (`TransferLimits`, decided by `admit` and `expired`): one transfer in flight per
signing key (a new announcement from the same key replaces the old one), the announced size of
one bundle and of all transfers in flight capped, and a transfer that received nothing for
``timeout_s`` expired (its partial file deleted), so announcements that are never completed
cannot fill the disk.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from shared.plan import MapChunk, MapTransferBegin


@dataclass(frozen=True)
class TransferLimits:
    max_bundle_bytes: int = 128 * 1024 * 1024      # one announced bundle file
    max_total_bytes: int = 256 * 1024 * 1024       # every transfer in flight together
    timeout_s: float = 600.0                       # no chunk for this long: expired
    per_owner: int = 1                             # transfers in flight per signing key

    def __post_init__(self) -> None:
        for name in ("max_bundle_bytes", "max_total_bytes", "per_owner"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}: expected an integer >= 1, got {v!r}")
        if not self.timeout_s > 0:
            raise ValueError(f"timeout_s: must be > 0, got {self.timeout_s!r}")


def chunk_problem(begin: MapTransferBegin, chunk: MapChunk) -> str | None:
    """None if ``chunk`` fits ``begin``, else a reason naming the field and the value."""
    if chunk.transfer_id != begin.transfer_id:
        return f"map_chunk.transfer_id: {chunk.transfer_id!r} is not the active transfer {begin.transfer_id!r}"
    if chunk.index >= begin.n_chunks:
        return f"map_chunk.index: {chunk.index} is beyond the last chunk {begin.n_chunks - 1}"
    if chunk.offset != chunk.index * begin.chunk_size:
        return f"map_chunk.offset: {chunk.offset} is not index * chunk_size = {chunk.index * begin.chunk_size}"
    expected = min(begin.chunk_size, begin.total_size - chunk.offset)
    if len(chunk.data) != expected:
        return f"map_chunk.data_b64: {len(chunk.data)} bytes, expected {expected} for chunk {chunk.index}"
    return None


@dataclass
class TransferProgress:
    begin: MapTransferBegin
    received: set[int] = field(default_factory=set)
    owner: str = ""                 # key id that announced it
    last_activity_s: float = 0.0    # monotonic time of the announcement or the last chunk

    def missing(self) -> list[int]:
        return [i for i in range(self.begin.n_chunks) if i not in self.received]

    @property
    def complete(self) -> bool:
        return len(self.received) == self.begin.n_chunks

    @property
    def received_bytes(self) -> int:
        b = self.begin
        return sum(min(b.chunk_size, b.total_size - i * b.chunk_size) for i in self.received)


def expired(active: Mapping[str, TransferProgress], limits: TransferLimits, now_s: float) -> list[str]:
    """The transfer ids that received nothing for ``limits.timeout_s``."""
    return [tid for tid, tp in active.items() if now_s - tp.last_activity_s >= limits.timeout_s]


def admit(begin: MapTransferBegin, owner: str, active: Mapping[str, TransferProgress], limits: TransferLimits,
          now_s: float) -> tuple[list[str], str | None]:
    """Whether ``begin`` from ``owner`` may start: (transfer ids to drop first, refusal reason or None).

    Expired transfers and, beyond ``per_owner``, the owner's oldest other transfers are dropped;
    the announced sizes must fit ``max_bundle_bytes`` and, with what stays, ``max_total_bytes``.
    A resumed announcement (same id, same content) is always admitted.
    """
    same = active.get(begin.transfer_id)
    if same is not None and same.begin == begin:
        return [], None
    if begin.total_size > limits.max_bundle_bytes:
        return [], (f"map_begin.total_size: {begin.total_size} bytes is above the onboard limit of "
                    f"{limits.max_bundle_bytes} bytes for one map bundle")
    drop = set(expired(active, limits, now_s))
    if same is not None:
        drop.add(begin.transfer_id)
    mine = sorted((tp.last_activity_s, tid) for tid, tp in active.items()
                  if tp.owner == owner and tid not in drop)
    for _, tid in mine[:max(0, len(mine) - limits.per_owner + 1)]:
        drop.add(tid)
    kept = sum(tp.begin.total_size for tid, tp in active.items() if tid not in drop)
    if kept + begin.total_size > limits.max_total_bytes:
        return [], (f"map_begin.total_size: {begin.total_size} bytes with {kept} bytes of other transfers in "
                    f"flight is above the onboard limit of {limits.max_total_bytes} bytes")
    return sorted(drop), None
