"""MAVSDK-Python's official examples (examples/*.py of github.com/mavlink/MAVSDK-Python), each
followed step by step against the SIL at the examples' own coordinates, asserting what the
example prints. Adapted only where MAVSDK 4 names differ (conformance_kit.Drone), where the
example sleeps (simulation time, `sim_sleep`), and where a fixed wing already in the air ends
differently from the multicopter the examples were written for (it loiters, it does not land).
"""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

import pytest

from conformance_kit import HOME, START, connect, distance_m, first, running_sil, sim_sleep
from shared.flight.params import TWIN_STRATOS

pytestmark = pytest.mark.timeout(120)


async def test_telemetry_example(udp_port):
    """examples/telemetry.py: battery, GPS info, in-air and position streams print values; and
    the other streams PX4 serves (quaternion attitude, local position, altitude, wind, UTC)."""
    with running_sil(udp_port):
        async with connect(udp_port) as drone:
            battery = await first(drone.telemetry.battery())
            assert 0.0 < battery.remaining_percent <= 100.0            # "Battery: ..."
            gps = await first(drone.telemetry.gps_info())
            assert gps.num_satellites > 0 and int(gps.fix_type) >= 3    # "GPS info: ..."
            assert await first(drone.telemetry.in_air()) is True        # "In air: True"
            pos = await first(drone.telemetry.position())               # print(position)
            assert distance_m(pos.latitude_deg, pos.longitude_deg, START[0], START[1]) < 1500.0
            assert abs(pos.absolute_altitude_m - START[2]) < 30.0
            assert abs(pos.relative_altitude_m - (pos.absolute_altitude_m - HOME[2])) < 0.5
            q = await first(drone.telemetry.attitude_quaternion())
            assert abs(q.w ** 2 + q.x ** 2 + q.y ** 2 + q.z ** 2 - 1.0) < 1e-4
            pv = await first(drone.telemetry.position_velocity_ned())
            assert math.hypot(pv.position.north_m, pv.position.east_m) < 1500.0
            assert abs(pv.position.down_m + (pos.absolute_altitude_m - HOME[2])) < 30.0
            alt = await first(drone.telemetry.altitude())
            assert abs(alt.altitude_amsl_m - pos.absolute_altitude_m) < 30.0
            wind = await first(drone.telemetry.wind())
            assert math.isfinite(wind.wind_x_ned_m_s)
            utc = await first(drone.telemetry.unix_epoch_time())
            assert utc > 1_600_000_000_000_000                          # us since 1970 (2020+)
            health = await first(drone.telemetry.health())
            assert health.is_global_position_ok and health.is_home_position_ok
            mode = await first(drone.telemetry.flight_mode())
            assert mode.name == "HOLD"


async def test_mission_example(udp_port):
    """examples/mission.py: three waypoints at 25 m with 10 m/s speed items and RTL after the
    mission: "Mission progress: n/3" up to 3/3, then Return (a fixed wing loiters at home)."""
    from mavsdk.plugins.mission import MissionItem, MissionPlan

    points = [(47.398039859999997, 8.5455725400000002), (47.398036222362471, 8.5450146439425509),
              (47.397825620791885, 8.5450092830163271)]
    with running_sil(udp_port, speed=50.0) as sil:
        async with connect(udp_port) as drone:
            items = [MissionItem(lat, lon, 25, 10, True, math.nan, math.nan,
                                 MissionItem.CameraAction.NONE, math.nan, math.nan, math.nan,
                                 math.nan, math.nan) for lat, lon in points]
            await drone.mission.set_return_to_launch_after_mission(True)
            await drone.mission.upload_mission(MissionPlan(items))       # "-- Uploading mission"
            health = await first(drone.telemetry.health(),
                                 pred=lambda h: h.is_global_position_ok and h.is_home_position_ok)
            assert health.is_global_position_ok                          # "... estimate OK"
            await drone.action.arm()                                     # "-- Arming"
            progress = drone.mission.mission_progress()
            await drone.mission.start_mission()                          # "-- Starting mission"
            seen = []
            async def watch():
                async for p in progress:
                    seen.append((p.current, p.total))                    # "Mission progress: c/t"
                    if p.current == p.total:
                        return
            await asyncio.wait_for(watch(), 90.0)
            assert seen[-1] == (3, 3) and all(t == 3 for _, t in seen)
            assert await drone.mission.is_mission_finished()
            mode = await first(drone.telemetry.flight_mode(), 30.0,
                               pred=lambda m: m.name == "RETURN_TO_LAUNCH")
            assert mode.name == "RETURN_TO_LAUNCH"
    speeds = [e["airspeed_mps"] for e in sil.events("speed_changed")]
    # the 10 m/s speed items, clamped to FW_AIRSPD_MIN of the airframe (the plant's v_min)
    assert speeds and speeds[0] == pytest.approx(TWIN_STRATOS.v_min_mps)


