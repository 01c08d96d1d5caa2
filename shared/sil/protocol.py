"""The MAVLink mission protocol (upload, download, clear) as a sans-I/O state machine.

`MissionProtocol` is driven by decoded MAVLink messages and a clock; it returns the messages to
send and records `ProtocolEvent`s. It never touches a socket or reads a clock itself, so it is
deterministic and testable without a network. Behaviour follows https://mavlink.io/en/services/mission.html:

- Upload: MISSION_COUNT -> MISSION_REQUEST_INT(seq) for each item -> MISSION_ITEM_INT(seq) ->
  MISSION_ACK. The receiver (this side) owns the timeout: a request not answered within the
  retry timeout is sent again; after `max_retries` re-requests of the same item the upload is
  abandoned with MISSION_ACK(MAV_MISSION_OPERATION_CANCELLED). The retry timeout is
  max(`retry_timeout_s`, 4 x smoothed round-trip time), capped at 2 s, with the RTT measured on
  items answered at the first request (Karn's rule), like TCP's RTO. Measured with MAVSDK 4.1 on
  loopback at 20 % loss both ways: a 0.25 s fixed timeout failed about 1 upload in 3 (MAVSDK's
  own transfer timer gives up when requests pause too long) while 0.1 s passed 8 of 8; a fixed
  short timeout on a slow link would instead send duplicate requests, which MAVSDK also counts
  as retries, hence the adaptive timeout with a 0.1 s floor by default. The new list replaces the stored one
  only when every item arrived and passed validation, so a rejected upload keeps the old mission.
- The final MISSION_ACK of an upload is sent `ack_copies` times back to back (default 3).
  Measured with MAVSDK 4.1: a lost final ACK is never recovered by the sender (it does not
  re-send the last item, it just times out), so one lost packet would fail a whole upload; the
  copies make that a 1-in-125 event at 20 % independent loss. The copies leave together, before
  the sender can start another transfer, so they cannot be mistaken for the ACK of a later one.
  A duplicate of the last item after the ACK (a sender that does retry) is answered with the
  same ACK again.
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT; MISSION_REQUEST_INT -> MISSION_ITEM_INT and the
  legacy MISSION_REQUEST -> MISSION_ITEM (float lat/lon). Serving is stateless.
- Clear: MISSION_CLEAR_ALL(type or MAV_MISSION_TYPE_ALL) -> MISSION_ACK(ACCEPTED).
- Mission, fence and rally lists are stored separately (`MissionStore`).

Threading: not thread safe; one owner calls `handle` / `poll`. Time is seconds of any monotonic
clock (the SIL uses wall time, because the peer's own timeouts are wall time).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

from shared.sil.mavlink import MAVLinkMessage, mavlink2

M = mavlink2


class MissionType(IntEnum):
    """MAV_MISSION_TYPE: the three separately stored lists."""

    MISSION = M.MAV_MISSION_TYPE_MISSION
    FENCE = M.MAV_MISSION_TYPE_FENCE
    RALLY = M.MAV_MISSION_TYPE_RALLY


MISSION_TYPE_ALL = M.MAV_MISSION_TYPE_ALL

#: Frames with latitude/longitude in x/y (float degrees in MISSION_ITEM, degE7 in MISSION_ITEM_INT).
GLOBAL_FRAMES = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
#: Frames whose z is relative to the home altitude.
RELATIVE_ALT_FRAMES = frozenset({M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
_INT_FRAMES = frozenset({M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})

#: Navigation commands the SIL flies (need a global frame).
NAV_COMMANDS = frozenset({M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM,
                          M.MAV_CMD_NAV_LOITER_TURNS, M.MAV_CMD_NAV_LOITER_TIME,
                          M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF})
#: Mission commands without a position (frame MAV_FRAME_MISSION or a global frame accepted).
MARKER_COMMANDS = frozenset({M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_DO_LAND_START})
FENCE_COMMANDS = frozenset({M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                            M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
                            M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                            M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
                            M.MAV_CMD_NAV_FENCE_RETURN_POINT})
RALLY_COMMANDS = frozenset({M.MAV_CMD_NAV_RALLY_POINT})


@dataclass(frozen=True)
class MissionItem:
    """One stored mission item, in MISSION_ITEM_INT form (x/y degE7 in global frames)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MissionType.MISSION

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7

    @classmethod
    def from_msg(cls, msg: Any) -> MissionItem:
        """From a decoded MISSION_ITEM_INT or (legacy, float) MISSION_ITEM."""
        x, y = msg.x, msg.y
        if msg.get_type() == "MISSION_ITEM":
            if msg.frame in GLOBAL_FRAMES:
                x, y = _deg_to_e7(msg.x), _deg_to_e7(msg.y)
            else:
                x, y = _float_to_int(msg.x), _float_to_int(msg.y)
        frame = msg.frame
        # Store float-frame global items in their INT twin so downloads are uniform.
        if frame == M.MAV_FRAME_GLOBAL:
            frame = M.MAV_FRAME_GLOBAL_INT
        elif frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT:
            frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        return cls(seq=msg.seq, frame=frame, command=msg.command, current=msg.current,
                   autocontinue=msg.autocontinue, param1=msg.param1, param2=msg.param2,
                   param3=msg.param3, param4=msg.param4, x=int(x), y=int(y), z=msg.z,
                   mission_type=getattr(msg, "mission_type", 0))

    def to_item_int(self, target_system: int, target_component: int) -> MAVLinkMessage:
        return M.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4, self.x, self.y,
            self.z, self.mission_type)

    def to_item(self, target_system: int, target_component: int) -> MAVLinkMessage:
        """Legacy float MISSION_ITEM (lat/lon in degrees, INT frames mapped to float frames)."""
        frame = self.frame
        if frame == M.MAV_FRAME_GLOBAL_INT:
            frame = M.MAV_FRAME_GLOBAL
        elif frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
            frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT
        scale = 1e-7 if self.frame in GLOBAL_FRAMES else 1.0
        return M.MAVLink_mission_item_message(
            target_system, target_component, self.seq, frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x * scale, self.y * scale, self.z, self.mission_type)


