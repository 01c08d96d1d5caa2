"""The OMPL side of the Local Path Planner (the only module of the project that imports ompl).

Spaces: `ob.OwenStateSpace(R_min, pitch)`, the Dubins airplane of Owen, Beard & McLain (the
dissertation's ref. [24], section 2.6), takes one symmetric pitch limit, and the envelope is
asymmetric (Twin Stratos: climb <= pi/90, descent <= pi/12). Two spaces, both admissible:

* the **ramp space**: pitch = the steeper limit (pi/12) and a motion validator that rejects
  every climb steeper than ``gamma_max`` (pi/90, measured on the horizontal 2D Dubins length,
  the low-altitude case); its motions are straight ramps that descend at up to 15 deg and climb
  at up to 2 deg, exactly the low-altitude paths of the envelope. (ompl.md: the asymmetric
  constructors of Vana/VanaOwen are not reachable from Python.)
* the **helix space**: pitch = the shallower limit (pi/90) for both directions; its
  high-altitude paths climb in helices, the only way to gain much height over a short horizontal
  distance; its descents are shallower than needed but admissible.

Validity: the conservative `FloorGrid`, scalar lookups per state, start and goal whitelisted (they
are checked against the exact obstacle map before planning). Motions are checked about every
100 m of Owen arc by OMPL's own Owen motion validator, wrapped by ours.

Termination: OMPL polls a `PlannerTerminationCondition` built from our `Termination` (deadline OR
cancel event); because RRTConnect's inner connect loop ignores it (ompl.md: 7 overruns in 16,000,
worst 214 s), our motion validator also rejects every motion once the termination fires, which
ends any inner loop within one motion check.

Headings: OMPL's yaw is counter-clockwise from +x, ours clockwise from north: yaw = pi/2 - chi.

RRT* rewiring ball: OMPL computes ``r = min(range, f * r_rrg(d, measure) * (log n / n)^(1/d))``
and lets us set only the factor ``f``. We pick ``f`` so the ball equals ``rewire_radius_m`` at
``n = REWIRE_REFERENCE_VERTICES`` (20, about the thesis's mean tree of 17, Tab. 5.15); the ball is
larger for smaller trees and shrinks as the tree grows, as RRT* requires.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from onboard.lpp.config import PlannerConfig, PlannerName
from onboard.lpp.floor_grid import FloorGrid

FloatArray = NDArray[np.float64]
REWIRE_REFERENCE_VERTICES = 20
_seeded = False


def quiet_ompl() -> None:
    """OMPL's console warnings (e.g. "RRTstar requires a symmetric space") are expected here."""
    ou.setLogLevel(ou.LOG_ERROR)


def seed_process(seed: int) -> bool:
    """Seed OMPL's global RNG. Only effective before the first draw in this process (ompl.md);
    returns True if it took effect. A persistent worker is therefore seeded once at start and a
    query sequence is reproducible given the seed and the order of queries."""
    global _seeded
    if _seeded:
        return False
    ou.RNG.setSeed(int(seed))
    _seeded = True
    return True


def yaw_from_chi(chi: float) -> float:
    """OMPL yaw (counter-clockwise from +x, in [-pi, pi), as SO(2) bounds require) of a heading."""
    return (math.pi / 2.0 - chi + math.pi) % (2.0 * math.pi) - math.pi


def chi_from_yaw(yaw: float) -> float:
    return math.atan2(math.cos(yaw), math.sin(yaw))   # pi/2 - yaw wrapped to (-pi, pi]


@dataclass
class RawCandidate:
    """A raw OMPL path: poses (K, 4) in our convention, OMPL's (unreliable) cost for triage."""

    poses: FloatArray
    ompl_cost_m: float
    exact: bool
    ntree: int
    nrrt: int
    t_found_s: float
    triage_m: float = math.nan      # our own length estimate, set by the planner
    route_only: bool = False        # a RouteQuery path: (x, y, heading) only, altitudes to fit


