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


def test_z_span_is_the_altitude_range_of_each_samples_half_segments() -> None:
    from gcs.gpp.problem import z_span

    # two legs: a descent 0 -> 3 (points 0-2) and a climb (points 3-5), a level one (6-7)
    z = np.array([10.0, 8.0, 6.0, 100.0, 104.0, 106.0, 50.0, 50.0])
    off = np.array([0, 3, 6, 8])
    lo, hi = z_span(z, off)
    assert np.array_equal(lo, [9.0, 7.0, 6.0, 100.0, 102.0, 105.0, 50.0, 50.0])
    assert np.array_equal(hi, [10.0, 9.0, 7.0, 102.0, 105.0, 106.0, 50.0, 50.0])
    lo1, hi1 = z_span(np.array([5.0]), np.array([0, 1]))
    assert lo1.tolist() == hi1.tolist() == [5.0]


#: The best candidate of APPLowEmissionZywiec in the GFS wind (seed 1) before the obstacle test
#: covered the chords between samples: its last leg descends along a ridge, every 100 m sample
#: just above the planning floor (0.1 m at one), the chord between two of them 1 m inside the
#: MIL's terrain margin (the MIL flight: NCOL 12).
ZYWIEC_GFS_SEED1_X = [
    3375.103753113379, -3640.515416671296, 789.1000377887403, 1.1187288467208056,
    2322.985257537132, 3553.137539391531, 549.485947643488, 2.828453452095649,
    2385.0658366238304, 3014.604812631425, 853.0560469503572, 1.8961820491905108,
    -2960.322480060236, 1730.0046277526203, 1279.5203316077475, 1.8589555775965867,
    -2160.4896541096196, 3410.8326640224686, 886.0742390408143, 3.546011757528345,
    -2214.7351150806444, -3128.842885847578, 616.7293207536841, 2.6106170278092957,
    0.7828863770326612, 0.27925429705130744, 1079.046280397451, -28.705124996399316]


def test_a_plan_whose_chords_enter_the_margin_between_clear_samples_collides(
        srtm_tile_dir: Any) -> None:
    """c_o tests every sample over the altitudes of its half segments, so a descent whose
    samples clear the floor but whose chord between them does not is a collision (the MIL flies
    the chords)."""
    from dataclasses import replace

    from gcs.gpp.scenario import load_scenario
    from gcs.mission_runner.scenarios import GFS_FILE, GFS_MEASUREMENT_RADIUS_M, gfs_wind
    from shared.paths import shared_data_dir

    if not (shared_data_dir() / GFS_FILE).is_file():
        pytest.skip(f"GFS GRIB2 file not found at {shared_data_dir() / GFS_FILE}")
    sc = load_scenario("zywiec")
    sc = replace(sc, measurement=replace(sc.measurement, radius_m=GFS_MEASUREMENT_RADIUS_M))
    bundle = build_map(sc, srtm_tile_dir).bundle
    bundle = bundle.replace(wind=gfs_wind(bundle))
    problem = build_problem(sc, bundle)
    x = np.array(ZYWIEC_GFS_SEED1_X)
    path = problem.path(x, 100.0)[:, :3]
    # the chords, every 2 m, against the MIL's obstacle map (the scenario's margins)
    seg = np.diff(path, axis=0)
    f = np.linspace(0.0, 1.0, 51)[:-1]
    dense = (path[:-1, None, :] + f[None, :, None] * seg[:, None, :]).reshape(-1, 3)
    om = bundle.obstacle_map()
    assert np.all(om.is_free(path)) and not np.all(om.is_free(dense))
    assert problem.evaluate(x[None]).n_collisions[0] > 0
