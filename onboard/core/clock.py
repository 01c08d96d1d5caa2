"""Which UTC the daemon trusts (sans-I/O): its own clock, the autopilot's GPS time, or none.

A companion computer without a real-time clock boots in 1970 (or drifts) and may have no NTP in
the field, so the daemon's wall clock is trusted only when the kernel says it is synchronised
(``adjtimex``: not ``STA_UNSYNC``, read by `onboard.adapters.system_clock`) and it is plausible
(after `MIN_PLAUSIBLE_UNIX_S`). The autopilot's UTC (MAVLink SYSTEM_TIME.time_unix_usec, from
GPS, via MAVSDK's ``unix_epoch_time``) is used when the system clock is not trusted, or when the
two disagree by more than ``max_disagreement_s`` (a synchronised clock that is wrong by more
than that is less likely than a GPS that is). A GPS sample is aged on the monotonic clock and
used for ``gps_max_age_s``. With neither, there is no trusted time (`TimeSource.NONE`): the
verifier then skips the time window and relies on the persisted sequence numbers alone.

``mode`` (config ``security.trusted_time``) forces a choice: ``system`` trusts the system clock
as is (test machines and containers whose kernel reports no sync state), ``autopilot`` only the
GPS time, ``none`` never any time; ``auto`` is the rule above.

Not thread safe; no I/O. Times: ``*_unix_ns`` UTC, ``*_mono_ns`` monotonic.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

MIN_PLAUSIBLE_UNIX_S = 1_704_067_200        # 2024-01-01: no clock earlier than this software is right


class TimeSource(enum.Enum):
    SYSTEM = "system"                 # synchronised system clock (or trusted by configuration)
    AUTOPILOT_GPS = "autopilot_gps"   # UTC from the autopilot's GPS (SYSTEM_TIME)
    NONE = "none"                     # no trusted time: replay protection by sequence numbers only


MODES = ("auto", "system", "autopilot", "none")


@dataclass(frozen=True)
class ClockPolicy:
    mode: str = "auto"
    max_disagreement_s: float = 5.0
    gps_max_age_s: float = 30.0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode: {self.mode!r} is not one of {', '.join(MODES)}")
        if not self.max_disagreement_s > 0 or not self.gps_max_age_s > 0:
            raise ValueError("max_disagreement_s and gps_max_age_s must be > 0")


def plausible(unix_ns: int) -> bool:
    return unix_ns >= MIN_PLAUSIBLE_UNIX_S * 10**9


class UtcClock:
    """Remembers the latest GPS time sample and answers ``now`` with its source."""

    def __init__(self, policy: ClockPolicy | None = None) -> None:
        self.policy = policy or ClockPolicy()
        self._gps: tuple[int, int] | None = None       # (gps_unix_ns, at_mono_ns)
        self.source = TimeSource.NONE

    def observe_gps(self, gps_unix_ns: int, at_mono_ns: int) -> None:
        """A UTC sample from the autopilot taken at ``at_mono_ns``; implausible ones (no fix: 0) are ignored."""
        if plausible(gps_unix_ns):
            self._gps = (int(gps_unix_ns), int(at_mono_ns))

    def _gps_now(self, mono_ns: int) -> int | None:
        if self._gps is None:
            return None
        gps_ns, at = self._gps
        age_ns = mono_ns - at
        if age_ns < 0 or age_ns > self.policy.gps_max_age_s * 1e9:
            return None
        return gps_ns + age_ns

    def now(self, system_unix_ns: int, system_synced: bool | None, mono_ns: int) -> tuple[int | None, TimeSource]:
        """(trusted UTC in ns or None, where it came from); also kept in ``source``."""
        mode = self.policy.mode
        gps = self._gps_now(mono_ns) if mode in ("auto", "autopilot") else None
        out: tuple[int | None, TimeSource]
        if mode == "none":
            out = (None, TimeSource.NONE)
        elif mode == "system":
            out = (system_unix_ns, TimeSource.SYSTEM)
        elif mode == "autopilot":
            out = (gps, TimeSource.AUTOPILOT_GPS) if gps is not None else (None, TimeSource.NONE)
        else:
            system_ok = bool(system_synced) and plausible(system_unix_ns)
            if system_ok and (gps is None or abs(system_unix_ns - gps) <= self.policy.max_disagreement_s * 1e9):
                out = (system_unix_ns, TimeSource.SYSTEM)
            elif gps is not None:
                out = (gps, TimeSource.AUTOPILOT_GPS)
            else:
                out = (None, TimeSource.NONE)
        self.source = out[1]
        return out