class _OwenLength(ob.OptimizationObjective):
    """Path length as the Owen distance, without PathLengthOptimizationObjective's informed sampler
    (which raises "PathLengthDirectInfSampler only supports RealVector, SE2..." in Owen space,
    ompl.md); BIT* and Informed RRT* then fall back to rejection sampling."""

    def __init__(self, si: ob.SpaceInformation) -> None:
        super().__init__(si)
        self._si = si

    def motionCost(self, a: ob.State, b: ob.State) -> ob.Cost:  # noqa: N802 (OMPL API)
        return ob.Cost(self._si.distance(a, b))

    def stateCost(self, s: ob.State) -> ob.Cost:  # noqa: N802
        return ob.Cost(0.0)


class _GuardedMotionValidator(ob.MotionValidator):
    """Owen motion validator + climb / descent caps + termination guard (module docstring).

    A motion climbing more than ``tan_climb`` (descending more than ``tan_descent``) times its
    horizontal 2D Dubins length is rejected; ``math.inf`` leaves that direction to the space."""

    def __init__(self, si: ob.SpaceInformation, inner: ob.MotionValidator, r_min_m: float,
                 tan_climb: float, tan_descent: float, stop: Callable[[], bool]) -> None:
        super().__init__(si)
        self._inner = inner
        self._stop = stop
        self._tan_up = tan_climb
        self._tan_down = tan_descent
        self._d2 = ob.DubinsStateSpace(r_min_m)
        self._a = self._d2.allocState()
        self._b = self._d2.allocState()
        self.stopped = 0

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL API)
        if self._stop():
            self.stopped += 1
            return False
        dz = s2[2] - s1[2]
        cap = self._tan_up if dz > 0.0 else self._tan_down
        if cap != math.inf:
            a, b = self._a, self._b
            a.setX(s1[0]); a.setY(s1[1]); a.setYaw(s1.getYaw())   # noqa: E702
            b.setX(s2[0]); b.setY(s2[1]); b.setYaw(s2.getYaw())   # noqa: E702
            if abs(dz) > self._d2.distance(a, b) * cap + 1e-6:
                return False
        return bool(self._inner.checkMotion(s1, s2))


class _Query:
    """What `run_portfolio` needs of a query besides its planner: the simplifier and the tree size
    (subclasses set ``si`` and ``config``)."""

    si: ob.SpaceInformation
    config: PlannerConfig

    def simplify(self, path: og.PathGeometric) -> og.PathGeometric:
        """OMPL's safe simplifiers only (ompl.md: partialShortcutPath, smoothBSpline and
        ropeShortcutPath produced collisions, broken paths or hangs)."""
        p = og.PathGeometric(path)
        if self.config.simplify_ompl and p.getStateCount() > 2:
            ps = og.PathSimplifier(self.si)
            ps.reduceVertices(p)
            ps.collapseCloseVertices(p)
        return p

    def tree_size(self, planner: ob.Planner) -> int:
        data = ob.PlannerData(self.si)
        planner.getPlannerData(data)
        return int(data.numVertices())


