"""The human-expert reference (gcs/gpp/expert.py): lanes cover the area, spacing, MIL NCOL."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.gpp.build import build_map, point_to_map
from gcs.gpp.errors import GppError
from gcs.gpp.expert import climb_loiters, expert_path, fly_expert, lawnmower_lanes
from gcs.gpp.scenario import load_scenario


def test_lanes_cover_the_disc_at_the_spacing() -> None:
    c, r, s = np.array([1000.0, -500.0]), 3000.0, 1500.0
    lanes = lawnmower_lanes(c, r, s, math.pi / 2)            # east-west lanes
    assert lanes.shape == (4, 2, 2)
    ys = lanes[:, 0, 1]
    assert np.allclose(np.diff(np.sort(ys)), s)             # the scenario's spacing
    assert np.allclose(lanes[:, 0, 1], lanes[:, 1, 1])      # each lane along the heading
    # every lane ends on the circle, and directions alternate
    assert np.allclose(np.linalg.norm(lanes.reshape(-1, 2) - c, axis=1), r)
    dx = lanes[:, 1, 0] - lanes[:, 0, 0]
    assert np.all(np.sign(dx[:-1]) == -np.sign(dx[1:]))
    # every point of the disc is within s / 2 (+ the chord's shortening) of a lane
    rng = np.random.default_rng(3)
    pts = c + r * np.sqrt(rng.random(2000))[:, None] * np.stack(
        [np.cos(a := rng.random(2000) * 2 * np.pi), np.sin(a)], axis=1)
    d = np.min(np.abs(pts[:, 1, None] - ys[None, :]), axis=1)
    assert d.max() <= s / 2 + 1e-6 + (r - 2 * s * 0.75)     # outer band: 750 m beside the lanes
    with pytest.raises(GppError, match="lane_spacing_m"):
        lawnmower_lanes(c, r, 0.0, 0.0)


def test_loiter_inserted_only_where_the_climb_does_not_fit() -> None:
    w = np.array([[0, 0, 500.0], [3000, 0, 900.0], [20000, 0, 900.0], [21000, 0, 700.0]])
    out = climb_loiters(w, 750.0, math.pi / 90, math.pi / 12)
    assert np.allclose(out[0], w[0]) and np.allclose(out[-1], w[-1])
    loiter = out[1:-3]
    assert len(loiter) % 24 == 0 and len(loiter) >= 24
    # the loiter circles the start's side circle and climbs at most 2 deg x 0.9
    step = np.linalg.norm(np.diff(out[:len(loiter) + 1, :2], axis=0), axis=1)
    dz = np.diff(out[:len(loiter) + 1, 2])
    assert np.all(dz <= np.tan(math.pi / 90) * 0.9 * step + 1e-6)
    # what remains of the climb fits the 3 km leg; the 200 m descent over 1 km needs no loiter
    assert out[len(loiter), 2] >= 900 - np.tan(math.pi / 90) * 0.9 * 3000 - 1e-6
    assert np.allclose(out[-3:], w[1:])


def test_zywiec_expert_is_independent_of_the_optimizer_and_flown_in_mil(srtm_tile_dir) -> None:
    sc = load_scenario("zywiec")
    built = build_map(sc, srtm_tile_dir)
    p = expert_path(sc, built)
    centre = point_to_map(sc.pollution.center, built.bundle.frame)[:2]
    assert np.allclose(p.center_m, centre)                  # the predicted peak, not an optimum
    assert len(p.lanes_m) == 4 and p.lane_spacing_m == 1500.0
    assert np.allclose(p.base_m[1:-1, 2], 900.0)
    f = fly_expert(sc, built, p)
    m = f.mil
    assert m.reached_goal and f.to_dict()["lanes"] == 4
    assert isinstance(m.ncol, int) and m.ncol >= 0          # reported, as Tab. 5.25 does
    assert m.ft_s > 0 and m.len_m > 4 * 2 * 1984.0           # at least the lanes
    assert f.to_dict()["passed"] == (m.ncol == 0 and m.ft_s <= m.ft_bound_s)
