"""Which of the SIL's MAVLink links a message goes out on, and PX4's forwarding between them (sans-I/O).

PX4 runs one MAVLink instance per link (in SITL: the GCS link on UDP 18570 -> 14550 and the
API / offboard link on 14580 -> 14540, both started with ``-f``, forwarding on:
ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink). The SIL has link 0 (``--connect`` /
``--listen``: the companion computer, where the onboard daemon connects) and optionally link 1
(``--gcs-link``: a ground station such as QGroundControl). `Router` keeps, per link, the
components heard on it and decides:

- **Forwarding** (`forward_to`, src/modules/mavlink/mavlink_main.cpp `Mavlink::handle_message` ->
  `Mavlink::forward_message`): a message received on a link with forwarding on is passed to
  every other link with forwarding on, unless it is addressed only to the autopilot itself
  (target system and component both ours); HEARTBEATs only while MAV_HB_FORW_EN is set; and only
  to a link on which the target component was seen (`MavlinkReceiver::component_was_seen`:
  target system 0 needs any component seen there, target component 0 any component of that
  system). Messages without target fields count as target 0 / 0. The bytes are passed on as
  received (sender ids and sequence number unchanged, as `Mavlink::pass_message` does).
- **The autopilot's own messages** (`links_for`): a reply addressed to a component (MISSION_*,
  COMMAND_ACK, PARAM_ERROR, ...) goes to the links where that component was seen (as PX4's
  micro-services answer on the instance the request came in on); everything else (streams,
  HEARTBEAT, STATUSTEXT, PARAM_VALUE, MISSION_CURRENT) goes out on every link.

Not thread safe; one owner (the SIL loop).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

_HEARTBEAT = "HEARTBEAT"


def targets(msg: Any) -> tuple[int, int]:
    """(target_system, target_component) of a decoded message; 0 for fields it does not have."""
    return int(getattr(msg, "target_system", 0) or 0), int(getattr(msg, "target_component", 0) or 0)


class Router:
    """The components heard per link and the forwarding rules (see the module docstring)."""

    def __init__(self, n_links: int, sysid: int, compid: int, forwarding: Sequence[bool] | None = None,
                 forward_heartbeats: bool = True) -> None:
        self.sysid, self.compid = int(sysid), int(compid)
        self.forwarding = tuple(forwarding) if forwarding is not None else (True,) * n_links
        if len(self.forwarding) != n_links:
            raise ValueError(f"forwarding: one flag per link ({n_links}), got {self.forwarding!r}")
        self.forward_heartbeats = forward_heartbeats
        self._seen: list[set[tuple[int, int]]] = [set() for _ in range(n_links)]

    @property
    def n_links(self) -> int:
        return len(self._seen)

    def heard(self, link: int, msg: Any) -> None:
        """``msg`` arrived on ``link``: its sender is a component seen there."""
        self._seen[link].add((int(msg.get_srcSystem()), int(msg.get_srcComponent())))

    def seen(self, link: int, system: int, component: int) -> bool:
        """`MavlinkReceiver::component_was_seen` for ``link``."""
        comps = self._seen[link]
        if system == 0:
            return bool(comps)
        return any(s == system and (component == 0 or c == component) for s, c in comps)

    def forward_to(self, link: int, msg: Any) -> list[int]:
        """The other links a message received on ``link`` is passed to (PX4 `forward_message`)."""
        if not self.forwarding[link]:
            return []
        ts, tc = targets(msg)
        if ts == self.sysid and tc == self.compid:
            return []                                  # addressed only to the autopilot
        if msg.get_type() == _HEARTBEAT and not self.forward_heartbeats:
            return []
        return [i for i in range(self.n_links)
                if i != link and self.forwarding[i] and self.seen(i, ts, tc)]

    def links_for(self, msg: Any) -> list[int]:
        """The links one of the autopilot's own messages goes out on."""
        ts, tc = targets(msg)
        if ts == 0:
            return list(range(self.n_links))
        hit = [i for i in range(self.n_links) if self.seen(i, ts, tc)]
        return hit or [0]