class OwenQuery(_Query):
    """One query's OMPL objects: space, SpaceInformation, ProblemDefinition, planner factory.

    Cheap to build (microseconds); the expensive per-map part is the `FloorGrid`, built once.
    Not thread safe; one query at a time per process (``solve()`` holds the GIL anyway).
    """

    def __init__(self, grid: FloorGrid, r_min_m: float, gamma_min_rad: float, gamma_max_rad: float,
                 start: FloatArray, goal: FloatArray, config: PlannerConfig,
                 stop: Callable[[], bool], helix_space: bool = False,
                 range_m: float | None = None) -> None:
        quiet_ompl()
        self.helix_space = helix_space
        self.range_m = float(range_m if range_m is not None else config.max_connection_distance_m)
        self.grid = grid
        self.config = config
        self._stop = stop
        x_lo, x_hi, y_lo, y_hi = grid.bounds_m
        # Altitude band of the samples: within z_headroom_m of the start/goal altitudes. Uniform
        # samples over the whole column (terrain min .. max) mostly land far above what a 2 deg
        # climb reaches from the start; the band keeps the tree reachable.
        z_lo = max(grid.terrain_min_m, min(start[2], goal[2]) - config.z_headroom_m)
        z_hi = max(start[2], goal[2]) + config.z_headroom_m + 1.0
        # Ramp space: the steeper limit + caps on the other direction; helix space: the shallower
        # limit both ways (module docstring). `run_portfolio` alternates both.
        steep, shallow = max(-gamma_min_rad, gamma_max_rad), min(-gamma_min_rad, gamma_max_rad)
        self.space = ob.OwenStateSpace(r_min_m, shallow if helix_space else steep)
        b = ob.RealVectorBounds(3)
        for i, (lo, hi) in enumerate(((x_lo, x_hi), (y_lo, y_hi), (z_lo, z_hi))):
            b.setLow(i, lo)
            b.setHigh(i, hi)
        self.space.setBounds(b)
        self.si = ob.SpaceInformation(self.space)
        sx, sy, sz = float(start[0]), float(start[1]), float(start[2])
        gx, gy, gz = float(goal[0]), float(goal[1]), float(goal[2])
        is_valid = grid.is_valid

        def valid(s: ob.State) -> bool:
            x, y, z = s[0], s[1], s[2]
            if is_valid(x, y, z):
                return True
            # start / goal were verified against the exact map; the grid is conservative
            return ((abs(x - sx) < 1e-3 and abs(y - sy) < 1e-3 and abs(z - sz) < 1e-3)
                    or (abs(x - gx) < 1e-3 and abs(y - gy) < 1e-3 and abs(z - gz) < 1e-3))

        self._valid = valid
        self.si.setStateValidityChecker(valid)
        self.si.setStateValidityCheckingResolution(
            min(1.0, grid.cell_m / self.space.getMaximumExtent()))
        self.si.setup()
        caps = (math.inf, math.inf) if helix_space else (
            math.tan(gamma_max_rad) if gamma_max_rad < steep else math.inf,
            math.tan(-gamma_min_rad) if -gamma_min_rad < steep else math.inf)
        self.motion_validator = _GuardedMotionValidator(
            self.si, self.si.getMotionValidator(), r_min_m, caps[0], caps[1], stop)
        self.si.setMotionValidator(self.motion_validator)
        self.start_state = self._state(start)
        self.goal_state = self._state(goal)
        for what, st in (("start", self.start_state), ("goal", self.goal_state)):
            if not (self.si.satisfiesBounds(st) and self.si.isValid(st)):
                raise AssertionError(f"internal: {what} state rejected by OMPL after the exact check")
        self.pdef = self._new_pdef()

    def _state(self, pose: FloatArray) -> ob.State:
        s = self.space.allocState()
        s[0], s[1], s[2] = float(pose[0]), float(pose[1]), float(pose[2])
        s.setYaw(yaw_from_chi(float(pose[3])))
        return s

    def _new_pdef(self) -> ob.ProblemDefinition:
        pd = ob.ProblemDefinition(self.si)
        pd.setStartAndGoalStates(self.start_state, self.goal_state, self.config.goal_tolerance_m)
        name = self.config.planner
        if name in (PlannerName.INFORMED_RRTSTAR, PlannerName.BITSTAR):
            pd.setOptimizationObjective(_OwenLength(self.si))
        else:
            pd.setOptimizationObjective(ob.PathLengthOptimizationObjective(self.si))
        return pd

    def make_planner(self) -> ob.Planner:
        c = self.config
        name = c.planner
        if name == PlannerName.RRT:
            p = og.RRT(self.si)
            p.setRange(self.range_m)
            p.setGoalBias(c.goal_bias)
        elif name in (PlannerName.RRTCONNECT, PlannerName.RRTCONNECT_ANYTIME):
            p = og.RRTConnect(self.si)
            p.setRange(self.range_m)
        elif name in (PlannerName.RRTSTAR, PlannerName.INFORMED_RRTSTAR):
            p = og.RRTstar(self.si) if name == PlannerName.RRTSTAR else og.InformedRRTstar(self.si)
            p.setRange(self.range_m)
            p.setGoalBias(c.goal_bias)
            p.setKNearest(False)
            p.setRewireFactor(self._rewire_factor())
        elif name == PlannerName.BITSTAR:
            p = og.BITstar(self.si)
            p.setRewireFactor(max(1.0, self._rewire_factor()))
            p.setSamplesPerBatch(50)
        else:  # pragma: no cover - PlannerName is closed
            raise AssertionError(name)
        p.setProblemDefinition(self.pdef)
        p.setup()
        return p

    def _rewire_factor(self) -> float:
        d = 4.0   # Owen space: R^3 x SO(2)
        measure = self.si.getSpaceMeasure()
        unit_ball = math.pi ** (d / 2.0) / math.gamma(d / 2.0 + 1.0)
        r_rrg = 2.0 * (1.0 + 1.0 / d) ** (1.0 / d) * (measure / unit_ball) ** (1.0 / d)
        n = REWIRE_REFERENCE_VERTICES
        shrink = (math.log(n) / n) ** (1.0 / d)
        return max(1e-3, self.config.rewire_radius_m / (r_rrg * shrink))

    def poses_of(self, path: og.PathGeometric) -> FloatArray:
        states = path.getStates()
        out = np.empty((len(states), 4))
        for k, s in enumerate(states):
            out[k] = (s[0], s[1], s[2], chi_from_yaw(s.getYaw()))
        return out

    def run(self, plan_stop: Callable[[], bool], on_candidate: Callable[[RawCandidate], None],
            t0: float) -> tuple[int, str]:
        """Plan until ``plan_stop()``; call ``on_candidate`` with every new raw path.

        Returns (NTREE of the last tree, OMPL's last status string). Anytime planners are solved
        in slices of ``chunk_s`` (a solve() continues the same tree); ``rrtconnect_anytime``
        restarts RRTConnect after each solution; ``rrt`` and ``rrtconnect`` stop at the first.
        """
        c = self.config
        name = c.planner
        restarts = name == PlannerName.RRTCONNECT_ANYTIME
        first_only = name in (PlannerName.RRT, PlannerName.RRTCONNECT)
        planner = self.make_planner()
        last_key: tuple[float, int] | None = None
        ntree = 0
        status = "no solve"
        while not plan_stop():
            slice_end = time.monotonic() + c.chunk_s
            if restarts or first_only:
                ptc = ob.PlannerTerminationCondition(plan_stop)
            else:
                ptc = ob.PlannerTerminationCondition(lambda: plan_stop() or time.monotonic() >= slice_end)
            st = planner.solve(ptc)
            status = st.asString()
            if st.getStatus() in (ob.PlannerStatus.INVALID_START, ob.PlannerStatus.INVALID_GOAL,
                                  ob.PlannerStatus.CRASH, ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE):
                break
            ntree = self.tree_size(planner)
            if self.pdef.hasSolution():
                exact = self.pdef.hasExactSolution()
                raw = self.pdef.getSolutionPath()
                key = (round(raw.length(), 3), raw.getStateCount())
                if key != last_key:
                    last_key = key
                    nrrt = raw.getStateCount()
                    simp = self.simplify(raw) if exact else og.PathGeometric(raw)
                    on_candidate(RawCandidate(self.poses_of(simp), float(simp.length()), exact,
                                              ntree, nrrt, time.monotonic() - t0))
                if exact and first_only:
                    break
            if restarts:
                planner.clear()
                self.pdef.clearSolutionPaths()
        return ntree, status


