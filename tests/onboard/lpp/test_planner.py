"""LocalPathPlanner on the synthetic world: every planner, statuses, bad input, termination."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from lpp_testkit import GOAL, POCKET_GOAL, START

from onboard.lpp import LppError, PlannerConfig, PlannerName, PlannerStatus, plan_local
from onboard.lpp.problem import LocalProblem
from shared.planning import Termination
from shared.flight import TWIN_STRATOS_ENVELOPE
from shared.flight.dubins import dubins_path_through

#: Wall-clock slack for CT assertions: 2 cores are shared with other jobs, and a preempted process
#: overruns any deadline; the strict CT figures come from bench/lpp.py.
SLACK_S = 0.5


def _independent_check(world, res) -> None:  # type: ignore[no-untyped-def]
    """Re-verify a returned path: our Dubins through its vertices every 5 m, exact map."""
    dense = dubins_path_through(res.vertices, TWIN_STRATOS_ENVELOPE, 5.0)
    assert world.obstacle_map.count_collisions(dense[:, :3]) == 0
    wp = res.waypoints
    assert world.obstacle_map.count_collisions(wp[:, :3]) == 0 and res.metrics.ncol == 0
    steps = np.linalg.norm(np.diff(wp[:, :3], axis=0), axis=1)
    assert steps.max() <= 100.0 + 1e-6
    assert np.allclose(wp[0, :3], res.vertices[0, :3])
    # climb / descent limits of the envelope between consecutive waypoints
    # (chords of arcs are up to 0.2 % shorter than the arc length the angle applies to)
    dz = np.diff(wp[:, 2])
    assert np.all(dz <= steps * math.sin(TWIN_STRATOS_ENVELOPE.gamma_max_rad) * 1.01 + 1e-6)
    bad = -dz > steps * math.sin(-TWIN_STRATOS_ENVELOPE.gamma_min_rad) * 1.01 + 1e-6
    assert not np.any(bad), (dz[bad], steps[bad])


@pytest.mark.parametrize("name", [p.value for p in PlannerName])
def test_every_planner_returns_a_verified_exact_path(world, name: str) -> None:  # type: ignore[no-untyped-def]
    res = plan_local(LocalProblem(START, GOAL, 1.0), PlannerConfig(planner=name), world=world)
    assert res.status is PlannerStatus.EXACT, res.reason
    assert res.metrics.ct_s <= 1.0 + SLACK_S
    np.testing.assert_allclose(res.vertices[0], START)
    np.testing.assert_allclose(res.vertices[-1], GOAL)
    np.testing.assert_allclose(res.waypoints[-1, :3], GOAL[:3], atol=1e-6)
    _independent_check(world, res)
    m = res.metrics
    straight = float(np.linalg.norm(GOAL[:3] - START[:3]))
    assert straight * 0.99 <= m.len_m <= straight * 2.0
    assert 0.0 < m.smoo <= 1.0 and m.nrrt >= 2 and m.npts == len(res.waypoints)
    # a tree's path (the anytime planner's may come from its constructors: NTREE 0)
    assert m.ntree >= 2 or name == PlannerName.RRTCONNECT_ANYTIME.value
    assert m.first_solution_s <= m.ct_s


def test_invalid_start_reasons(world) -> None:  # type: ignore[no-untyped-def]
    r = plan_local(LocalProblem([2000, 7500, 400, 0], GOAL, 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_START and "below terrain" in r.reason
    r = plan_local(LocalProblem([5500, 10500, 1200, 0], GOAL, 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_START and "no-fly zone 'test box'" in r.reason
    r = plan_local(LocalProblem([-500, 7500, 1200, 0], GOAL, 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_START and "outside the map" in r.reason
    assert not r.ok and r.waypoints.shape == (0, 4)


def test_invalid_goal_reasons(world) -> None:  # type: ignore[no-untyped-def]
    r = plan_local(LocalProblem(START, [10000, 7500, 1500, 0], 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_GOAL and "below terrain" in r.reason
    r = plan_local(LocalProblem(START, [16000, 1300, 1200, 0], 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_GOAL and "wall S" in r.reason
    r = plan_local(LocalProblem(START, [21000, 7500, 1200, 0], 0.5), world=world)
    assert r.status is PlannerStatus.INVALID_GOAL and "outside the map" in r.reason


def test_misuse_raises(world) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(LppError, match="problem"):
        plan_local({"start": START}, world=world)  # type: ignore[arg-type]
    with pytest.raises(LppError, match="config"):
        plan_local(LocalProblem(START, GOAL), {"planner": "rrt"}, world=world)  # type: ignore[arg-type]
    with pytest.raises(LppError, match="start: non-finite"):
        LocalProblem([np.nan, 0, 0, 0], GOAL)


@pytest.mark.parametrize("name", ["rrtconnect", "rrtconnect_anytime", "rrtstar", "bitstar"])
def test_unreachable_goal_times_out_on_budget(world, name: str) -> None:  # type: ignore[no-untyped-def]
    t = time.monotonic()
    r = plan_local(LocalProblem(START, POCKET_GOAL, 0.5), PlannerConfig(planner=name), world=world)
    ct = time.monotonic() - t
    assert r.status in (PlannerStatus.TIMEOUT, PlannerStatus.APPROXIMATE), r.reason
    assert ct <= 0.5 + SLACK_S
    if r.status is PlannerStatus.APPROXIMATE:        # a verified path to the closest pose, not the goal
        assert r.goal_distance_m > 100.0
        _independent_check(world, r)


@pytest.mark.parametrize("name", ["rrtconnect", "rrtstar", "bitstar"])
def test_cancel_event_is_honoured_within_50_ms(world, name: str) -> None:  # type: ignore[no-untyped-def]
    """Latency from the event to plan_local's return. Median of 3 runs <= 50 ms (measured 1-8 ms
    idle); every run well below the budget even when the 2 shared cores are preempted."""
    latencies = []
    for _ in range(3):
        ev = threading.Event()
        fired: list[float] = []

        def fire() -> None:
            fired.append(time.monotonic())
            ev.set()

        timer = threading.Timer(0.15, fire)
        timer.start()
        try:
            r = plan_local(LocalProblem(START, POCKET_GOAL, 10.0), PlannerConfig(planner=name),
                           Termination.after(10.0, event=ev), world=world)
        finally:
            timer.cancel()
        latencies.append(time.monotonic() - fired[0])
        assert r.status in (PlannerStatus.CANCELLED, PlannerStatus.APPROXIMATE), r.reason
    assert sorted(latencies)[1] <= 0.05, latencies
    assert max(latencies) <= 0.05 + SLACK_S, latencies


def test_motion_validator_rejects_everything_after_termination(world) -> None:  # type: ignore[no-untyped-def]
    """The guard that stops inner loops ignoring OMPL's termination (RRTConnect's connect)."""
    from onboard.lpp._ompl_backend import OwenQuery

    stop = [False]
    env = TWIN_STRATOS_ENVELOPE
    q = OwenQuery(world.grid(100.0, 20.0), env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                  START, GOAL, PlannerConfig(), stop=lambda: stop[0])
    a = q._state(START)
    b = q._state(np.array([4000.0, 7500.0, 1210.0, math.pi / 2]))
    assert q.si.checkMotion(a, b)
    stop[0] = True
    assert not q.si.checkMotion(a, b)
    # the ramp space (pitch pi/12): a 2.9 deg climb is rejected, a 2.9 deg descent is not
    stop[0] = False
    up = q._state(np.array([4000.0, 7500.0, 1300.0, math.pi / 2]))
    down = q._state(np.array([4000.0, 7500.0, 1100.0, math.pi / 2]))
    assert not q.si.checkMotion(a, up) and q.si.checkMotion(a, down)
    # the helix space (pitch pi/90 both ways) rejects neither by the cap: OMPL's own geometry
    # turns both into helices
    h = OwenQuery(world.grid(100.0, 20.0), env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                  START, GOAL, PlannerConfig(), stop=lambda: False, helix_space=True)
    assert h.motion_validator._tan_up == math.inf and h.motion_validator._tan_down == math.inf


def test_anytime_first_solution_fast_and_budget_used(world) -> None:  # type: ignore[no-untyped-def]
    r = plan_local(LocalProblem(START, GOAL, 1.0), PlannerConfig(), world=world)
    assert r.status is PlannerStatus.EXACT
    assert r.metrics.first_solution_s < 0.2 and r.metrics.candidates >= 2
    assert 0.5 <= r.metrics.ct_s <= 1.0 + SLACK_S


def test_route_query_validity_is_the_ceiling_and_the_nfz_bands(world) -> None:  # type: ignore[no-untyped-def]
    """RouteQuery (planar Dubins, 2.5D): a point is valid when its floor lies below the ceiling
    max(start, goal) + z_headroom_m and outside a no-fly band (loiters reach any altitude)."""
    from onboard.lpp._ompl_backend import RouteQuery

    env = TWIN_STRATOS_ENVELOPE

    def query(headroom_m: float) -> RouteQuery:
        return RouteQuery(world.grid(100.0, 20.0), env.r_min_m, env.gamma_min_rad,
                          env.gamma_max_rad, START, GOAL, PlannerConfig(z_headroom_m=headroom_m),
                          stop=lambda: False)

    def valid(q: RouteQuery, x: float, y: float) -> bool:
        s = q.space.allocState()
        s.setX(x); s.setY(y); s.setYaw(0.0)       # noqa: E702
        return bool(q.si.isValid(s))

    q = query(600.0)
    assert valid(q, START[0], START[1]) and valid(q, GOAL[0], GOAL[1])
    # the hill top: floor 2000 + 120 m, above the 1300 + 600 m ceiling; under a higher one, valid
    assert not valid(q, 10000.0, 7500.0) and valid(query(900.0), 10000.0, 7500.0)
    assert valid(q, 10000.0, 1000.0)                  # the valley floor south of the hill
    assert not valid(q, 5500.0, 10500.0)              # inside the full-height NFZ box


def test_route_candidates_are_fitted_and_verified(world) -> None:  # type: ignore[no-untyped-def]
    """Planar route candidates get a fitted altitude profile and pass the exact verification."""
    from onboard.lpp._ompl_backend import RouteQuery, run_portfolio
    from onboard.lpp.postprocess import verify_through
    from onboard.lpp.profile import fit_altitudes

    env = TWIN_STRATOS_ENVELOPE
    stop = Termination.after(0.5)
    q = RouteQuery(world.grid(100.0, 20.0), env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                   START, GOAL, PlannerConfig(), stop=stop)
    cands: list = []
    run_portfolio([q], stop, cands.append, time.monotonic())
    assert cands and all(c.route_only and c.exact for c in cands)
    verified = 0
    for c in cands[:10]:
        np.testing.assert_array_equal(c.poses[0], START)
        for w in fit_altitudes(c.poses, env, world.terrain_floor_m):
            vp, _ = verify_through(w, env, world.is_free, 15.0)
            if vp is not None:
                verified += 1
                assert vp.length_m >= float(np.hypot(*(GOAL[:2] - START[:2])))
                break
    assert verified >= 1
