"""GCS link monitor (sans-I/O): liveliness token + message lease -> UP / SUSPECT / LOST.

Evidence of a live GCS is either its liveliness token being present or any verified message
received less than ``lease_s`` ago. When the evidence ends the link is SUSPECT; when it stays gone
for ``grace_s`` the link is LOST (the mission core then plans the return home). Any evidence
returns it to UP at once. The monitor starts SUSPECT at its creation time, so a daemon that boots
(or restarts in flight) without a ground station declares the link LOST after the grace time.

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
    MESSAGE = "message"          # any verified message from the GCS
    TICK = "tick"                # time passed


class LinkState(enum.Enum):
    UP = "up"
    SUSPECT = "suspect"
    LOST = "lost"


@dataclass(frozen=True)
class LinkStatus:
    state: LinkState
    since_ns: int               # when the current state began
    changed: bool               # this step changed the state


class LinkMonitor:
    def __init__(self, now_ns: int, lease_s: float, grace_s: float) -> None:
        if not lease_s > 0:
            raise ValueError(f"lease_s: must be > 0, got {lease_s!r}")
        if not grace_s >= 0:
            raise ValueError(f"grace_s: must be >= 0, got {grace_s!r}")
        self._lease_ns = int(lease_s * 1e9)
        self._grace_ns = int(grace_s * 1e9)
        self._token = False
        self._last_msg_ns: int | None = None
        self._evidence_lost_ns = now_ns
        self._state = LinkState.SUSPECT
        self._since_ns = now_ns

    @property
    def state(self) -> LinkState:
        return self._state

    def step(self, now_ns: int, event: LinkEvent = LinkEvent.TICK) -> LinkStatus:
        if event is LinkEvent.TOKEN_UP:
            self._token = True
        elif event is LinkEvent.TOKEN_DOWN:
            self._token = False
        elif event is LinkEvent.MESSAGE:
            self._last_msg_ns = now_ns
        msg_fresh = self._last_msg_ns is not None and now_ns - self._last_msg_ns < self._lease_ns
        if self._token or msg_fresh:
            new = LinkState.UP
        else:
            if self._state is LinkState.UP:
                # Evidence ended at the later of the token loss (now) and the message lease expiry.
                lease_end = (self._last_msg_ns + self._lease_ns) if self._last_msg_ns is not None else now_ns
                self._evidence_lost_ns = now_ns if event is LinkEvent.TOKEN_DOWN else min(now_ns, lease_end)
            new = LinkState.LOST if now_ns - self._evidence_lost_ns >= self._grace_ns else LinkState.SUSPECT
        changed = new is not self._state
        if changed:
            log.info("gcs link %s -> %s", self._state.value, new.value,
                     extra={"event": "link_state", "from": self._state.value, "to": new.value,
                            "cause": event.value, "t_mono_ns": now_ns})
            self._state = new
            self._since_ns = now_ns
        return LinkStatus(self._state, self._since_ns, changed)
