"""The anytime Local Path Planner: ``LocalPathPlanner(world, config).solve(problem, termination)``
(dissertation 4.5, eq. 4.16, 5.6).

Contract: from ``problem.start`` to ``problem.goal`` (poses in the map frame) within
``problem.budget_s`` and the caller's `shared.planning.Termination` (deadline, cancel event),
whichever ends first; returns a `LocalPlanResult` whose status is a `PlannerStatus`: EXACT
(verified path to the goal), APPROXIMATE (verified path to the closest reachable pose), TIMEOUT /
CANCELLED (nothing verified), INVALID_START / INVALID_GOAL (with the reason). Misuse raises
`LppError`. A returned path always passed the exact verification: the Dubins airplane path
through its vertices (shared.flight, the asymmetric envelope), sampled every ``verify_step_m``,
is free in the exact obstacle map (``ObstacleMap.is_free``) and, in wind, is a ground track the
aircraft can hold (`PlanningWorld.ground_track_problem`: the wind triangle and the bank it needs
in the map's 4D wind along the path, eqs. 2.2, 3.9, 5.9); a candidate failing either is never
returned, the next one is tried. In wind every path of the query is planned with the wind-safe
turn radius of its region (`PlanningWorld.envelope_for`), so its turns are ground arcs the
aircraft holds downwind at full bank, and its local waypoints are lifted so the altitude the
autopilot commands on a leg is never below the path (`onboard.lpp.follow`; those altitudes are
verified too), and its loiters end with a short straight so that their helices turn on the side
their site was screened for (`onboard.lpp.climb.LOITER_LEAD_M`); in still air all four are
exactly the still-air planner. Among verified paths, one that is still free ``follow_buffer_m``
lower (room for the follower's altitude error; the buffer fades out within 1 km of the start and
the goal) beats one that is not, then the shorter one wins. Returns within the budget plus at
most one exact check.

Phases (the methods of the same names; `TimeBudget` holds the deadlines and the cost book):

1. ``_check_ends``: start and goal against the exact obstacle map.
2. ``_construct`` (``rrtconnect_anytime`` only; the thesis's planners are compared by their
   trees): deterministic candidates: ramp chains when the goal is steeper than a straight climb
   or descent reaches (`onboard.lpp.climb`); the straight route and the geodesic routes a 2 deg
   climb can follow (`onboard.lpp.routes`; each also without the vertices whose turns loop,
   `profile.shortened_route`), in the order of their estimated length, each with its altitude
   profile fitted and a loiter climb where it must climb faster than 2 deg allows
   (`onboard.lpp.profile`); and, when the straight route needs a loiter, loiters at sites
   clear of terrain off it (`climb.LoiterSites`). At most ``construct_share`` of the planning
   time, except that routes are fitted past it while nothing is verified or their estimate is
   below the best verified length (never past the planning deadline).
3. ``_search``: OMPL trees until the planning deadline (`_ompl_backend`): for
   ``rrtconnect_anytime`` RRTConnect restarted over a cycle of planar route trees, the ramp
   space, the helix space and the ramp space with Tab. 5.17's 10 km range; the thesis's planners
   (RRT*, RRT, ...) in one space. Every new raw path is a candidate.
4. Each candidate (``_consider``): triaged by our own length bound; smoothed with Algorithm 6
   using exact checks; verified; then its altitudes fitted over its route and verified again
   (the shorter verified one counts). A planar route gets its altitudes from the fit only.
   Candidates that arrive when the budget is short wait in a queue for ``_drain`` (the reserve).
5. ``_refine``: the best path's vertex headings and positions (exact checks), Algorithm 6 again;
   ``_refit``: its profile fitted once more if time is left.
6. ``_result``: local waypoints every ``waypoint_spacing_m`` (100 m, 5.6.5) from the Dubins path
   through the best vertices; the 5.2 metrics.

Anytime: a verified path exists as soon as the first candidate passes (a few ms on open terrain);
the rest of the budget only improves it. Blocking: runs on the calling thread and holds the GIL
inside OMPL's solve; the daemon uses `onboard.lpp.worker` (a persistent process) instead. Not
thread safe (one query at a time per planner). Call ``world.prepare(grid_cell_m,
grid_extra_margin_m)`` once per map before the first query (the worker does at map load), or the
first query spends its budget building the grids. Figures and tuning history: `docs/lpp.md`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from onboard.lpp._ompl_backend import OwenQuery, RawCandidate, RouteQuery, run_portfolio, seed_process
from onboard.lpp.budget import TimeBudget
from onboard.lpp.climb import LOITER_LEAD_M, LoiterSites, ramp_chains
from onboard.lpp.config import PlannerConfig, PlannerName
from onboard.lpp.errors import LppError
from onboard.lpp.floor_grid import FloorGrid
from onboard.lpp.follow import commanded_ceiling_m, lifted_waypoints
from onboard.lpp.postprocess import (VerifiedPath, refine_headings, refine_positions, segment_free,
                                     segments_free, smooth_algorithm6, verify_many, verify_through)
from onboard.lpp.problem import LocalPlanResult, LocalProblem, PlanMetrics
from onboard.lpp.profile import (FitSettings, climb_deficit_m, fit_altitudes, loiter_chain,
                                 route_estimate_m, shortened_route)
from onboard.lpp.routes import GeodesicRoutes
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
#: a candidate is post-processed only if its length bound is below this factor times the best
#: verified length (smoothing and refinement shorten a raw chain by 5-30 %)
TRIAGE_SLACK = 1.15
#: the climb allowances (m) of the planar route trees, one tree each (`RouteQuery`): routes that
#: need no loiter, routes over terrain a loiter of ~one turn reaches, any route under the ceiling
ROUTE_CLIMB_EXTRA_M = (0.0, 150.0, math.inf)
#: the loiter allowances (m) of the geodesic routes the constructor fits (`routes.GeodesicRoutes`)
GEODESIC_CLIMB_EXTRA_M = (0.0, 150.0, 400.0)
#: the follower's altitude buffer (``follow_buffer_m``) fades in over this distance from the
#: start and the goal, which are checked against the margins only
FOLLOW_BUFFER_FADE_M = 1000.0


@dataclass
class _Query:
    """The state of one `LocalPathPlanner.solve` call: the problem, its time plan, the floor grid
    and the candidate ledger (best verified path, best approximate one, the queue, the counts)."""

    problem: LocalProblem
    budget: TimeBudget
    grid: FloorGrid
    sites: LoiterSites
    geodesic: GeodesicRoutes
    best: VerifiedPath | None = None
    best_cand: RawCandidate | None = None
    approx: tuple[float, VerifiedPath, RawCandidate] | None = None
    pending: list[RawCandidate] = field(default_factory=list)
    tried: int = 0
    rejected: int = 0
    last_reject: str = ""
    first_s: float = math.nan
    ntree: int = 0
    ompl_status: str = "no solve"
    wind_rejected: int = 0                   # verified paths whose ground track cannot be held
    wind_reason: str = ""

    def offer(self, vp: VerifiedPath | None, cand: RawCandidate) -> None:
        if vp is not None and vp.beats(self.best):
            self.best, self.best_cand = vp, cand


class LocalPathPlanner:
    """The anytime local planner on one `PlanningWorld` (see the module docstring)."""

    def __init__(self, world: PlanningWorld, config: PlannerConfig | None = None) -> None:
        if not isinstance(world, PlanningWorld):
            raise LppError(f"world: expected a PlanningWorld, got {type(world).__name__}")
        cfg = config if config is not None else PlannerConfig()
        if not isinstance(cfg, PlannerConfig):
            raise LppError(f"config: expected a PlannerConfig, got {type(cfg).__name__}")
        self.world = world
        self.config = cfg
        self.env = world.envelope
        self.fit = FitSettings(step_m=cfg.verify_step_m, clearance_m=cfg.altitude_clearance_m,
                               n_loiter_points=cfg.loiter_points,
                               loiter_lead_m=0.0 if world.wind is None else LOITER_LEAD_M)
        self._buffer_m = cfg.follow_buffer_m
        self._ends: FloatArray | None = None       # (2, 2) start and goal (x, y) of the query

    # -- the query ------------------------------------------------------------------------------

    def solve(self, problem: LocalProblem, termination: Termination | None = None) -> LocalPlanResult:
        if not isinstance(problem, LocalProblem):
            raise LppError(f"problem: expected a LocalProblem, got {type(problem).__name__}")
        if termination is not None and not isinstance(termination, Termination):
            raise LppError(f"termination: expected a Termination, got {type(termination).__name__}")
        budget = TimeBudget(problem.budget_s, self.config, termination)
        self._ends = np.vstack([problem.start[:2], problem.goal[:2]])
        self.env = self.world.envelope_for(problem.start, problem.goal, self.config.z_headroom_m)
        invalid = self._check_ends(problem, budget)
        if invalid is not None:
            return invalid
        seed_process(self.config.seed)
        key = (self.config.grid_cell_m, self.config.grid_extra_margin_m)
        q = _Query(problem, budget, self.world.grid(*key),
                   self.world.loiter_sites(*key, self.env.r_min_m), self.world.geodesic_routes(*key))
        if self.config.planner is PlannerName.RRTCONNECT_ANYTIME:
            self._construct(q)      # the thesis's planners (Tab. 5.16) are compared by their trees
        self._search(q)
        self._drain(q)
        self._refine(q)
        self._refit(q)
        return self._result(q)

    def _check_ends(self, problem: LocalProblem, budget: TimeBudget) -> LocalPlanResult | None:
        for status, name, pose in ((PlannerStatus.INVALID_START, "start", problem.start),
                                   (PlannerStatus.INVALID_GOAL, "goal", problem.goal)):
            why = self.world.blocked_reason(pose)
            if why is not None:
                return self._outcome(status, f"{name} {why}", PlanMetrics(ct_s=budget.elapsed_s()))
        return None

    def _construct(self, q: _Query) -> None:
        """Phase 2: ramp chains for a steep goal, the fitted straight route, the geodesic
        routes, loiter sites off the straight route (module docstring); within
        ``construct_share`` of the planning time (the routes: see the module docstring), the
        trees get the rest."""
        s, g = q.problem.start, q.problem.goal
        stop = q.budget.plan.sooner(q.budget.t0_s + self.config.construct_share
                                    * (q.budget.plan.remaining_s() + q.budget.elapsed_s()))
        for poses in ramp_chains(s, g, self.env, q.grid, max_chains=self.config.ramp_chains):
            if stop() or q.best is not None:
                break       # all about as long: the first that verifies is as good as the rest
            self._consider(q, self._candidate(q, poses))
        if not (self.config.direct_fit and self.config.fit_altitudes) or stop():
            return
        # the straight route first (anytime: on open terrain a path in a few ms, elsewhere a
        # path with a loiter), then the shortest routes a 2 deg climb can follow with growing
        # loiter allowances (routes.GeodesicRoutes), each also without the vertices whose turns
        # loop, fitted in the order of their estimated length; past the share (never past the
        # planning deadline) while nothing is verified or the estimate is below the best
        # verified length (under load the share can end with the straight route's long loiter,
        # before the route that needs none is fitted)
        direct = np.vstack([s, g])
        self._consider(q, self._candidate(q, direct, route_only=True))
        deficit = climb_deficit_m(direct, self.env, self.world.terrain_floor_m, self.fit)
        up = self.env.tan_gamma_max * self.fit.slope_factor
        ceiling = max(s[2], g[2]) + self.config.z_headroom_m
        routes = [direct]
        for r in q.geodesic.routes(s, g, up, GEODESIC_CLIMB_EXTRA_M, ceiling):
            if r is None or q.budget.plan():
                continue
            # the grid route and the shortened one, both fitted: the shorter one may cross a
            # no-fly zone (the estimate does not see them) or need a loiter that does not fit
            for x in (r, shortened_route(r, self.env, self.world.terrain_floor_m, self.fit)):
                if not any(np.array_equal(x, y) for y in routes):
                    routes.append(x)
        for est, _, r in sorted((self._estimate_m(r), k, r) for k, r in enumerate(routes[1:])):
            if q.budget.plan() or (stop() and q.best is not None and est >= q.best.length_m):
                return
            c = self._candidate(q, r, route_only=True)
            c.triage_m = est
            self._consider(q, c)
        if stop() or deficit <= 0.0:
            return
        # the straight route must climb faster than the limit: loiter climbs at sites clear of
        # terrain (onboard.lpp.climb.LoiterSites), ranked by their detour
        for e in q.sites.entries(s, g, up, self.config.loiter_sites):
            if stop():
                break
            chain = loiter_chain(s, e[:4], int(e[4]), g, self.env, self.world.terrain_floor_m,
                                 self.fit, self._free_many, q.sites)
            if chain is not None:
                self._consider(q, self._candidate(q, chain))

    def _search(self, q: _Query) -> None:
        """Phase 3: the OMPL trees until the planning deadline."""
        cfg, env, stop = self.config, self.env, q.budget.plan
        s, g = q.problem.start, q.problem.goal

        def owen(helix: bool, range_m: float | None = None) -> OwenQuery:
            return OwenQuery(q.grid, env.r_min_m, env.gamma_min_rad, env.gamma_max_rad, s, g, cfg,
                             stop=stop, helix_space=helix, range_m=range_m)

        def take(c: RawCandidate) -> None:
            self._consider(q, c)

        t0 = q.budget.t0_s
        if cfg.planner is PlannerName.RRTCONNECT_ANYTIME:
            trees: list[OwenQuery | RouteQuery] = [owen(False), owen(True)]
            if cfg.long_range_m > cfg.max_connection_distance_m:
                trees.append(owen(False, cfg.long_range_m))
            if cfg.route_queries and cfg.fit_altitudes:
                routes = [RouteQuery(q.grid, env.r_min_m, env.gamma_min_rad, env.gamma_max_rad,
                                     s, g, cfg, stop=stop, climb_extra_m=x)
                          for x in ROUTE_CLIMB_EXTRA_M]
                trees = [t for i in range(max(len(routes), len(trees)))
                         for t in (routes[i:i + 1] + trees[i:i + 1])]
            q.ntree, q.ompl_status = run_portfolio(trees, stop, take, t0)
        else:
            # one space: the helix space when the goal climbs faster than a straight path can
            horiz = float(np.hypot(*(g[:2] - s[:2])))
            steep_climb = g[2] - s[2] > horiz * env.tan_gamma_max
            q.ntree, q.ompl_status = owen(steep_climb).run(stop, take, t0)

    def _drain(self, q: _Query) -> None:
        """The queued candidates, shortest bound first, while their processing still fits."""
        q.pending.sort(key=lambda c: c.triage_m)
        for c in q.pending[: self.config.max_candidates]:
            if not q.budget.fits(q.budget.worst_s["candidate"]):
                break
            if q.best is not None and c.triage_m >= q.best.length_m * TRIAGE_SLACK:
                continue
            q.offer(self._process(q, c), c)

    def _refine(self, q: _Query) -> None:
        """Phase 5: the best path's vertex headings, then positions, then Algorithm 6 again (a
        moved vertex may have become redundant), with exact checks, while the reserve lasts."""
        cfg = self.config
        if q.best is None or not (cfg.refine_headings or cfg.refine_positions):
            return
        budget = q.budget

        def feasible(a: FloatArray, b: FloatArray) -> bool:
            # a check that might not fit any more says "infeasible" (the vertex stays as it was)
            if not budget.fits(budget.worst_s["check"]):
                return False
            with budget.timed("check"):
                return self._free(a, b)

        budget.start_refinement()
        stop = budget.refine_stop
        poses = q.best.vertices
        if cfg.refine_headings:
            poses = refine_headings(poses, self.env, feasible, stop=stop)
        if cfg.refine_positions:
            poses = refine_positions(poses, self.env, feasible, stop)
        if cfg.smooth_algorithm6 and len(poses) > 2 and not stop():
            poses = smooth_algorithm6(poses, feasible, stop=stop)
        if not np.array_equal(poses, q.best.vertices):
            vp, _ = self._verify(q, poses)
            if q.best_cand is not None:
                q.offer(vp, q.best_cand)

    def _refit(self, q: _Query) -> None:
        """The refined vertices moved: their profile fitted once more, if that still fits."""
        if q.best is None or q.best_cand is None or not self.config.fit_altitudes:
            return
        w = q.budget.worst_s
        vp = self._fitted(q, q.best.vertices, q.best, cost_s=w["fit"] + w["verify"])
        if vp is not q.best:
            q.offer(vp, q.best_cand)

    # -- candidates -----------------------------------------------------------------------------

    def _candidate(self, q: _Query, poses: FloatArray, route_only: bool = False) -> RawCandidate:
        return RawCandidate(poses, math.nan, True, 0, len(poses), q.budget.elapsed_s(),
                            route_only=route_only)

    def _consider(self, q: _Query, c: RawCandidate) -> None:
        """Take one raw candidate: post-process it now if it may beat the best and its processing
        fits the budget, else queue it for `_drain`."""
        if math.isnan(q.first_s):
            q.first_s = c.t_found_s
        if not c.exact:
            d = float(np.linalg.norm(c.poses[-1, :3] - q.problem.goal[:3]))
            if q.best is None and (q.approx is None or d < q.approx[0] - 1.0) and not q.budget.hard():
                vp = self._process(q, c)
                if vp is not None:
                    q.approx = (d, vp, c)
            return
        if math.isnan(c.triage_m):
            c.triage_m = (self._estimate_m(c.poses) if c.route_only
                          else self._bound_m(q, c.poses, flat=self.config.fit_altitudes))
        if q.best is not None and c.triage_m >= q.best.length_m * TRIAGE_SLACK:
            return
        if not q.budget.fits(q.budget.worst_s["candidate"]):
            q.pending.append(c)
            return
        q.offer(self._process(q, c), c)

    def _estimate_m(self, poses: FloatArray) -> float:
        """A planar route's length once fitted, roughly (`profile.route_estimate_m`)."""
        return route_estimate_m(poses, self.env, self.world.terrain_floor_m, self.fit)

    def _bound_m(self, q: _Query, poses: FloatArray, flat: bool) -> float:
        """A cheap length estimate of a chain from the start to the goal, our own Dubins lengths
        (OMPL's are not trusted): ``flat``, what its route costs once its altitudes are fitted
        (the horizontal chain, at least the climb the goal needs at the limit); else the Dubins
        airplane chain through its vertices as they are."""
        p = poses.copy()
        p[0], p[-1] = q.problem.start, q.problem.goal
        if flat:
            p[:, 2] = p[0, 2]
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                chain = float(np.sum(dubins_airplane_lengths(p[:-1], p[1:], self.env)))
        except FlightError:
            return math.inf
        climb = float(q.problem.goal[2] - q.problem.start[2])
        return max(chain, climb / math.sin(self.env.gamma_max_rad)) if flat else chain

    def _process(self, q: _Query, c: RawCandidate) -> VerifiedPath | None:
        with q.budget.timed("candidate"):
            q.tried += 1
            poses = c.poses.copy()
            poses[0] = q.problem.start                # exact poses, never OMPL's copies of them
            if c.exact:
                poses[-1] = q.problem.goal             # a tree node within the goal tolerance
            if c.route_only:
                vp = self._fitted(q, poses, None)
                why = "no fitted altitude profile of the route passed verification"
            else:
                vp, why = self._smoothed(q, poses)
                if c.exact:
                    vp = self._fitted(q, poses, vp)
            if vp is None:
                q.rejected += 1
                q.last_reject = why
                log.debug("candidate rejected: %s", why)
            return vp

    def _smoothed(self, q: _Query, poses: FloatArray) -> tuple[VerifiedPath | None, str]:
        """Algorithm 6 with exact checks, verified; else the raw vertices, verified (Algorithm 6
        keeps nodes whose own edge may be infeasible in the exact geometry)."""
        if not self.config.smooth_algorithm6:
            return self._verify(q, poses)
        vp, why = self._verify(q, smooth_algorithm6(poses, self._free, stop=q.budget.hard))
        return (vp, why) if vp is not None else self._verify(q, poses)

    def _fitted(self, q: _Query, poses: FloatArray, vp: VerifiedPath | None,
                cost_s: float = 0.0) -> VerifiedPath | None:
        """The altitude profiles fitted over the route of ``poses`` (`profile.fit_altitudes`),
        verified; the shortest that passes if shorter than ``vp``, else ``vp``. Nothing starts
        unless ``cost_s`` still fits the budget."""
        if not self.config.fit_altitudes or not q.budget.fits(cost_s):
            return vp
        with q.budget.timed("fit"):
            fits = fit_altitudes(poses, self.env, self.world.terrain_floor_m, self.fit,
                                 self._free_many, q.sites)
        fits = [w for w in fits
                if vp is None or self._bound_m(q, w, flat=False) < vp.length_m - 1.0]
        if not fits or not q.budget.fits(q.budget.worst_s["verify"]):
            return vp
        with q.budget.timed("verify"):       # the wind checks count as verification
            held = [self._held(q, wp) for wp, _ in
                    verify_many(fits, self.env, self.world.is_free, self.config.verify_step_m)]
        best = vp
        for wp in held:
            if wp is not None:
                wp = self._buffer_checked(wp)
                if wp.beats(best):
                    best = wp
        return best

    def _verify(self, q: _Query, poses: FloatArray) -> tuple[VerifiedPath | None, str]:
        with q.budget.timed("verify"):
            vp, why = verify_through(poses, self.env, self.world.is_free, self.config.verify_step_m)
            ok = self._held(q, vp)
            ok = None if ok is None else self._buffer_checked(ok)
            return ok, (why if vp is None or ok is not None else q.wind_reason)

    def _held(self, q: _Query, vp: VerifiedPath | None) -> VerifiedPath | None:
        """A path free in the obstacle map, if its ground track can be held in the map's wind
        (`PlanningWorld.ground_track_problem`) and the altitudes the autopilot commands over its
        lifted waypoints are free (`_commanded_problem`); else None. Still air: ``vp``."""
        if vp is None or self.world.wind is None:
            return vp
        why = self.world.ground_track_problem(vp.samples, q.problem.t_s)
        if why is None:
            why = self._commanded_problem(vp)
        if why is not None:
            q.wind_rejected += 1
            q.wind_reason = f"ground track in the wind: {why}"
            return None
        return vp

    def _commanded_problem(self, vp: VerifiedPath) -> str | None:
        """None if the altitudes the autopilot commands over the lifted waypoints of ``vp``
        (`onboard.lpp.follow`) are free too, else where not."""
        p = vp.samples[:, :3]
        top = commanded_ceiling_m(p, self.config.waypoint_spacing_m)
        up = top > p[:, 2] + 0.5
        if not np.any(up):
            return None
        hi = p[up].copy()
        hi[:, 2] = top[up]
        free = self.world.is_free(hi)
        if bool(np.all(free)):
            return None
        x, y, z = hi[int(np.argmin(free))]
        return (f"the altitude the autopilot commands at ({x:.0f}, {y:.0f}) m, {z:.0f} m AMSL "
                f"(the leg's waypoint), is not free")

    def _buffer_checked(self, vp: VerifiedPath) -> VerifiedPath:
        """``vp`` with ``buffered`` set: its samples are still free ``follow_buffer_m`` lower
        (the buffer fading out within ``FOLLOW_BUFFER_FADE_M`` of the query's start and goal)."""
        if self._buffer_m <= 0.0 or self._ends is None:
            return vp
        p = vp.samples[:, :3]
        d = np.min(np.hypot(p[:, None, 0] - self._ends[None, :, 0],
                            p[:, None, 1] - self._ends[None, :, 1]), axis=1)
        low = p.copy()
        low[:, 2] -= self._buffer_m * np.minimum(1.0, d / FOLLOW_BUFFER_FADE_M)
        return dataclasses.replace(vp, buffered=bool(np.all(self.world.is_free(low))))

    def _free(self, a: FloatArray, b: FloatArray) -> bool:
        return segment_free(a, b, self.env, self.world.is_free, self.config.verify_step_m)

    def _free_many(self, a: FloatArray, b: FloatArray) -> NDArray[np.bool_]:
        return segments_free(a, b, self.env, self.world.is_free, self.config.verify_step_m)

    # -- the answer -----------------------------------------------------------------------------

    def _result(self, q: _Query) -> LocalPlanResult:
        ct = q.budget.elapsed_s
        if q.best is not None and q.best_cand is not None:
            chosen, cand, status, gdist, reason = q.best, q.best_cand, PlannerStatus.EXACT, 0.0, ""
        elif q.approx is not None:
            gdist, chosen, cand = q.approx
            status = PlannerStatus.APPROXIMATE
            reason = f"goal not reached; path ends {gdist:.0f} m from the goal (closest reachable)"
        else:
            if q.tried:
                why = (f"{q.rejected} of {q.tried} candidate paths failed exact verification "
                       f"(last: {q.last_reject})")
                if q.wind_rejected:
                    why += (f"; {q.wind_rejected} paths free of obstacles could not be held in "
                            f"the wind (last: {q.wind_reason})")
            else:
                why = f"no path found by {self.config.planner.value} (OMPL: {q.ompl_status})"
            st = PlannerStatus.CANCELLED if q.budget.hard.cancelled() else PlannerStatus.TIMEOUT
            t = ct()
            return self._outcome(st, f"{why} within {t:.3f} s",
                                 PlanMetrics(ct_s=t, ntree=q.ntree, candidates=q.tried,
                                             rejected=q.rejected, first_solution_s=q.first_s))
        env, spacing = self.env, self.config.waypoint_spacing_m
        if self.world.wind is None:
            waypoints = np.asarray(dubins_path_through(chosen.vertices, env, spacing),
                                   dtype=np.float64)
        else:       # in wind the waypoints keep the autopilot on or above the path (follow.py)
            waypoints = lifted_waypoints(chosen.vertices, env, spacing, self.config.verify_step_m)
        coarse = np.asarray(dubins_path_through(chosen.vertices, env, SMOO_STEP_M), dtype=np.float64)
        ncol = int(self.world.obstacle_map.count_collisions(waypoints[:, :3]))
        length = _len_m(waypoints[:, :3])
        metrics = PlanMetrics(ct_s=ct(), len_m=length, smoo=_smoo(coarse[:, :3]), ntree=cand.ntree,
                              nrrt=cand.nrrt, npts=len(waypoints), ncol=ncol,
                              ft_s=length / AIRSPEED_MPS, first_solution_s=q.first_s,
                              candidates=q.tried, rejected=q.rejected)
        if ncol:   # cannot happen after verify_through at a finer step; never return it as valid
            return self._outcome(PlannerStatus.TIMEOUT,
                                 f"internal: verified path has {ncol} colliding waypoints", metrics)
        return self._outcome(status, reason, metrics, waypoints=waypoints, vertices=chosen.vertices,
                             goal_distance_m=gdist)

    def _outcome(self, status: PlannerStatus, reason: str, metrics: PlanMetrics,
                 **paths: object) -> LocalPlanResult:
        return LocalPlanResult(status=status, metrics=metrics, reason=reason,
                               planner=self.config.planner.value, seed=self.config.seed,
                               **paths)  # type: ignore[arg-type]


def plan_local(problem: LocalProblem, config: PlannerConfig | None = None,
               termination: Termination | None = None, *, world: PlanningWorld) -> LocalPlanResult:
    """One query: ``LocalPathPlanner(world, config).solve(problem, termination)``."""
    return LocalPathPlanner(world, config).solve(problem, termination)
