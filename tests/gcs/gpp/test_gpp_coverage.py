"""Measurement polygon and its zigzag coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.gpp.coverage import MeasurementPolygon
from gcs.gpp.errors import GppError
from shared.flight import TWIN_STRATOS_ENVELOPE
from shared.flight.dubins import dubins_path_through

R = TWIN_STRATOS_ENVELOPE.r_min_m


def _inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    # convex polygon, counter/clockwise agnostic
    a, b = poly, np.roll(poly, -1, axis=0)
    cross = (b[:, 0] - a[:, 0])[None] * (pts[:, 1, None] - a[None, :, 1]) - \
        (b[:, 1] - a[:, 1])[None] * (pts[:, 0, None] - a[None, :, 0])
    return np.all(cross <= 1e-6, axis=1) | np.all(cross >= -1e-6, axis=1)


@pytest.mark.parametrize("heading_deg, n_lanes", [(0.0, 6), (90.0, 6), (30.0, 5)])
def test_lanes_cover_the_polygon_inside_it(heading_deg: float, n_lanes: int) -> None:
    m = MeasurementPolygon(3000.0, 8, 700.0, 1000.0, math.radians(heading_deg))
    m.check_fits(R)
    lanes = m.lanes()
    assert lanes.shape[0] == n_lanes      # floor(width across the lanes / spacing)
    assert np.all(_inside(m.vertices(), lanes.reshape(-1, 2)))
    d = lanes[:, 1] - lanes[:, 0]
    chi = np.arctan2(d[:, 0], d[:, 1])
    # alternate directions along the lane heading
    assert np.allclose(np.cos(chi - math.radians(heading_deg)), [(-1) ** j for j in range(n_lanes)],
                       atol=1e-9)
    across = np.array([math.cos(math.radians(heading_deg)), -math.sin(math.radians(heading_deg))])
    off = lanes[:, 0] @ across
    assert np.allclose(np.diff(off), 1000.0)


def test_four_variants_fly_the_same_lanes_and_are_flyable() -> None:
    m = MeasurementPolygon(3000.0, 8, 700.0, 1000.0)
    base = {tuple(np.round(p, 6)) for p in m.lanes().reshape(-1, 2)}
    for v in range(4):
        poses = m.lane_poses(v)
        assert {tuple(np.round(p, 6)) for p in poses[:, :2]} == base
        assert np.all(poses[:, 2] == 700.0)
        path = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 50.0)
        assert np.allclose(path[:, 2], 700.0)
    assert not np.allclose(m.lane_poses(0)[0], m.lane_poses(1)[0])


def test_a_polygon_that_cannot_fit_the_turn_radius_is_rejected() -> None:
    with pytest.raises(GppError, match=r"measurement.lane_spacing_m: 500.0 is below 2 x"):
        MeasurementPolygon(3000.0, 8, 700.0, 500.0).check_fits(R)
    with pytest.raises(GppError, match=r"measurement.radius_m: 800.0 is too small"):
        MeasurementPolygon(800.0, 8, 700.0, 1000.0).check_fits(R)
