"""A ground station written from the MAVLink service specifications, on pymavlink's `mavutil`.

It follows https://mavlink.io/en/services/mission.html, /command.html and /parameter.html step
by step, with the specs' client-side rules: a request unanswered within the timeout (default
1500 ms) is sent again, up to 5 times; uploads send each item the vehicle requests and end at
the vehicle's MISSION_ACK; downloads request items in order and end with a MISSION_ACK;
commands are re-sent with `confirmation` incremented; a parameter list is complete when every
index 0..param_count-1 arrived, missing ones are read by index.

Nothing here knows the SIL: it talks MAVLink 2 to whatever autopilot answers on the port.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as M  # noqa: E402

TIMEOUT_S = 1.5
RETRIES = 5


class SpecClient:
    """One GCS (system 255, component 190) listening on udpin:127.0.0.1:PORT."""

    def __init__(self, port: int, target: tuple[int, int] = (1, 1)) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=190, dialect="common")
        self.target = target
        self.inbox: list[Any] = []

    def close(self) -> None:
        self.conn.close()

    # -- plumbing ------------------------------------------------------------------------------
    def pump(self, timeout_s: float = 0.02) -> None:
        m = self.conn.recv_match(blocking=True, timeout=timeout_s)
        while m is not None:
            if m.get_type() != "BAD_DATA":
                self.inbox.append(m)
            m = self.conn.recv_match(blocking=False)

    def send(self, msg: Any) -> None:
        self.conn.mav.send(msg)

    def heartbeat(self) -> None:
        self.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0,
                                              M.MAV_STATE_ACTIVE, 3))

    def wait_vehicle(self, timeout_s: float = 10.0) -> Any:
        hb = self.recv("HEARTBEAT", timeout_s, lambda m: m.get_srcSystem() == self.target[0])
        return hb

    def take(self, kind: str, pred: Callable[[Any], bool] = lambda _: True) -> Any | None:
        for i, m in enumerate(self.inbox):
            if m.get_type() == kind and pred(m):
                return self.inbox.pop(i)
        return None

    def recv(self, kind: str, timeout_s: float = TIMEOUT_S,
             pred: Callable[[Any], bool] = lambda _: True) -> Any:
        deadline = time.monotonic() + timeout_s
        while True:
            m = self.take(kind, pred)
            if m is not None:
                return m
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {kind} within {timeout_s} s")
            self.pump()

    def collect(self, kind: str, seconds: float,
                pred: Callable[[Any], bool] = lambda _: True) -> list[Any]:
        """Every `kind` message arriving within `seconds`."""
        out = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pump()
            m = self.take(kind, pred)
            while m is not None:
                out.append(m)
                m = self.take(kind, pred)
        return out

    def forget(self) -> None:
        self.pump(0.05)
        self.inbox.clear()

    def request(self, msg: Any, kind: str, pred: Callable[[Any], bool] = lambda _: True,
                timeout_s: float = TIMEOUT_S, retries: int = RETRIES) -> Any:
        """Send `msg`, wait for `kind`; on a timeout send again (the specs' client retry)."""
        for _ in range(retries + 1):
            self.send(msg)
            try:
                return self.recv(kind, timeout_s, pred)
            except TimeoutError:
                continue
        raise TimeoutError(f"no {kind} after {retries + 1} tries")

    # -- mission protocol ----------------------------------------------------------------------
    def upload(self, items: list[Any], mission_type: int = 0,
               on_request: Callable[[Any], bool] = lambda _: True) -> Any:
        """Upload MISSION_ITEM_INTs; returns the vehicle's MISSION_ACK. `on_request(req)` may
        return False to ignore a request (to test the vehicle's re-requests)."""
        self.forget()
        ts, tc = self.target
        first = self.request(M.MAVLink_mission_count_message(ts, tc, len(items), mission_type),
                             "MISSION_REQUEST_INT", lambda m: m.mission_type == mission_type)
        pending = [first]
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            for req in pending:
                if on_request(req):
                    self.send(items[req.seq])
            pending = []
            self.pump()
            ack = self.take("MISSION_ACK", lambda m: m.mission_type == mission_type)
            if ack is not None:
                return ack
            req = self.take("MISSION_REQUEST_INT", lambda m: m.mission_type == mission_type)
            if req is not None:
                pending.append(req)
        raise TimeoutError("upload did not end")

    def download(self, mission_type: int = 0) -> list[Any]:
        self.forget()
        ts, tc = self.target
        n = self.request(M.MAVLink_mission_request_list_message(ts, tc, mission_type),
                         "MISSION_COUNT", lambda m: m.mission_type == mission_type).count
        items = [self.request(M.MAVLink_mission_request_int_message(ts, tc, s, mission_type),
                              "MISSION_ITEM_INT", lambda m, s=s: m.seq == s)
                 for s in range(n)]
        self.send(M.MAVLink_mission_ack_message(ts, tc, M.MAV_MISSION_ACCEPTED, mission_type))
        return items

    def clear(self, mission_type: int = M.MAV_MISSION_TYPE_ALL) -> Any:
        ts, tc = self.target
        return self.request(M.MAVLink_mission_clear_all_message(ts, tc, mission_type),
                            "MISSION_ACK")

    def set_current(self, seq: int) -> Any:
        ts, tc = self.target
        return self.request(M.MAVLink_mission_set_current_message(ts, tc, seq),
                            "MISSION_CURRENT", lambda m: m.seq == seq)

    # -- command protocol ----------------------------------------------------------------------
    def command_long(self, command: int, *params: float) -> Any:
        p = list(params) + [0.0] * (7 - len(params))
        ts, tc = self.target
        for confirmation in range(RETRIES + 1):
            self.send(M.MAVLink_command_long_message(ts, tc, command, confirmation, *p))
            try:
                return self.recv("COMMAND_ACK", TIMEOUT_S, lambda a: a.command == command)
            except TimeoutError:
                continue
        raise TimeoutError(f"no COMMAND_ACK for {command}")

    def command_int(self, command: int, frame: int, params: tuple[float, float, float, float],
                    x: int, y: int, z: float) -> Any:
        ts, tc = self.target
        msg = M.MAVLink_command_int_message(ts, tc, frame, command, 0, 0, *params, x, y, z)
        return self.request(msg, "COMMAND_ACK", lambda a: a.command == command)

    # -- parameter protocol --------------------------------------------------------------------
    def param_list(self) -> dict[str, Any]:
        """All parameters {name: PARAM_VALUE}; missing indices are read by index."""
        self.forget()
        ts, tc = self.target
        self.send(M.MAVLink_param_request_list_message(ts, tc))
        got: dict[int, Any] = {}
        count = None
        quiet_until = time.monotonic() + TIMEOUT_S
        while time.monotonic() < quiet_until:
            self.pump()
            m = self.take("PARAM_VALUE")
            while m is not None:
                if m.param_index < m.param_count:          # 65535: PX4's _HASH_CHECK
                    got[m.param_index] = m
                    count = m.param_count
                    quiet_until = time.monotonic() + 0.3
                m = self.take("PARAM_VALUE")
        assert count is not None, "no PARAM_VALUE"
        for i in range(count):
            if i not in got:
                got[i] = self.request(M.MAVLink_param_request_read_message(ts, tc, b"", i),
                                      "PARAM_VALUE", lambda m, i=i: m.param_index == i)
        return {_name(m.param_id): m for m in got.values()}

    def param_read(self, name: str) -> Any:
        ts, tc = self.target
        return self.request(M.MAVLink_param_request_read_message(ts, tc, name.encode(), -1),
                            "PARAM_VALUE", lambda m: _name(m.param_id) == name)

    def param_set(self, name: str, wire_value: float, param_type: int) -> Any:
        ts, tc = self.target
        return self.request(M.MAVLink_param_set_message(ts, tc, name.encode(), wire_value,
                                                        param_type),
                            "PARAM_VALUE", lambda m: _name(m.param_id) == name)


def _name(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0]


def item(seq: int, lat: float, lon: float, alt_rel: float = 100.0, command: int = 16,
         frame: int = 6, mission_type: int = 0, current: int | None = None,
         target: tuple[int, int] = (1, 1), **params: float) -> Any:
    p = {"param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0, **params}
    cur = int(seq == 0) if current is None else current
    return M.MAVLink_mission_item_int_message(
        *target, seq, frame, command, cur, 1, p["param1"], p["param2"], p["param3"],
        p["param4"], int(round(lat * 1e7)), int(round(lon * 1e7)), alt_rel, mission_type)
