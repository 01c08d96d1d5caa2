from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp import LppError, PlannerConfig, PlannerName
from onboard.lpp.problem import LocalProblem


def test_defaults_are_inside_their_declared_ranges() -> None:
    cfg = PlannerConfig()
    for name, (lo, hi, default, doc) in PlannerConfig.ranges().items():
        assert lo <= getattr(cfg, name) <= hi, name
        assert doc
    # Tab. 5.13 / 5.17 values
    assert cfg.goal_bias == 0.3 and cfg.goal_tolerance_m == 10.0 and cfg.rewire_radius_m == 1000.0
    assert cfg.waypoint_spacing_m == 100.0


@pytest.mark.parametrize("field,value", [
    ("goal_bias", 1.5), ("goal_bias", -0.1), ("max_connection_distance_m", 10.0),
    ("goal_tolerance_m", 0.0), ("verify_step_m", math.nan), ("chunk_s", math.inf),
    ("max_candidates", 0), ("max_candidates", 2.5), ("seed", -1), ("goal_bias", "0.3"),
])
def test_out_of_range_values_raise_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(LppError, match=field):
        PlannerConfig(**{field: value})  # type: ignore[arg-type]


def test_bool_fields_reject_non_bools() -> None:
    with pytest.raises(LppError, match="simplify_ompl"):
        PlannerConfig(simplify_ompl=1)  # type: ignore[arg-type]


def test_unknown_planner_name_raises_listing_the_choices() -> None:
    with pytest.raises(LppError, match="planner: unknown planner name 'prm'.*rrtstar"):
        PlannerConfig(planner="prm")  # type: ignore[arg-type]
    assert PlannerConfig(planner="RRTstar").planner is PlannerName.RRTSTAR  # type: ignore[arg-type]


def test_from_mapping_rejects_unknown_keys_and_round_trips() -> None:
    cfg = PlannerConfig(planner=PlannerName.BITSTAR, goal_bias=0.1)
    assert PlannerConfig.from_mapping(cfg.to_dict()) == cfg
    with pytest.raises(LppError, match="ball_radius"):
        PlannerConfig.from_mapping({"ball_radius": 3})


@pytest.mark.parametrize("budget", [0.0, -1.0, math.nan, math.inf, True])
def test_budget_must_be_positive_and_finite(budget: float) -> None:
    with pytest.raises(LppError, match="budget_s"):
        LocalProblem([0, 0, 1000, 0], [5000, 0, 1000, 0], budget)


@pytest.mark.parametrize("pose", [[0, 0, math.nan, 0], [0, math.inf, 1000, 0], [0, 0, 1000],
                                  "abc", [0, 0, 1000, 0, 1]])
def test_bad_poses_raise_naming_start(pose: object) -> None:
    with pytest.raises(LppError, match="start"):
        LocalProblem(pose, [5000, 0, 1000, 0])  # type: ignore[arg-type]
