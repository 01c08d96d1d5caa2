"""FlightSim stepping API and simulate(): the plant the SIL autopilot and the MIL validator use."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight import TWIN_STRATOS, AircraftState, FlightError, FlightSim, simulate


class ConstantWind:
    def __init__(self, enu_mps: tuple[float, float, float]) -> None:
        self.v = np.asarray(enu_mps, dtype=float)
        self.calls = 0

    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray:
        self.calls += 1
        return np.tile(self.v, (len(points), 1))


def test_initial_state_and_properties() -> None:
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], math.pi / 2))
    assert s.t_s == 0.0
    assert s.airspeed_mps == 22.0 and s.groundspeed_mps == pytest.approx(22.0)
    np.testing.assert_allclose(s.ground_velocity_enu_mps, [22.0, 0.0, 0.0], atol=1e-12)
    assert 100.0 <= s.power_w <= 110.0


def test_step_line_converges_to_the_line_and_holds_altitude() -> None:
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, -200.0, 480.0], 0.0))
    s.step_line([0.0, 0.0, 500.0], [10000.0, 0.0, 500.0], 200.0)
    st = s.state
    assert s.t_s == pytest.approx(200.0)
    assert abs(st.pos_m[1]) < 1.0                   # on the line y = 0
    assert abs(st.pos_m[2] - 500.0) < 0.5           # altitude of p_to
    assert st.chi_rad == pytest.approx(math.pi / 2, abs=1e-2)


def test_duration_remainder_is_carried() -> None:
    a = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], 0.0))
    b = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], 0.0))
    for _ in range(100):
        a.step_line([0.0, 0.0, 500.0], [0.0, 5000.0, 500.0], 0.03)
    b.step_line([0.0, 0.0, 500.0], [0.0, 5000.0, 500.0], 3.0)
    assert a.t_s == pytest.approx(b.t_s)
    np.testing.assert_allclose(a.state.pos_m, b.state.pos_m, atol=1e-9)


@pytest.mark.parametrize("clockwise", [True, False])
def test_step_orbit_holds_radius_and_direction(clockwise: bool) -> None:
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, -1000.0, 600.0], math.pi / 2))
    s.step_orbit([0.0, 0.0, 700.0], 1000.0, clockwise, 600.0)
    radii = []
    chis = []
    for _ in range(60):
        s.step_orbit([0.0, 0.0, 700.0], 1000.0, clockwise, 1.0)
        radii.append(float(np.hypot(*s.state.pos_m[:2])))
        chis.append(s.state.chi_rad)
    # the vector field with the first-order course loop settles ~6 m outside (no feed-forward)
    assert max(abs(r - 1000.0) for r in radii) < 10.0
    assert abs(s.state.pos_m[2] - 700.0) < 0.5
    turn = math.remainder(chis[-1] - chis[0], math.tau)
    assert (turn > 0) == clockwise                  # chi grows clockwise


def test_orbit_tighter_than_roll_limit_flies_the_min_radius() -> None:
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, -300.0, 600.0], math.pi / 2))
    s.step_orbit([0.0, 0.0, 600.0], 300.0, False, 600.0)
    assert abs(s.state.phi_rad) <= TWIN_STRATOS.phi_max_rad * 1.05


def test_wind_crab_and_ground_speed() -> None:
    wind = ConstantWind((0.0, 5.0, 0.0))             # blowing towards north
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], math.pi / 2), wind)
    s.step_line([0.0, 0.0, 500.0], [20000.0, 0.0, 500.0], 300.0)
    st = s.state
    assert abs(st.pos_m[1]) < 1.0                    # wind rejected
    assert st.vg_mps == pytest.approx(math.sqrt(22.0 ** 2 - 25.0), abs=0.05)
    assert st.psi_rad > st.chi_rad                   # nose turned south, into the wind
    assert wind.calls < 400                          # sampled about once a second


def test_simulate_straight_line_reaches_goal() -> None:
    tr = simulate(np.array([[0.0, 0.0, 1000.0], [3000.0, 0.0, 1000.0], [6000.0, 0.0, 1100.0]]))
    assert tr.reached_goal
    assert np.max(np.abs(tr.pos_m[:, 1])) < 1e-6
    assert tr.ft_s == pytest.approx(6000.0 / 22.0, rel=0.02)
    assert tr.pos_m[-1, 2] == pytest.approx(1100.0, abs=3.0)
    assert set(np.unique(tr.wp_index)) == {1, 2}
    assert len(tr.t_s) == len(tr.pos_m) == len(tr.power_w) == len(tr.vg_mps)


def test_simulate_is_deterministic_and_records_at_record_dt() -> None:
    wp = np.array([[0.0, 0.0, 1000.0], [2000.0, 2000.0, 1000.0], [4000.0, 0.0, 1000.0]])
    a = simulate(wp, record_dt_s=1.0)
    b = simulate(wp, record_dt_s=1.0)
    np.testing.assert_array_equal(a.pos_m, b.pos_m)
    assert np.allclose(np.diff(a.t_s)[:-1], 1.0)


def test_simulate_with_wind_reports_ground_speed() -> None:
    wp = np.array([[0.0, 0.0, 1000.0], [0.0, 8000.0, 1000.0]])
    tr = simulate(wp, wind=ConstantWind((0.0, -6.0, 0.0)))   # headwind
    assert tr.reached_goal
    assert np.median(tr.vg_mps) == pytest.approx(16.0, abs=0.05)
    assert tr.ft_s == pytest.approx(8000.0 / 16.0, rel=0.02)


@pytest.mark.parametrize("bad", [
    np.zeros((1, 3)), np.zeros((3, 2)), np.array([[0.0, 0.0, 0.0], [1.0, np.nan, 0.0]]),
    np.array([[5.0, 5.0, 0.0], [5.0, 5.0, 100.0]]),
])
def test_simulate_rejects_bad_waypoints(bad: np.ndarray) -> None:
    with pytest.raises(FlightError, match="waypoints_m"):
        simulate(bad)


def test_bad_commands_raise_naming_the_field() -> None:
    s = FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], 0.0))
    with pytest.raises(FlightError, match="duration_s"):
        s.step_line([0, 0, 0], [1, 0, 0], -1.0)
    with pytest.raises(FlightError, match="p_to"):
        s.step_line([0, 0, 0], [1, np.inf, 0], 1.0)
    with pytest.raises(FlightError, match="radius_m"):
        s.step_orbit([0, 0, 0], 0.0, True, 1.0)
    with pytest.raises(FlightError, match="dt_s"):
        FlightSim(TWIN_STRATOS, AircraftState.initial([0.0, 0.0, 500.0], 0.0), dt_s=0.0)
    with pytest.raises(FlightError, match="pos_m"):
        AircraftState.initial([0.0, 0.0], 0.0)


def test_trajectory_energy_and_mission_time() -> None:
    wp = np.array([[0.0, 0.0, 500.0], [22000.0, 0.0, 500.0]])
    tr = simulate(wp, t0_s=100.0, record_dt_s=1.0)
    assert tr.t_s[0] == 100.0
    assert tr.ft_s == pytest.approx(1000.0, abs=0.1)
    assert tr.energy_wh == pytest.approx(float(tr.power_w[0]) * tr.ft_s / 3600.0, rel=1e-6)


def test_state0_and_step_waypoints_match_simulate() -> None:
    from shared.flight import PolylineTracker

    wp = np.array([[0.0, 0.0, 800.0], [3000.0, 1000.0, 850.0], [5000.0, -1000.0, 900.0]])
    st0 = AircraftState.initial([-200.0, -300.0, 790.0], 1.0, t_s=5.0)
    tr = simulate(wp, state0=st0)
    sim = FlightSim(TWIN_STRATOS, st0)
    sim.step_waypoints(PolylineTracker(wp, TWIN_STRATOS.l1_m, 25.0), 10_000.0)
    np.testing.assert_allclose(sim.state.pos_m, tr.pos_m[-1], atol=1e-9)
    assert tr.t_s[0] == 5.0 and tr.reached_goal
