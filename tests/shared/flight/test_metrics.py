"""Metrics of section 5.2 and the flight-time bounds of 5.6.5 / eq. (5.11)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shared.flight import TWIN_STRATOS, FlightError
from shared.flight.metrics import (eee_path_wh, ft_bound_eq511_s, ft_bound_s, ft_s, len_m, ncol,
                                   npts, smoo)


def test_len_and_npts() -> None:
    w = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 12.0]])
    assert len_m(w) == pytest.approx(17.0)
    assert npts(w) == 3


def test_smoo_reference_shapes_of_fig_5_2() -> None:
    straight = np.array([[k * 100.0, 0.0, 500.0] for k in range(10)])
    assert smoo(straight) == pytest.approx(1.0)
    # constant pi/2 turns: a staircase
    stairs = [[0.0, 0.0, 0.0]]
    for k in range(9):
        dx, dy = ((100.0, 0.0) if k % 2 == 0 else (0.0, 100.0))
        stairs.append([stairs[-1][0] + dx, stairs[-1][1] + dy, 0.0])
    assert smoo(np.array(stairs)) == pytest.approx(0.5)
    # reversals: 9 overlapping segments back and forth
    zigzag = np.array([[100.0 * (k % 2), 0.0, 0.0] for k in range(10)])
    assert smoo(zigzag) == pytest.approx(0.0)


def test_smoo_is_3d_and_ignores_duplicates() -> None:
    w = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 0.0, 100.0]])
    assert smoo(w) == pytest.approx(0.5)


def test_thesis_ft_bounds_5_6_5() -> None:
    """Tabs. 5.18, 5.20, 5.22: the original thesis poses and safety multipliers."""
    s1, g1 = (12000.0, 2500.0, 2100.0), (770.0, 3300.0, 1900.0)
    assert round(ft_bound_s(s1, g1, 2.0)) == 1024                     # AdaptiveLPP1
    s2, g2 = (3850.0, 4800.0, 5300.0), (22750.0, 6850.0, 5500.0)
    assert round(ft_bound_s(s2, g2, 6.0)) == 5185                     # AdaptiveLPP2
    assert round(ft_bound_s(s1, g1, 3.0)) == 1535                     # AdaptiveLPP3
    # the SPEC's adapted LPP2 poses (z lowered by 3400 m) give the same bound
    assert round(ft_bound_s((3850, 4800, 1900), (22750, 6850, 2100), 6.0)) == 5185


def test_ft_bound_eq_5_11() -> None:
    w = np.array([[0.0, 0.0, 1000.0], [3000.0, 4000.0, 1000.0]])
    assert ft_bound_eq511_s(w, 2.0) == pytest.approx(2.0 * 5000.0 / 22.0)
    climb = np.array([[0.0, 0.0, 1000.0], [1000.0, 0.0, 1100.0]])
    assert ft_bound_eq511_s(climb, 1.0) == pytest.approx(
        (1000.0 + 100.0 / math.sin(math.pi / 90)) / 22.0)
    descent = np.array([[0.0, 0.0, 1100.0], [1000.0, 0.0, 1000.0]])
    assert ft_bound_eq511_s(descent, 1.0) == pytest.approx(
        (1000.0 + 100.0 / math.sin(math.pi / 12)) / 22.0)
    # the limits and the airspeed come from the aircraft profile
    other = dataclasses.replace(TWIN_STRATOS, gamma_max_rad=0.1, gamma_min_rad=-0.2,
                                va_cmd_mps=20.0)
    assert ft_bound_eq511_s(climb, 1.0, other) == pytest.approx(
        (1000.0 + 100.0 / math.sin(0.1)) / 20.0)
    assert ft_bound_eq511_s(descent, 1.0, other) == pytest.approx(
        (1000.0 + 100.0 / math.sin(0.2)) / 20.0)
    with pytest.raises(FlightError, match="params"):
        ft_bound_eq511_s(climb, 1.0, 22.0)  # type: ignore[arg-type]


class CountBelow:
    """Obstacle map double: everything below z = 500 m collides."""

    def count_collisions(self, points: np.ndarray) -> int:
        return int(np.sum(np.asarray(points)[:, 2] < 500.0))


def test_ncol_and_ft() -> None:
    w = np.array([[0.0, 0.0, 400.0], [1.0, 0.0, 600.0], [2.0, 0.0, 450.0]])
    assert ncol(w, CountBelow()) == 2
    assert ft_s(np.array([10.0, 11.0, 25.5])) == pytest.approx(15.5)
    with pytest.raises(FlightError, match="obstacles"):
        ncol(w, object())  # type: ignore[arg-type]


def test_eee_path_matches_cruise_power() -> None:
    w = np.array([[0.0, 0.0, 500.0], [22000.0, 0.0, 500.0]])        # 1000 s of cruise
    assert eee_path_wh(w) == pytest.approx(103.6 * 1000.0 / 3600.0, rel=0.02)


@pytest.mark.parametrize("bad", [np.zeros((1, 3)), np.array([[0, 0, 0], [1, 2, np.inf]]),
                                 np.zeros((4, 2))])
def test_bad_paths_raise_naming_the_field(bad: np.ndarray) -> None:
    for f in (len_m, smoo, npts):
        with pytest.raises(FlightError, match="pos_m"):
            f(bad)


def test_bad_bounds_raise() -> None:
    with pytest.raises(FlightError, match="s_m"):
        ft_bound_s((0, 0, 0), (1, 0, 0), 0.0)
    with pytest.raises(FlightError, match="finite"):
        ft_bound_s((0, 0, 0), (np.nan, 0, 0), 2.0)