async def test_mission_raw_example(udp_port):
    """examples/mission_raw.py: two MISSION_ITEM_INTs (frame 6, NAV_WAYPOINT) upload: "-- Done"."""
    from mavsdk.plugins.mission_raw import MissionItem

    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            items = [MissionItem(0, 6, 16, 1, 1, 0, 10, 0, math.nan, int(47.40271757 * 10**7),
                                 int(8.54285027 * 10**7), 30.0, 0),
                     MissionItem(1, 6, 16, 0, 1, 0, 10, 0, math.nan, int(47.40271757 * 10**7),
                                 int(8.54361892 * 10**7), 30.0, 0)]
            await drone.mission_raw.upload_mission(items)                 # "-- Done"
            back = await drone.mission_raw.download_mission()
            assert [(i.x, i.y, i.z) for i in back] == [(i.x, i.y, i.z) for i in items]
    assert [e["count"] for e in sil.events("mission_uploaded")] == [2]


def _example_plan(path: Path) -> Path:
    """The structure of examples/example-mission.plan (QGC plan v1: takeoff, four waypoints at
    50 m, RTL) with one rally point, written here from the QGC plan format."""
    def simple(cmd, frame, lat, lon, alt, n):
        return {"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1,
                "autoContinue": True, "command": cmd, "doJumpId": n, "frame": frame,
                "params": [0, 0, 0, None, lat, lon, alt], "type": "SimpleItem"}
    wps = [(47.397742, 8.5455939), (47.39822664479198, 8.545560383312846),
           (47.398249311957585, 8.544924206259822), (47.397741626132294, 8.544924213007533)]
    items = [simple(22 if i == 0 else 16, 3, lat, lon, 50, i + 1) for i, (lat, lon) in
             enumerate(wps)]
    items.append({"autoContinue": True, "command": 20, "doJumpId": 5, "frame": 2,
                  "params": [0, 0, 0, 0, 0, 0, 0], "type": "SimpleItem"})
    plan = {"fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
            "geoFence": {"circles": [], "polygons": [], "version": 2},
            "mission": {"cruiseSpeed": 15, "firmwareType": 12, "globalPlanAltitudeMode": 1,
                        "hoverSpeed": 5, "items": items, "plannedHomePosition": list(HOME),
                        "vehicleType": 1, "version": 2},
            "rallyPoints": {"points": [[47.3985, 8.5460, 100.0]], "version": 2}}
    path.write_text(json.dumps(plan))
    return path


async def test_mission_import_example_six_runs(udp_port, tmp_path):
    """examples/mission_import.py run six times on one link: "5 mission items imported",
    "Mission uploaded", and the rally upload after it succeeds every time (with three copies of
    each final ACK it failed in 4 of 6 runs)."""
    plan = _example_plan(tmp_path / "example-mission.plan")
    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            for _ in range(6):
                data = await drone.mission_raw.import_qgroundcontrol_mission(str(plan))
                assert len(data.mission_items) == 5                   # "5 mission items imported"
                await drone.mission_raw.upload_mission(data.mission_items)   # "Mission uploaded"
                await drone.mission_raw.upload_rally_points(data.rally_items)
    kinds = [e["mission_type"] for e in sil.events("mission_uploaded")]
    assert kinds == ["mission", "rally"] * 6


async def test_geofence_example_then_px4_geofence_action(udp_port):
    """examples/geofence.py: an inclusion polygon of +-0.0001 deg uploads ("Uploaded"). The
    aircraft loiters outside it, so PX4 reports the breach and applies GF_ACTION (2: Hold)."""
    from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon

    lat, lon = 47.3977508, 8.5456074
    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            texts = drone.telemetry.status_text()
            pts = [Point(lat - 0.0001, lon - 0.0001), Point(lat + 0.0001, lon - 0.0001),
                   Point(lat + 0.0001, lon + 0.0001), Point(lat - 0.0001, lon + 0.0001)]
            polygon = Polygon(pts, FenceType.INCLUSION)
            await drone.geofence.upload_geofence(GeofenceData([polygon], []))   # "Uploaded"
            breach = await first(texts, 10.0, pred=lambda t: "Geofence" in t.text)
            assert "breached" in breach.text
            back = await drone.geofence.download_geofence()
            assert len(back.polygons) == 1 and len(back.polygons[0].points) == 4
            assert back.polygons[0].fence_type == FenceType.INCLUSION
    ev = sil.events("failsafe")
    assert ev and ev[0]["reason"] == "geofence" and ev[0]["action"] == "hold"


