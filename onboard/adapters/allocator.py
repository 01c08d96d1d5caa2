"""`tune_allocator`: glibc malloc settings for a long-running daemon fed large buffers.

The daemon receives requests of up to 12 MiB (plans) on Zenoh's threads and verifies them in
worker threads. glibc raises its mmap threshold to the size of each large block freed (up to
32 MiB), so after the first plan every later 12 MiB buffer comes from a per-thread arena and
stays in the process when freed: under a flood of forged plans the RSS grew by the arenas'
high-water marks. A fixed threshold (`M_MMAP_THRESHOLD`, 128 KiB, glibc's initial value)
turns that adjustment off, so large buffers are mapped and returned on free, and
`M_ARENA_MAX` 2 bounds the arenas the dozen Zenoh / MAVSDK threads may create (mallopt(3)).
Elsewhere (musl, macOS) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging

log = logging.getLogger(__name__)

M_MMAP_THRESHOLD = -3           # mallopt(3) parameters, <malloc.h>
M_ARENA_MAX = -8
MMAP_THRESHOLD_BYTES = 128 * 1024
ARENA_MAX = 2


def tune_allocator() -> bool:
    """Apply the settings above (before threads start); True when glibc took both."""
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name) if name else None
        mallopt = getattr(libc, "mallopt", None) if libc is not None else None
    except OSError:
        mallopt = None
    if mallopt is None:
        return False
    ok = bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_ARENA_MAX, ARENA_MAX))
    log.debug("malloc tuned: mmap threshold %d bytes, %d arenas (%s)", MMAP_THRESHOLD_BYTES, ARENA_MAX,
              "ok" if ok else "refused", extra={"event": "allocator", "ok": ok})
    return ok
