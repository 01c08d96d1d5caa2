"""`TrustedClock`: the daemon's UTC, from `onboard.core.clock.UtcClock` fed with real clocks.

``system_synced()`` asks the kernel with ``adjtimex(2)`` (read only: ``modes = 0``) whether the
system clock is synchronised (NTP / chrony / systemd-timesyncd clear ``STA_UNSYNC``); None when
the call is not available (not Linux). GPS samples come from the autopilot adapter
(``Autopilot.utc_sample``), which may have none (no SYSTEM_TIME, no GPS fix): the clock then
says so (`TimeSource.NONE` or the system clock).

Threading: ``now_ns`` may be called from the verifier's worker thread; the state it reads is
replaced atomically (a tuple), so no lock is needed.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import logging
import time
from collections.abc import Callable
from typing import Any

from onboard.core.clock import ClockPolicy, TimeSource, UtcClock

log = logging.getLogger(__name__)

_STA_UNSYNC = 0x0040


class _Timex(ctypes.Structure):
    _fields_ = [("modes", ctypes.c_uint), ("offset", ctypes.c_long), ("freq", ctypes.c_long),
                ("maxerror", ctypes.c_long), ("esterror", ctypes.c_long), ("status", ctypes.c_int),
                ("constant", ctypes.c_long), ("precision", ctypes.c_long), ("tolerance", ctypes.c_long),
                ("time_sec", ctypes.c_long), ("time_usec", ctypes.c_long), ("tick", ctypes.c_long),
                ("ppsfreq", ctypes.c_long), ("jitter", ctypes.c_long), ("shift", ctypes.c_int),
                ("stabil", ctypes.c_long), ("jitcnt", ctypes.c_long), ("calcnt", ctypes.c_long),
                ("errcnt", ctypes.c_long), ("stbcnt", ctypes.c_long), ("tai", ctypes.c_int),
                ("_pad", ctypes.c_int * 11)]


@functools.lru_cache(maxsize=1)
def _libc() -> Any:
    """The C library, loaded once (``find_library`` may run ``ldconfig``: only if the usual name fails)."""
    try:
        return ctypes.CDLL("libc.so.6", use_errno=True)
    except OSError:
        name = ctypes.util.find_library("c")
        return ctypes.CDLL(name, use_errno=True) if name else None


def system_synced() -> bool | None:
    """True / False from the kernel's NTP state; None when ``adjtimex`` cannot be asked."""
    try:
        libc = _libc()
        if libc is None:
            return None
        tx = _Timex()
        if libc.adjtimex(ctypes.byref(tx)) < 0:
            return None
        return not (tx.status & _STA_UNSYNC)
    except (OSError, AttributeError):
        return None


class TrustedClock:
    """``now_ns()``: trusted UTC or None; ``source``: where it came from (for the status)."""

    def __init__(self, policy: ClockPolicy, autopilot: Any = None, *,
                 unix_ns: Callable[[], int] = time.time_ns, mono_ns: Callable[[], int] = time.monotonic_ns,
                 synced: Callable[[], bool | None] = system_synced, sync_check_s: float = 10.0) -> None:
        self._clock = UtcClock(policy)
        self._autopilot = autopilot
        self._unix, self._mono, self._synced_fn = unix_ns, mono_ns, synced
        self._sync_check_ns = int(sync_check_s * 1e9)
        self._synced: tuple[bool | None, int] | None = None
        self._last_source: TimeSource | None = None

    def _is_synced(self, mono: int) -> bool | None:
        cached = self._synced
        if cached is None or mono - cached[1] >= self._sync_check_ns:
            cached = (self._synced_fn(), mono)
            self._synced = cached
        return cached[0]

    def now_ns(self) -> int | None:
        mono = self._mono()
        sample = getattr(self._autopilot, "utc_sample", None)
        if sample is not None:
            self._clock.observe_gps(*sample)
        utc, source = self._clock.now(self._unix(), self._is_synced(mono), mono)
        if source is not self._last_source:
            self._last_source = source
            log.info("trusted time from %s", source.value, extra={"event": "time_source", "source": source.value})
        return utc

    @property
    def source(self) -> TimeSource:
        """Where the last answer of ``now_ns`` came from."""
        return self._clock.source

    def current_source(self) -> TimeSource:
        """Where UTC comes from right now (evaluates ``now_ns``; for the status)."""
        self.now_ns()
        return self._clock.source
