"""Goal-side altitude relaxation (onboard.lpp.goal_lift): the lifted-goal geometry, and the
AdaptiveLPP1 first-leg scenario it exists for (real SRTM tile; skipped without it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard.lpp import PlannerConfig, PlannerStatus, plan_local
from shared import scenarios
from onboard.lpp.goal_lift import GoalLifts, lift_height_m, lifted_pose, turn_height_m
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared.flight import TWIN_STRATOS_ENVELOPE as ENV
from shared.flight.dubins import dubins_airplane_path

GOAL = np.array([1000.0, 2000.0, 1900.0, math.pi])


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("turns", [1, 2, 5])
def test_final_leg_is_a_helix_of_r_min_on_the_chosen_side(side: int, turns: int) -> None:
    dz = lift_height_m(ENV, turns)
    lift = lifted_pose(GOAL, ENV, dz, side)
    assert lift[2] == pytest.approx(GOAL[2] + dz)
    assert np.hypot(*(lift[:2] - GOAL[:2])) == pytest.approx(ENV.r_min_m * math.sqrt(2.0))
    path = dubins_airplane_path(lift, GOAL, ENV)
    assert path.case == "high"
    helix = [s for s in path.segments if s.kind == "helix"]
    assert len(helix) == 1 and helix[0].turns == turns
    assert helix[0].radius_m == pytest.approx(ENV.r_min_m, rel=1e-5)
    assert {s.turn for s in path.segments} == {"R" if side == 1 else "L"}
    # at the descent limit all the way: the length is the lower bound |dz| / sin |gamma_min|
    assert path.gamma_rad == pytest.approx(ENV.gamma_min_rad, rel=1e-6)
    assert path.length_m == pytest.approx(dz / math.sin(-ENV.gamma_min_rad), rel=1e-6)
    # the helix circle is the one on the chosen side of the goal's heading (south: right = west)
    cx, _ = helix[0].center_m  # type: ignore[misc]
    assert (cx - GOAL[0]) * side < 0


def test_turn_height_is_about_103_m() -> None:
    assert turn_height_m(ENV) == pytest.approx(103.0, abs=1.0)


class _OpenGrid:
    cell_m = 100.0

    def is_valid(self, x: float, y: float, z: float) -> bool:
        return True

    def is_valid_many(self, points: np.ndarray) -> np.ndarray:
        return np.ones(len(points), dtype=bool)


def _lifts(is_free, floor_z: float) -> GoalLifts:  # type: ignore[no-untyped-def]
    start = np.array([12000.0, 2000.0, 2100.0, -math.pi / 2])
    return GoalLifts(start, GOAL, ENV, is_free, _OpenGrid(), lambda xy: np.full(len(xy), floor_z),  # type: ignore[arg-type]
                     z_max_m=2700.0, step_m=15.0, max_turns=8)


def test_lifts_stop_below_the_first_blocked_altitude_and_order_from_the_needed_one() -> None:
    def free(p: np.ndarray) -> np.ndarray:     # blocked east of the goal, and above 2400 m
        return (p[:, 0] < GOAL[0] + 50.0) & (p[:, 2] < 2400.0)

    gl = _lifts(free, floor_z=2150.0)
    assert gl.lifts and {g.side for g in gl.lifts} == {1}            # right of south = west
    assert max(g.pose[2] for g in gl.lifts) < 2400.0
    assert gl.goal_in_hole
    firsts = gl.direct_paths()[0]
    assert firsts[1, 2] >= 2150.0 - turn_height_m(ENV)               # from one turn below needed
    tree = gl.for_trees(2)
    assert tree[0].pose[2] >= 2150.0 and tree[0].dz_m == min(g.dz_m for g in gl.lifts
                                                             if g.pose[2] >= 2150.0)
    # a goal not below the floor of the straight line is not a hole: the planner skips lifts
    assert not _lifts(free, floor_z=1500.0).goal_in_hole


@pytest.mark.srtm
def test_adaptive_lpp1_first_leg_is_solved_within_the_budget(srtm_tile_dir) -> None:  # type: ignore[no-untyped-def]
    """Issue 8: 10 of the 14 lead-in poses, fixed seeds, the daemon's 0.95 s budget; >= 9/10
    EXACT. Measured (in-process, load average ~14 on 2 cores): these 10 queries 2/10 EXACT with
    ``goal_lift=False``, 10/10 with it; the whole scenario x 5 seeds 14/70 before, 70/70 after."""
    sc = scenarios.load("adaptive_lpp1_leg")
    world = PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir))
    budget = float(sc.extra["budget_s"])
    exact = 0
    reasons = []
    for k, i in enumerate((0, 1, 3, 5, 7, 8, 9, 10, 12, 13)):
        s, g = sc.pairs[i]
        r = plan_local(LocalProblem(s, g, budget), PlannerConfig(seed=k + 1), world=world)
        if r.status is PlannerStatus.EXACT:
            exact += 1
            assert r.metrics.ncol == 0
            assert world.obstacle_map.count_collisions(r.waypoints[:, :3]) == 0
            np.testing.assert_allclose(r.waypoints[-1, :3], g[:3], atol=1e-6)
        else:
            reasons.append(f"pair {i}: {r.status.value} {r.reason}")
        assert r.metrics.ct_s <= budget + 0.5        # CT under load; the bench measures CT
    assert exact >= 9, reasons
