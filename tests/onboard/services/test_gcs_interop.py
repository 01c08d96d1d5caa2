"""The GCS's own uplink (gcs.adapters.uplink, H7) against the daemon's ZenohGroundLink."""

from __future__ import annotations

import asyncio

from shared.plan import Command, Pose, Signer, generate_private_key
from onboard.adapters.zenoh_link import ZenohGroundLink
from onboard.config import ZenohConfig

from daemon_harness import Daemon, until, write_config
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla


async def test_gcs_uplink_map_plan_command_status(tmp_path, tcp_port) -> None:
    from gcs.adapters.uplink import UplinkConfig, ZenohUplink
    key = generate_private_key()
    cfg = write_config(tmp_path, key)
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "map.bundle")
    start = lla(-6000, 0, CRUISE_M)
    link = ZenohGroundLink("ts1", ZenohConfig(listen=(f"tcp/127.0.0.1:{tcp_port}",), lease_ms=500))
    async with Daemon(cfg, Pose(start.lat_deg, start.lon_deg, CRUISE_M, 90.0, 22.0), link=link) as d:
        up = await asyncio.to_thread(ZenohUplink, UplinkConfig("ts1", (f"tcp/127.0.0.1:{tcp_port}",), timeout_s=5),
                                     Signer(key, "ts1"))
        try:
            assert await asyncio.to_thread(up.wait_connected, 5)
            up.on_status()
            up.hold_link()
            r = await asyncio.to_thread(up.push_map, bpath, bundle_id=bundle.bundle_id, chunk_size=8192)
            assert r.accepted and r.detail["complete"], r
            plan = east_plan(bundle)
            r = await asyncio.to_thread(up.send_plan, plan)
            assert r.accepted, r.reason
            r = await asyncio.to_thread(up.send_command, Command("start"))
            assert r.accepted, r.reason
            await until(lambda: up.latest_status is not None and up.latest_status.state == "MISSION"
                        and up.latest_status.plan_id == plan.plan_id, what="status over Zenoh")
            assert d.sup.core.link.value == "up"
            # The same map again: already active, nothing re-sent.
            r = await asyncio.to_thread(up.push_map, bpath, bundle_id=bundle.bundle_id, chunk_size=8192)
            assert r.accepted and "already" in r.reason
            up.release_link()
            await until(lambda: d.sup.core.state.value in ("RTH_PLANNING", "RTH"), timeout_s=8, what="RTH")
        finally:
            await asyncio.to_thread(up.close)
