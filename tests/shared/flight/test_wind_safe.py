"""The wind-safe turn radius and the ground-track check (shared.flight.wind_safe), and that the
plant of eq. (5.9) really holds a wind-safe path where it misses a still-air one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight import TWIN_STRATOS, TWIN_STRATOS_ENVELOPE, FlightError, simulate
from shared.flight.dubins import dubins_path_through
from shared.flight.wind_safe import (check_ground_track, max_wind_mps, wind_safe_envelope,
                                     wind_safe_radius_m)
from shared.maps import WindMap, wind_enu_from_meteorological

#: an S-shaped route with a reversal: turns of every direction relative to any wind
VERTICES = np.array([[0.0, 0.0, 1000.0, 0.0], [3000.0, 3000.0, 1000.0, math.pi],
                     [0.0, 6000.0, 1000.0, 0.5]])


def _deviation_m(track: np.ndarray, poly: np.ndarray) -> float:
    a, b = poly[:-1, :2], poly[1:, :2]
    ab = b - a
    p = track[:, None, :2]
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0, 1)
    d = p - (a + t[..., None] * ab)
    return float(np.max(np.sqrt(np.min(np.sum(d * d, axis=2), axis=1))))


def test_radius_is_the_downwind_full_bank_radius() -> None:
    assert wind_safe_radius_m(TWIN_STRATOS, 0.0) == TWIN_STRATOS.r_min_m
    g_tan = 9.80665 * math.tan(math.pi / 30)
    assert wind_safe_radius_m(TWIN_STRATOS, 10.0) == pytest.approx(32.0 ** 2 / g_tan)
    assert wind_safe_radius_m(TWIN_STRATOS, 15.0) == pytest.approx(1328.2, abs=0.1)
    with pytest.raises(FlightError, match="wind_mps"):
        wind_safe_radius_m(TWIN_STRATOS, -1.0)
    assert wind_safe_envelope(TWIN_STRATOS_ENVELOPE, TWIN_STRATOS, 0.0) is TWIN_STRATOS_ENVELOPE
    env = wind_safe_envelope(TWIN_STRATOS_ENVELOPE, TWIN_STRATOS, 10.0, round_m=25.0)
    assert env.r_min_m == 1000.0 and env.gamma_max_rad == TWIN_STRATOS_ENVELOPE.gamma_max_rad


def test_max_wind_reads_the_region_and_the_altitudes() -> None:
    x = np.array([0.0, 10_000.0, 20_000.0])
    z = np.array([0.0, 1000.0, 2000.0, 3000.0])
    v = np.zeros((3, 1, 4, 1, 3))
    v[0, 0, 1, 0] = (3.0, 4.0, 0.0)          # 5 m/s at x 0, 1000 m
    v[2, 0, 3, 0] = (0.0, 20.0, 0.0)         # 20 m/s at x 20 km, 3000 m
    wm = WindMap(x, np.zeros(1), z, np.zeros(1), v)
    assert max_wind_mps(None, 0.0, 1e4) == 0.0
    assert max_wind_mps(wm, 0.0, 1e4) == 20.0
    assert max_wind_mps(wm, 500.0, 1500.0) == 5.0                       # nodes 0-2 bracket it
    assert max_wind_mps(wm, 0.0, 1e4, box_m=(0.0, 5000.0, -1.0, 1.0)) == 5.0
    assert max_wind_mps(wm, 2500.0, 2600.0, box_m=(0.0, 5000.0, -1.0, 1.0)) == 0.0


@pytest.mark.parametrize("from_deg", [0.0, 90.0, 200.0, 315.0])
def test_wind_safe_path_is_held_and_still_air_path_is_not(from_deg: float) -> None:
    wm = WindMap.constant(wind_enu_from_meteorological(10.0, from_deg)[0])
    env = wind_safe_envelope(TWIN_STRATOS_ENVELOPE, TWIN_STRATOS, 10.0)
    ok = check_ground_track(dubins_path_through(VERTICES, env, 15.0), wm, 0.0, TWIN_STRATOS)
    assert ok.ok and ok.bank_max_rad <= TWIN_STRATOS.phi_max_rad * 1.01, ok.reason
    assert 12.0 - 0.5 < ok.vg_min_mps and ok.ft_s > 0
    still = dubins_path_through(VERTICES, TWIN_STRATOS_ENVELOPE, 15.0)
    bad = check_ground_track(still, wm, 0.0, TWIN_STRATOS)
    assert not bad.ok and "deg of bank" in bad.reason
    # the same still-air path is fine in calm air
    assert check_ground_track(still, WindMap.constant([0.0, 0.0]), 0.0, TWIN_STRATOS).ok


def test_headwind_as_strong_as_the_airspeed_holds_no_track() -> None:
    line = np.column_stack([np.zeros(50), np.linspace(0, 5000, 50), np.full(50, 1000.0)])
    head = WindMap.constant([0.0, -21.5])    # from the north, along the track northwards
    c = check_ground_track(line, head, 0.0, TWIN_STRATOS)
    assert not c.ok and "ground speed 0.5 m/s" in c.reason and "cannot be held" in c.reason
    tail = check_ground_track(line, WindMap.constant([0.0, 10.0]), 0.0, TWIN_STRATOS)
    assert tail.ok and tail.ft_s == pytest.approx(5000.0 / 32.0, rel=1e-6)
    with pytest.raises(FlightError, match="points_m"):
        check_ground_track(line[:1], head, 0.0, TWIN_STRATOS)


def test_plant_holds_the_wind_safe_path_in_wind() -> None:
    """Eq. (5.9) with the L1 follower in a 10 m/s wind: the wind-safe path is flown within a few
    metres, the still-air one misses its turns by more than the 50 m half margin."""
    wm = WindMap.constant(wind_enu_from_meteorological(10.0, 270.0)[0])
    env = wind_safe_envelope(TWIN_STRATOS_ENVELOPE, TWIN_STRATOS, 10.0)
    safe = dubins_path_through(VERTICES, env, 100.0)[:, :3]
    still = dubins_path_through(VERTICES, TWIN_STRATOS_ENVELOPE, 100.0)[:, :3]
    tr_safe = simulate(safe, wind=wm, record_dt_s=1.0)
    tr_still = simulate(still, wind=wm, record_dt_s=1.0)
    assert tr_safe.reached_goal and tr_still.reached_goal
    assert _deviation_m(tr_safe.pos_m, safe) < 25.0
    assert _deviation_m(tr_still.pos_m, still) > 50.0


def test_wind_at_times_is_the_maps_4d_interpolation() -> None:
    from shared.flight.wind_safe import wind_at_times

    wm = WindMap.synthetic((0.0, 2e4), (0.0, 2e4), (0.0, 8000.0), (0.0, 43200.0), seed=3)
    rng = np.random.default_rng(1)
    p = np.column_stack([rng.uniform(-1e3, 2.1e4, (300, 2)), rng.uniform(0.0, 9000.0, 300)])
    t = rng.uniform(-600.0, 44000.0, 300)
    np.testing.assert_allclose(wind_at_times(wm, p, t), wm.wind_enu_mps_at(p, t), atol=1e-9)
    one = WindMap.constant([3.0, -4.0])
    np.testing.assert_allclose(wind_at_times(one, p[:5], t[:5]), np.tile([3.0, -4.0, 0.0], (5, 1)))
