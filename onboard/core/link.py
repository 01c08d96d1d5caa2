"""GCS link monitor (sans-I/O): authenticated evidence of the ground station -> UP / SUSPECT / LOST.

Evidence of a live GCS is a verified message (a signed heartbeat or any signed request)
received less than ``lease_s`` ago and, only with ``presence=Presence.LIVELINESS``, the GCS's
Zenoh liveliness token being present. When the evidence ends the link is SUSPECT; when it stays
gone for ``grace_s`` the link is LOST (the mission core then plans the return home). Any evidence
returns it to UP at once. A signed ``leaving`` heartbeat ends the evidence at once (an operator
closing the link on purpose). The monitor starts SUSPECT at its creation time, so a daemon that
boots (or restarts in flight) without a ground station declares the link LOST after the grace time
(plus ``startup_s``: a restarted daemon refuses the heartbeats of its restored replay margin,
`onboard.services.persist.HEARTBEAT_MARGIN_US`, and gives the ground station that long first).

Why signed heartbeats and not the liveliness token (the default, `Presence.SIGNED_HEARTBEATS`):
anyone who can reach the Zenoh port can declare the token, so with it a keyless peer could keep
the link "up" while the real ground station is gone (no return home) or, by declaring and
undeclaring it, make the link flap. Heartbeats reuse the Ed25519 envelopes of every other
request (`shared.plan.signing`, own sequence space, replay-protected), need no certificate
authority, and work over any Zenoh topology (peer, router, a bridge), which mutual TLS with
access control per certificate would not. In this mode token events are ignored entirely.
``LIVELINESS`` is for test configurations (and links already mutually authenticated by mTLS).

Times are monotonic nanoseconds (``t_mono_ns``). Not thread safe; no I/O.
"""

from __future__ import annotations

import enum
import logging
from dataclasses import dataclass

log = logging.getLogger(__name__)


class LinkEvent(enum.Enum):
    TOKEN_UP = "token_up"        # liveliness PUT of the GCS token
    TOKEN_DOWN = "token_down"    # liveliness DELETE (clean close, or Zenoh lease expiry)
    MESSAGE = "message"          # any verified message from the GCS (a heartbeat or a request)
    LEAVING = "leaving"          # a verified heartbeat that ends the session on purpose
    TICK = "tick"                # time passed


class LinkState(enum.Enum):
    UP = "up"
    SUSPECT = "suspect"
    LOST = "lost"


class Presence(enum.Enum):
    SIGNED_HEARTBEATS = "signed_heartbeats"   # only verified messages count
    LIVELINESS = "liveliness"                 # the unauthenticated Zenoh token counts too (tests, mTLS)


@dataclass(frozen=True)
class LinkStatus:
    state: LinkState
    since_ns: int               # when the current state began
    changed: bool               # this step changed the state


class LinkMonitor:
    def __init__(self, now_ns: int, lease_s: float, grace_s: float,
                 presence: Presence = Presence.LIVELINESS, startup_s: float = 0.0) -> None:
        if not lease_s > 0:
            raise ValueError(f"lease_s: must be > 0, got {lease_s!r}")
        if not grace_s >= 0:
            raise ValueError(f"grace_s: must be >= 0, got {grace_s!r}")
        if not startup_s >= 0:
            raise ValueError(f"startup_s: must be >= 0, got {startup_s!r}")
        self.presence = presence
        self._lease_ns = int(lease_s * 1e9)
        self._grace_ns = int(grace_s * 1e9)
        self._token = False
        self._last_msg_ns: int | None = None
        self._evidence_lost_ns = now_ns + int(startup_s * 1e9)
        self._state = LinkState.SUSPECT
        self._since_ns = now_ns
        self.ignored_token_events = 0

    @property
    def state(self) -> LinkState:
        return self._state

    def step(self, now_ns: int, event: LinkEvent = LinkEvent.TICK) -> LinkStatus:
        ended_now = False
        if event in (LinkEvent.TOKEN_UP, LinkEvent.TOKEN_DOWN) and self.presence is Presence.SIGNED_HEARTBEATS:
            self.ignored_token_events += 1          # unauthenticated: neither keeps alive nor ends
        elif event is LinkEvent.TOKEN_UP:
            self._token = True
        elif event is LinkEvent.TOKEN_DOWN:
            self._token = False
            ended_now = True
        elif event is LinkEvent.MESSAGE:
            self._last_msg_ns = now_ns
        elif event is LinkEvent.LEAVING:
            self._last_msg_ns = None
            ended_now = True
        msg_fresh = self._last_msg_ns is not None and now_ns - self._last_msg_ns < self._lease_ns
        if self._token or msg_fresh:
            new = LinkState.UP
        else:
            if self._state is LinkState.UP:
                # Evidence ended at the later of the token loss (now) and the message lease expiry.
                lease_end = (self._last_msg_ns + self._lease_ns) if self._last_msg_ns is not None else now_ns
                self._evidence_lost_ns = now_ns if ended_now else min(now_ns, lease_end)
            new = LinkState.LOST if now_ns - self._evidence_lost_ns >= self._grace_ns else LinkState.SUSPECT
        changed = new is not self._state
        if changed:
            log.info("gcs link %s -> %s", self._state.value, new.value,
                     extra={"event": "link_state", "from": self._state.value, "to": new.value,
                            "cause": event.value, "t_mono_ns": now_ns, "presence": self.presence.value})
            self._state = new
            self._since_ns = now_ns
        return LinkStatus(self._state, self._since_ns, changed)
