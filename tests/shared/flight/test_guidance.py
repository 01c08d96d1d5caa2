"""L1 follower (Park, Deyst & How 2004) and the 5.4.3 calibration of the follower + plant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from shared.flight import TWIN_STRATOS, FlightError, PolylineTracker, simulate
from shared.flight.dubins import dubins_path_through
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE
from shared.flight.guidance import l1_course_command, line_reference, orbit_course_command


def test_l1_command_turns_towards_the_reference_point() -> None:
    # flying north (chi = 0) at 22 m/s; reference to the north-east: turn right (chi grows)
    right = l1_course_command(0.0, 0.0, 0.0, 22.0, 0.0, 50.0, 86.6, 2.0)
    left = l1_course_command(0.0, 0.0, 0.0, 22.0, 0.0, -50.0, 86.6, 2.0)
    assert right > 0.0 > left and right == pytest.approx(-left)
    # chi_dot requested = a_cmd / v = 2 v sin(eta) / L1, with eta = 30 deg and L1 = 100 m
    assert right * 2.0 == pytest.approx(2.0 * 22.0 * 0.5 / 100.0, rel=1e-3)
    # reference straight ahead: no turn; behind: the full-turn command
    assert l1_course_command(0.0, 0.0, 0.0, 22.0, 0.0, 0.0, 100.0, 2.0) == 0.0
    behind = l1_course_command(0.0, 0.0, 0.0, 22.0, 0.0, 10.0, -100.0, 2.0)
    assert behind == pytest.approx(2.0 * 22.0 / math.hypot(10.0, 100.0) / 2.0)


def test_l1_command_uses_ground_velocity() -> None:
    # crabbing: nose north-west but the ground track is north, reference ahead: no turn
    assert l1_course_command(0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 100.0, 2.0) == 0.0


def test_line_reference() -> None:
    rx, ry, t = line_reference(0.0, -60.0, -500.0, 0.0, 500.0, 0.0, 100.0)
    assert (rx, ry) == pytest.approx((80.0, 0.0)) and t == pytest.approx(0.5)
    rx, ry, _ = line_reference(0.0, -300.0, -500.0, 0.0, 500.0, 0.0, 100.0)   # beyond L1
    assert (rx, ry) == pytest.approx((0.0, 0.0))


def test_orbit_field_points_along_the_circle_inwards_outside_and_home_from_afar() -> None:
    for cw in (True, False):
        # on the circle, south of the centre: tangent (clockwise travel is westwards)
        chi = orbit_course_command(0.0, -1000.0, 0.0, 0.0, 0.0, 1000.0, cw)
        assert math.sin(chi) == pytest.approx(-1.0 if cw else 1.0)
    # far outside: straight at the centre (north from the south); inside: outwards of tangent
    chi = orbit_course_command(0.0, -50000.0, 0.0, 0.0, 0.0, 1000.0, True)
    assert math.cos(chi) == pytest.approx(1.0, abs=0.01)
    chi = orbit_course_command(0.0, -500.0, 0.0, 0.0, 0.0, 1000.0, True)
    assert math.cos(chi) < 0.0 and math.sin(chi) < 0.0            # west-south-west: outwards
    # the command is within pi of the current course (no wrap-around turn)
    assert abs(orbit_course_command(0.0, -1000.0, 10.0, 0.0, 0.0, 1000.0, True) - 10.0) <= math.pi


@pytest.mark.parametrize("off_deg", [0.0, 60.0, 120.0, 180.0, 240.0, 300.0])
@pytest.mark.parametrize("dist_m", [150.0, 600.0, 2000.0])
def test_orbit_of_500_m_is_captured_from_every_entry(off_deg: float, dist_m: float) -> None:
    """R 500 m is 1.07 R_min (bank limit ~6 deg): the earlier L1 orbit reference ran saturated
    into limit cycles 300-1100 m from the centre after 200 s for entries 60-180 deg off the
    inbound radial (the flaky RTL loiter test); the vector field is within 85 m by then."""
    from shared.flight.model import AircraftState
    from shared.flight.params import TWIN_STRATOS
    from shared.flight.sim import FlightSim
    p = np.array([0.0, -dist_m, 700.0])
    sim = FlightSim(TWIN_STRATOS, AircraftState(0.0, p, math.radians(off_deg)))   # 0: inbound
    sim.step_orbit([0.0, 0.0, 700.0], 500.0, True, 200.0)
    d = []
    for _ in range(60):
        sim.step_orbit([0.0, 0.0, 700.0], 500.0, True, 1.0)
        d.append(math.hypot(*sim.state.pos_m[:2]))
    assert max(abs(x - 500.0) for x in d) < 85.0, (min(d), max(d))


def test_tracker_switches_on_the_bisector_and_ends_at_the_goal_plane() -> None:
    w = np.array([[0.0, 0.0, 100.0], [1000.0, 0.0, 200.0], [1000.0, 1000.0, 300.0]])
    tr = PolylineTracker(w, 100.0, acceptance_m=0.0)
    rx, ry, h = tr.update(500.0, 0.0)
    assert tr.leg == 0 and h == pytest.approx(150.0) and (rx, ry) == pytest.approx((600.0, 0.0))
    rx, ry, _ = tr.update(950.0, 0.0)   # L1 circle reaches past the corner: looks ahead
    assert tr.leg == 0 and rx == pytest.approx(1000.0) and ry > 0.0
    tr.update(990.0, 11.0)              # past the 45 deg bisector of the corner
    assert tr.leg == 1 and tr.active_waypoint_index == 2
    tr.update(1000.0, 999.0)
    assert not tr.done
    tr.update(1000.0, 1000.5)
    assert tr.done


def test_tracker_merges_duplicates_and_rejects_bad_input() -> None:
    w = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 5.0], [100.0, 0.0, 0.0], [200.0, 0.0, 0.0]])
    tr = PolylineTracker(w, 100.0)
    assert tr.n_waypoints == 3 and tr.original_index == [1, 2, 3]
    with pytest.raises(FlightError, match="l1_m"):
        PolylineTracker(w, 0.0)
    with pytest.raises(FlightError, match="acceptance_m"):
        PolylineTracker(w, 100.0, acceptance_m=-1.0)
    with pytest.raises(FlightError, match=r"waypoints_m\[1, 2\]"):
        PolylineTracker(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.nan]]), 100.0)


def _helix_poses() -> np.ndarray:
    """The calibration helix of 5.4.3 / Fig. 5.7: 100 waypoints, the thesis gives only the
    Dubins length (about 18837 m). Our reconstruction: radius 1000 m, three turns, 300 m of
    climb, headings tangent; its Dubins airplane path is 18836.7 m long."""
    th = np.linspace(0.0, 6.0 * math.pi, 100)
    return np.stack([1000.0 * np.cos(th), 1000.0 * np.sin(th), 1000.0 + 300.0 * th / th[-1],
                     (-th) % (2.0 * math.pi)], axis=1)


def _min_dist_to_polyline(poly: np.ndarray, q: np.ndarray) -> float:
    a = poly[:-1]
    d = poly[1:] - a
    t = np.clip(np.sum((q - a) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-12), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * d - q, axis=1)))


def test_helix_calibration_5_4_3() -> None:
    """Thesis: mean distance to the waypoints 3.37 m, to the ideal path 4.88 m (no wind).

    The follower flies the Dubins airplane path through the 100 waypoints, sampled every 100 m
    (the LPP's local waypoint spacing)."""
    poses = _helix_poses()
    ideal = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 1.0)[:, :3]
    length = float(np.sum(np.linalg.norm(np.diff(ideal, axis=0), axis=1)))
    assert length == pytest.approx(18837.0, abs=5.0)
    wp = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 100.0)[:, :3]
    tr = simulate(wp, record_dt_s=0.5)
    assert tr.reached_goal
    err_wp = np.array([_min_dist_to_polyline(tr.pos_m, q) for q in poses[:, :3]])
    err_path, _ = cKDTree(ideal).query(tr.pos_m)
    assert err_wp.mean() <= 5.0
    assert err_path.mean() <= 7.0
    assert tr.ft_s == pytest.approx(length / 22.0, rel=0.01)


