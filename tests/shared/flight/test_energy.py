"""Power and EEE of Twin Stratos (4.12, 4.13, 5.5, 5.6, 5.7.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.flight import TWIN_STRATOS, AircraftParams, FlightError
from shared.flight.energy import eee_wh, isa_density_kg_m3, power_required_w


class ConstantWind:
    def __init__(self, v: tuple[float, float, float]) -> None:
        self.v = np.asarray(v, dtype=float)

    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray:
        return np.tile(self.v, (len(points), 1))


def test_isa_density() -> None:
    assert isa_density_kg_m3(0.0) == pytest.approx(1.225)
    assert isa_density_kg_m3(5000.0) == pytest.approx(0.736, abs=0.002)   # Tab. 5.1: 0.738


def test_cruise_power_calibrated_to_thesis_eee_per_ft() -> None:
    """The thesis' EEE / FT is about 104 W for Twin Stratos cruising at 22 m/s."""
    p = float(power_required_w(22.0, 500.0, 0.0))
    assert 100.0 <= p <= 110.0


def test_power_grows_with_climb_bank_and_altitude() -> None:
    level = float(power_required_w(22.0, 500.0))
    climb = float(power_required_w(22.0, 500.0, math.radians(5.0)))
    weight = TWIN_STRATOS.mass_kg * 9.80665
    assert climb - level == pytest.approx(
        weight * 22.0 * math.sin(math.radians(5.0)) / TWIN_STRATOS.eta_prop, rel=0.01)
    assert float(power_required_w(22.0, 500.0, 0.0, phi_rad=math.pi / 30)) > level
    assert float(power_required_w(22.0, 4000.0)) != level


def test_descent_does_not_regenerate_by_default() -> None:
    p = float(power_required_w(22.0, 500.0, -0.3))
    assert p == pytest.approx(TWIN_STRATOS.p_ctrl_w)
    regen = AircraftParams(regen_fraction=0.5)
    assert float(power_required_w(22.0, 500.0, -0.3, regen)) < regen.p_ctrl_w


def test_power_is_vectorised() -> None:
    p = power_required_w(np.array([20.0, 22.0, 25.0]), np.array([500.0, 500.0, 500.0]))
    assert p.shape == (3,)
    # 22 m/s is close to the minimum-power speed of this polar
    assert p[1] < p[2]


def test_eee_uses_ground_speed_with_wind() -> None:
    w = np.array([[0.0, 0.0, 500.0], [0.0, 22000.0, 500.0]])
    calm = eee_wh(w)
    assert calm == pytest.approx(float(power_required_w(22.0, 500.0)) * 1000.0 / 3600.0)
    head = eee_wh(w, wind=ConstantWind((0.0, -11.0, 0.0)))
    tail = eee_wh(w, wind=ConstantWind((0.0, 11.0, 0.0)))
    assert head == pytest.approx(2.0 * calm)                 # v_g = 11 m/s
    assert tail == pytest.approx(calm * 22.0 / 33.0)
    # wind stronger than the airspeed: v_g clamped to a small positive value (5.7.1)
    stuck = eee_wh(w, wind=ConstantWind((0.0, -30.0, 0.0)), vg_min_mps=1.0)
    assert stuck == pytest.approx(calm * 22.0)


def test_bad_inputs_raise() -> None:
    with pytest.raises(FlightError, match="va_mps"):
        power_required_w(0.0, 500.0)
    with pytest.raises(FlightError, match="alt_amsl_m"):
        power_required_w(22.0, np.nan)
    with pytest.raises(FlightError, match="pos_m"):
        eee_wh(np.zeros((1, 3)))
    with pytest.raises(FlightError, match="cd0"):
        AircraftParams(cd0=-0.1)
    with pytest.raises(FlightError, match="l1_m"):
        AircraftParams(l1_m=float("nan"))
