"""The MAVLink mission protocol of PX4 as a sans-I/O state machine (upload, download, clear).

`MissionProtocol` follows `MavlinkMissionManager` (src/modules/mavlink/mavlink_mission.cpp and
mavlink_mission.h) and https://mavlink.io/en/services/mission.html. It is driven by decoded
MAVLink messages and a clock, returns the messages to send and records `ProtocolEvent`s; it
never touches a socket or reads a clock itself.

States IDLE, GETLIST (receiving an upload) and SENDLIST (serving a download), one transfer at a
time, with one partner (system, component):

- Addressing: only messages whose target_system is ours and whose target_component is ours,
  MAV_COMP_ID_MISSIONPLANNER (190) or 0 are handled (CHECK_SYSID_COMPID_MISSION).
- Upload: MISSION_COUNT -> MISSION_REQUEST_INT(seq) per item -> MISSION_ITEM_INT -> one
  MISSION_ACK. The receiver owns the timeouts: the awaited item is requested again every
  0.25 s after the last request (MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT) for as long as the
  transfer lives; a transfer that hears nothing from its partner for 5 s
  (MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT) is abandoned with STATUSTEXT "Operation timeout"
  and no MISSION_ACK. MISSION_COUNT again before the first item re-sends request 0; from
  another partner, or after items arrived, it is answered MAV_MISSION_ERROR. An item with an
  unexpected seq is ignored; an item of another mission type gets MAV_MISSION_ERROR. A rejected
  item (`items.item_result`) ends the transfer with its result; the stored list changes only
  when every item arrived, so a failed upload keeps the old list. A copy of the last item after
  the final ACK (the sender missed our ACK) is answered ACCEPTED again; other items outside a
  transfer get MAV_MISSION_ERROR.
- Current item on upload: the item flagged `current` becomes the current item; with none
  flagged the event carries -1 and the navigator keeps its index (`mission.Navigator`). An
  upload whose checksum (`items.mission_crc32`) equals the stored list's changes nothing
  ("Only need to update if the mission actually changed"), not even the current item.
- COUNT 0 clears the list (ACCEPTED); more than `max_items` is MAV_MISSION_NO_SPACE.
- Download: MISSION_REQUEST_LIST -> MISSION_COUNT; requests must come in order (the next seq or
  the previous one again), anything else ends the transfer with MAV_MISSION_ERROR; MISSION_ACK
  from the partner ends it; requests outside a download are silently ignored. MISSION_REQUEST
  (float) is answered with MISSION_ITEM, MISSION_REQUEST_INT with MISSION_ITEM_INT. The
  `current` flag of a downloaded mission item is 1 on the navigator's current item
  (`current_seq`), not what the uploader flagged.
- MISSION_CLEAR_ALL (one type or MAV_MISSION_TYPE_ALL) -> MISSION_ACK(ACCEPTED); ignored with a
  STATUSTEXT while a transfer runs. MISSION_SET_CURRENT -> event "set_current" (the navigator
  answers with MISSION_CURRENT); out of range: STATUSTEXT "WPM: WP CURR CMD: Not in list".

Threading: not thread safe; one owner calls `handle` / `poll`. Time is seconds of any monotonic
clock (the SIL uses wall time, because the peer's own timeouts are wall time).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from shared.sil.items import (MISSION_TYPE_ALL, MissionItem, MissionType, fits_list,
                              item_result, mission_crc32)
from shared.sil.mavlink import MAVLinkMessage, mavlink2 as M

RETRY_TIMEOUT_S = 0.25          # MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT (mavlink_mission.h)
PROTOCOL_TIMEOUT_S = 5.0        # MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
MISSION_PLANNER_COMPID = 190    # MAV_COMP_ID_MISSIONPLANNER


class MissionStore:
    """The three stored lists (mission, fence, rally), each an immutable tuple, and their CRCs."""

    def __init__(self) -> None:
        self._lists: dict[MissionType, tuple[MissionItem, ...]] = {t: () for t in MissionType}
        self._crc: dict[MissionType, int] = {t: 0 for t in MissionType}

    def get(self, mission_type: int) -> tuple[MissionItem, ...]:
        return self._lists[MissionType(mission_type)]

    def crc32(self, mission_type: int) -> int:
        return self._crc[MissionType(mission_type)]

    def replace(self, mission_type: int, items: Sequence[MissionItem]) -> None:
        t = MissionType(mission_type)
        self._lists[t] = tuple(items)
        self._crc[t] = mission_crc32(items) if items else 0


@dataclass(frozen=True)
class ProtocolEvent:
    """Something the owner of the protocol must react to.

    kind: "uploaded" (a new list replaced the old one; `count` items; `current_seq` the flagged
    item or -1), "unchanged" (an identical list was uploaded), "cleared", "upload_failed"
    (`result` = MAV_MISSION_RESULT, the old list kept), "upload_timeout", "set_current" (`seq`),
    "final_ack_dropped" (the injected loss of an upload's final ACK).
    """

    kind: str
    mission_type: int
    count: int = 0
    result: int = M.MAV_MISSION_ACCEPTED
    partner: tuple[int, int] = (0, 0)
    current_seq: int = -1


class _State(Enum):
    IDLE = "idle"
    GETLIST = "getlist"
    SENDLIST = "sendlist"


@dataclass
class _Transfer:
    """What MavlinkMissionManager keeps of the transfer under way (or the last one)."""

    partner: tuple[int, int] = (0, 0)
    mission_type: int = MissionType.MISSION
    count: int = 0
    seq: int = 0
    current_seq: int = -1
    items: list[MissionItem] = field(default_factory=list)
    last_sent_s: float = 0.0
    last_recv_s: float = 0.0


class MissionProtocol:
    """Mission micro-service of one vehicle (sans-I/O, see the module docstring).

    `handle(msg, now_s)` consumes one decoded message and returns the replies; `poll(now_s)`
    returns re-requests and ends timed-out transfers. `current_seq()` is asked for the current
    item when a mission is downloaded. Events accumulate until `pop_events()`.
    """

    def __init__(self, store: MissionStore, *, sysid: int = 1, compid: int = 1,
                 max_items: int = 1000, current_seq: Callable[[], int] = lambda: -1) -> None:
        self.store = store
        self.sysid, self.compid = int(sysid), int(compid)
        self.max_items = int(max_items)
        self._current_seq = current_seq
        self._state = _State.IDLE
        self._t = _Transfer()
        self._events: list[ProtocolEvent] = []
        self._drop_final_ack = False

    # -- queries -------------------------------------------------------------------------------
    @property
    def state(self) -> str:
        return self._state.value

    @property
    def upload_in_progress(self) -> bool:
        return self._state is _State.GETLIST

    def next_deadline_s(self) -> float | None:
        """When `poll` next has something to do (None when idle)."""
        if self._state is _State.IDLE:
            return None
        end = self._t.last_recv_s + PROTOCOL_TIMEOUT_S
        if self._state is _State.GETLIST:
            return min(end, self._t.last_sent_s + RETRY_TIMEOUT_S)
        return end

    def pop_events(self) -> list[ProtocolEvent]:
        events, self._events = self._events, []
        return events

    def drop_next_final_ack(self) -> None:
        """Fault injection: the final MISSION_ACK of the next successful upload is not sent
        (as if the link lost exactly that packet); the list is stored all the same."""
        self._drop_final_ack = True

    # -- inputs --------------------------------------------------------------------------------
    def handle(self, msg: Any, now_s: float) -> list[MAVLinkMessage]:
        """Replies to one mission-protocol message (others, or not addressed to us, return [])."""
        kind = msg.get_type()
        handler = self._HANDLERS.get(kind)
        if handler is None or not self._addressed(msg):
            return []
        return handler(self, msg, (msg.get_srcSystem(), msg.get_srcComponent()), now_s)

    def poll(self, now_s: float) -> list[MAVLinkMessage]:
        """Re-request the awaited item every 0.25 s; abandon a transfer silent for 5 s
        (MavlinkMissionManager::send, "check for timed-out operations")."""
        t = self._t
        if self._state is _State.GETLIST and now_s - t.last_sent_s > RETRY_TIMEOUT_S:
            return [self._request(now_s)]
        if self._state is not _State.IDLE and now_s - t.last_recv_s > PROTOCOL_TIMEOUT_S:
            if self._state is _State.GETLIST:
                self._events.append(ProtocolEvent("upload_timeout", t.mission_type, t.count,
                                                  M.MAV_MISSION_OPERATION_CANCELLED, t.partner))
            self._state = _State.IDLE
            return [_text(M.MAV_SEVERITY_CRITICAL, "Operation timeout")]
        return []

    # -- helpers -------------------------------------------------------------------------------
    def _addressed(self, msg: Any) -> bool:
        return (getattr(msg, "target_system", -1) == self.sysid
                and getattr(msg, "target_component", -1) in (self.compid, MISSION_PLANNER_COMPID,
                                                             0))

    def _ack(self, to: tuple[int, int], result: int, mtype: int | None = None) -> MAVLinkMessage:
        return M.MAVLink_mission_ack_message(to[0], to[1], result,
                                             self._t.mission_type if mtype is None else mtype)

    def _request(self, now_s: float) -> MAVLinkMessage:
        t = self._t
        t.last_sent_s = now_s
        return M.MAVLink_mission_request_int_message(t.partner[0], t.partner[1], t.seq,
                                                     t.mission_type)

    # -- upload --------------------------------------------------------------------------------
    def _on_count(self, msg: Any, partner: tuple[int, int], now_s: float) -> list[MAVLinkMessage]:
        mtype = getattr(msg, "mission_type", 0)
        t = self._t
        if self._state is _State.GETLIST:
            t.last_recv_s = now_s
            if partner != t.partner:
                return [self._ack(partner, M.MAV_MISSION_ERROR, mtype)]
            if t.seq != 0:
                return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: REJ. CMD: Busy"),
                        self._ack(partner, M.MAV_MISSION_ERROR)]
            return [self._request(now_s)]           # our first MISSION_REQUEST was lost
        if self._state is _State.SENDLIST:
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: IGN MISSION_COUNT: Busy"),
                    self._ack(partner, M.MAV_MISSION_ERROR, mtype)]
        if mtype not in MissionType._value2member_map_:
            return [self._ack(partner, M.MAV_MISSION_INVALID, mtype)]
        self._t = t = _Transfer(partner=partner, mission_type=mtype, count=msg.count,
                                last_recv_s=now_s, last_sent_s=now_s)
        if msg.count > self.max_items:
            self._events.append(ProtocolEvent("upload_failed", mtype, msg.count,
                                              M.MAV_MISSION_NO_SPACE, partner))
            return [self._ack(partner, M.MAV_MISSION_NO_SPACE)]
        if msg.count == 0:
            self.store.replace(mtype, ())
            self._events.append(ProtocolEvent("cleared", mtype, partner=partner))
            return [self._ack(partner, M.MAV_MISSION_ACCEPTED)]
        self._state = _State.GETLIST
        return [self._request(now_s)]

    def _on_item(self, msg: Any, partner: tuple[int, int], now_s: float) -> list[MAVLinkMessage]:
        t = self._t
        if partner != t.partner:
            return [_text(M.MAV_SEVERITY_CRITICAL, "REJ. MIS ITEM: partner id mismatch")]
        if getattr(msg, "mission_type", 0) != t.mission_type:
            return [self._ack(partner, M.MAV_MISSION_ERROR)]
        if self._state is _State.IDLE:
            if t.count > 0 and t.seq == msg.seq + 1:
                return [self._ack(partner, M.MAV_MISSION_ACCEPTED)]   # our final ACK was lost
            return [_text(M.MAV_SEVERITY_CRITICAL, "IGN MISSION_ITEM: No transfer"),
                    self._ack(partner, M.MAV_MISSION_ERROR)]
        if self._state is _State.SENDLIST:
            return [_text(M.MAV_SEVERITY_CRITICAL, "IGN MISSION_ITEM: Busy"),
                    self._ack(partner, M.MAV_MISSION_ERROR)]
        t.last_recv_s = now_s
        if msg.seq != t.seq:
            return []
        item = MissionItem.from_msg(msg)
        result = item_result(msg, item)
        if result == M.MAV_MISSION_ACCEPTED and not fits_list(item):
            result = int(M.MAV_MISSION_ERROR)
        if result != M.MAV_MISSION_ACCEPTED:
            self._state = _State.IDLE
            self._events.append(ProtocolEvent("upload_failed", t.mission_type, t.count, result,
                                              partner))
            t.count = 0                              # no "duplicate of the last item" ACK
            return [_text(M.MAV_SEVERITY_CRITICAL, "IGN MISSION_ITEM: Invalid item"),
                    self._ack(partner, result)]
        t.items.append(item)
        if item.current and t.mission_type == MissionType.MISSION:
            t.current_seq = item.seq
        t.seq = msg.seq + 1
        if t.seq < t.count:
            return [self._request(now_s)]
        self._state = _State.IDLE
        if mission_crc32(t.items) == self.store.crc32(t.mission_type) and self.store.get(
                t.mission_type):
            self._events.append(ProtocolEvent("unchanged", t.mission_type, t.count,
                                              partner=partner, current_seq=t.current_seq))
        else:
            self.store.replace(t.mission_type, t.items)
            self._events.append(ProtocolEvent("uploaded", t.mission_type, t.count,
                                              partner=partner, current_seq=t.current_seq))
        if self._drop_final_ack:
            self._drop_final_ack = False
            self._events.append(ProtocolEvent("final_ack_dropped", t.mission_type, t.count,
                                              partner=partner))
            return []
        return [self._ack(partner, M.MAV_MISSION_ACCEPTED)]

    # -- download ------------------------------------------------------------------------------
    def _on_request_list(self, msg: Any, partner: tuple[int, int],
                         now_s: float) -> list[MAVLinkMessage]:
        mtype = getattr(msg, "mission_type", 0)
        t = self._t
        if self._state is _State.SENDLIST and t.seq == t.count:
            self._state = _State.IDLE                # the last download's ACK never came
        busy = self._state is _State.GETLIST or (
            self._state is _State.SENDLIST and (t.mission_type != mtype or t.partner != partner))
        if busy:
            return [_text(M.MAV_SEVERITY_INFO, "Mission download request ignored, already active")]
        if mtype not in MissionType._value2member_map_:
            return [self._ack(partner, M.MAV_MISSION_UNSUPPORTED, mtype)]
        count = len(self.store.get(mtype))
        self._state = _State.SENDLIST
        self._t = _Transfer(partner=partner, mission_type=mtype, count=count, last_recv_s=now_s,
                            last_sent_s=now_s)
        return [M.MAVLink_mission_count_message(partner[0], partner[1], count, mtype)]

    def _on_request(self, msg: Any, partner: tuple[int, int],
                    now_s: float) -> list[MAVLinkMessage]:
        t = self._t
        if self._state is _State.IDLE:
            return []                                # silently ignored, as PX4 does
        if partner != t.partner:
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: REJ. CMD: partner id mismatch")]
        if self._state is _State.GETLIST:
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: REJ. CMD: Busy")]
        if getattr(msg, "mission_type", 0) != t.mission_type:
            return []
        t.last_recv_s = now_s
        if msg.seq == t.seq and t.seq < t.count:
            t.seq += 1
        elif msg.seq != t.seq - 1:
            self._state = _State.IDLE
            return [self._ack(partner, M.MAV_MISSION_ERROR),
                    _text(M.MAV_SEVERITY_CRITICAL, "WPM: REJ. CMD: Req. WP was unexpected")]
        items = self.store.get(t.mission_type)
        if not 0 <= msg.seq < len(items):
            self._state = _State.IDLE
            return [self._ack(partner, M.MAV_MISSION_ERROR)]
        item = items[msg.seq]
        current = int(t.mission_type == MissionType.MISSION and msg.seq == self._current_seq())
        t.last_sent_s = now_s
        if msg.get_type() == "MISSION_REQUEST_INT":
            return [item.to_item_int(partner, current)]
        return [item.to_item(partner, current)]

    def _on_ack(self, msg: Any, partner: tuple[int, int], now_s: float) -> list[MAVLinkMessage]:
        t = self._t
        if partner != t.partner:
            return [_text(M.MAV_SEVERITY_CRITICAL, "REJ. WP CMD: partner id mismatch")]
        mtype = getattr(msg, "mission_type", 0)
        if self._state is _State.SENDLIST and mtype == t.mission_type:
            self._state = _State.IDLE
        elif self._state is _State.GETLIST and msg.type == M.MAV_MISSION_OPERATION_CANCELLED:
            self._state = _State.IDLE               # the sender gave up; keep the old list
            self._events.append(ProtocolEvent("upload_failed", t.mission_type, t.count,
                                              M.MAV_MISSION_OPERATION_CANCELLED, partner))
            t.count = 0
        return []

    # -- clear / set current -------------------------------------------------------------------
    def _on_clear(self, msg: Any, partner: tuple[int, int], now_s: float) -> list[MAVLinkMessage]:
        if self._state is not _State.IDLE:
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: IGN CLEAR CMD: Busy")]
        mtype = getattr(msg, "mission_type", 0)
        if mtype == MISSION_TYPE_ALL:
            types = list(MissionType)
        elif mtype in MissionType._value2member_map_:
            types = [MissionType(mtype)]
        else:
            return [self._ack(partner, M.MAV_MISSION_ERROR, mtype)]
        for mt in types:
            self.store.replace(mt, ())
            self._events.append(ProtocolEvent("cleared", int(mt), partner=partner))
        return [self._ack(partner, M.MAV_MISSION_ACCEPTED, mtype)]

    def _on_set_current(self, msg: Any, partner: tuple[int, int],
                        now_s: float) -> list[MAVLinkMessage]:
        if self._state is not _State.IDLE:
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: IGN WP CURR CMD: Busy")]
        if not 0 <= msg.seq < len(self.store.get(MissionType.MISSION)):
            return [_text(M.MAV_SEVERITY_CRITICAL, "WPM: WP CURR CMD: Not in list")]
        self._events.append(ProtocolEvent("set_current", MissionType.MISSION,
                                          partner=partner, current_seq=int(msg.seq)))
        return []

    _HANDLERS: dict[str, Callable[[MissionProtocol, Any, tuple[int, int], float],
                                  list[MAVLinkMessage]]] = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item, "MISSION_ITEM": _on_item,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request, "MISSION_REQUEST": _on_request,
        "MISSION_ACK": _on_ack,
        "MISSION_CLEAR_ALL": _on_clear,
        "MISSION_SET_CURRENT": _on_set_current,
    }


def _text(severity: int, text: str) -> MAVLinkMessage:
    """A STATUSTEXT (at most 50 characters)."""
    return M.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0)
