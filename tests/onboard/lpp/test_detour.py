"""Detours for steep goals (onboard.lpp.detour): chains of the required length that lose the
height along the way, and the AdaptiveLPP1 query after the goal change they exist for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp import PlannerConfig, PlannerStatus, plan_local
from shared import scenarios
from onboard.lpp.detour import LENGTH_SLACK, detour_chains, required_length_m
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared.flight import TWIN_STRATOS_ENVELOPE as ENV
from shared.flight.dubins import dubins_airplane_path

START = np.array([3000.0, 3000.0, 2200.0, math.pi / 2])
STEEP_GOAL = np.array([6000.0, 2000.0, 1900.0, math.pi / 2])     # 300 m down in 3.2 km


def test_chains_have_the_required_length_and_descend_at_the_limit_without_helices(world) -> None:
    grid = world.grid(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    l_req = required_length_m(START, STEEP_GOAL, ENV)
    assert l_req == pytest.approx(300.0 / math.tan(-ENV.gamma_min_rad))
    chains = detour_chains(START, STEEP_GOAL, ENV, grid, max_chains=6)
    assert 2 <= len(chains) <= 6
    for c in chains:
        np.testing.assert_array_equal(c[0], START)
        np.testing.assert_array_equal(c[-1], STEEP_GOAL)
        legs = [dubins_airplane_path(c[i], c[i + 1], ENV) for i in range(2)]
        assert {p.case for p in legs} == {"low"}                    # no helix, no extra arc
        total = sum(p.length_m for p in legs)
        assert total == pytest.approx(l_req * (1.0 + LENGTH_SLACK), rel=0.02)
        for p in legs:
            assert ENV.gamma_min_rad <= p.gamma_rad < 0.0
        assert np.all(grid.is_valid_many(np.vstack([p.sample(50.0)[:, :3] for p in legs])))
    vias = np.array([c[1, :2] for c in chains])
    assert np.ptp(vias[:, 0]) > 1000.0 or np.ptp(vias[:, 1]) > 1000.0   # spread, not neighbours


def test_no_chains_for_a_goal_a_straight_glide_reaches(world) -> None:
    grid = world.grid(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    gentle = np.array([12000.0, 3000.0, 2000.0, math.pi / 2])      # 200 m down in 9 km
    assert detour_chains(START, gentle, ENV, grid) == []
    assert detour_chains(START, STEEP_GOAL, ENV, grid, max_chains=0) == []


@pytest.mark.srtm
def test_adaptive_lpp1_after_the_goal_change_flies_the_shortest_descent(srtm_tile_dir) -> None:  # type: ignore[no-untyped-def]
    """Issue 8: the query the daemon made 300 s into AdaptiveLPP1 (e2e seed 3, heading away
    from a goal 425 m lower and 4.5 km off). Without detours, in-process at 0.95 s: 20 seeds
    gave 12.2-18.1 km, 4 of them over 15.5 km (FT over the 1024 s bound); with them 20/20
    within 12184-12308 m, l_req 12183 m."""
    sc = scenarios.load("adaptive_lpp1")
    world = PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir))
    start = np.array([5787.545, 2305.506, 2025.44, math.radians(257.515)])
    goal = np.array([8700.0, 5700.0, 1600.0, math.pi / 4])
    l_req = required_length_m(start, goal, ENV)
    for seed in (1, 2, 3):
        r = plan_local(LocalProblem(start, goal, 0.95), PlannerConfig(seed=seed), world=world)
        assert r.status is PlannerStatus.EXACT, r.reason
        assert r.metrics.len_m <= 1.05 * l_req, (seed, r.metrics.len_m, l_req)
        assert world.obstacle_map.count_collisions(r.waypoints[:, :3]) == 0
