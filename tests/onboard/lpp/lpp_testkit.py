"""The LPP test world (imported by name, so it never clashes with other conftest modules): a small synthetic world (own terrain array, one NFZ, a walled-in
pocket for unsolvable queries) and the real Tatra scenario when the SRTM tile is present."""

from __future__ import annotations

import math

import numpy as np
from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, NoFlyZone, Terrain

#: a reachable query over / around the hill (map metres, AMSL, heading rad clockwise from north)
START = np.array([2000.0, 7500.0, 1200.0, math.pi / 2])
GOAL = np.array([18000.0, 7500.0, 1300.0, math.pi / 2])
#: a goal inside the pocket walled by four full-height NFZs (free itself, unreachable)
POCKET_GOAL = np.array([16000.0, 2500.0, 1200.0, 0.0])


def _rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def make_bundle(with_block_on_goal: bool = False) -> MapBundle:
    x = np.arange(0.0, 20001.0, 100.0)
    y = np.arange(0.0, 15001.0, 100.0)
    gx, gy = np.meshgrid(x, y)
    elev = 500.0 + 1500.0 * np.exp(-((gx - 10000.0) ** 2 + (gy - 7500.0) ** 2) / (2 * 2500.0 ** 2))
    terrain = Terrain(x_m=x, y_m=y, elev_m=elev.astype(np.float32), source="test-hill")
    zones = [NoFlyZone("box", "test box", _rect(4000, 9000, 7000, 12000), 0.0, 5000.0)]
    # pocket around POCKET_GOAL: walls 300 m thick, 2 km inner square
    cx, cy, h, t = 16000.0, 2500.0, 1000.0, 300.0
    zones += [
        NoFlyZone("wall-s", "wall S", _rect(cx - h - t, cy - h - t, cx + h + t, cy - h), 0.0, 5000.0),
        NoFlyZone("wall-n", "wall N", _rect(cx - h - t, cy + h, cx + h + t, cy + h + t), 0.0, 5000.0),
        NoFlyZone("wall-w", "wall W", _rect(cx - h - t, cy - h, cx - h, cy + h), 0.0, 5000.0),
        NoFlyZone("wall-e", "wall E", _rect(cx + h, cy - h, cx + h + t, cy + h), 0.0, 5000.0),
    ]
    if with_block_on_goal:
        zones.append(NoFlyZone("on-goal", "covers GOAL", _rect(17000, 6500, 19000, 8500), 0.0, 5000.0))
    frame = LocalFrame(49.0, 19.0, 0.0)
    return MapBundle(frame=frame, box=(49.0, 19.0, 49.13, 19.27), terrain=terrain,
                     airspace=Airspace(tuple(zones)), margin_h_m=100.0, margin_v_m=100.0)