class RouteQuery(_Query):
    """A horizontal route query (2.5D): RRTConnect in OMPL's planar `DubinsStateSpace(R_min)`.

    Why: in the Owen spaces every tree vertex carries a random altitude, and a 2 deg climb limit
    makes most shortcuts between vertices infeasible or long; but what the aircraft needs from
    the tree is a horizontal route whose altitude profile can be flown, and
    `onboard.lpp.profile.fit_altitudes` gives a route its lowest profile, with a loiter climb where
    the route climbs faster than 2 deg allows. A planar state (x, y, heading) is valid when some
    admissible altitude exists there below its ``top``: the floor of its `FloorGrid` cell
    (terrain + margins) is below the top and that altitude is not inside a no-fly band (else the
    band's top is below the top). The top is the lowest of the ceiling ``max(start z, goal z) +
    z_headroom_m`` and two reach cones widened by ``climb_extra_m``: what a climb at gamma_max
    from the start reaches over the straight distance, and what a descent at gamma_min to the goal
    leaves. With ``climb_extra_m = 0`` the tree finds routes that need no loiter (round the
    terrain); a larger allowance admits routes over terrain that a loiter of about that height
    makes reachable (``inf``: the ceiling only). The planner cycles several allowances, because a
    single one returns the same route every time when the straight line is valid. Routes over
    terrain above the top are pruned in the tree. Candidates carry only (x, y, heading); the
    planner fits their altitudes and verifies them exactly like every other candidate.

    Same interface as `OwenQuery` for `run_portfolio` (``route_only`` marks its candidates).
    """

    route_only = True
    helix_space = False
    #: a turn without a route is abandoned after this (s); a connected planar space gives
    #: RRTConnect its route in a few ms
    restart_cap_s = 0.1

    def __init__(self, grid: FloorGrid, r_min_m: float, gamma_min_rad: float, gamma_max_rad: float,
                 start: FloatArray, goal: FloatArray, config: PlannerConfig,
                 stop: Callable[[], bool], range_m: float | None = None,
                 climb_extra_m: float = math.inf) -> None:
        quiet_ompl()
        self.range_m = float(range_m if range_m is not None else config.max_connection_distance_m)
        self.climb_extra_m = float(climb_extra_m)
        self.grid = grid
        self.config = config
        x_lo, x_hi, y_lo, y_hi = grid.bounds_m
        self.space = ob.DubinsStateSpace(r_min_m, False)
        b = ob.RealVectorBounds(2)
        b.setLow(0, x_lo); b.setHigh(0, x_hi)      # noqa: E702
        b.setLow(1, y_lo); b.setHigh(1, y_hi)      # noqa: E702
        self.space.setBounds(b)
        self.si = ob.SpaceInformation(self.space)
        sx, sy, sz = float(start[0]), float(start[1]), float(start[2])
        gx, gy, gz = float(goal[0]), float(goal[1]), float(goal[2])
        ceiling = max(sz, gz) + config.z_headroom_m
        up, down = math.tan(gamma_max_rad), math.tan(-gamma_min_rad)
        extra = self.climb_extra_m
        column = grid.column
        hypot = math.hypot

        def top_at(x: float, y: float) -> float:
            if extra == math.inf:
                return ceiling
            return min(ceiling, sz + up * hypot(x - sx, y - sy) + extra,
                       gz + down * hypot(x - gx, y - gy) + extra)

        def valid(s: ob.State) -> bool:
            x, y = s.getX(), s.getY()
            if ((abs(x - sx) < 1e-3 and abs(y - sy) < 1e-3)
                    or (abs(x - gx) < 1e-3 and abs(y - gy) < 1e-3)):
                return True                    # verified against the exact map before planning
            col = column(x, y)
            if col is None:
                return False
            floor, lo, hi = col
            top = top_at(x, y)
            if floor > top:
                return False
            return floor < lo or floor > hi or hi < top      # at the floor, or above the band

        self._valid = valid
        self._column = column
        self._top = top_at
        self.si.setStateValidityChecker(valid)
        self.si.setStateValidityCheckingResolution(
            min(1.0, grid.cell_m / self.space.getMaximumExtent()))
        self.si.setup()
        self.motion_validator = _StopMotionValidator(self.si, self.si.getMotionValidator(), stop)
        self.si.setMotionValidator(self.motion_validator)
        self.start_pose = np.asarray(start, dtype=np.float64)
        self.goal_pose = np.asarray(goal, dtype=np.float64)
        self.start_state = self._state(start)
        self.goal_state = self._state(goal)
        self.pdef = ob.ProblemDefinition(self.si)
        self.pdef.setStartAndGoalStates(self.start_state, self.goal_state, config.goal_tolerance_m)
        self.pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(self.si))

    def _state(self, pose: FloatArray) -> ob.State:
        s = self.space.allocState()
        s.setX(float(pose[0])); s.setY(float(pose[1]))           # noqa: E702
        s.setYaw(yaw_from_chi(float(pose[3])))
        return s

    def make_planner(self) -> ob.Planner:
        p = og.RRTConnect(self.si)
        p.setRange(self.range_m)
        p.setProblemDefinition(self.pdef)
        p.setup()
        return p

    def poses_of(self, path: og.PathGeometric) -> FloatArray:
        """(x, y, z, heading); z is the lowest admissible altitude of the cell (a placeholder:
        `fit_altitudes` replaces every intermediate altitude), start and goal exact."""
        states = path.getStates()
        out = np.empty((len(states), 4))
        for k, s in enumerate(states):
            x, y = s.getX(), s.getY()
            col = self._column(x, y)
            z = min(col[0], self._top(x, y)) if col is not None else self.start_pose[2]
            out[k] = (x, y, z, chi_from_yaw(s.getYaw()))
        out[0] = self.start_pose
        out[-1, 2] = self.goal_pose[2]
        return out


