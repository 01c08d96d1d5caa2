"""Local Path Planner: `plan_local(problem, config, termination, world=...)` (4.5, eq. 4.16, 5.6).

Pipeline (Fig. 4.6, 5.6.2): validate the input; check start and goal against the exact obstacle map
(INVALID_START / INVALID_GOAL with the reason); grow trees in OMPL's Owen Dubins-airplane space
(and, for ``rrtconnect_anytime``, planar route trees, `_ompl_backend.RouteQuery`) until the
planning deadline (the budget minus a post-processing reserve) or the cancel event.
Every new raw path is simplified (OMPL reduceVertices + collapseCloseVertices), triaged by our own
Dubins length, smoothed with Algorithm 6 using exact Dubins checks, joined by the Dubins airplane
path through the remaining vertices (shared.flight, asymmetric envelope) and verified by sampling
it every ``verify_step_m`` against the exact obstacle map. Its altitudes are then fitted over its
horizontal route (`postprocess.fit_altitudes`: the lowest profile over terrain + margin within
the climb / descent limits, so no leg needs the loops a too-high tree vertex costs at -2 deg)
and the fitted chain is verified the same way; the shorter verified one is kept. A planar route
gets its altitudes from the fit only. In the reserve the best verified path gets its vertex
headings and positions refined (exact checks), its altitudes fitted again if time is left, and is
verified again. The shortest *verified* path (our own length) is returned; a path failing
verification is never returned, the next candidate is tried. Anytime: a verified path exists as
soon as the first raw path is found (median a few ms); the rest of the budget only improves it.
Local waypoints every ``waypoint_spacing_m`` (100 m, 5.6.5) are sampled from that Dubins path.

Statuses: EXACT (verified to the goal), APPROXIMATE (verified to the closest reachable pose),
TIMEOUT / CANCELLED (nothing verified), INVALID_START / INVALID_GOAL. Misuse raises `LppError`.

Blocking: runs on the calling thread and holds the GIL inside OMPL's solve for up to the budget;
the daemon uses `onboard.lpp.worker` (a persistent process) instead.

Default configuration (``PlannerConfig()``) and why -- `bench/lpp.py`, Tatra 10 pairs, 1 s budget,
2 cores shared with other jobs (load average 4-7, so every time below is pessimistic):

* ``rrtconnect_anytime``: RRTConnect restarted for the whole budget, cycling three trees -- the
  climb space (+pi/12 with the -2 deg descent validator), the descent space (symmetric pi/90,
  whose helices lose height) and the climb space with Tab. 5.17's 10 km range -- each restart
  capped at 0.3 s, every solution a candidate (ompl.md's racing recipe folded into one process).
  Unless the goal needs loops to lose or gain height, a planar route tree takes a turn before
  each of them (capped at 0.1 s): on Tatra pair 4 (a ridge, then 250-350 m down at -2 deg) the
  Owen trees' random vertex altitudes cost 1.8-2.2 km of descent loops and their routes stayed
  long after fitting; route trees give 20-130 routes per second that fit and verify.
  300/300 verified EXACT paths at 30 seeds, NCOL 0, every pair's median LEN within 1.061 x its
  30 s run (worst CT 1.014 s at load average 13-16; 0.97 s at load 4-5 before the route trees),
  and (measured before the altitude fit) the shortest mean LEN and the best Tab. 5.16 fitness;
  see DEFAULT_RATIONALE for the figures.
* RRT* (the thesis's choice, Tab. 5.16) stays selectable as ``rrtstar``. In this space it reaches
  the goal *pose* (10 m in Owen distance, heading included) unreliably within 0.7 s: 80-97 % EXACT
  in 3-seed runs, the rest APPROXIMATE, because a goal-biased extension must land exactly on a pose that
  the -2 deg descent limit makes unreachable from most tree nodes. BIT* and Informed RRT* run with
  rejection sampling only (OMPL's informed sampler rejects the Owen space) and did not beat it.
* ``goal_lift`` (onboard.lpp.goal_lift): when the straight start-goal line crosses floor higher
  than the goal (a ridge before a goal in a valley), start -> lifted goal -> goal chains are
  tried first (a Dubins leg to a pose k helix turns above the goal, then the helix descent at
  -2 deg, like a loiter to altitude) and trees to lifted goals lead the restart cycle.
  AdaptiveLPP1's first leg (scenario ``adaptive_lpp1_leg``, 14 lead-in poses, 0.95 s, load
  average 10-17 on 2 cores): a fresh process per query (as ``plan-local``) 26/70 EXACT without,
  199/200 with it; in one process 14/70 without, 70/70 with it (CT max 0.986 s, median LEN
  17.1-19.7 km per start, 23.2 km for the start heading away from the goal). Tatra pairs x 3
  seeds: 100 % both, CT mean 0.801 s / max 0.934 s (0.821 / 1.009 without), LEN mean 13565 m
  (13646 m without).
* ``detour_chains`` (onboard.lpp.detour): when the goal is steeper than a straight glide or
  climb reaches, ``[start, via, goal]`` chains of the required length ``|dz| / tan(limit)`` that
  lose (gain) the height along the way are tried first; one that verifies is the optimum.
  AdaptiveLPP1 after its goal change (425 m down, 4.5 km off, heading away; 20 seeds, 0.95 s,
  loaded machine): 12.2-18.1 km and 4/20 over 15.5 km without, 20/20 within 12184-12308 m with
  them. Tatra pairs x 3 seeds: LEN mean 12952 m (13129 m without), pair 4 median 12410 m
  (12822 m); the first leg (adaptive_lpp1_leg x 3): mean 15830 m / max 19628 m (16201 / 23368).
* MCD 4 km for the short trees (5.6.4: >= 2 full turns = 3 km; 3 / 4 / 6 / 10 km measured within
  noise of each other for this planner), goal bias 0.3 and ball radius 1000 m (Tabs. 5.13 / 5.17,
  used by the RRT* family), goal tolerance 10 m, waypoints every 100 m.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.lpp._ompl_backend import OwenQuery, RawCandidate, RouteQuery, run_portfolio, seed_process
from onboard.lpp.config import PlannerConfig, PlannerName
from onboard.lpp.detour import detour_chains
from onboard.lpp.errors import LppError
from onboard.lpp.floor_grid import FloorGrid
from onboard.lpp.goal_lift import GoalLifts, LiftedQuery
from onboard.lpp.postprocess import (VerifiedPath, fit_altitudes, refine_headings, refine_positions,
                                     segment_free, smooth_algorithm6, verify_through)
from onboard.lpp.problem import LocalPlanResult, LocalProblem, PlanMetrics
from onboard.lpp.world import PlanningWorld
from shared.flight import FlightError
from shared.flight.dubins import dubins_airplane_lengths, dubins_path_through
from shared.flight.metrics import len_m as _len_m
from shared.flight.metrics import smoo as _smoo
from shared.planning import PlannerStatus, Termination

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]
AIRSPEED_MPS = 22.0          # Tab. 5.13 #1, for FT = LEN / v_a
SMOO_STEP_M = 500.0          # SMOO is computed on a 500 m resampling (5.6.3, 5.6.5)
#: a candidate is post-processed only if its Dubins chain (before smoothing) is shorter than
#: this factor times the best verified length (smoothing + heading refinement shorten it, 5-30 %)
TRIAGE_SLACK = 1.15

DEFAULT_RATIONALE = """\
bench/lpp.py, Tatra 10 pairs x 30 seeds, 1 s budget, IDLE 2-core machine (2026-12-13, fcb822f:
detours for steep goals added): 300/300 EXACT (verified), NCOL 0, CT mean 0.766 s / max 0.884 s,
first verified solution mean 14 ms / max 51 ms, LEN mean 12964 m, SMOO 0.941; per-pair median
LEN / the best of two earlier 30 s runs 0.9998-1.0085 (pairs 4 and 6: 1.0085).
bench/lpp.py, Tatra 10 pairs x 30 seeds, 1 s budget, IDLE 2-core machine (2026-12-13, main after
the lpp-len and lpp-leg merges: fitted altitudes, planar route trees, goal lift): 300/300 EXACT
(verified), NCOL 0, CT mean 0.769 s / max 0.911 s, first verified solution mean 20 ms / max 77 ms,
LEN mean 12967 m, SMOO 0.941; per-pair median LEN / the best of two earlier 30 s runs (and of
every path seen): 1.000-1.012, pair 4 1.012 (12512 / 12369 m). AdaptiveLPP1's first leg
(`--scenario adaptive_lpp1_leg`, 14 lead-in poses x 5 seeds, 0.95 s): 70/70 EXACT, CT max
0.851 s, LEN mean 15653 m (26/70 EXACT before the goal lift, at load 13-15).
Earlier, loaded figures:
bench/lpp.py, Tatra 10 pairs x 30 seeds, 1 s budget, load average 13-16 on 2 shared cores, the
bench at nice 19 (2026-12-13, branch lpp-len, fitted altitudes + planar route trees): 300/300 EXACT
(verified), NCOL 0, CT mean 0.810 s / max 1.014 s (14 ms over under that load: traced overruns end
in a preempted refinement step), first verified solution mean 48 ms / max 0.44 s, LEN mean 13403 m,
SMOO 0.938, NTREE 24, NRRT 6.7, NPTS 136; per-pair median LEN / 30 s run of the same code:
1.000-1.061, pair 4 1.040 (12860 / 12369 m). The previous code on the same machine and load: CT max
1.076 s, LEN mean 13788 m, median / its own 30 s run 1.000-1.160 (pair 4 1.120 = 14789 / 13209 m,
pair 8 1.160); at load 4-5 it had measured CT max 0.973 s and pair 4 at 1.126.
Before the altitude fit (the other planners, which now get it too, were not re-measured):
3 seeds, all planners, load 4-5: EXACT rate rrtconnect_anytime, rrtconnect,
informed_rrtstar, bitstar 100 %, rrtstar 97 %, rrt 93 % (an earlier run: rrtstar 80-93 %);
mean LEN 13145 m (anytime) vs 14865-15565 m (others), SMOO 0.931-0.939 for all; Tab. 5.16 fitness:
rrtconnect_anytime 84 %, bitstar 52 %, rrt 48 %, rrtconnect 44 %, informed_rrtstar 37 %,
rrtstar 35 %."""


def _goal_lift(problem: LocalProblem, cfg: PlannerConfig, world: PlanningWorld, grid: FloorGrid,
               plan_stop: Termination, on_candidate: Callable[[RawCandidate], None],
               t0: float, have_path: Callable[[], bool]) -> list[OwenQuery]:
    """Goal-side altitude relaxation (onboard.lpp.goal_lift) when the goal lies in a hole: the
    deterministic start -> lifted goal -> goal chains go to ``on_candidate`` at once (they are
    smoothed and verified like any tree path); returns the OMPL queries to lifted goals that lead
    rrtconnect_anytime's cycle: to the lowest lift once a chain is verified (``have_path()``),
    else to the lifts just above the ridge."""
    if not cfg.goal_lift:
        return []
    env = world.envelope
    terrain = world.terrain

    def floor_m(xy: FloatArray) -> FloatArray:
        e = np.asarray(terrain.elevation_m(xy[:, 0], xy[:, 1]), dtype=np.float64)
        return e + world.margin_v_m

    z_max = max(problem.start[2], problem.goal[2]) + cfg.z_headroom_m
    lifts = GoalLifts(problem.start, problem.goal, env, world.is_free, grid, floor_m, z_max,
                      cfg.verify_step_m, cfg.goal_lift_max_turns, stop=plan_stop)
    if not lifts.goal_in_hole:
        return []
    for poses in lifts.direct_paths()[: cfg.goal_lift_direct]:
        if plan_stop():
            break
        on_candidate(RawCandidate(poses, math.nan, True, 0, len(poses), time.monotonic() - t0))
    if cfg.planner != PlannerName.RRTCONNECT_ANYTIME:
        return []                          # single-tree planners: the direct chains only
    chosen = lifts.lowest() if have_path() else lifts.for_trees(cfg.goal_lift_trees)
    return [LiftedQuery(g, problem.goal, grid, env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                        problem.start, cfg, plan_stop)
            for g in chosen[: cfg.goal_lift_trees]]


@dataclass
class _Best:
    path: VerifiedPath
    cand: RawCandidate


def plan_local(problem: LocalProblem, config: PlannerConfig | None = None,
               termination: Termination | None = None, *, world: PlanningWorld) -> LocalPlanResult:
    """Plan from ``problem.start`` to ``problem.goal``; see the module docstring.

    ``termination`` (deadline OR cancel event) is combined with ``problem.budget_s``: the query
    ends at whichever comes first. Returns within the budget plus one motion check / one exact
    verification (measured worst overrun in `bench/lpp.py`).
    """
    t0 = time.monotonic()
    if not isinstance(problem, LocalProblem):
        raise LppError(f"problem: expected a LocalProblem, got {type(problem).__name__}")
    cfg = config if config is not None else PlannerConfig()
    if not isinstance(cfg, PlannerConfig):
        raise LppError(f"config: expected a PlannerConfig, got {type(cfg).__name__}")
    if not isinstance(world, PlanningWorld):
        raise LppError(f"world: expected a PlanningWorld, got {type(world).__name__}")
    if termination is not None and not isinstance(termination, Termination):
        raise LppError(f"termination: expected a Termination, got {type(termination).__name__}")
    # Internal deadline: the budget minus a small margin for preemption and the return path, so
    # the caller sees CT <= budget even when the process loses the CPU for tens of ms.
    hard_s = t0 + problem.budget_s - min(cfg.safety_margin_s, 0.1 * problem.budget_s)
    term = termination.sooner(hard_s) if termination is not None else Termination(deadline_s=hard_s)
    env = world.envelope

    def result(status: PlannerStatus, reason: str, **kw: object) -> LocalPlanResult:
        metrics = kw.pop("metrics", None) or PlanMetrics(ct_s=time.monotonic() - t0)
        return LocalPlanResult(status=status, metrics=metrics, reason=reason,  # type: ignore[arg-type]
                               planner=cfg.planner.value, seed=cfg.seed, **kw)  # type: ignore[arg-type]

    why = world.blocked_reason(problem.start)
    if why is not None:
        return result(PlannerStatus.INVALID_START, f"start {why}")
    why = world.blocked_reason(problem.goal)
    if why is not None:
        return result(PlannerStatus.INVALID_GOAL, f"goal {why}")

    seed_process(cfg.seed)
    grid = world.grid(cfg.grid_cell_m, cfg.grid_extra_margin_m)
    # The motion validator's guard fires at the planning deadline, so no inner OMPL loop (nor a
    # simplification after it) runs into the post-processing reserve.
    def query(descent_space: bool, range_m: float | None = None) -> OwenQuery:
        return OwenQuery(grid, env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                         problem.start, problem.goal, cfg, stop=plan_stop, descent_space=descent_space,
                         range_m=range_m)

    # Single-space planners take the space the start-goal pair needs: the descent space when the
    # goal is lower than a -2 deg straight glide reaches, else the climb space.
    horiz = float(np.hypot(*(problem.goal[:2] - problem.start[:2])))
    steep_descent = problem.start[2] - problem.goal[2] > horiz * math.tan(-env.gamma_min_rad)
    steep_climb = problem.goal[2] - problem.start[2] > horiz * math.tan(env.gamma_max_rad)
    # Altitude fitting (postprocess.fit_altitudes) removes the loops a tree vertex's random
    # altitude costs; when the goal itself needs loops to lose or gain height they stay anyway
    # (Tatra pairs 1 and 9: the same lengths with and without it), and the fit only costs time.
    fit_on = cfg.fit_altitudes and not (steep_descent or steep_climb)
    reserve = min(cfg.post_reserve_s, 0.4 * problem.budget_s)
    plan_stop = term.sooner(hard_s - reserve)
    step = cfg.verify_step_m

    def feasible(a: FloatArray, b: FloatArray) -> bool:
        return segment_free(a, b, env, world.is_free, step)

    best: _Best | None = None
    best_approx: tuple[float, VerifiedPath, RawCandidate] | None = None
    pending: list[RawCandidate] = []
    tried = 0
    rejected = 0
    last_reject = ""
    first_s = math.nan

    proc_max_s = 0.0
    # keep the last few per cent of the budget for building the waypoints and the metrics
    # (adaptive: 3 x the slowest exact chain verification seen, which is what the final steps
    # cost: one more verification + the waypoints + NCOL; under CPU contention it grows)
    verify_max_s = [0.01]
    fit_max_s = [0.005]      # slowest fit_altitudes so far (numpy only, no exact checks)

    def finish_s() -> float:
        return min(max(0.04, 3.0 * verify_max_s[0]), 0.25 * problem.budget_s)

    def verify(poses: FloatArray) -> tuple[VerifiedPath | None, str]:
        t = time.monotonic()
        try:
            return verify_through(poses, env, world.is_free, step)
        finally:
            verify_max_s[0] = max(verify_max_s[0], time.monotonic() - t)

    def _chain_length(poses: FloatArray, flat: bool = False) -> float:
        p = poses.copy()
        p[0], p[-1] = problem.start, problem.goal
        if flat:      # the horizontal route only: what fit_altitudes reaches when it fits
            p[:, 2] = p[0, 2]
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                return float(np.sum(dubins_airplane_lengths(p[:-1], p[1:], env)))
        except FlightError:
            return math.inf

    def process(c: RawCandidate) -> VerifiedPath | None:
        nonlocal proc_max_s
        t = time.monotonic()
        try:
            return _process(c)
        finally:
            proc_max_s = max(proc_max_s, time.monotonic() - t)

    def _process(c: RawCandidate) -> VerifiedPath | None:
        nonlocal tried, rejected, last_reject
        tried += 1
        poses = c.poses.copy()
        poses[0] = problem.start               # exact poses, never OMPL's copies of them
        if c.exact:
            poses[-1] = problem.goal            # a tree node within goal_tolerance_m -> the goal
        if c.route_only:
            # a horizontal route (RouteQuery): its altitudes are fitted, then verified
            vp = refit(poses, None)
            if vp is None:
                rejected += 1
                last_reject = "no fitted altitude profile of the route passed verification"
            return vp
        if cfg.smooth_algorithm6:
            poses = smooth_algorithm6(poses, feasible, stop=term)
        vp, why_not = verify(poses)
        if vp is None and cfg.smooth_algorithm6:
            # Algorithm 6 keeps nodes whose own edge may be infeasible in the exact geometry; the
            # raw simplified vertices are the other candidate of the same tree path.
            poses = c.poses.copy()
            poses[0] = problem.start
            if c.exact:
                poses[-1] = problem.goal
            vp, why_not = verify(poses)
        if c.exact:
            vp = refit(poses, vp)
        if vp is None:
            rejected += 1
            last_reject = why_not
            log.debug("candidate rejected: %s", why_not)
        return vp

    def refit(poses: FloatArray, vp: VerifiedPath | None,
              stop: Callable[[], bool] = term) -> VerifiedPath | None:
        """The altitude profile fitted over the route of ``poses`` (postprocess.fit_altitudes),
        verified; returned instead of ``vp`` only when it passes and is shorter."""
        if not fit_on or stop():
            return vp
        t = time.monotonic()
        fits = fit_altitudes(poses, env, world.terrain_floor_m, step, cfg.altitude_clearance_m)
        fit_max_s[0] = max(fit_max_s[0], time.monotonic() - t)
        for w in fits:
            if stop():
                break
            if vp is not None and _chain_length(w) >= vp.length_m - 1.0:
                continue
            wp, _ = verify(w)
            if wp is not None and (vp is None or wp.length_m < vp.length_m):
                return wp
        return vp

    def on_candidate(c: RawCandidate) -> None:
        nonlocal best, best_approx, first_s
        if math.isnan(first_s):
            first_s = c.t_found_s
        if not c.exact:
            d = float(np.linalg.norm(c.poses[-1, :3] - problem.goal[:3]))
            if best is None and (best_approx is None or d < best_approx[0] - 1.0) and not term():
                vp = process(c)
                if vp is not None:
                    best_approx = (d, vp, c)
            return
        # Triage by our own Dubins length through the simplified vertices (OMPL's lengths are not
        # trusted, and post-processing changes them a lot); verify at once when it may beat the
        # best and the slowest verification so far still fits before the hard deadline.
        # (with fitted altitudes a route is about as long as its horizontal chain)
        c.triage_m = _chain_length(c.poses, flat=fit_on)
        if best is not None and c.triage_m >= best.path.length_m * TRIAGE_SLACK:
            return
        if term() or term.remaining_s() < 1.5 * proc_max_s + finish_s():
            pending.append(c)
            return
        vp = process(c)
        if vp is not None and (best is None or vp.length_m < best.path.length_m):
            best = _Best(vp, c)

    if steep_descent or steep_climb:
        # a steep goal: chains that lose / gain the height along a detour of the required length
        # (onboard.lpp.detour), the optimum when one is free; they are all about that long, so
        # the first verified one ends the constructor
        for poses in detour_chains(problem.start, problem.goal, env, grid, max_chains=cfg.detour_chains):
            if plan_stop() or best is not None:
                break
            on_candidate(RawCandidate(poses, math.nan, True, 0, len(poses), time.monotonic() - t0))
    lifted = _goal_lift(problem, cfg, world, grid, plan_stop, on_candidate, t0,
                        lambda: best is not None)
    if cfg.planner == PlannerName.RRTCONNECT_ANYTIME:
        # restarts cycle: climb space, descent space, climb space with the long range (a direct
        # start-goal connection becomes possible; short edges find detours, long ones shortcuts);
        # with a goal in a hole, trees to lifted goals (onboard.lpp.goal_lift) lead the cycle
        qs: list[OwenQuery | RouteQuery] = [query(False), query(True)]
        if cfg.long_range_m > cfg.max_connection_distance_m:
            qs.append(query(False, cfg.long_range_m))
        if cfg.route_queries and fit_on:
            # a planar route tree before every Owen tree: its routes get fitted altitude
            # profiles (postprocess.fit_altitudes, so not without it). Left out when the goal
            # needs loops to lose or gain height, which its straight-distance reach cones exclude.
            rq = RouteQuery(grid, env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                            problem.start, problem.goal, cfg, stop=plan_stop)
            qs = [x for q in qs for x in (rq, q)]
        qs = list(lifted[:1]) + qs[:1] + list(lifted[1:]) + qs[1:]
        ntree, ompl_status = run_portfolio(qs, plan_stop, on_candidate, t0)
    else:
        ntree, ompl_status = query(steep_descent).run(plan_stop, on_candidate, t0)
    # Post-processing reserve: the most promising pending candidates, best first, until the hard
    # deadline (each exact check is short, so the overrun is bounded by one verification).
    pending.sort(key=lambda c: c.triage_m)
    for c in pending[: cfg.max_candidates]:
        # start another verification only if the slowest one so far still fits the budget
        if term() or term.remaining_s() < 1.5 * proc_max_s + finish_s():
            break
        if best is not None and c.triage_m >= best.path.length_m * TRIAGE_SLACK:
            continue
        vp = process(c)
        if vp is not None and (best is None or vp.length_m < best.path.length_m):
            best = _Best(vp, c)

    if best is not None and (cfg.refine_headings or cfg.refine_positions):
        # Remaining reserve: refine the best path only (every candidate would cost restarts):
        # headings of its vertices, then a local descent on their positions, then Algorithm 6
        # again (a moved vertex may have become redundant); exact checks throughout.
        check_max = [0.02]

        def timed_feasible(a: FloatArray, b: FloatArray) -> bool:
            # a refinement step makes up to 2 x tries checks between two polls of refine_stop;
            # a check that might not fit any more says "infeasible" (the vertex stays as it was)
            if term() or term.remaining_s() < 1.5 * check_max[0] + finish_s():
                return False
            t = time.monotonic()
            ok = feasible(a, b)
            check_max[0] = max(check_max[0], time.monotonic() - t)
            return ok

        # the work between two polls of refine_stop (a vectorised length evaluation of every
        # move of a vertex, or exact checks) grows with the vertex count and the CPU contention:
        # the largest gap seen so far is kept in reserve too
        last_poll = [time.monotonic()]
        gap_max = [0.0]

        def refine_stop() -> bool:
            now = time.monotonic()
            gap_max[0] = max(gap_max[0], now - last_poll[0])
            last_poll[0] = now
            return term() or term.remaining_s() < (max(2.0 * check_max[0], 1.5 * gap_max[0])
                                                   + finish_s())

        poses = best.path.vertices
        if cfg.refine_headings:
            poses = refine_headings(poses, env, timed_feasible, stop=refine_stop)
        if cfg.refine_positions:
            poses = refine_positions(poses, env, timed_feasible, refine_stop)
        if cfg.smooth_algorithm6 and len(poses) > 2 and not refine_stop():
            poses = smooth_algorithm6(poses, timed_feasible, stop=refine_stop)
        if not np.array_equal(poses, best.path.vertices):
            vp, _ = verify(poses)
            if vp is not None and vp.length_m < best.path.length_m:
                best = _Best(vp, best.cand)

    if best is not None and fit_on:
        # the refined vertices moved: fit the altitude profile over their route once more, if
        # the refinement left the time for it
        def fit_stop() -> bool:
            return term() or term.remaining_s() < 1.5 * (fit_max_s[0] + verify_max_s[0]) + finish_s()

        vp = refit(best.path.vertices, best.path, fit_stop)
        if vp is not None and vp is not best.path:
            best = _Best(vp, best.cand)

    if best is not None:
        chosen, cand, status, gdist, reason = best.path, best.cand, PlannerStatus.EXACT, 0.0, ""
    elif best_approx is not None:
        gdist, chosen, cand = best_approx
        status = PlannerStatus.APPROXIMATE
        reason = f"goal not reached; path ends {gdist:.0f} m from the goal (closest reachable)"
    else:
        ct = time.monotonic() - t0
        if tried:
            why = f"{rejected} of {tried} candidate paths failed exact verification (last: {last_reject})"
        else:
            why = f"no path found by {cfg.planner.value} (OMPL: {ompl_status})"
        st = PlannerStatus.CANCELLED if term.cancelled() else PlannerStatus.TIMEOUT
        return result(st, f"{why} within {ct:.3f} s",
                      metrics=PlanMetrics(ct_s=ct, ntree=ntree, candidates=tried, rejected=rejected,
                                          first_solution_s=first_s))

    waypoints = np.asarray(dubins_path_through(chosen.vertices, env, cfg.waypoint_spacing_m),
                           dtype=np.float64)
    coarse = np.asarray(dubins_path_through(chosen.vertices, env, SMOO_STEP_M), dtype=np.float64)
    ncol = int(world.obstacle_map.count_collisions(waypoints[:, :3]))
    length = _len_m(waypoints[:, :3])
    ct = time.monotonic() - t0
    metrics = PlanMetrics(ct_s=ct, len_m=length, smoo=_smoo(coarse[:, :3]), ntree=cand.ntree, nrrt=cand.nrrt,
                          npts=len(waypoints), ncol=ncol, ft_s=length / AIRSPEED_MPS,
                          first_solution_s=first_s, candidates=tried, rejected=rejected)
    if ncol:   # cannot happen after verify_through at a finer step; never return it as valid
        return result(PlannerStatus.TIMEOUT, f"internal: verified path has {ncol} colliding waypoints",
                      metrics=metrics)
    return result(status, reason, metrics=metrics, waypoints=waypoints, vertices=chosen.vertices,
                  goal_distance_m=gdist)
