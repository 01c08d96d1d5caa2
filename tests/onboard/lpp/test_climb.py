"""Climbs (onboard.lpp.climb): ramp chains of the length a steep climb needs, loiter exits, the
loiter site map; and the AdaptiveLPP1 goal change the right-way-round envelope makes short."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp import PlannerConfig, PlannerStatus, plan_local
from onboard.lpp.climb import (LENGTH_SLACK, LOITER_LEAD_M, LoiterSites, helix_radius_m,
                               loiter_exit, ramp_chains, required_length_m)
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared import scenarios
from shared.flight import TWIN_STRATOS_ENVELOPE as ENV
from shared.flight.dubins import dubins_airplane_path

START = np.array([3000.0, 3000.0, 1000.0, math.pi / 2])
STEEP_GOAL = np.array([6000.0, 2000.0, 1300.0, math.pi / 2])     # 300 m up in 3.2 km


def test_ramps_have_the_required_length_and_climb_at_the_limit_without_helices(world) -> None:  # type: ignore[no-untyped-def]
    grid = world.grid(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    l_req = required_length_m(START, STEEP_GOAL, ENV)
    assert l_req == pytest.approx(300.0 / math.tan(ENV.gamma_max_rad))       # 8.6 km at 2 deg
    chains = ramp_chains(START, STEEP_GOAL, ENV, grid, max_chains=6)
    assert 2 <= len(chains) <= 6
    for c in chains:
        np.testing.assert_array_equal(c[0], START)
        np.testing.assert_array_equal(c[-1], STEEP_GOAL)
        legs = [dubins_airplane_path(c[i], c[i + 1], ENV) for i in range(2)]
        assert {p.case for p in legs} == {"low"}                    # no helix, no extra arc
        total = sum(p.length_m for p in legs)
        assert total == pytest.approx(l_req * (1.0 + LENGTH_SLACK), rel=0.02)
        for p in legs:
            assert 0.0 < p.gamma_rad <= ENV.gamma_max_rad
        assert np.all(grid.is_valid_many(np.vstack([p.sample(50.0)[:, :3] for p in legs])))
    vias = np.array([c[1, :2] for c in chains])
    assert np.ptp(vias[:, 0]) > 1000.0 or np.ptp(vias[:, 1]) > 1000.0   # spread, not neighbours


def test_no_ramps_for_a_goal_a_straight_path_reaches(world) -> None:  # type: ignore[no-untyped-def]
    grid = world.grid(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    gentle = np.array([12000.0, 3000.0, 1250.0, math.pi / 2])       # 250 m up in 9 km
    assert ramp_chains(START, gentle, ENV, grid) == []
    assert ramp_chains(START, STEEP_GOAL, ENV, grid, max_chains=0) == []
    # a 300 m descent in 3.2 km is within the 15 deg descent limit: not steep either
    assert ramp_chains(STEEP_GOAL, START, ENV, grid) == []


@pytest.mark.parametrize("side", [1, -1])
def test_a_loiter_exit_gives_a_helix_beside_the_entry(side: int) -> None:
    entry = np.array([0.0, 0.0, 1000.0, 0.0])                       # heading north
    for dz in (250.0, 600.0):
        leg = dubins_airplane_path(entry, loiter_exit(entry, dz, side, ENV.r_min_m), ENV)
        assert leg.case == "high" and leg.segments[0].kind == "helix"
        assert leg.gamma_rad == pytest.approx(ENV.gamma_max_rad)
        assert leg.length_2d_m == pytest.approx(dz / ENV.tan_gamma_max, rel=1e-6)
        r = helix_radius_m(dz, ENV.tan_gamma_max, ENV.r_min_m)
        assert leg.segments[0].radius_m == pytest.approx(r, rel=1e-6)
        x = leg.sample(25.0)[:, 0]
        assert side * x.max() if side > 0 else -x.min() == pytest.approx(2 * r, rel=0.02)
        assert np.all(side * x >= -1.0)                          # on the side asked for
    assert math.isnan(helix_radius_m(50.0, ENV.tan_gamma_max, ENV.r_min_m))   # under one turn


#: still air keeps its old loiter geometry (bench/lpp.py's figures), whose right-hand loiters
#: the solver flies on the left at most headings: for a right-hand loiter the car path is one
#: right arc, which LSR (0, 0, arc) ties with RSR (arc, 0, 0); the Dubins airplane solver takes
#: the first word of the tie and puts the climb helix on its first circle, the left one
STILL_AIR_SIDE = pytest.mark.xfail(strict=True, reason="issue 21: still-air loiters keep the "
                                   "tie (lead 0); fixing it changes bench/lpp.py's figures")


@pytest.mark.parametrize("side,lead_m", [(1, LOITER_LEAD_M), (-1, LOITER_LEAD_M),
                                         pytest.param(1, 0.0, marks=STILL_AIR_SIDE)])
@pytest.mark.parametrize("r_min_m", [ENV.r_min_m, 1350.0])
def test_a_loiter_climbs_on_its_side_at_any_heading(side: int, r_min_m: float,
                                                     lead_m: float) -> None:
    """With the lead straight after its exit arc (the loiters planned in wind) the helix turns
    on the side asked for; the site screen (`LoiterSites.clear`) checks that side's circle."""
    from onboard.lpp.profile import _whole_turns
    from shared.flight import Envelope

    env = Envelope(r_min_m, ENV.gamma_min_rad, ENV.gamma_max_rad)
    for chi in (0.3, 1.0, 2.5, 4.0):
        entry = np.array([0.0, 0.0, 1000.0, chi])
        for dz in (600.0, _whole_turns(600.0, env.tan_gamma_max, env, lead_m)):
            ex = loiter_exit(entry, dz, side, r_min_m, lead_m=lead_m)
            leg = dubins_airplane_path(entry, ex, env)
            assert leg.case == "high" and leg.segments[0].kind == "helix"
            assert leg.segments[0].radius_m == pytest.approx(
                helix_radius_m(dz, env.tan_gamma_max, r_min_m, lead_m=lead_m), rel=1e-6)
            heading = np.unwrap(leg.sample(25.0)[:, 3])
            assert side * (heading[-1] - heading[0]) > 0.0


