"""UTC instants as the project writes them: ISO 8601 with a ``Z`` (``2011-01-15T12:00:00Z``).

Used by the map bundle (the UTC instant of its wind ``t = 0``), the plan (its planned launch) and
the command lines (``--launch-utc``). Only UTC is accepted: a time without a zone, or with an
offset other than zero, is an error (a wrong zone shifts the whole forecast).
"""

from __future__ import annotations

import re
from datetime import datetime, timezone

__all__ = ["format_utc", "parse_utc", "seconds_between"]

_ISO = re.compile(r"^(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2})(?::(\d{2})(\.\d{1,6})?)?"
                  r"(Z|[+-]00:?00)$", re.IGNORECASE)


def parse_utc(text: object, field: str = "time") -> datetime:
    """``YYYY-MM-DDTHH:MM[:SS[.ffffff]]Z`` (or ``+00:00``) -> an aware UTC datetime.

    Raises ValueError naming ``field`` and the value for anything else."""
    if not isinstance(text, str):
        raise ValueError(f"{field}: expected an ISO 8601 UTC time like 2011-01-15T12:00Z, "
                         f"got {text!r}")
    m = _ISO.match(text.strip())
    if m is None:
        raise ValueError(f"{field}: {text!r} is not an ISO 8601 UTC time like 2011-01-15T12:00Z "
                         "(the zone must be Z or +00:00)")
    y, mo, d, h, mi = (int(m.group(i)) for i in range(1, 6))
    sec = int(m.group(6) or 0)
    micro = int((m.group(7) or ".0")[1:].ljust(6, "0"))
    try:
        return datetime(y, mo, d, h, mi, sec, micro, tzinfo=timezone.utc)
    except ValueError as exc:
        raise ValueError(f"{field}: {text!r} is not a valid date and time ({exc})") from None


def format_utc(t: datetime) -> str:
    """An aware datetime as ``YYYY-MM-DDTHH:MM:SSZ`` (microseconds kept when non-zero)."""
    if t.tzinfo is None:
        raise ValueError(f"format_utc needs an aware datetime, got naive {t!r}")
    u = t.astimezone(timezone.utc)
    text = u.strftime("%Y-%m-%dT%H:%M:%S")
    if u.microsecond:
        text += f".{u.microsecond:06d}"
    return text + "Z"


def seconds_between(t0: datetime, t1: datetime) -> float:
    """``t1 - t0`` in seconds."""
    return (t1 - t0).total_seconds()
