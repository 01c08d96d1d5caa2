"""Decision vector, decoding and the batch cost of the five criteria."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from gcs.gpp.build import build_map, build_problem
from gcs.gpp.errors import GppError
from gcs.gpp.planner import GlobalPathPlanner
from shared.planning import PlannerStatus, Termination
from gcs.gpp.scenario import parse_scenario


def _problem(doc: dict[str, Any]) -> Any:
    sc = parse_scenario(doc)
    return build_problem(sc, build_map(sc).bundle)


@pytest.fixture
def problem(tiny_doc: dict[str, Any]) -> Any:
    return _problem(tiny_doc)


def test_decision_vector_layout_and_round_trip(problem: Any) -> None:
    assert problem.dim == 4 * (2 + 2) + 4                       # eq. (4.5)
    ws = np.array([[1000.0, 2000.0, 900.0, 1.0]])
    wg = np.array([[-1000.0, 500.0, 800.0, 2.0], [0.0, 0.0, 700.0, 3.0]])
    x = problem.encode(ws, wg, [600.0, 900.0])
    d = problem.decode(x)
    assert d.ns[0] == 1 and d.ng[0] == 2
    assert np.allclose(d.ws[0, :1], ws) and np.allclose(d.wg[0], wg)
    assert np.allclose(d.wm[0], [600.0, 900.0])
    poses = problem.control_poses(x)
    assert np.allclose(poses[0], problem.start) and np.allclose(poses[-1], problem.goal)
    assert np.allclose(poses[1], ws[0])
    assert np.allclose(poses[-3:-1], wg)
    lanes = problem.polygon.lanes().shape[0]
    assert len(poses) == 2 + 1 + 2 + 2 * lanes
    with pytest.raises(GppError, match="decision vector: length 3"):
        problem.decode(np.zeros(3))


def test_population_cost_is_the_cost_of_each_candidate(problem: Any) -> None:
    X = problem.bounds.uniform(np.random.default_rng(5), 40)
    batch = problem.evaluate(X)
    for i in (0, 7, 39):
        one = problem.evaluate(X[i:i + 1])
        assert one.total[0] == pytest.approx(batch.total[i], rel=1e-12)
        assert one.n_collisions[0] == batch.n_collisions[i]
    w = problem.weights
    recomposed = (w["obstacle"] * batch.obstacle + w["length"] * batch.length
                  + w["wind"] * batch.wind + w["energy"] * batch.energy
                  + w["pollution"] * batch.pollution)
    assert np.allclose(recomposed, batch.total)                  # eq. (4.4)
    assert np.allclose(batch.obstacle, 1000.0 * batch.n_collisions)


def test_criteria_respond_as_defined(problem: Any) -> None:
    t = problem.template()
    base = problem.evaluate(t[None]).row(0)
    # c_p (4.15): 0.005 / m * 100 per metre of offset from the pollution centre
    moved = t.copy()
    moved[-1] += 400.0
    r = problem.evaluate(moved[None]).row(0)
    assert r["c_p"] - base["c_p"] == pytest.approx(100 * 0.005 * 400.0, rel=0.05)
    # c_o (4.8): a waypoint deep under the ground collides; unnormalised counts
    low = problem.encode(np.array([[1500.0, -1500.0, 150.0, 0.0]]), np.zeros((0, 4)), t[-2:])
    rl = problem.evaluate(low[None]).row(0)
    assert rl["planned_ncol"] > 0 and rl["c_o"] == 1000.0 * rl["planned_ncol"]
    # c_m (4.10) and c_e (4.13): a detour costs length and energy
    far = problem.encode(np.array([[6000.0, 8000.0, 1400.0, 0.0]]), np.zeros((0, 4)), t[-2:])
    rf = problem.evaluate(far[None]).row(0)
    assert rf["planned_len_m"] > base["planned_len_m"] + 5000
    assert rf["c_e"] > base["c_e"] and rf["c_m"] > base["c_m"]


def test_wind_aware_energy_prefers_tailwind(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["criteria"]["weights"]["pollution"] = 0.0          # point to point
    tiny_doc["start"].update(x_m=-3000.0, y_m=4000.0, alt_amsl_m=1300.0, heading_deg=90.0)
    tiny_doc["goal"].update(x_m=6000.0, y_m=4000.0, alt_amsl_m=1300.0, heading_deg=90.0)
    tiny_doc["map"]["airspace"] = {"zones": []}
    out = {}
    for name, frm in (("tail", 270.0), ("head", 90.0)):
        tiny_doc["map"]["wind"] = {"model": "constant", "speed_mps": 6.0, "from_deg": frm}
        p = _problem(tiny_doc)
        out[name] = p.evaluate(p.template()[None]).row(0)
    assert out["tail"]["planned_len_m"] == pytest.approx(out["head"]["planned_len_m"])
    # 9 km at 22 +- 6 m/s: energy ratio (22 + 6) / (22 - 6)
    assert out["head"]["planned_eee_wh"] / out["tail"]["planned_eee_wh"] == pytest.approx(28 / 16, rel=0.02)
    # c_w (4.11): level flight, tailwind is beneficial (negative), headwind costly
    assert out["tail"]["c_w"] < 0 < out["head"]["c_w"]


def test_zero_pollution_weight_is_point_to_point(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["criteria"]["weights"]["pollution"] = 0.0
    p = _problem(tiny_doc)
    assert p.polygon is None
    x = p.template()
    poses = p.control_poses(x)
    assert len(poses) == 2
    path = p.path(x, 100.0)
    assert np.allclose(path[0], p.start) and np.allclose(path[-1, :3], p.goal[:3])
    assert p.evaluate(x[None]).row(0)["c_p"] == 0.0


def test_cost_per_candidate_is_vectorised(problem: Any) -> None:
    X = problem.bounds.uniform(np.random.default_rng(2), 300)
    problem.evaluate(X[:10])
    t0 = time.process_time()
    problem.evaluate(X)
    per = (time.process_time() - t0) / 300
    assert per < 5e-3          # loose bound on a shared CI core; bench/gpp.py measures the figure


def test_planner_solves_and_is_reproducible(problem: Any) -> None:
    a = GlobalPathPlanner("aco_r", seed=3).solve(problem, Termination(max_cfe=1500))
    b = GlobalPathPlanner("aco_r", seed=3).solve(problem, Termination(max_cfe=1500))
    assert a.cost == b.cost and np.array_equal(a.x, b.x)
    assert a.status is PlannerStatus.EXACT
    assert a.cfe <= 1500
    assert a.cost <= problem.evaluate(problem.template()[None]).total[0] + 1e-9
    steps = np.linalg.norm(np.diff(a.local_path[:, :3], axis=0), axis=1)
    assert steps.max() <= 100.0 + 1e-6
    assert math.isclose(a.history[-1, 2], a.cost)


def test_wind_terms_equal_the_five_gaussians_of_eq_4_11(problem: Any) -> None:
    """`_c_w_terms` builds the five Gaussians from two exponentials: the same values as the
    direct form, over the whole circle (relative angles past +-pi and exactly at 0, +-pi/2,
    +-pi) and the slope range."""
    from gcs.gpp.problem import gauss
    rng = np.random.default_rng(4)
    chi = np.concatenate([rng.uniform(-10.0, 10.0, 20000), np.zeros(5)])
    frm = np.concatenate([rng.uniform(0.0, 2 * math.pi, 20000),
                          [0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi]])
    slope = np.concatenate([rng.uniform(0.0, 0.3, 20000), np.full(5, 0.1)])
    rel = np.mod(chi - frm + math.pi, 2 * math.pi) - math.pi
    direct = (gauss(rel, math.pi / 2) + gauss(rel, -math.pi / 2)
              + gauss(rel, 0.0) * (math.pi / 4 - slope)
              + (gauss(rel, -math.pi) + gauss(rel, math.pi)) * (slope - math.pi / 4))
    got = problem._c_w_terms(chi, slope, frm)
    np.testing.assert_allclose(got, direct, rtol=1e-12, atol=1e-14)


def test_the_plan_path_is_drawn_with_the_solver_the_cost_function_used(problem: Any) -> None:
    """`evaluate` and `path` both use the compiled Dubins solver: where a medium pair has no
    exact root, the numpy and the compiled solver may break a bit-level tie between two
    equally long paths differently, and the plan must be the path that was costed."""
    import gcs.gpp.problem as gp
    calls: list[tuple[str, Any]] = []
    real_s, real_t = gp.dubins_airplane_sample, gp.dubins_path_through

    def spy_s(*a: Any, **k: Any) -> Any:
        calls.append(("sample", k.get("compiled")))
        return real_s(*a, **k)

    def spy_t(*a: Any, **k: Any) -> Any:
        calls.append(("through", k.get("compiled")))
        return real_t(*a, **k)
    gp.dubins_airplane_sample, gp.dubins_path_through = spy_s, spy_t
    try:
        x = problem.bounds.uniform(np.random.default_rng(8), 1)[0]
        problem.evaluate(x[None])
        path = problem.path(x, 100.0)
    finally:
        gp.dubins_airplane_sample, gp.dubins_path_through = real_s, real_t
    assert ("sample", True) in calls and ("through", True) in calls
    assert all(c is True for _, c in calls), calls
    assert path.shape[1] == 4 and len(path) > 10


def test_obstacle_criterion_keeps_the_horizontal_terrain_margin(tiny_doc: dict[str, Any]) -> None:
    """c_o counts a sampled point against the terrain envelope (the highest ground within the
    planning horizontal margin), like `shared.maps.ObstacleMap.is_free` with the same margins."""
    from shared.maps import ObstacleMap

    tiny_doc["margins"]["horizontal_m"] = 300.0      # + the 60 m buffer: beyond the 200 m grid
    problem = _problem(tiny_doc)
    assert problem.margin_h_m == 360.0
    om = ObstacleMap(problem.terrain, None, margin_h_m=problem.margin_h_m,
                     margin_v_m=problem.margin_v_m)
    x0, x1, y0, y1 = problem._edge
    rng = np.random.default_rng(7)
    n = 50_000
    x, y = rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)
    floor = om.terrain_floor_m(x, y)
    z = floor + rng.uniform(-150.0, 150.0, n)
    bad = problem._bad_points(x, y, z)
    assert np.array_equal(bad == 1.0, ~om.is_free(np.column_stack([x, y, z])))
    # beside a slope, above the ground + vertical margin but below the envelope: a collision
    ground = problem.terrain.elevation_m(x, y) + problem.margin_v_m
    beside = (z > ground) & (z <= floor)
    assert beside.sum() > 1000 and np.all(bad[beside] == 1.0)