def test_helix_through_the_bare_waypoints() -> None:
    """The same helix flown through the 100 waypoints themselves (chords of 190 m)."""
    poses = _helix_poses()
    ideal = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 1.0)[:, :3]
    tr = simulate(poses[:, :3], record_dt_s=0.5)
    err_path, _ = cKDTree(ideal).query(tr.pos_m)
    assert err_path.mean() <= 7.0


def _sine(amplitude_m: float, wavelength_m: float, step_m: float) -> np.ndarray:
    x = np.arange(0.0, 3.0 * wavelength_m + step_m / 2, step_m)
    return np.stack([x, amplitude_m * np.sin(2 * math.pi * x / wavelength_m),
                     np.full_like(x, 1500.0)], axis=1)


def test_sine_path_feasible_and_too_tight() -> None:
    """A sine-shaped path. With its tightest radius (811 m) above R_min (470 m) the follower
    holds it within a few metres. With 203 m (A = 500 m, wavelength 2 km) the roll limit pi/30
    cannot be beaten: the aircraft cuts the bends by up to ~190 m, more than the 100 m safety
    margin of Tab. 5.5 -- the mechanism behind the terrain hit of Fig. 5.28 (a path the follower
    cannot hold). The roll PD (40 / 3.9, damping 0.31) also overshoots the pi/30 soft limit to
    about 0.16 rad when the command swings from one limit to the other."""
    ref_ok = _sine(500.0, 4000.0, 1.0)
    ok = simulate(_sine(500.0, 4000.0, 20.0))
    d_ok, _ = cKDTree(ref_ok).query(ok.pos_m)
    assert ok.reached_goal and d_ok.max() < 5.0
    ref_tight = _sine(500.0, 2000.0, 1.0)
    tight = simulate(_sine(500.0, 2000.0, 20.0))
    d, _ = cKDTree(ref_tight).query(tight.pos_m)
    assert tight.reached_goal
    assert 100.0 < d.max() < 250.0                       # bounded, but beyond the margin
    assert np.max(np.abs(tight.phi)) < 2.0 * TWIN_STRATOS.phi_max_rad
    assert np.max(np.abs(tight.pos_m[:, 2] - 1500.0)) < 0.5


