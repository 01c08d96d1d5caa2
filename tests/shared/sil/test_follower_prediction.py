"""`shared.flight.sim.fly_mission_legs` (the onboard daemon's predictor of the aircraft) agrees
with the SIL autopilot flying the same mission: the same leg logic and plant, so the pose a plan
starts from is one the aircraft really reaches (issue 5: plans began at poses it could not)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight import FlightError
from shared.flight.model import AircraftState
from shared.flight.params import TWIN_STRATOS
from shared.flight.sim import fly_mission_legs
from shared.sil import FlightMode
from shared.sil.mavlink import mavlink2 as M
from shared.sil.mission import Navigator, NavItem
from shared.sil.vehicle import Vehicle

#: a lane east, a corner north (climbing), a corner west: 100 m spacing like a local path
ROUTE = np.array([[x, 0.0, 1000.0] for x in range(600, 2100, 100)]
                 + [[2000.0, y, 1000.0 + 0.5 * y] for y in range(100, 1600, 100)]
                 + [[x, 1500.0, 1750.0] for x in range(1900, 0, -100)], dtype=float)


def sil_flight(pos: np.ndarray, heading_deg: float, duration_s: float) -> np.ndarray:
    veh = Vehicle(pos, math.radians(heading_deg))
    nav = Navigator(home_m=np.array([0.0, 0.0, 400.0]), r_min_m=TWIN_STRATOS.r_min_m,
                    va_mps=TWIN_STRATOS.va_cmd_mps)
    nav.set_items([NavItem(i, M.MAV_CMD_NAV_WAYPOINT, p) for i, p in enumerate(ROUTE)], veh.pos_m)
    nav.set_mode(FlightMode.MISSION, veh.pos_m)
    while veh.t_s < duration_s - 1e-9:
        nav.update(veh.pos_m, veh.t_s)
        veh.fly(nav.guidance(veh.pos_m), 0.25)
    return np.append(veh.pos_m, veh.state.chi_rad)


@pytest.mark.parametrize("pos, heading_deg", [
    ((0.0, 0.0, 1000.0), 90.0),          # on the lane
    ((-900.0, -300.0, 1000.0), 0.0),     # off the track, heading 90 deg away from the leg
    ((300.0, 400.0, 1100.0), 225.0),     # heading away from the first item
])
@pytest.mark.parametrize("duration_s", [20.0, 90.0, 200.0])
def test_prediction_matches_the_sil(pos, heading_deg, duration_s) -> None:
    p0 = np.array(pos)
    want = sil_flight(p0, heading_deg, duration_s)
    got = fly_mission_legs(AircraftState(0.0, p0, math.radians(heading_deg)), ROUTE, 0, p0, duration_s)
    assert np.linalg.norm(got.pos_m - want[:3]) < 1.0, (got.pos_m, want)
    assert abs((got.chi_rad - want[3] + math.pi) % math.tau - math.pi) < 1e-3


def test_past_the_last_waypoint_it_flies_on_and_bad_input_names_the_field() -> None:
    p0 = np.array([0.0, 0.0, 1000.0])
    s = fly_mission_legs(AircraftState(0.0, p0, math.pi / 2), ROUTE[:3], 0, p0, 60.0)
    assert s.pos_m[0] == pytest.approx(60.0 * TWIN_STRATOS.va_cmd_mps, rel=0.01) and abs(s.pos_m[1]) < 1.0
    with pytest.raises(FlightError, match="next_index"):
        fly_mission_legs(AircraftState(0.0, p0, 0.0), ROUTE, len(ROUTE), p0, 10.0)
    with pytest.raises(FlightError, match="waypoints_m"):
        fly_mission_legs(AircraftState(0.0, p0, 0.0), [[0.0, math.nan, 0.0]], 0, p0, 10.0)
