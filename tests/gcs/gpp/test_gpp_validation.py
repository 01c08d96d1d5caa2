"""MIL validation (`gcs.gpp.validation.validate`): the plant and eq. (5.11) fly the aircraft
profile the scenario gives (Twin Stratos by default: climb <= 2 deg, descent <= 15 deg)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from gcs.gpp.build import build_map
from gcs.gpp.pipeline import mil_validate_path
from gcs.gpp.scenario import parse_scenario
from gcs.gpp.validation import validate
from shared.flight import TWIN_STRATOS, simulate


def _leg(z0: float, z1: float, length_m: float = 6000.0) -> tuple[np.ndarray, np.ndarray]:
    """A straight leg north over the tiny map (ground <= 915 m), sampled every 100 m."""
    n = int(length_m / 100.0) + 1
    y = np.linspace(-3000.0, -3000.0 + length_m, n)
    path = np.column_stack([np.full(n, -3000.0), y, np.linspace(z0, z1, n)])
    return path, path[[0, -1]]


def test_the_plant_and_the_bound_follow_the_profile(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["map"]["wind"] = {"model": "none"}
    bundle = build_map(parse_scenario(tiny_doc)).bundle
    # 300 m of climb over 6 km is 2.9 deg: steeper than the 2 deg climb limit, so the Twin
    # Stratos falls behind the climb; the same drop is flown at 2.9 deg (dives reach 15 deg)
    up, up_w = _leg(1300.0, 1600.0)
    climb = simulate(up, params=TWIN_STRATOS)
    assert climb.gamma.max() == pytest.approx(math.pi / 90, abs=1e-6)
    z_4500 = np.interp(1500.0, climb.pos_m[:, 1], climb.pos_m[:, 2])   # 4.5 km along
    assert z_4500 < 1300.0 + 4500.0 * math.tan(math.pi / 90) + 5.0
    dive = simulate(_leg(1600.0, 1300.0)[0], params=TWIN_STRATOS)
    assert dive.gamma.min() < -math.radians(2.5)
    rep = validate(up, up_w, bundle, s_m=1.0)
    assert rep.ft_bound_s == pytest.approx((6000.0 + 300.0 / math.sin(math.pi / 90)) / 22.0)
    down, down_w = _leg(1600.0, 1300.0)
    rep_d = validate(down, down_w, bundle, s_m=1.0)
    assert rep_d.ft_bound_s == pytest.approx((6000.0 + 300.0 / math.sin(math.pi / 12)) / 22.0)
    assert rep.ncol == rep_d.ncol == 0 and rep.reached_goal and rep_d.reached_goal
    # a profile that climbs at 5 deg flies the climb in the same time but spends more energy
    # early; its eq. (5.11) bound counts the climb at 5 deg
    steep = dataclasses.replace(TWIN_STRATOS, gamma_max_rad=math.radians(5.0))
    rep_s = validate(up, up_w, bundle, s_m=1.0, params=steep)
    assert rep_s.ft_bound_s == pytest.approx(
        (6000.0 + 300.0 / math.sin(math.radians(5.0))) / 22.0)
    assert rep_s.eee_wh != pytest.approx(rep.eee_wh, rel=1e-3)


def test_the_scenario_profile_reaches_the_validator(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["map"]["wind"] = {"model": "none"}
    tiny_doc["success"] = {"ft_safety_factor": 1.0}
    up, up_w = _leg(1300.0, 1600.0)
    sc = parse_scenario(tiny_doc)
    bundle = build_map(sc).bundle
    base = mil_validate_path(sc, bundle, up, up_w)
    tiny_doc["kinematics"] = {"gamma_max_deg": 5.0}
    sc5 = parse_scenario(tiny_doc)
    over = mil_validate_path(sc5, bundle, up, up_w)
    assert base.ft_bound_s == pytest.approx((6000.0 + 300.0 / math.sin(math.pi / 90)) / 22.0)
    assert over.ft_bound_s == pytest.approx(
        (6000.0 + 300.0 / math.sin(math.radians(5.0))) / 22.0)


def test_a_flight_150_m_beside_a_cliff_collides(tiny_doc: dict[str, Any]) -> None:
    """NCOL of the MIL flight counts the horizontal terrain margin (the bundle's obstacle map):
    a straight flight 150 m beside a 450 m cliff face, 50 m below its top, collides with a
    200 m horizontal margin; 250 m beside it, it does not."""
    from shared.maps import Terrain

    tiny_doc["map"]["wind"] = {"model": "none"}
    base = build_map(parse_scenario(tiny_doc)).bundle
    t = base.terrain
    cliff_y = 1000.0
    elev = np.where(t.y_m[:, None] >= cliff_y, 950.0, 500.0) * np.ones((1, len(t.x_m)))
    cliff = Terrain(t.x_m, t.y_m, elev.astype(np.float32), source="test-cliff")
    bundle = base.replace(terrain=cliff, airspace=None, margin_h_m=200.0, margin_v_m=100.0)
    for offset_m, want_free in ((150.0, False), (250.0, True)):
        y = cliff_y - offset_m
        path = np.column_stack([np.linspace(-3000.0, 3000.0, 61), np.full(61, y),
                                np.full(61, 1000.0)])
        rep = validate(path, path[[0, -1]], bundle, s_m=2.0)
        assert rep.reached_goal
        assert (rep.ncol == 0) is want_free, (offset_m, rep.ncol)