def _deg_to_e7(v: float) -> int:
    if not math.isfinite(v):
        return 2**31 - 1  # INT32_MAX: out of range, rejected by validation
    return int(round(v * 1e7))


def _float_to_int(v: float) -> int:
    return int(round(v)) if math.isfinite(v) else 0


def validate_item(item: MissionItem) -> int:
    """The MAV_MISSION_RESULT for one item (MAV_MISSION_ACCEPTED if the SIL can store and fly it).

    Checks, in order: command supported for the list type (MAV_MISSION_UNSUPPORTED), frame
    (MAV_MISSION_UNSUPPORTED_FRAME; terrain-relative frames are not supported), latitude in
    [-90, 90] (MAV_MISSION_INVALID_PARAM5_X), longitude in [-180, 180]
    (MAV_MISSION_INVALID_PARAM6_Y), a finite altitude (MAV_MISSION_INVALID_PARAM7), and
    non-negative loiter time / turns (MAV_MISSION_INVALID_PARAM1).
    """
    allowed = {MissionType.MISSION: NAV_COMMANDS | MARKER_COMMANDS,
               MissionType.FENCE: FENCE_COMMANDS,
               MissionType.RALLY: RALLY_COMMANDS}.get(MissionType(item.mission_type))
    if allowed is None or item.command not in allowed:
        return int(M.MAV_MISSION_UNSUPPORTED)
    positional = item.command not in MARKER_COMMANDS
    if positional:
        if item.frame not in GLOBAL_FRAMES:
            return int(M.MAV_MISSION_UNSUPPORTED_FRAME)
    elif item.frame not in GLOBAL_FRAMES | {M.MAV_FRAME_MISSION}:
        return int(M.MAV_MISSION_UNSUPPORTED_FRAME)
    if positional:
        if not -90.0 <= item.lat_deg <= 90.0:
            return int(M.MAV_MISSION_INVALID_PARAM5_X)
        if not -180.0 <= item.lon_deg <= 180.0:
            return int(M.MAV_MISSION_INVALID_PARAM6_Y)
        if not math.isfinite(item.z):
            return int(M.MAV_MISSION_INVALID_PARAM7)
    if item.command in (M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LOITER_TURNS) and not (
            math.isfinite(item.param1) and item.param1 >= 0.0):
        return int(M.MAV_MISSION_INVALID_PARAM1)
    return int(M.MAV_MISSION_ACCEPTED)


class MissionStore:
    """The three stored lists (mission, fence, rally), each an immutable tuple of items."""

    def __init__(self) -> None:
        self._lists: dict[MissionType, tuple[MissionItem, ...]] = {t: () for t in MissionType}

    def get(self, mission_type: int) -> tuple[MissionItem, ...]:
        return self._lists[MissionType(mission_type)]

    def replace(self, mission_type: int, items: Sequence[MissionItem]) -> None:
        self._lists[MissionType(mission_type)] = tuple(items)