class _ConstantWind:
    def __init__(self, v: tuple[float, float, float]) -> None:
        self.v = np.asarray(v, dtype=float)

    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray:
        return np.tile(self.v, (len(points), 1))


def test_r_min_turns_in_wind_need_roll_margin() -> None:
    """Dubins paths planned at R_min = 470 m (roll pi/30 at 22 m/s airspeed) flown in a 4 m/s
    wind: downwind the ground speed is 26 m/s, the ground radius at pi/30 roll grows to ~650 m
    and the aircraft drifts out of the turns by hundreds of metres. Calm air, or a follower
    allowed pi/20 of roll, holds the same path within ~20 m. Planners must leave a margin."""
    from shared.flight import AircraftParams

    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(0, 5000, (8, 2)), rng.uniform(1000, 1300, 8),
                             rng.uniform(0, 2 * math.pi, 8)])
    ideal = cKDTree(dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 1.0)[:, :3])
    wp = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 100.0)[:, :3]
    wind = _ConstantWind((2.4, 3.2, 0.0))
    calm, _ = ideal.query(simulate(wp, record_dt_s=0.5).pos_m)
    windy, _ = ideal.query(simulate(wp, wind=wind, record_dt_s=0.5).pos_m)
    margin, _ = ideal.query(simulate(wp, wind=wind, record_dt_s=0.5,
                                     params=AircraftParams(phi_max_rad=math.pi / 20)).pos_m)
    assert calm.max() < 25.0
    assert windy.max() > 100.0
    assert margin.max() < 25.0