class _StopMotionValidator(ob.MotionValidator):
    """OMPL's own motion validator + the termination guard of `_GuardedMotionValidator`."""

    def __init__(self, si: ob.SpaceInformation, inner: ob.MotionValidator,
                 stop: Callable[[], bool]) -> None:
        super().__init__(si)
        self._inner = inner
        self._stop = stop
        self.stopped = 0

    def checkMotion(self, s1: ob.State, s2: ob.State) -> bool:  # noqa: N802 (OMPL API)
        if self._stop():
            self.stopped += 1
            return False
        return bool(self._inner.checkMotion(s1, s2))


def run_portfolio(queries: list[OwenQuery | RouteQuery], plan_stop: Callable[[], bool],
                  on_candidate: Callable[[RawCandidate], None], t0: float) -> tuple[int, str]:
    """``rrtconnect_anytime``: RRTConnect restarted until ``plan_stop()``, cycling through the
    given queries (ramp and helix spaces, planar routes); every solution is a candidate
    (ompl.md's recipe that met < 1 s worst case, with the pitch variants in one process instead of
    two). A turn ends at its solution or after ``restart_s`` (a `RouteQuery`: its own shorter
    ``restart_cap_s``); a route query whose planar space showed no route in two consecutive turns
    (its reach cones are a heuristic, they may cut every route) leaves the cycle."""
    queries = list(queries)
    planners = {id(q): q.make_planner() for q in queries}   # one per query, however often it turns
    misses = {id(q): 0 for q in queries}     # consecutive turns without a solution, per query
    ntree, status, k = 0, "no solve", 0
    cap = queries[0].config.restart_s
    while queries and not plan_stop():
        i = k % len(queries)
        k += 1
        q = queries[i]
        planner = planners[id(q)]
        route = getattr(q, "route_only", False)
        # a tree stuck in a bad region is abandoned after restart_s (restart strategy)
        t_end = time.monotonic() + (min(cap, q.restart_cap_s) if route else cap)  # type: ignore[union-attr]
        st = planner.solve(ob.PlannerTerminationCondition(
            lambda: plan_stop() or time.monotonic() >= t_end))
        status = st.asString()
        bad = st.getStatus() in (ob.PlannerStatus.INVALID_START, ob.PlannerStatus.INVALID_GOAL,
                                 ob.PlannerStatus.CRASH, ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE)
        if bad and not route:
            break
        if not bad and q.pdef.hasExactSolution():
            misses[id(q)] = 0
            ntree = q.tree_size(planner)
            raw = q.pdef.getSolutionPath()
            simp = q.simplify(raw)
            on_candidate(RawCandidate(q.poses_of(simp), float(simp.length()), True, ntree,
                                      raw.getStateCount(), time.monotonic() - t0,
                                      route_only=route))
        else:
            misses[id(q)] += 1
        planner.clear()
        q.pdef.clearSolutionPaths()
        if route and (bad or misses[id(q)] >= 2) and not plan_stop():
            # every turn of this query leaves the cycle (it may hold several); k points at the
            # query after this turn's in the remaining cycle
            k = sum(1 for other in queries[:i] if other is not q)
            queries = [other for other in queries if other is not q]
    return ntree, status
