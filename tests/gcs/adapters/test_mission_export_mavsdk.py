"""MAVSDK's own QGroundControl importer reads our .plan files with the planned AMSL altitudes."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.adapters.mission_export import write_qgc_plan
from sil import SilAutopilot, SilConfig

PATH = [{"lat_deg": 49.70 + 0.001 * i, "lon_deg": 19.20 + 0.002 * i, "alt_amsl_m": 900.0 + 5 * i}
        for i in range(12)]


async def test_mavsdk_imports_the_plan(tmp_path: Path, udp_port: int) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    plan = tmp_path / "m.plan"
    write_qgc_plan(plan, PATH)
    cfg = SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=49.70, home_lon_deg=19.20,
                    home_alt_amsl_m=400.0, start_lat_deg=49.70, start_lon_deg=19.20,
                    start_alt_amsl_m=900.0, start_heading_deg=90.0)
    with SilAutopilot(cfg):
        mcfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(mcfg) as mavsdk:
            await mavsdk.add_any_connection(f"udpin://127.0.0.1:{udp_port}")
            system = await mavsdk.first_autopilot(timeout_s=10.0)
            assert system is not None
            mr = MissionRawAsync(system)
            try:
                imported = await mr.import_qgroundcontrol_mission(str(plan))
                items = imported.mission_items
                assert len(items) == len(PATH)
                for item, wp in zip(items, PATH):
                    assert item.command == 16 and item.frame in (0, 5)
                    assert item.x == pytest.approx(wp["lat_deg"] * 1e7, abs=1)
                    assert item.y == pytest.approx(wp["lon_deg"] * 1e7, abs=1)
                    assert item.z == pytest.approx(wp["alt_amsl_m"])
                # and the autopilot accepts it as a mission
                await mr.upload_mission(items)
            finally:
                mr.destroy()
