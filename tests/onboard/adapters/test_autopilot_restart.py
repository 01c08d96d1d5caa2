"""An autopilot reboot seen by `MavsdkAutopilot` against the real `stratos-sil` process
(`SilProcess.restart`: SIGKILL and start again at the same pose): the SIL is back within a
second, before MAVSDK's 3 s heartbeat timeout, so the connection never drops and only the boot
time going back shows the reboot (``vehicle.autopilot_restarts``). With its dataman the mission
is still on board; without it, none (issue 15 row 9, the adapter's half)."""

from __future__ import annotations

import asyncio

import pytest

from shared.plan import GeoPoint
from sil import SilProcess
from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot

from test_autopilot_contract import ALT, LAT, LON, running, until

pytestmark = [pytest.mark.timeout(90)]


@pytest.mark.parametrize("keep", [True, False])
async def test_sil_restart_counted_and_mission_read_back(tmp_path, udp_port, keep) -> None:
    args = ["--connect", f"udpout:127.0.0.1:{udp_port}", "--home", f"{LAT},{LON - 0.01},400",
            "--start", f"{LAT},{LON},{ALT},90", "--speed", "20", "--dataman", str(tmp_path / "dataman.json")]
    pts = [GeoPoint(LAT, LON + (i + 1) * 0.02, ALT) for i in range(6)]
    sil = await asyncio.to_thread(SilProcess(args).start)
    try:
        async with running(MavsdkAutopilot(f"udpin://127.0.0.1:{udp_port}", first_autopilot_timeout_s=5)) as ap:
            await until(lambda: ap.vehicle.connected and ap.vehicle.pose is not None, what="connection")
            await ap.upload_mission(pts, start=True)
            await until(lambda: ap.vehicle.mission_current_seq >= 1, timeout_s=30, what="item 1 current")
            await asyncio.sleep(1.5)                              # a few SYSTEM_TIMEs of this boot
            assert ap.vehicle.autopilot_restarts == 0
            drops: list[bool] = []

            async def watch() -> None:
                while True:
                    drops.append(not ap.vehicle.connected)
                    await asyncio.sleep(0.02)
            w = asyncio.ensure_future(watch())
            await asyncio.to_thread(sil.restart, keep_mission=keep)
            await until(lambda: ap.vehicle.autopilot_restarts == 1, timeout_s=10, what="the restart seen")
            w.cancel()
            got = await ap.download_mission()
            assert len(got) == (len(pts) if keep else 0)
            print(f"restart seen, connection dropped: {any(drops)}")
    finally:
        await asyncio.to_thread(sil.stop)