@dataclass(frozen=True)
class ProtocolEvent:
    """Something the owner of the protocol must react to.

    kind: "uploaded" (a new list replaced the old one; `count` items), "cleared",
    "upload_rejected" (`result` = MAV_MISSION_RESULT, the old list kept) or "upload_timeout".
    """

    kind: str
    mission_type: int
    count: int = 0
    result: int = M.MAV_MISSION_ACCEPTED
    partner: tuple[int, int] = (0, 0)


@dataclass
class _Upload:
    partner: tuple[int, int]
    mission_type: int
    count: int
    items: list[MissionItem]
    deadline_s: float
    retries: int = 0
    sent_s: float = 0.0


class MissionProtocol:
    """Mission micro-service of one vehicle (sans-I/O).

    `handle(msg, now_s)` consumes one decoded message addressed to this vehicle and returns the
    replies; `poll(now_s)` returns re-requests whose timeout expired. Events accumulate until
    `pop_events()`.
    """

    def __init__(self, store: MissionStore, *, max_items: int = 1000,
                 retry_timeout_s: float = 0.1, max_retries: int = 20, ack_copies: int = 3,
                 validator: Callable[[MissionItem], int] = validate_item) -> None:
        self.store = store
        self.max_items = int(max_items)
        self.retry_timeout_s = float(retry_timeout_s)
        self.max_retries = int(max_retries)
        self.ack_copies = max(1, int(ack_copies))
        self._validator = validator
        self._upload: _Upload | None = None
        self._last_ack: dict[tuple[tuple[int, int], int], tuple[int, int]] = {}
        self._events: list[ProtocolEvent] = []
        self._srtt_s: float | None = None

    @property
    def timeout_s(self) -> float:
        """The current re-request timeout (s)."""
        if self._srtt_s is None:
            return self.retry_timeout_s
        return min(max(self.retry_timeout_s, 4.0 * self._srtt_s), max(2.0, self.retry_timeout_s))

    # -- queries -------------------------------------------------------------------------------
    @property
    def upload_in_progress(self) -> bool:
        return self._upload is not None

    def next_deadline_s(self) -> float | None:
        return self._upload.deadline_s if self._upload is not None else None

    def pop_events(self) -> list[ProtocolEvent]:
        events, self._events = self._events, []
        return events

    # -- inputs --------------------------------------------------------------------------------
    def handle(self, msg: Any, now_s: float) -> list[MAVLinkMessage]:
        """Replies to one mission-protocol message (others return [])."""
        kind = msg.get_type()
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mtype = getattr(msg, "mission_type", 0)
        if kind == "MISSION_COUNT":
            return self._on_count(partner, msg.count, mtype, now_s)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            return self._on_item(partner, msg, now_s)
        if kind == "MISSION_REQUEST_LIST":
            if mtype not in MissionType._value2member_map_:
                return [self._ack(partner, M.MAV_MISSION_UNSUPPORTED, mtype)]
            return [M.MAVLink_mission_count_message(partner[0], partner[1],
                                                    len(self.store.get(mtype)), mtype)]
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._on_request(partner, msg, kind == "MISSION_REQUEST_INT")
        if kind == "MISSION_CLEAR_ALL":
            return self._on_clear(partner, mtype)
        if kind == "MISSION_ACK":
            up = self._upload
            if up is not None and up.partner == partner and up.mission_type == mtype:
                # The sender cancelled its upload; keep the old list.
                self._upload = None
                self._events.append(ProtocolEvent("upload_rejected", mtype, up.count,
                                                  M.MAV_MISSION_OPERATION_CANCELLED, partner))
            return []
        return []

    def poll(self, now_s: float) -> list[MAVLinkMessage]:
        """Re-request the awaited item if its timeout expired; give up after `max_retries`."""
        up = self._upload
        if up is None or now_s < up.deadline_s:
            return []
        up.retries += 1
        if up.retries > self.max_retries:
            self._upload = None
            self._events.append(ProtocolEvent("upload_timeout", up.mission_type, up.count,
                                              M.MAV_MISSION_OPERATION_CANCELLED, up.partner))
            return [self._ack(up.partner, M.MAV_MISSION_OPERATION_CANCELLED, up.mission_type)]
        return [self._request(up, now_s)]

    # -- upload --------------------------------------------------------------------------------
    def _on_count(self, partner: tuple[int, int], count: int, mtype: int,
                  now_s: float) -> list[MAVLinkMessage]:
        if mtype not in MissionType._value2member_map_:
            return [self._ack(partner, M.MAV_MISSION_UNSUPPORTED, mtype)]
        up = self._upload
        if up is not None and up.partner != partner:
            return [self._ack(partner, M.MAV_MISSION_DENIED, mtype)]
        if up is not None and up.mission_type == mtype and up.count == count and not up.items:
            # The sender repeated MISSION_COUNT because our first request was lost.
            return [self._request(up, now_s)]
        self._upload = None
        if count > self.max_items:
            self._reject(partner, mtype, count, M.MAV_MISSION_NO_SPACE)
            return [self._ack(partner, M.MAV_MISSION_NO_SPACE, mtype)] * self.ack_copies
        if count == 0:
            self.store.replace(mtype, ())
            self._events.append(ProtocolEvent("uploaded", mtype, 0, partner=partner))
            return [self._ack(partner, M.MAV_MISSION_ACCEPTED, mtype)] * self.ack_copies
        self._last_ack.pop((partner, mtype), None)
        self._upload = _Upload(partner, mtype, count, [], now_s + self.timeout_s)
        return [self._request(self._upload, now_s)]

    def _on_item(self, partner: tuple[int, int], msg: Any, now_s: float) -> list[MAVLinkMessage]:
        mtype = getattr(msg, "mission_type", 0)
        up = self._upload
        if up is None or up.partner != partner or up.mission_type != mtype:
            done = self._last_ack.get((partner, mtype))
            if done is not None and msg.seq == done[0] - 1:
                return [self._ack(partner, done[1], mtype)]  # our ACK was lost
            return []
        expected = len(up.items)
        if msg.seq != expected:
            if msg.seq > expected:  # we missed one: ask for it again at once
                return [self._request(up, now_s)]
            return []  # a stale duplicate
        item = MissionItem.from_msg(msg)
        result = self._validator(item)
        if result != M.MAV_MISSION_ACCEPTED:
            self._upload = None
            self._reject(partner, mtype, up.count, result)
            return [self._ack(partner, result, mtype)] * self.ack_copies
        if up.retries == 0:
            rtt = max(now_s - up.sent_s, 0.0)
            self._srtt_s = rtt if self._srtt_s is None else 0.875 * self._srtt_s + 0.125 * rtt
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            return [self._request(up, now_s)]
        self._upload = None
        self.store.replace(mtype, up.items)
        self._last_ack[(partner, mtype)] = (up.count, M.MAV_MISSION_ACCEPTED)
        self._events.append(ProtocolEvent("uploaded", mtype, up.count, partner=partner))
        return [self._ack(partner, M.MAV_MISSION_ACCEPTED, mtype)] * self.ack_copies

    def _reject(self, partner: tuple[int, int], mtype: int, count: int, result: int) -> None:
        self._last_ack[(partner, mtype)] = (count, result)
        self._events.append(ProtocolEvent("upload_rejected", mtype, count, result, partner))

    # -- download / clear ----------------------------------------------------------------------
    def _on_request(self, partner: tuple[int, int], msg: Any,
                    as_int: bool) -> list[MAVLinkMessage]:
        mtype = getattr(msg, "mission_type", 0)
        if mtype not in MissionType._value2member_map_:
            return [self._ack(partner, M.MAV_MISSION_UNSUPPORTED, mtype)]
        items = self.store.get(mtype)
        if not 0 <= msg.seq < len(items):
            return [self._ack(partner, M.MAV_MISSION_INVALID_SEQUENCE, mtype)]
        item = items[msg.seq]
        return [item.to_item_int(*partner) if as_int else item.to_item(*partner)]

    def _on_clear(self, partner: tuple[int, int], mtype: int) -> list[MAVLinkMessage]:
        if mtype == MISSION_TYPE_ALL:
            types = list(MissionType)
        elif mtype in MissionType._value2member_map_:
            types = [MissionType(mtype)]
        else:
            return [self._ack(partner, M.MAV_MISSION_UNSUPPORTED, mtype)]
        if self._upload is not None and self._upload.mission_type in types:
            self._upload = None
        for t in types:
            self.store.replace(t, ())
            self._events.append(ProtocolEvent("cleared", int(t), partner=partner))
        return [self._ack(partner, M.MAV_MISSION_ACCEPTED, mtype)] * self.ack_copies

    # -- builders ------------------------------------------------------------------------------
    @staticmethod
    def _ack(partner: tuple[int, int], result: int, mtype: int) -> MAVLinkMessage:
        return M.MAVLink_mission_ack_message(partner[0], partner[1], result, mtype)

    def _request(self, up: _Upload, now_s: float) -> MAVLinkMessage:
        up.sent_s = now_s
        up.deadline_s = now_s + self.timeout_s
        return M.MAVLink_mission_request_int_message(up.partner[0], up.partner[1],
                                                     len(up.items), up.mission_type)