async def test_all_params_example(udp_port):
    """examples/all_params.py: every int and float parameter prints "NAME: value" with the
    PX4 type and the airframe's value; one set each way reads back."""
    from shared.sil.params import INT32, NAMES, ParamStore, airframe_defaults, param_def
    with running_sil(udp_port) as sil:
        async with connect(udp_port) as drone:
            all_params = await drone.param.get_all_params()
            ints = {p.name: p.value for p in all_params.int_params}
            floats = {p.name: p.value for p in all_params.float_params}
            expected = ParamStore(airframe_defaults(TWIN_STRATOS)).values()
            assert set(ints) | set(floats) == set(NAMES)
            for name, value in {**ints, **floats}.items():
                assert (name in ints) == (param_def(name).param_type == INT32), name
                assert value == pytest.approx(expected[name], abs=1e-4), name
            await drone.param.set_param_int("NAV_DLL_ACT", 2)
            await drone.param.set_param_float("NAV_LOITER_RAD", -650.0)
            assert await drone.param.get_param_int("NAV_DLL_ACT") == 2
            assert await drone.param.get_param_float("NAV_LOITER_RAD") == pytest.approx(-650.0)
    assert [e["name"] for e in sil.events("param_set")] == ["NAV_DLL_ACT", "NAV_LOITER_RAD"]


async def test_goto_example(udp_port):
    """examples/goto.py: arm, take off (a fixed wing in the air climbs MIS_TAKEOFF_ALT and
    holds), goto_location 20 m above home at (47.397606, 8.543060): the aircraft circles there."""
    target = (47.397606, 8.543060)
    with running_sil(udp_port, speed=60.0) as sil:
        async with connect(udp_port) as drone:
            await first(drone.core.connection_state(), pred=lambda s: s.is_connected)
            await first(drone.telemetry.health(), pred=lambda h: h.is_global_position_ok)
            home = await first(drone.telemetry.home())
            absolute_altitude = home.absolute_altitude_m        # "Fetching amsl altitude ..."
            assert absolute_altitude == pytest.approx(HOME[2], abs=0.01)
            await drone.action.arm()                            # "-- Arming"
            await drone.action.takeoff()                        # "-- Taking off"
            await sim_sleep(sil, 1.0)
            flying_alt = absolute_altitude + 20.0
            await drone.action.goto_location(*target, flying_alt, 0)
            await sim_sleep(sil, 600.0)
            pos = await first(drone.telemetry.position())
            mode = await first(drone.telemetry.flight_mode())
    d = distance_m(pos.latitude_deg, pos.longitude_deg, *target)
    r = 500.0                                       # NAV_LOITER_RAD of the airframe file
    assert mode.name == "HOLD" and abs(d - r) < 0.25 * r, d
    assert sil.events("reposition")[-1]["alt_amsl_m"] == pytest.approx(flying_alt, abs=0.01)
    assert [e["mode"] for e in sil.events("mode_changed")][:2] == ["AUTO.TAKEOFF", "AUTO.LOITER"]


async def test_do_orbit_then_return_to_launch_example(udp_port):
    """examples/do_orbit.py: take off, orbit (47.398036, 8.545015) 10 m above the current
    altitude at radius 10 (a fixed wing orbits at no less than its minimum turn radius), then
    return_to_launch: Return mode."""
    from mavsdk.plugins.action import OrbitYawBehavior

    center = (47.398036222362471, 8.5450146439425509)
    with running_sil(udp_port, speed=60.0) as sil:
        async with connect(udp_port) as drone:
            await first(drone.telemetry.health(),
                        pred=lambda h: h.is_global_position_ok and h.is_home_position_ok)
            position = await first(drone.telemetry.position())
            orbit_height = position.absolute_altitude_m + 10
            await drone.action.arm()
            await drone.action.takeoff()
            await sim_sleep(sil, 10.0)
            await drone.action.do_orbit(radius_m=10, velocity_ms=2,
                                        yaw_behavior=OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                                        latitude_deg=center[0], longitude_deg=center[1],
                                        absolute_altitude_m=orbit_height)
            await sim_sleep(sil, 400.0)
            pos = await first(drone.telemetry.position())
            await drone.action.return_to_launch()               # "--- Landing"
            mode = await first(drone.telemetry.flight_mode(), pred=lambda m: m.name ==
                               "RETURN_TO_LAUNCH")
    orbit = sil.events("orbit")[-1]
    assert distance_m(orbit["lat_deg"], orbit["lon_deg"], *center) < 1.0
    d = distance_m(pos.latitude_deg, pos.longitude_deg, *center)
    assert abs(d - TWIN_STRATOS.r_min_m) < 0.25 * TWIN_STRATOS.r_min_m, d
    assert abs(pos.absolute_altitude_m - orbit_height) < 10.0
    assert mode.name == "RETURN_TO_LAUNCH"
