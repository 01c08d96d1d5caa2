"""Eq. (5.9) plant and the wind triangle eq. (2.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from shared.flight import TWIN_STRATOS, AircraftState, FlightError
from shared.flight.model import derivatives, ground_speed, ground_speed_array, rk4_step

G = 9.80665


@settings(max_examples=200, deadline=None, derandomize=True)
@given(va=st.floats(15.0, 30.0), chi=st.floats(0.0, 2 * math.pi), gamma=st.floats(-0.2, 0.2),
       we=st.floats(-12.0, 12.0), wn=st.floats(-12.0, 12.0), wu=st.floats(-1.0, 1.0))
def test_wind_triangle_closes(va: float, chi: float, gamma: float, we: float, wn: float,
                              wu: float) -> None:
    """eq. (2.2): |v_g d - w| = v_a along the inertial direction (chi, gamma)."""
    vg, psi = ground_speed(va, chi, gamma, we, wn, wu)
    assume(vg > 0.6)                   # below the floor the triangle has no solution
    d = np.array([math.sin(chi) * math.cos(gamma), math.cos(chi) * math.cos(gamma),
                  math.sin(gamma)])
    air = vg * d - np.array([we, wn, wu])
    assert np.linalg.norm(air) == pytest.approx(va, rel=1e-9)
    assert psi == pytest.approx(math.atan2(air[0], air[1]), abs=1e-9)
    assert ground_speed_array(np.array([va]), np.array([chi]), np.array([gamma]),
                              np.array([[we, wn, wu]]))[0] == pytest.approx(vg)


def test_ground_speed_floor_when_wind_exceeds_airspeed() -> None:
    vg, _ = ground_speed(10.0, 0.0, 0.0, 0.0, -30.0, 0.0)
    assert vg == pytest.approx(0.5)


def _run(s, n: int, h_cmd: float, chi_cmd: float, dt: float = 0.05):
    for _ in range(n):
        s = rk4_step(s, dt, h_cmd, chi_cmd, 22.0, 0.0, 0.0, 0.0, TWIN_STRATOS)
    return s


def test_steady_turn_at_roll_limit_has_coordinated_turn_rate() -> None:
    s0 = AircraftState.initial([0.0, 0.0, 500.0], 0.0).as_tuple()
    s = _run(s0, 200, 500.0, 3.0)      # far course command: roll saturates at pi/30
    assert s[6] == pytest.approx(TWIN_STRATOS.phi_max_rad, abs=1e-4)
    d = derivatives(s, 500.0, s[3] + 1.0, 22.0, 0.0, 0.0, 0.0, TWIN_STRATOS)
    assert d[3] == pytest.approx(G * math.tan(math.pi / 30) / 22.0, rel=1e-6)


def test_climb_and_descent_respect_tab_5_3_limits() -> None:
    """The plant clamps gamma^c to the profile: climb at pi/90, dive at pi/12 (Tab. 5.3)."""
    s0 = AircraftState.initial([0.0, 0.0, 500.0], 0.0).as_tuple()
    up = _run(s0, 200, 2000.0, 0.0)
    assert up[4] == pytest.approx(math.pi / 90, abs=1e-6)
    assert up[4] == pytest.approx(TWIN_STRATOS.climb_max_rad, abs=1e-6)
    down = _run(s0, 200, 0.0, 0.0)
    assert down[4] == pytest.approx(-math.pi / 12, abs=1e-6)
    assert down[4] == pytest.approx(-TWIN_STRATOS.descent_max_rad, abs=1e-6)
    settle = _run(s0, 400, 510.0, 0.0)
    assert settle[2] == pytest.approx(510.0, abs=0.05)


def test_airspeed_is_held_with_b_va_zero() -> None:
    s0 = AircraftState.initial([0.0, 0.0, 500.0], 0.0, va_mps=20.0).as_tuple()
    assert _run(s0, 100, 500.0, 0.0)[5] == 20.0


def test_rk4_converges_at_fourth_order() -> None:
    s0 = AircraftState.initial([0.0, 0.0, 500.0], 0.0).as_tuple()
    s0 = (*s0[:6], 0.02, 0.0)          # a small initial bank: smooth dynamics, no saturation
    ref = _run(s0, 800, 500.0, 0.01, dt=0.0125)
    e1 = math.dist(ref[:2], _run(s0, 100, 500.0, 0.01, dt=0.1)[:2])
    e2 = math.dist(ref[:2], _run(s0, 200, 500.0, 0.01, dt=0.05)[:2])
    assert e2 < e1 / 8.0


def test_state_validation() -> None:
    with pytest.raises(FlightError, match="va_mps"):
        AircraftState.initial([0, 0, 0], 0.0, va_mps=-1.0)
    with pytest.raises(FlightError, match="chi_rad"):
        AircraftState.initial([0, 0, 0], float("nan"))
