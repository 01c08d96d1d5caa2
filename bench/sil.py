"""Benchmark of the SIL autopilot (shared.sil core run by sil.runner) with MAVSDK as the client.

    .venv/bin/python bench/sil.py [--json] [--hours H] [--speed X]

Figures:
- realtime_factor: simulation seconds per wall second while MAVSDK flies a one-hour mission
  (a 19.8 km square, 79 km, at 22 m/s) with telemetry at 10 Hz of simulation time (capped at
  50 Hz per stream of wall time) and a MAVSDK position subscription; the SIL runs flat out
  (`--speed`, default 1000, i.e. as fast as the CPU allows). Target >= 50.
- upload_500_s: median wall time of MAVSDK `upload_mission` with 500 items (5 runs). Target <= 0.5.
- upload_500_loss20_s: the same under 20 % random loss both ways (seeded); `attempts` counts
  MAVSDK uploads tried until one succeeded (at most 20; None: none did). MAVSDK gives up after
  sending one item 5 times, and its transfer timer when requests pause; with PX4's 0.25 s
  re-request timeout (which the SIL follows) a 500-item upload at 20 % loss often fails on
  the MAVSDK side, as it would against PX4.
- back_to_back_failures: MAVSDK uploads of 20 items, 30 in a row on a clean link, that failed.
  Target 0 (one final MISSION_ACK per transfer, as PX4).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import socket
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from shared.geo import LocalFrame  # noqa: E402
from shared.sil import LinkFaults, SilConfig  # noqa: E402
from sil.runner import SilAutopilot  # noqa: E402

HOME = (49.70, 19.20, 400.0)
FRAME = LocalFrame(*HOME)


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _items(points_m: np.ndarray) -> list:
    from mavsdk.asyncio.plugins.mission_raw import MissionItem
    lat, lon, alt = FRAME.lla_from_map(points_m)
    return [MissionItem(seq=i, frame=6, command=16, current=int(i == 0), autocontinue=1,
                        x=int(round(la * 1e7)), y=int(round(lo * 1e7)), z=float(a - HOME[2]),
                        mission_type=0) for i, (la, lo, a) in enumerate(zip(lat, lon, alt))]


@contextlib.asynccontextmanager
async def _client(port: int):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=10.0)
        if system is None:
            raise RuntimeError("MAVSDK did not discover the SIL")
        tel, mr = TelemetryAsync(system), MissionRawAsync(system)
        try:
            yield tel, mr, system
        finally:
            tel.destroy()
            mr.destroy()


def _config(port: int, **kw) -> SilConfig:
    return SilConfig(link=f"udpout:127.0.0.1:{port}", home_lat_deg=HOME[0], home_lon_deg=HOME[1],
                     home_alt_amsl_m=HOME[2], start_lat_deg=HOME[0], start_lon_deg=HOME[1],
                     start_alt_amsl_m=900.0, start_heading_deg=90.0, **kw)


async def bench_realtime(hours: float, speed: float) -> dict:
    port = _free_port()
    side = 22.0 * 3600.0 * hours / 4.0
    square = np.array([[side, 0, 900], [side, side, 900], [0, side, 900], [0, 0, 900]], float)
    with SilAutopilot(_config(port, speed=speed, telemetry_rate_hz=10.0)) as sil:
        async with _client(port) as (tel, mr, _):
            await mr.upload_mission(_items(square))
            positions = 0

            async def count_positions() -> None:
                nonlocal positions
                async for _ in tel.subscribe_position():
                    positions += 1

            counter = asyncio.ensure_future(count_positions())
            t_sim0, t0 = sil.t_sim_s, time.perf_counter()
            await mr.start_mission()
            while sil.t_sim_s - t_sim0 < 3600.0 * hours:
                await asyncio.sleep(0.05)
            wall = time.perf_counter() - t0
            sim = sil.t_sim_s - t_sim0
            counter.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await counter
        reached = len(sil.events("item_reached"))
    return {"realtime_factor": sim / wall, "sim_s": sim, "wall_s": wall,
            "positions_received": positions, "items_reached": reached}


async def bench_upload(n: int, runs: int, loss: float) -> dict:
    from mavsdk.asyncio.plugins.mission_raw import MissionRawError
    port = _free_port()
    pts = np.array([[200.0 * (i % 25), 200.0 * (i // 25), 900.0] for i in range(n)])
    items = _items(pts)
    times, attempts = [], 0
    with SilAutopilot(_config(port, faults=LinkFaults(loss=loss), seed=1)):
        async with _client(port) as (_, mr, _s):
            for _ in range(runs):
                while attempts < 20 * runs:
                    attempts += 1
                    t0 = time.perf_counter()
                    try:
                        await mr.upload_mission(items)
                    except MissionRawError:
                        continue
                    times.append(time.perf_counter() - t0)
                    break
    if not times:
        return {"median_s": None, "min_s": None, "max_s": None, "runs": runs,
                "attempts": None}
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times),
            "runs": runs, "attempts": attempts}


async def bench_back_to_back(n_uploads: int = 30) -> dict:
    port = _free_port()
    failures = 0
    with SilAutopilot(_config(port)):
        async with _client(port) as (_, mr, _s):
            for k in range(n_uploads):
                pts = np.array([[300.0 * i, 50.0 * k, 900.0] for i in range(20)])
                try:
                    await mr.upload_mission(_items(pts))
                except Exception:       # noqa: BLE001 - any failure counts
                    failures += 1
    return {"failures": failures, "uploads": n_uploads}


async def main_async(args: argparse.Namespace) -> dict:
    rt = await bench_realtime(args.hours, args.speed)
    up = await bench_upload(500, 5, 0.0)
    lossy = await bench_upload(500, 1, 0.2)
    b2b = await bench_back_to_back()
    return {"realtime_factor": round(rt["realtime_factor"], 1),
            "realtime_detail": {k: round(v, 2) if isinstance(v, float) else v
                                for k, v in rt.items()},
            "upload_500_s": round(up["median_s"], 4),
            "upload_500_detail": {k: round(v, 4) if isinstance(v, float) else v
                                  for k, v in up.items()},
            "upload_500_loss20_s": None if lossy["median_s"] is None else round(lossy["median_s"], 3),
            "upload_500_loss20_attempts": lossy["attempts"],
            "back_to_back_failures": b2b["failures"],
            "targets": {"realtime_factor": ">= 50", "upload_500_s": "<= 0.5",
                        "back_to_back_failures": "0 of 30"}}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--hours", type=float, default=1.0, help="mission length (h of sim time)")
    p.add_argument("--speed", type=float, default=1000.0, help="SIL speed factor (flat out)")
    args = p.parse_args()
    res = asyncio.run(main_async(args))
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"{'figure':28s} {'value':>10s}  target")
    print(f"{'realtime_factor':28s} {res['realtime_factor']:10.1f}  >= 50 "
          f"({res['realtime_detail']['sim_s']:.0f} s sim in "
          f"{res['realtime_detail']['wall_s']:.1f} s wall, telemetry 10 Hz sim)")
    print(f"{'upload_500_s':28s} {res['upload_500_s']:10.3f}  <= 0.5 (median of 5)")
    lossy = res['upload_500_loss20_s']
    print(f"{'upload_500_loss20_s':28s} {'-' if lossy is None else f'{lossy:10.3f}':>10s}  "
          f"(attempts {res['upload_500_loss20_attempts']})")
    print(f"{'back_to_back_failures':28s} {res['back_to_back_failures']:10d}  0 of 30")
    return 0


if __name__ == "__main__":
    sys.exit(main())
