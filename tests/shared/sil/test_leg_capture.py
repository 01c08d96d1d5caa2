"""A leg that starts with the aircraft heading away from its waypoint is captured in one turn.

Regression test: with L1 (100 m) far below the minimum turn radius (469 m) the SIL used to S-turn
along such a leg for 5-10 minutes of simulation time (a mission started from the loiter at x20
reached its first item after 320 s of flight instead of ~100 s, so a faster SIL looked slower).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight.params import TWIN_STRATOS
from shared.sil import FlightMode
from shared.sil.mavlink import mavlink2 as M
from shared.sil.mission import Navigator, NavItem
from shared.sil.vehicle import Vehicle


def time_to_first_item(heading_deg: float, wp_xy: tuple[float, float], limit_s: float = 1200.0) -> float:
    veh = Vehicle(np.array([0.0, 0.0, 1000.0]), math.radians(heading_deg))
    nav = Navigator(home_m=np.array([0.0, 0.0, 400.0]), r_min_m=TWIN_STRATOS.r_min_m,
                    va_mps=TWIN_STRATOS.va_cmd_mps)
    wp = np.array([wp_xy[0], wp_xy[1], 1000.0])
    nav.set_items([NavItem(0, M.MAV_CMD_NAV_WAYPOINT, wp),
                   NavItem(1, M.MAV_CMD_NAV_WAYPOINT, wp + np.array([0.0, 100.0, 0.0]))], veh.pos_m)
    nav.set_mode(FlightMode.MISSION, veh.pos_m)
    while veh.t_s < limit_s:
        if any(e.kind == "item_reached" and e.seq == 0 for e in nav.update(veh.pos_m, veh.t_s)):
            return veh.t_s
        veh.fly(nav.guidance(veh.pos_m), 0.25)
    return math.inf


@pytest.mark.parametrize("heading_deg", [135.0, 180.0, 225.0])
@pytest.mark.parametrize("wp_xy", [(160.0, 640.0), (0.0, -2000.0)])
def test_leg_behind_is_captured_in_one_turn(heading_deg: float, wp_xy: tuple[float, float]) -> None:
    r, v = TWIN_STRATOS.r_min_m, TWIN_STRATOS.va_cmd_mps
    if wp_xy[1] < 0:
        heading_deg = (heading_deg + 180.0) % 360.0       # the waypoint behind, whichever side
    # A half turn, then at most the distance plus the turn diameter in a straight line.
    bound_s = 1.15 * (math.pi * r / v + (math.hypot(*wp_xy) + 2 * r) / v)   # roll-in, turn entry
    t = time_to_first_item(heading_deg, wp_xy)
    assert t <= bound_s, f"heading {heading_deg} deg, waypoint {wp_xy}: {t:.0f} s > {bound_s:.0f} s"


def test_leg_ahead_unchanged() -> None:
    """On a leg it already follows the aircraft flies straight: 1 km in 1000/22 s (+ a step)."""
    assert time_to_first_item(0.0, (0.0, 1000.0)) <= 1000.0 / TWIN_STRATOS.va_cmd_mps + 0.5
