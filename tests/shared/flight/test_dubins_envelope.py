"""Envelope: the Twin Stratos constraints (Tab. 5.3) and validation of bad input."""

from __future__ import annotations

import dataclasses
import math

import pytest

from shared.flight.envelope import G0_MPS2, TWIN_STRATOS_ENVELOPE, Envelope
from shared.flight.errors import FlightError


def test_twin_stratos_matches_thesis() -> None:
    env = TWIN_STRATOS_ENVELOPE
    # R = v^2 / (g tan phi) = 22^2 / (9.80665 tan(pi/30)); the thesis quotes 469 m (and 470 m)
    assert env.r_min_m == pytest.approx(22.0**2 / (G0_MPS2 * math.tan(math.pi / 30)), rel=1e-15)
    assert 469.0 <= env.r_min_m <= 470.0
    assert env.gamma_min_rad == -math.pi / 90
    assert env.gamma_max_rad == math.pi / 12
    assert env.tan_gamma_max == pytest.approx(math.tan(math.pi / 12))
    assert env.tan_gamma_min_abs == pytest.approx(math.tan(math.pi / 90))


def test_from_airspeed_formula() -> None:
    env = Envelope.from_airspeed(30.0, math.radians(30), -0.1, 0.2)
    assert env.r_min_m == pytest.approx(900.0 / (G0_MPS2 * math.tan(math.radians(30))))
    assert (env.gamma_min_rad, env.gamma_max_rad) == (-0.1, 0.2)


def test_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        TWIN_STRATOS_ENVELOPE.r_min_m = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("r", [0.0, -5.0, math.nan, math.inf, -math.inf])
def test_bad_radius(r: float) -> None:
    with pytest.raises(FlightError, match="r_min_m") as ei:
        Envelope(r, -0.1, 0.1)
    assert repr(r) in str(ei.value) or str(r) in str(ei.value)


@pytest.mark.parametrize(
    ("gmin", "gmax", "field"),
    [
        (0.1, 0.1, "gamma range is empty"),
        (0.2, 0.1, "gamma range is empty"),
        (0.05, 0.1, "gamma_min_rad"),
        (-0.1, -0.05, "gamma_max_rad"),
        (-0.1, 0.0, "gamma_max_rad"),
        (0.0, 0.1, "gamma_min_rad"),
        (-2.0, 0.1, "gamma_min_rad"),
        (-0.1, 1.6, "gamma_max_rad"),
        (math.nan, 0.1, "gamma_min_rad"),
        (-0.1, math.inf, "gamma_max_rad"),
    ],
)
def test_bad_gamma(gmin: float, gmax: float, field: str) -> None:
    with pytest.raises(FlightError, match=field):
        Envelope(469.0, gmin, gmax)


def test_bad_types_and_airspeed() -> None:
    with pytest.raises(FlightError, match="r_min_m"):
        Envelope("wide", -0.1, 0.1)  # type: ignore[arg-type]
    with pytest.raises(FlightError, match="va_mps"):
        Envelope.from_airspeed(0.0, 0.1, -0.1, 0.1)
    with pytest.raises(FlightError, match="phi_max_rad"):
        Envelope.from_airspeed(22.0, math.pi / 2, -0.1, 0.1)
    with pytest.raises(FlightError, match="phi_max_rad"):
        Envelope.from_airspeed(22.0, 0.0, -0.1, 0.1)
