"""Map-bundle transfer bookkeeping (sans-I/O): which chunks are valid, which are still missing.

A transfer is announced by a `MapTransferBegin` (total size, SHA-256, chunk size) and then filled
chunk by chunk in any order; chunk ``i`` covers bytes ``[i * chunk_size, min((i+1) * chunk_size,
total_size))``. Re-sending a chunk is harmless (idempotent), so an interrupted upload resumes by
asking `missing()` and sending only those.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from shared.plan import MapChunk, MapTransferBegin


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

    def missing(self) -> list[int]:
        return [i for i in range(self.begin.n_chunks) if i not in self.received]

    @property
    def complete(self) -> bool:
        return len(self.received) == self.begin.n_chunks

    @property
    def received_bytes(self) -> int:
        b = self.begin
        return sum(min(b.chunk_size, b.total_size - i * b.chunk_size) for i in self.received)
