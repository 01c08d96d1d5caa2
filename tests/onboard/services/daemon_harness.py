"""Run a Supervisor in-process with fakes (loopback link, fake autopilot, fake planner) and a
signing GCS, for service-level tests."""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
from pathlib import Path

import yaml

from shared.plan import (Command, Heartbeat, MapChunk, MapTransferBegin, Plan, Pose, Reply, Signer,
                         generate_private_key, save_public_key)
from shared.plan.codec import decode
from onboard.adapters.autopilot import FakeAutopilot
from onboard.adapters.ground import LoopbackGroundLink
from onboard.adapters.planner import FakePlanner
from onboard.adapters.sdnotify import SdNotifier
from onboard.config import load_config
from onboard.supervisor import Adapters, Supervisor

from onboard_fixtures import CRUISE_M, lla


def write_config(tmp: Path, key, home_xy_m: tuple[float, float] = (-8000.0, 0.0), home_heading_deg: float = 270.0,
                 extra: dict | None = None, **planner) -> Path:
    save_public_key(key, tmp / "gcs.pub")
    home = lla(home_xy_m[0], home_xy_m[1], CRUISE_M)
    d = {"vehicle_id": "ts1", "mavlink": {"url": "udpin://127.0.0.1:14540"},
         "zenoh": {"listen": ["tcp/127.0.0.1:7501"], "lease_ms": 500}, "link": {"grace_s": 1.0},
         "security": {"trusted_keys": [{"path": "gcs.pub"}]}, "cache_dir": "cache",
         "home": {**home.to_dict(), "heading_deg": home_heading_deg},
         "planner": {"budget_s": 2, "lookahead_s": 3, "retry_s": 0.5, "max_attempts": 2, **planner},
         "telemetry": {"rate_hz": 10}}
    for k, v in (extra or {}).items():                 # one level deep: {"security": {"trusted_time": ...}}
        d[k] = {**d[k], **v} if isinstance(v, dict) and isinstance(d.get(k), dict) else v
    f = tmp / "onboard.yaml"
    f.write_text(yaml.safe_dump(d))
    return f


class Gcs:
    def __init__(self, link: LoopbackGroundLink, signer: Signer) -> None:
        self.side = link.gcs_side()
        self.signer = signer
        self._beating: asyncio.Task | None = None

    def hold_link(self, interval_s: float = 0.1) -> None:
        """Send signed heartbeats every ``interval_s`` (the ground station holding the link)."""
        async def beat() -> None:
            while True:
                await self.side.heartbeat(self.signer.sign(Heartbeat(int(interval_s * 1000))))
                await asyncio.sleep(interval_s)
        if self._beating is None:
            self._beating = asyncio.ensure_future(beat())

    async def release_link(self, leaving: bool = True) -> None:
        """Stop the heartbeats (``leaving``: with a last signed "leaving" one, as `stratos-gcs link` does)."""
        if self._beating is not None:
            self._beating.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._beating
            self._beating = None
        if leaving:
            await self.side.heartbeat(self.signer.sign(Heartbeat(100, leaving=True)))

    async def send(self, kind: str, payload) -> Reply:
        return decode("reply", await self.side.request(kind, self.signer.sign(payload)))

    async def plan(self, plan: Plan) -> Reply:
        return await self.send("plan", plan)

    async def cmd(self, text: str) -> Reply:
        return await self.send("cmd", Command.parse(text))

    async def push_map(self, path: Path, chunk_size: int = 64 * 1024) -> Reply:
        data = path.read_bytes()
        sha = hashlib.sha256(data).hexdigest()
        from shared.maps import MapBundle
        bid = MapBundle.load(path).bundle_id
        begin = MapTransferBegin(f"t-{sha[:16]}", bid, len(data), sha, chunk_size)
        r = await self.send("map", begin)
        for i in r.detail.get("missing", []):
            r = await self.send("map", MapChunk(begin.transfer_id, i, i * chunk_size,
                                                data[i * chunk_size:(i + 1) * chunk_size]))
            if not r.accepted:
                return r
        return r


class Daemon:
    def __init__(self, cfg_path: Path, pose: Pose, planner: FakePlanner | None = None, time_scale: float = 20.0,
                 link=None, **supervisor):
        self.cfg = load_config(cfg_path)
        self.link = link if link is not None else LoopbackGroundLink()
        self.autopilot = FakeAutopilot(pose, time_scale=time_scale)
        self.planner = planner or FakePlanner()
        self.sup = Supervisor(self.cfg, Adapters(self.autopilot, self.link, self.planner, SdNotifier({})),
                              **supervisor)
        self.stop = asyncio.Event()
        self.task: asyncio.Future | None = None

    async def __aenter__(self) -> Daemon:
        self.task = asyncio.ensure_future(self.sup.run(self.stop))
        await asyncio.wait_for(self.sup.ready.wait(), 5)
        await asyncio.wait_for(self.sup.map_ready.wait(), 5)
        return self

    async def __aexit__(self, *exc) -> None:
        self.stop.set()
        with contextlib.suppress(asyncio.CancelledError):
            await asyncio.wait_for(self.task, 5)

    def status(self) -> dict:
        return json.loads(self.link.statuses[-1]) if self.link.statuses else {}


async def until(pred, timeout_s: float = 10.0, what: str = "") -> None:
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout_s
    while not pred():
        if loop.time() > end:
            raise AssertionError(f"timed out waiting for {what}")
        await asyncio.sleep(0.02)


def make_gcs(daemon: Daemon, key) -> Gcs:
    return Gcs(daemon.link, Signer(key, "ts1"))


__all__ = ["Daemon", "Gcs", "generate_private_key", "make_gcs", "until", "write_config"]
