"""Envelope: the Twin Stratos constraints (Tab. 5.3), derived from the aircraft profile, and
validation of bad input."""

from __future__ import annotations

import dataclasses
import math

import pytest

import shared.flight as flight
from shared.flight.envelope import G0_MPS2, TWIN_STRATOS_ENVELOPE, Envelope
from shared.flight.errors import FlightError
from shared.flight.params import TWIN_STRATOS, AircraftParams


def test_twin_stratos_matches_thesis() -> None:
    """Tab. 5.3 / 5.13: climb at most pi/90 ("when ascending"), descend at most pi/12."""
    env = TWIN_STRATOS_ENVELOPE
    # R = v^2 / (g tan phi) = 22^2 / (9.80665 tan(pi/30)); the thesis quotes 469 m (and 470 m)
    assert env.r_min_m == pytest.approx(22.0**2 / (G0_MPS2 * math.tan(math.pi / 30)), rel=1e-15)
    assert 469.0 <= env.r_min_m <= 470.0
    assert env.gamma_min_rad == -math.pi / 12           # steepest descent
    assert env.gamma_max_rad == math.pi / 90            # steepest climb
    assert env.climb_max_rad == math.pi / 90 and env.descent_max_rad == math.pi / 12
    assert env.tan_gamma_max == pytest.approx(math.tan(math.pi / 90))
    assert env.tan_gamma_min_abs == pytest.approx(math.tan(math.pi / 12))


def test_the_envelope_comes_from_the_aircraft_profile() -> None:
    """One source: the planner envelope is the profile's, wherever it is imported from."""
    assert TWIN_STRATOS_ENVELOPE == TWIN_STRATOS.envelope()
    assert flight.TWIN_STRATOS_ENVELOPE is TWIN_STRATOS_ENVELOPE
    assert TWIN_STRATOS_ENVELOPE.r_min_m == TWIN_STRATOS.r_min_m
    assert (TWIN_STRATOS.climb_max_rad, TWIN_STRATOS.descent_max_rad) == (
        TWIN_STRATOS_ENVELOPE.climb_max_rad, TWIN_STRATOS_ENVELOPE.descent_max_rad)
    steep = dataclasses.replace(TWIN_STRATOS, gamma_max_rad=0.1, va_cmd_mps=25.0)
    env = steep.envelope()
    assert env.gamma_max_rad == 0.1 and env.gamma_min_rad == TWIN_STRATOS.gamma_min_rad
    assert env.r_min_m == pytest.approx(25.0**2 / (G0_MPS2 * math.tan(math.pi / 30)))
    # a planner may plan wider turns than the aircraft can fly, never tighter ones
    assert TWIN_STRATOS.envelope(750.0).r_min_m == 750.0
    with pytest.raises(FlightError, match="r_min_m"):
        TWIN_STRATOS.envelope(400.0)
    with pytest.raises(FlightError, match="gamma"):
        AircraftParams(gamma_min_rad=0.1)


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