def test_loiter_sites_see_the_hill_and_the_box(world) -> None:  # type: ignore[no-untyped-def]
    grid = world.grid(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    sites = LoiterSites(grid, ENV.r_min_m)
    r = ENV.r_min_m
    # the hill (top 2000 m at (10000, 7500)): a circle round it must clear it, one far off not
    assert sites.floor_at_m(10000.0, 7500.0 + r, r) > 1900.0
    assert sites.floor_at_m(3000.0, 2000.0, r) < 700.0
    assert sites.floor_at_m(3000.0, 2000.0, 2.0 * r) >= sites.floor_at_m(3000.0, 2000.0, r) - 1e-9
    assert sites.floor_at_m(100.0, 7500.0, r) == math.inf           # the circle leaves the box
    assert sites.floor_at_m(5500.0, 10500.0, r) > 5000.0            # above the NFZ top only
    # entries: a climb from the valley start towards a goal behind the hill finds clear sites
    start = np.array([2000.0, 2000.0, 1200.0, 0.0])
    goal = np.array([18000.0, 13000.0, 2300.0, 0.0])
    entries = sites.entries(start, goal, ENV.tan_gamma_max * 0.98, 3)
    assert 2 <= len(entries) <= 6
    for e in entries:
        assert e[4] in (1.0, -1.0)
        centre = e[:2] + e[4] * r * np.array([math.cos(e[3]), -math.sin(e[3])])
        assert sites.floor_at_m(float(centre[0]), float(centre[1]), r) < e[2]


@pytest.mark.srtm
def test_adaptive_lpp1_after_the_goal_change_is_well_under_the_old_descent_bound(srtm_tile_dir) -> None:  # type: ignore[no-untyped-def]
    """AdaptiveLPP1 (Tab. 5.18/5.19): 2100 m -> 1600 m. At a 2 deg descent limit no path could be
    shorter than 500 / sin(2 deg) = 14.3 km; the thesis flies 9.5-10.0 km, so the aircraft must
    dive steeply. From the start and from the query the daemon made 300 s in (425 m down, 4.5 km
    off, heading away), our verified paths are far below that bound."""
    sc = scenarios.load("adaptive_lpp1")
    world = PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir))
    world.prepare(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    goal2 = sc.events[0]["goal"]
    bound_m = 500.0 / math.sin(math.pi / 90)
    assert bound_m == pytest.approx(14326.0, abs=1.0)
    after = np.array([5787.545, 2305.506, 2025.44, math.radians(257.515)])
    for start in (sc.pairs[0][0], after):
        for seed in (1, 2):
            r = plan_local(LocalProblem(start, goal2, 0.95), PlannerConfig(seed=seed), world=world)
            assert r.status is PlannerStatus.EXACT, r.reason
            assert r.metrics.len_m < 0.75 * bound_m, (seed, r.metrics.len_m)
            assert world.obstacle_map.count_collisions(r.waypoints[:, :3]) == 0
