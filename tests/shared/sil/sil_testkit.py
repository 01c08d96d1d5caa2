"""Helpers for the SIL tests (imported by name, so they never clash with other conftest modules): a SIL config near Żywiec, a MAVSDK client, a raw pymavlink GCS."""

from __future__ import annotations

import asyncio
import contextlib
import socket
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass
from typing import Any

from shared.sil import SilConfig
from shared.sil.mavlink import mavlink2, new_codec

HOME = (49.70, 19.20, 400.0)
START = (49.70, 19.20, 900.0, 90.0)


def sil_config(port: int, **overrides: Any) -> SilConfig:
    kw: dict[str, Any] = dict(link=f"udpout:127.0.0.1:{port}", home_lat_deg=HOME[0],
                              home_lon_deg=HOME[1], home_alt_amsl_m=HOME[2],
                              start_lat_deg=START[0], start_lon_deg=START[1],
                              start_alt_amsl_m=START[2], start_heading_deg=START[3])
    kw.update(overrides)
    return SilConfig(**kw)


_CODECS: dict[tuple[int, int], Any] = {}


def wire(msg: Any, src: tuple[int, int] = (255, 190)) -> Any:
    """`msg` packed and parsed again, so it carries `src` as its sender (for sans-I/O tests)."""
    codec = _CODECS.setdefault(src, new_codec(*src))
    return codec.parse_buffer(msg.pack(codec))[0]


def core_for(**overrides: Any) -> Any:
    """A sans-I/O `AutopilotCore` near Zywiec (flat world), no socket and no thread."""
    from shared.geo import LocalFrame
    from shared.sil.core import AutopilotCore, Environment
    cfg = sil_config(9, **overrides)
    return AutopilotCore(cfg, Environment(LocalFrame(*HOME), cfg.terrain, cfg.wind),
                         utc_start_s=1.7e9)


@dataclass
class Client:
    system: Any
    tel: Any
    act: Any
    mr: Any


@contextlib.asynccontextmanager
async def mavsdk_client(port: int, timeout_s: float = 10.0) -> AsyncIterator[Client]:
    """MAVSDK listening on udpin://127.0.0.1:port (the SIL connects with udpout)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=timeout_s)
        assert system is not None, "no autopilot discovered"
        client = Client(system, TelemetryAsync(system), ActionAsync(system),
                        MissionRawAsync(system))
        try:
            yield client
        finally:
            for plugin in (client.tel, client.act, client.mr):
                with contextlib.suppress(Exception):
                    plugin.destroy()


async def first(agen: Any, timeout_s: float = 5.0,
                pred: Callable[[Any], bool] = lambda _: True) -> Any:
    """The first value of an async generator that satisfies `pred` (then closes it)."""
    async def run() -> Any:
        async for v in agen:
            if pred(v):
                return v
        raise AssertionError("stream ended")
    try:
        return await asyncio.wait_for(run(), timeout_s)
    finally:
        with contextlib.suppress(Exception):
            await agen.aclose()


def waypoint_items(points: list[tuple[float, float, float]], command: int = 16,
                   **params: float) -> list[Any]:
    from mavsdk.asyncio.plugins.mission_raw import MissionItem
    return [MissionItem(seq=i, frame=6, command=command, current=int(i == 0), autocontinue=1,
                        x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=alt - HOME[2],
                        mission_type=0, **params) for i, (lat, lon, alt) in enumerate(points)]


class RawGcs:
    """A pymavlink-dialect ground station on a UDP socket (for error codes MAVSDK hides)."""

    def __init__(self, port: int, sysid: int = 255, compid: int = 190) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.codec = new_codec(sysid, compid)
        self.peer: tuple[str, int] | None = None
        self.inbox: list[Any] = []

    def close(self) -> None:
        self.sock.close()

    def _pump(self) -> None:
        try:
            data, addr = self.sock.recvfrom(65535)
        except (socket.timeout, BlockingIOError):
            return
        self.peer = addr
        self.inbox += self.codec.parse_buffer(data) or []

    def wait_peer(self, timeout_s: float = 5.0) -> None:
        deadline = time.monotonic() + timeout_s
        while self.peer is None and time.monotonic() < deadline:
            self._pump()
        assert self.peer is not None, "SIL never sent anything"

    def send(self, msg: Any) -> None:
        assert self.peer is not None
        self.sock.sendto(msg.pack(self.codec), self.peer)
        self.codec.seq = (self.codec.seq + 1) % 256

    def recv(self, kind: str, timeout_s: float = 2.0,
             pred: Callable[[Any], bool] = lambda _: True) -> Any:
        deadline = time.monotonic() + timeout_s
        while True:
            for i, m in enumerate(self.inbox):
                if m.get_type() == kind and pred(m):
                    del self.inbox[i]
                    return m
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {kind} within {timeout_s} s")
            self._pump()

    def drain(self) -> None:
        """Forget everything received so far, including datagrams still in the socket."""
        self.sock.setblocking(False)
        try:
            while True:
                try:
                    self.sock.recvfrom(65535)
                except (BlockingIOError, socket.timeout):
                    break
        finally:
            self.sock.settimeout(0.05)
        self.inbox.clear()

    def upload(self, items: list[Any], mission_type: int = 0, timeout_s: float = 3.0) -> int:
        """Upload MISSION_ITEM_INT messages; returns the MISSION_ACK result."""
        M = mavlink2
        self.drain()
        self.send(M.MAVLink_mission_count_message(1, 1, len(items), mission_type))
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._pump()
            for m in list(self.inbox):
                self.inbox.remove(m)
                if m.get_type() == "MISSION_REQUEST_INT" and m.mission_type == mission_type:
                    self.send(items[m.seq])
                elif m.get_type() == "MISSION_ACK" and m.mission_type == mission_type:
                    # A request re-sent (every 0.25 s) while our answer was in flight makes us
                    # send an item twice; its late copy is answered after the ACK. Let those
                    # answers arrive and forget them before the next transfer.
                    time.sleep(0.3)
                    self.drain()
                    return int(m.type)
        raise TimeoutError("upload did not finish")

    def download(self, mission_type: int = 0) -> list[Any]:
        M = mavlink2
        self.drain()
        self.send(M.MAVLink_mission_request_list_message(1, 1, mission_type))
        count = self.recv("MISSION_COUNT", pred=lambda m: m.mission_type == mission_type).count
        out = []
        for seq in range(count):
            self.send(M.MAVLink_mission_request_int_message(1, 1, seq, mission_type))
            out.append(self.recv("MISSION_ITEM_INT", pred=lambda m, s=seq: m.seq == s))
        self.send(M.MAVLink_mission_ack_message(1, 1, 0, mission_type))
        return out


def item_int(seq: int, lat: float, lon: float, alt_rel: float = 500.0, command: int = 16,
             frame: int = 6, mission_type: int = 0, **params: float) -> Any:
    p = {"param1": 0.0, "param2": 0.0, "param3": 0.0, "param4": 0.0, **params}
    return mavlink2.MAVLink_mission_item_int_message(
        1, 1, seq, frame, command, int(seq == 0), 1, p["param1"], p["param2"], p["param3"],
        p["param4"], int(round(lat * 1e7)), int(round(lon * 1e7)), alt_rel, mission_type)
