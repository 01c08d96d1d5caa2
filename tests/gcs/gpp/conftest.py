"""A small synthetic-terrain scenario the GPP tests build in a fraction of a second."""

from __future__ import annotations

import copy
from typing import Any

import pytest

TINY: dict[str, Any] = {
    "version": 1,
    "id": "TinySynthetic",
    "description": "test scenario on synthetic terrain",
    "map": {
        "box": {"south_deg": 49.65, "west_deg": 19.13, "north_deg": 49.75, "east_deg": 19.28},
        "origin": {"lat_deg": 49.685, "lon_deg": 19.19, "alt_m": 348.0},
        "terrain": {"source": "synthetic", "spacing_m": 200.0, "seed": 4},
        "airspace": {"zones": [{"id": "NFZ-T", "polygon_m": [[3000, 3000], [4500, 3000],
                                                             [4500, 4500], [3000, 4500]],
                                "floor_m": 0.0, "ceiling_m": 2000.0}]},
        "wind": {"model": "constant", "speed_mps": 4.0, "from_deg": 270.0},
    },
    "start": {"x_m": -400.0, "y_m": -200.0, "alt_amsl_m": 518.0, "heading_deg": 225.0},
    "goal": {"x_m": 100.0, "y_m": 200.0, "alt_amsl_m": 544.0, "heading_deg": 45.0},
    "measurement": {"radius_m": 2000.0, "vertices": 8, "alt_amsl_m": 1300.0,
                    "lane_spacing_m": 1200.0},
    "pollution": {"center": {"x_m": 500.0, "y_m": 1000.0, "alt_amsl_m": 1300.0},
                  "rate_per_m": 0.005},
    "margins": {"horizontal_m": 100.0, "vertical_m": 100.0},
    "decision": {"max_waypoints_start": 2, "max_waypoints_goal": 2, "alt_min_m": 600.0,
                 "alt_max_m": 1600.0, "box_margin_m": 200.0},
    "criteria": {"weights": {"obstacle": 0.2, "length": 0.2, "wind": 0.2, "energy": 0.2,
                             "pollution": 0.2},
                 "scaling": {"obstacle": 1000.0, "length": 0.01, "wind": 1.0, "energy": 10.0,
                             "pollution": 100.0},
                 "sample_step_m": 150.0},
    "optimizer": {"algorithm": "aco_r", "seed": 1, "max_cfe": 2000},
}


@pytest.fixture
def tiny_doc() -> dict[str, Any]:
    return copy.deepcopy(TINY)
