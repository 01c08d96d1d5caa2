"""MAVSDK's own QGroundControl importer reads our .plan files with the planned AMSL altitudes."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.adapters.mission_export import ExportZone, SafetyContext, write_qgc_plan
from sil import SilAutopilot, SilConfig

PATH = [{"lat_deg": 49.70 + 0.001 * i, "lon_deg": 19.20 + 0.002 * i, "alt_amsl_m": 900.0 + 5 * i}
        for i in range(12)]
# One fenced zone beside the path and one the path crosses above its ceiling (no fence).
CONTEXT = SafetyContext(home=(49.70, 19.20, 400.0), rally_alt_rel_m=300.0, zones=(
    ExportZone("beside", "beside", ((49.72, 19.20), (49.72, 19.21), (49.73, 19.21)), 0.0, 1500.0,
               "0..1500 m AMSL"),
    ExportZone("under", "under", ((49.70, 19.21), (49.71, 19.21), (49.71, 19.22)), 0.0, 600.0,
               "0..600 m AMSL", overflown=True)))


async def test_mavsdk_imports_the_plan(tmp_path: Path, udp_port: int) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

    plan = tmp_path / "m.plan"
    write_qgc_plan(plan, PATH, home=(49.70, 19.20, 400.0), context=CONTEXT)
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
                assert len(items) == len(PATH) + 1
                assert items[0].command == 178 and items[0].param2 == pytest.approx(22.0)
                for item, wp in zip(items[1:], PATH):
                    assert item.command == 16 and item.frame in (0, 5)
                    assert item.x == pytest.approx(wp["lat_deg"] * 1e7, abs=1)
                    assert item.y == pytest.approx(wp["lon_deg"] * 1e7, abs=1)
                    assert item.z == pytest.approx(wp["alt_amsl_m"])
                # The exclusion fence (only the zone the path never crosses) and the rally point.
                fence = imported.geofence_items
                assert {f.command for f in fence} == {5002}          # FENCE_POLYGON_VERTEX_EXCLUSION
                assert len(fence) == 3
                rally = imported.rally_items
                assert len(rally) == 1 and rally[0].x == pytest.approx(49.70 * 1e7, abs=1)
                # and the autopilot takes the whole mission, DO_CHANGE_SPEED included (PX4
                # accepts it), with its fence and rally point, as QGC would upload them.
                await mr.upload_mission(items)
                await mr.upload_geofence(fence)
                await mr.upload_rally_points(rally)
                assert len(await mr.download_mission()) == len(items)
            finally:
                mr.destroy()
