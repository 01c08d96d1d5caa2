"""The sans-I/O navigator driven by the real plant (Vehicle = FlightSim), no network."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight.params import TWIN_STRATOS
from shared.sil import FlightMode, SilError
from shared.sil.mavlink import mavlink2 as M
from shared.sil.mission import LineGuidance, Navigator, NavItem, OrbitGuidance
from shared.sil.vehicle import Battery, Vehicle


def fly(nav: Navigator, veh: Vehicle, seconds: float, step: float = 0.25) -> list:
    events = []
    t = veh.t_s
    end = t + seconds
    while t < end and not veh.stopped:
        events += nav.update(veh.pos_m, t)
        if nav.landed:
            break
        veh.fly(nav.guidance(veh.pos_m), step)
        t = veh.t_s
    return events


def setup(items: list[NavItem]) -> tuple[Navigator, Vehicle]:
    veh = Vehicle(np.array([0.0, 0.0, 800.0]), math.radians(90.0))
    nav = Navigator(home_m=np.array([0.0, 0.0, 400.0]), r_min_m=TWIN_STRATOS.r_min_m,
                    va_mps=TWIN_STRATOS.va_cmd_mps)
    nav.set_items(items, veh.pos_m)
    nav.set_mode(FlightMode.MISSION, veh.pos_m)
    return nav, veh


def kinds(events, kind):
    return [e.seq for e in events if e.kind == kind]


def test_waypoints_then_loiter_time_then_land():
    items = [NavItem(0, M.MAV_CMD_NAV_WAYPOINT, np.array([3000.0, 0.0, 850.0])),
             NavItem(1, M.MAV_CMD_DO_LAND_START, None),
             NavItem(2, M.MAV_CMD_NAV_LOITER_TIME, np.array([3000.0, 3000.0, 850.0]),
                     param1=120.0, param3=-600.0),
             NavItem(3, M.MAV_CMD_NAV_LAND, np.array([0.0, 3000.0, 500.0]))]
    nav, veh = setup(items)
    assert isinstance(nav.guidance(veh.pos_m), LineGuidance)
    events = fly(nav, veh, 3000.0)
    assert kinds(events, "item_reached") == [0, 1, 2, 3]
    assert nav.landed and any(e.kind == "landed" for e in events)
    loiter_start = next(i for i, e in enumerate(events) if e.kind == "current_changed" and e.seq == 2)
    assert loiter_start >= 0


def test_loiter_orbit_direction_and_radius_clamped():
    nav, veh = setup([NavItem(0, M.MAV_CMD_NAV_LOITER_UNLIM, np.array([2000.0, 0.0, 800.0]),
                              param3=-100.0)])
    g = nav.guidance(veh.pos_m)
    assert isinstance(g, OrbitGuidance)
    assert not g.clockwise and g.radius_m == pytest.approx(TWIN_STRATOS.r_min_m)
    events = fly(nav, veh, 600.0)
    assert kinds(events, "item_reached") == [0] and not nav.finished   # unlimited: never done


def test_rtl_line_at_fixed_altitude_then_orbit_home():
    nav, veh = setup([NavItem(0, M.MAV_CMD_NAV_WAYPOINT, np.array([5000.0, 5000.0, 600.0]))])
    fly(nav, veh, 60.0)
    nav.set_mode(FlightMode.RTL, veh.pos_m)
    g = nav.guidance(veh.pos_m)
    assert isinstance(g, LineGuidance)
    assert g.p_to_m[2] == pytest.approx(max(veh.pos_m[2], 400.0 + 150.0))
    events = fly(nav, veh, 600.0)
    assert [e.kind for e in events].count("rtl_home") == 1
    assert isinstance(nav.guidance(veh.pos_m), OrbitGuidance)


def test_mission_mode_needs_items_and_finished_mission_stays_finished():
    """PX4 (mission_base.cpp): re-entering Mission after the end loiters at the Hold point
    ("No valid mission available, loitering") until the current item is set; only a disarm
    while not in Mission (checkMissionRestart) restarts at item 0."""
    veh = Vehicle(np.array([0.0, 0.0, 800.0]), 0.0)
    nav = Navigator(home_m=np.zeros(3), r_min_m=469.0, va_mps=22.0)
    with pytest.raises(SilError, match="AUTO.MISSION"):
        nav.set_mode(FlightMode.MISSION, veh.pos_m)
    wps = [NavItem(i, M.MAV_CMD_NAV_WAYPOINT, np.array([0.0, 1000.0 * (i + 1), 800.0]))
           for i in range(2)]
    nav.set_items(wps, veh.pos_m)
    nav.set_mode(FlightMode.MISSION, veh.pos_m)
    events = fly(nav, veh, 300.0)
    assert nav.finished and kinds(events, "mission_finished") == [1]
    nav.set_mode(FlightMode.LOITER, veh.pos_m)
    hold = nav.guidance(veh.pos_m)
    events = nav.set_mode(FlightMode.MISSION, veh.pos_m)
    assert nav.finished and nav.current_seq == 1
    assert any("No valid mission" in e.text for e in events)
    assert nav.guidance(veh.pos_m) == hold                      # keeps circling the Hold point
    assert nav.set_current(0, veh.pos_m) and not nav.finished
    assert isinstance(nav.guidance(veh.pos_m), LineGuidance)
    fly(nav, veh, 300.0)
    nav.set_mode(FlightMode.LOITER, veh.pos_m)
    nav.note_disarmed()
    nav.set_mode(FlightMode.MISSION, veh.pos_m)
    assert not nav.finished and nav.current_seq == 0


def test_battery_drains_with_flightsim_power():
    veh = Vehicle(np.array([0.0, 0.0, 800.0]), 0.0, battery=Battery(capacity_wh=100.0))
    veh.fly(LineGuidance(np.array([0.0, 0.0, 800.0]), np.array([0.0, 50000.0, 800.0])), 360.0)
    # ~104 W cruise for 0.1 h -> ~10 Wh of 100 Wh
    assert 8.0 < veh.battery.used_wh < 13.0
    assert 0.87 < veh.battery.remaining_frac < 0.92
    assert veh.battery.voltage_v < 6 * 4.2


def test_autocontinue_zero_holds_at_the_item_until_set_current():
    from shared.sil.items import MissionItem
    raw = MissionItem(0, 5, 16, 1, 0, 0, 0, 0, 0, 0, 0, 0.0)        # autocontinue 0
    items = [NavItem(0, M.MAV_CMD_NAV_WAYPOINT, np.array([3000.0, 0.0, 800.0]), raw=raw),
             NavItem(1, M.MAV_CMD_NAV_WAYPOINT, np.array([6000.0, 0.0, 800.0]))]
    nav, veh = setup(items)
    events = fly(nav, veh, 400.0)
    assert kinds(events, "item_reached") == [0] and nav.current_seq == 0
    g = nav.guidance(veh.pos_m)
    assert isinstance(g, OrbitGuidance) and g.center_m[0] == 3000.0
    assert nav.set_current(1, veh.pos_m)
    assert kinds(fly(nav, veh, 400.0), "item_reached") == [1]
