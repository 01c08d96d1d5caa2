"""Packaged scenarios on the real SRTM tile (skipped without it)."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.lpp import PlannerConfig, PlannerStatus, plan_local
from shared import scenarios
from shared.scenarios import ScenarioError
from shared.scenarios.local import disc_floor_m, has_loiter_room
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld

pytestmark = pytest.mark.srtm


@pytest.fixture(scope="module")
def worlds(srtm_tile_dir):  # type: ignore[no-untyped-def]
    out = {}
    for name in scenarios.names():
        sc = scenarios.load(name)
        out[name] = (sc, PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir)),
                     PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir, include_events=True)))
        for w in out[name][1:]:
            w.prepare(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    return out


def _clearance(world: PlanningWorld, p: np.ndarray) -> float:
    return float(p[2] - world.terrain.elevation_m(np.array([p[0]]), np.array([p[1]]))[0])


def _line_blocked(world: PlanningWorld, a: np.ndarray, b: np.ndarray) -> bool:
    t = np.linspace(0.0, 1.0, 400)[:, None]
    return not bool(np.all(world.is_free(a[:3] * (1 - t) + b[:3] * t)))


def test_names_and_unknown_name() -> None:
    assert {"tatra_pairs", "adaptive_lpp1", "adaptive_lpp2", "adaptive_lpp3"} <= set(scenarios.names())
    with pytest.raises(ScenarioError, match="unknown name 'nope'"):
        scenarios.load("nope")


def test_adaptive_placements_match_spec(worlds) -> None:  # type: ignore[no-untyped-def]
    sc1, w1, _ = worlds["adaptive_lpp1"]
    (s, g), = sc1.pairs
    g2 = sc1.events[0]["goal"]
    # SPEC.md: clearances 564 / 556 / 343 m (resampled terrain: +-30 m)
    for p, c in ((s, 564.0), (g, 556.0), (g2, 343.0)):
        assert abs(_clearance(w1, p) - c) < 30.0
        assert w1.blocked_reason(p) is None
    assert _line_blocked(w1, s, g)
    sc2, w2, _ = worlds["adaptive_lpp2"]
    (s, g), = sc2.pairs
    assert abs(_clearance(w2, s) - 593.0) < 30.0 and abs(_clearance(w2, g) - 427.0) < 30.0
    assert _line_blocked(w2, s, g)
    sc3, w3, w3_after = worlds["adaptive_lpp3"]
    (s, g), = sc3.pairs
    assert w3_after.blocked_reason(g) is None            # the storm cell obscures, not covers
    assert _line_blocked(w3_after, np.array([9000.0, 2700.0, 1950.0, 0.0]), g)


def test_tatra_pairs_are_ten_free_pairs_about_10_km_apart(worlds) -> None:  # type: ignore[no-untyped-def]
    sc, w, _ = worlds["tatra_pairs"]
    assert len(sc.pairs) == 10
    blocked = climbs_behind_ridges = 0
    for s, g in sc.pairs:
        for p in (s, g):
            assert w.blocked_reason(p) is None
            # clear of terrain + both margins (the horizontal one too), with room to hold
            assert p[2] > disc_floor_m(w.terrain, p[0], p[1], w.margin_h_m, w.margin_v_m) + 100.0
            assert has_loiter_room(w.terrain, p, w.envelope.r_min_m, w.margin_h_m, w.margin_v_m)
        assert abs(np.linalg.norm(g[:2] - s[:2]) - 10000.0) < 500.0
        assert max(s[2], g[2]) <= float(np.max(w.terrain.elev_m))   # below the highest point
        blocked += _line_blocked(w, s, g)
        t = np.linspace(0.02, 0.98, 400)
        ridge = float(np.max(w.terrain_floor_m(s[0] + t * (g[0] - s[0]), s[1] + t * (g[1] - s[1]))))
        climbs_behind_ridges += 400.0 <= g[2] - s[2] <= 900.0 and ridge > g[2]
    assert blocked >= 8                                   # most pairs need a detour
    assert climbs_behind_ridges >= 4                      # issue 14: the 2 deg climb's hard case


def test_a_climb_behind_a_ridge_is_near_its_climb_bound(worlds) -> None:  # type: ignore[no-untyped-def]
    """Tatra pair 7: the goal 482 m up, 10 km off, behind a ridge 116 m higher than itself. No
    path is shorter than 482 m / sin(2 deg) = 13.8 km; a route round the ridge that climbs at the
    limit all the way meets that bound (the 30 s reference: 13.8 km), and the median of 1 s paths is
    within 10 % of it (the straight line over the ridge needs a loiter and 19-20 km)."""
    sc, w, _ = worlds["tatra_pairs"]
    s, g = sc.pairs[7]
    bound = (g[2] - s[2]) / np.sin(w.envelope.gamma_max_rad)
    lens = []
    for seed in (1, 2, 3):
        r = plan_local(LocalProblem(s, g, 1.0), PlannerConfig(seed=seed), world=w)
        assert r.status is PlannerStatus.EXACT, r.reason
        assert r.metrics.ncol == 0 and r.metrics.ct_s <= 1.0 + 0.5
        assert r.metrics.len_m >= bound - 30.0          # waypoint chords: a little under the arc
        lens.append(r.metrics.len_m)
    assert float(np.median(lens)) <= 1.10 * bound, (lens, bound)     # the bench's criterion


@pytest.mark.parametrize("name,pair,budget", [
    ("tatra_pairs", 0, 1.0), ("tatra_pairs", 8, 1.0), ("adaptive_lpp2", 0, 1.0),
    # the goal of AdaptiveLPP1 sits in a valley 1.5 km wide that must be entered heading south:
    # first solutions took 0.01-1.4 s; the scenario's own criterion is max CT <= 4.55 s (Tab. 5.18)
    ("adaptive_lpp1", 0, 4.5),
])
def test_default_planner_solves_scenarios(worlds, name: str, pair: int, budget: float) -> None:  # type: ignore[no-untyped-def]
    sc, w, _ = worlds[name]
    s, g = sc.pairs[pair]
    r = plan_local(LocalProblem(s, g, budget), PlannerConfig(), world=w)
    assert r.status is PlannerStatus.EXACT, r.reason
    assert r.metrics.ncol == 0 and r.metrics.ct_s <= budget + 0.5


def test_adaptive_lpp3_replans_around_the_new_zone(worlds) -> None:  # type: ignore[no-untyped-def]
    sc, _, w_after = worlds["adaptive_lpp3"]
    _, g = sc.pairs[0]
    here = np.array([9000.0, 2700.0, 2000.0, -np.pi / 2])     # roughly 150 s after the start
    r = plan_local(LocalProblem(here, g, 1.0), PlannerConfig(), world=w_after)
    assert r.status is PlannerStatus.EXACT, r.reason
    assert w_after.obstacle_map.count_collisions(r.waypoints[:, :3]) == 0
