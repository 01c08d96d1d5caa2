"""`SilConfig.park_until_mission` (``stratos-sil --park``): the aircraft waits at its start pose
until a mission starts, then flies from exactly that pose and heading (the LPP scenarios)."""

from __future__ import annotations

import numpy as np
import pytest

from sil_testkit import core_for
from shared.sil import FlightMode
from shared.sil.mavlink import mavlink2 as M
from shared.sil.mission import NavItem


@pytest.mark.parametrize("park", [True, False])
def test_parked_at_the_start_pose_until_the_mission_starts(park: bool) -> None:
    core = core_for(park_until_mission=park)
    p0 = core.vehicle.pos_m.copy()
    for _ in range(40):
        core.advance(0.25)
    assert core.t_s == pytest.approx(10.0)
    moved_before = float(np.linalg.norm(core.vehicle.pos_m - p0))
    if not park:
        assert moved_before > 150.0            # loitering
        return
    assert moved_before == 0.0
    core.nav.set_items([NavItem(0, M.MAV_CMD_NAV_WAYPOINT, p0 + np.array([5000.0, 0.0, 0.0]))],
                       core.vehicle.pos_m)
    core.set_mode(FlightMode.MISSION)
    for _ in range(40):
        core.advance(0.25)
    d = core.vehicle.pos_m - p0                 # straight on along the start heading (east)
    assert d[0] == pytest.approx(10.0 * 22.0, rel=0.05) and abs(d[1]) < 1.0
