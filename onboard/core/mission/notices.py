"""Operator notices: the decisions an operator should see, as MAVLink STATUSTEXT (issue 16.7).

QGroundControl shows the autopilot's STATUSTEXT; the daemon's reach it through the autopilot,
which forwards them to the ground station's link (PX4's MAVLink forwarding). Every state
transition is announced with the severity of the state it enters (`SEVERITY_OF_STATE`); other
decisions (a plan or map refused, a parameter mismatch, a fault, an energy warning) call
``Notices.say`` with their own severity. Texts are short (STATUSTEXT carries 50 characters;
longer ones are cut) and start with ``TS:`` so an operator tells the daemon from the autopilot.

Rate limit (`Notices`): the text just sent is not repeated within ``repeat_s`` (a change back
and forth, mission -> stand-down -> mission, is news each time); at most ``burst``
notices per ``window_s`` (a token bucket); CRITICAL and worse always go out (still deduplicated).
What is dropped is counted (``suppressed``) and logged, never queued: a late notice misleads.
"""

from __future__ import annotations

import logging

from onboard.core.mission.model import MissionState, Notify, Transition

log = logging.getLogger(__name__)

S = MissionState

MAX_TEXT = 50
PREFIX = "TS: "
#: MAV_SEVERITY names, most severe first (MAVLink common.xml MAV_SEVERITY)
SEVERITIES = ("EMERGENCY", "ALERT", "CRITICAL", "ERROR", "WARNING", "NOTICE", "INFO", "DEBUG")
_URGENT = frozenset(SEVERITIES[:3])

#: the severity of entering each state
SEVERITY_OF_STATE: dict[MissionState, str] = {
    S.IDLE: "INFO", S.READY: "INFO", S.MISSION: "INFO", S.REPLANNING: "NOTICE", S.GOTO: "NOTICE",
    S.RTH_PLANNING: "WARNING", S.RTH: "WARNING", S.HOME: "NOTICE", S.HOLD: "WARNING", S.COMPLETE: "INFO",
    S.NAIVE_RTL: "CRITICAL", S.STOOD_DOWN: "CRITICAL",
}

#: how each state is named on the operator's screen
_LABEL: dict[MissionState, str] = {
    S.IDLE: "idle", S.READY: "ready", S.MISSION: "mission", S.REPLANNING: "replanning", S.GOTO: "goto",
    S.RTH_PLANNING: "RTH planning", S.RTH: "RTH", S.HOME: "home", S.HOLD: "hold", S.COMPLETE: "complete",
    S.NAIVE_RTL: "naive RTL", S.STOOD_DOWN: "stand-down",
}


def text_of(label: str, detail: str) -> str:
    """``TS: label: detail`` cut to the 50 characters of a STATUSTEXT."""
    t = f"{PREFIX}{label}: {detail}" if detail else f"{PREFIX}{label}"
    return t if len(t) <= MAX_TEXT else t[:MAX_TEXT - 1] + "~"


def transition_notice(tr: Transition) -> tuple[str, str]:
    """(severity, text) announcing ``tr`` (the cause names why: link_lost, planned, energy, ...)."""
    return SEVERITY_OF_STATE[tr.to_state], text_of(_LABEL[tr.to_state], tr.cause.replace("_", " "))


class Notices:
    """The rate limiter of operator notices. Not thread safe (one owner)."""

    def __init__(self, repeat_s: float = 30.0, burst: int = 5, window_s: float = 10.0) -> None:
        self.repeat_ns = int(repeat_s * 1e9)
        self.burst = burst
        self.refill_ns = int(window_s * 1e9 / burst)
        self.tokens = float(burst)
        self._t_ns: int | None = None
        self._prev: tuple[str, int] | None = None     # the last text sent, and when
        self.suppressed = 0

    def say(self, now_ns: int, severity: str, text: str) -> Notify | None:
        """The `Notify` of ``text`` (``TS: `` in front, cut to 50 characters) to send now, or None
        when the rate limit drops it."""
        if severity not in SEVERITIES:
            raise ValueError(f"severity: {severity!r} is not one of {', '.join(SEVERITIES)}")
        text = text if text.startswith(PREFIX) else PREFIX + text
        text = text if len(text) <= MAX_TEXT else text[:MAX_TEXT - 1] + "~"
        if self._t_ns is not None:
            self.tokens = min(float(self.burst), self.tokens + (now_ns - self._t_ns) / self.refill_ns)
        self._t_ns = now_ns
        if self._prev is not None and self._prev[0] == text and now_ns - self._prev[1] < self.repeat_ns:
            return None
        if severity not in _URGENT:
            if self.tokens < 1.0:
                self.suppressed += 1
                log.info("operator notice dropped by the rate limit: %s", text,
                         extra={"event": "notice_suppressed", "text": text, "suppressed": self.suppressed})
                return None
            self.tokens -= 1.0
        self._prev = (text, now_ns)
        log.info("operator notice %s: %s", severity, text,
                 extra={"event": "notice", "severity": severity, "text": text})
        return Notify(severity, text)
