"""The LPP in the map's wind (issue 21.1): the wind-safe radius of the query, the ground-track
check, the lifted waypoints; still air (no wind, or a zero wind) unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lpp_testkit import GOAL, START

from onboard.lpp import LppError, PlannerConfig, PlannerStatus
from onboard.lpp.follow import commanded_ceiling_m, lifted_waypoints
from onboard.lpp.planner import LocalPathPlanner
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared.flight import TWIN_STRATOS, TWIN_STRATOS_ENVELOPE, simulate
from shared.flight.dubins import dubins_path_through
from shared.flight.wind_safe import check_ground_track, wind_safe_radius_m
from shared.maps import WindMap, wind_enu_from_meteorological

SLACK_S = 0.5      # CT slack on the shared machine; the CT figures come from bench/wind.py


@pytest.fixture(scope="module")
def windy(bundle):  # type: ignore[no-untyped-def]
    wm = WindMap.constant(wind_enu_from_meteorological(10.0, 250.0)[0])
    w = PlanningWorld.from_bundle(bundle.replace(wind=wm))
    cfg = PlannerConfig()
    w.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
    return w


def test_zero_wind_is_still_air(bundle) -> None:  # type: ignore[no-untyped-def]
    w = PlanningWorld.from_bundle(bundle.replace(wind=WindMap.constant([0.0, 0.0])))
    assert w.wind is None
    assert w.envelope_for(START, GOAL, 600.0) is w.envelope is TWIN_STRATOS_ENVELOPE
    assert w.ground_track_problem(np.array([[0, 0, 1e3], [9e3, 0, 1e3]]), 0.0) is None


def test_query_envelope_has_the_wind_safe_radius(windy) -> None:  # type: ignore[no-untyped-def]
    env = windy.envelope_for(START, GOAL, 600.0)
    r = wind_safe_radius_m(TWIN_STRATOS, 10.0)
    assert r <= env.r_min_m < r + 25.0 and env.r_min_m % 25.0 == 0.0
    assert env.gamma_max_rad == TWIN_STRATOS_ENVELOPE.gamma_max_rad


def test_windy_plan_is_a_ground_track_the_aircraft_holds(windy) -> None:  # type: ignore[no-untyped-def]
    planner = LocalPathPlanner(windy, PlannerConfig(seed=3))
    res = planner.solve(LocalProblem(START, GOAL, 1.0))
    assert res.status is PlannerStatus.EXACT, res.reason
    assert res.metrics.ct_s <= 1.0 + SLACK_S and res.metrics.ncol == 0
    env = planner.env
    dense = dubins_path_through(res.vertices, env, 15.0)
    assert windy.obstacle_map.count_collisions(dense[:, :3]) == 0
    assert check_ground_track(dense, windy.wind, 0.0, TWIN_STRATOS).ok
    # the waypoints: the same ground track, never below the path, ends unchanged
    plain = dubins_path_through(res.vertices, env, 100.0)
    wp = res.waypoints
    assert np.allclose(wp[:, :2], plain[:, :2]) and np.all(wp[:, 2] >= plain[:, 2] - 1e-9)
    assert np.allclose(wp[[0, -1], :3], res.vertices[[0, -1], :3])
    # flown by the plant in the same wind: free, on the planned ground track
    tr = simulate(wp[:, :3], wind=windy.wind, record_dt_s=1.0)
    assert tr.reached_goal
    assert windy.obstacle_map.count_collisions(tr.pos_m) == 0


def test_wind_faster_than_the_airspeed_is_refused_with_the_reason(bundle) -> None:  # type: ignore[no-untyped-def]
    # 23 m/s from the east: a route eastwards over open ground (north of the hill and the NFZ)
    # is a headwind stronger than the 22 m/s airspeed
    wm = WindMap.constant(wind_enu_from_meteorological(23.0, 90.0)[0])
    w = PlanningWorld.from_bundle(bundle.replace(wind=wm))
    w.prepare(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    start = np.array([2000.0, 13500.0, 1500.0, math.pi / 2])
    goal = np.array([9000.0, 13500.0, 1500.0, math.pi / 2])
    res = LocalPathPlanner(w, PlannerConfig(seed=1)).solve(LocalProblem(start, goal, 0.6))
    assert res.status is PlannerStatus.TIMEOUT
    assert "could not be held in the wind" in res.reason and "cannot be held" in res.reason


def test_problem_time_is_checked_and_serialised() -> None:
    p = LocalProblem(START, GOAL, 1.0, t_s=1800.0)
    assert LocalProblem.from_dict(p.to_dict()).t_s == 1800.0
    assert LocalProblem.from_dict({"start": START, "goal": GOAL}).t_s == 0.0
    with pytest.raises(LppError, match="t_s"):
        LocalProblem(START, GOAL, 1.0, t_s=math.nan)


def test_lifted_waypoints_keep_the_autopilot_on_or_above_the_path() -> None:
    v = np.array([[0.0, 0.0, 1000.0, 0.0], [0.0, 3000.0, 1100.0, 0.0], [0.0, 5000.0, 600.0, 0.0]])
    env = TWIN_STRATOS_ENVELOPE
    plain = dubins_path_through(v, env, 100.0)
    lifted = lifted_waypoints(v, env, 100.0, 15.0)
    assert lifted.shape == plain.shape and np.allclose(lifted[:, :2], plain[:, :2])
    assert lifted[0, 2] == 1000.0 and lifted[-1, 2] == 600.0
    climb = plain[:, 1] <= 3000.0
    assert np.allclose(lifted[climb, 2], plain[climb, 2])          # climbs unchanged
    # on the dive, each waypoint holds the altitude of the one before (the leg's highest point)
    k = int(np.argmax(plain[:, 2]))
    assert np.allclose(lifted[k + 1:-1, 2], plain[k:-2, 2], atol=0.5)
    dense = dubins_path_through(v, env, 15.0)
    top = commanded_ceiling_m(dense, 100.0)
    assert np.all(top >= dense[:, 2]) and top.max() == pytest.approx(1100.0, abs=1.0)
    # the commanded altitude on every leg is within the ceiling of its samples
    for i in range(1, len(lifted)):
        on_leg = (dense[:, 1] >= lifted[i - 1, 1]) & (dense[:, 1] <= lifted[i, 1])
        assert np.all(top[on_leg] >= lifted[i, 2] - 1.0)


_PROBE = """
import sys
import numpy as np
from lpp_testkit import GOAL, START, make_bundle
from onboard.lpp import PlannerConfig
from onboard.lpp.planner import LocalPathPlanner
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared.maps import WindMap
b = make_bundle()
wm = WindMap.synthetic((0, 2e4), (0, 1.5e4), (0, 8000), (0, 43200), seed=2, ref_speed_mps=8.0)
w = PlanningWorld.from_bundle(b.replace(wind=wm))
cfg = PlannerConfig(seed=1)
w.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
r = LocalPathPlanner(w, cfg).solve(LocalProblem(START, GOAL, 0.6, t_s=5000.0))
print(r.status.value, sorted({m.split(".")[0] for m in sys.modules} & {"numba", "llvmlite"}))
"""


def test_planning_in_a_forecast_wind_loads_no_numba() -> None:
    """The aircraft's install holds no numba (tests/onboard/test_no_numba_onboard.py): the
    ground-track check reads a time-varying wind by slices, not by the compiled kernel."""
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                         timeout=300, check=True, cwd=Path(__file__).parent)
    assert out.stdout.strip().endswith("[]"), (out.stdout, out.stderr[-2000:])


def test_query_radius_snaps_up_to_prepared_loiter_sites(bundle) -> None:  # type: ignore[no-untyped-def]
    """A query whose wind-safe radius is at most 10 % below one whose loiter sites are built
    takes that radius (no 0.2-0.5 s site build inside its budget); a much smaller one does not."""
    x = np.array([0.0, 20000.0])
    z = np.array([0.0, 1500.0, 2800.0, 5000.0])
    v = np.zeros((2, 1, 4, 1, 3))
    v[:, :, :, 0, 0] = np.array([9.0, 9.0, 10.0, 30.0])
    wm = WindMap(x, np.zeros(1), z, np.zeros(1), v)
    w = PlanningWorld.from_bundle(bundle.replace(wind=wm))
    cfg = PlannerConfig()
    # the map's terrain (500-2000 m) + margin + headroom reaches 2700 m: 10 m/s, 1000 m radius
    w.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
    assert w.envelope_for(None, None, cfg.z_headroom_m).r_min_m == 1000.0
    low = np.array([2000.0, 7500.0, 800.0, 0.0])             # 9 m/s -> 950 m, snapped to 1000
    assert w.envelope_for(low, low, 100.0).r_min_m == 1000.0
    high = np.array([2000.0, 7500.0, 4000.0, 0.0])           # 30 m/s at 5000 m: its own radius
    assert w.envelope_for(high, high, 600.0).r_min_m == pytest.approx(
        math.ceil(wind_safe_radius_m(TWIN_STRATOS, 30.0) / 25.0) * 25.0)


@pytest.mark.srtm
def test_a_climb_behind_a_ridge_loiters_where_its_site_is_clear_in_strong_wind(
        srtm_tile_dir) -> None:  # type: ignore[no-untyped-def]
    """Tatra pair 8 (896 m up behind a ridge) in 15 m/s (R 1350 m): the one clear loiter circle
    is the start's right-hand one. Its helix must turn right (`climb.LOITER_LEAD_M`) and its
    whole turns be screened on the R ring: then a ~36 km path; before, every fitted profile
    collided within the 1 s budget and the trees found a 62-81 km one in 5 s."""
    from shared import scenarios

    sc = scenarios.load("tatra_pairs")
    wm = WindMap.constant(wind_enu_from_meteorological(15.0, 270.0)[0])
    w = PlanningWorld.from_bundle(sc.build_bundle(srtm_tile_dir).replace(wind=wm))
    cfg = PlannerConfig()
    w.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
    s, g = sc.pairs[8]
    r = LocalPathPlanner(w, cfg).solve(LocalProblem(s, g, 2.0))
    assert r.status is PlannerStatus.EXACT, r.reason
    assert r.metrics.len_m < 45_000.0
    assert w.ground_track_problem(r.waypoints[:, :3], 0.0) is None
