"""Goal-side altitude relaxation for the Local Path Planner ("loiter to altitude").

The problem it solves (AdaptiveLPP1's first leg, issue 8): a goal in a valley behind a ridge. The
path must cross the ridge and then lose more height than the -2 deg (``gamma_min``) descent limit
allows over the remaining horizontal distance; only high-altitude Dubins airplane paths (helices,
Owen et al. 2014) lose it. OMPL's climb space rejects those descents (its validator enforces
-2 deg on the planar length while OMPL's own geometry would descend at up to 15 deg) and its
descent space (symmetric pi/90) needs both trees to meet through a rare helix edge, so within the
0.63 s search RRTConnect found no path in about a third of the queries.

The relaxation: plan to a *lifted goal* G' above the goal and finish with our own Dubins airplane
leg G' -> goal, which descends in helices at the limit angle, as an autopilot's loiter-to-altitude
does. G' lies on one of the goal's two turning circles, a quarter turn before the goal, ``k``
helix turns of height ``2 pi R tan|gamma_min|`` (about 103 m) above it, so the final leg is that
quarter turn plus ``k`` helix turns on the circle of the side chosen (the shortest Dubins path;
`shared.flight.dubins` puts a descent's helix at the goal end). Only lifts whose final leg passes
the exact check are used; every path built from them is post-processed and verified by the
planner like any other candidate (never returned unverified).

Two uses, both through the planner's normal candidate pipeline:

* `GoalLifts.direct_paths`: the cheap deterministic constructor tried first: ``[start, goal]``
  and ``[start, G', goal]`` for every usable lift (one Dubins leg + the helix leg).
* `LiftedQuery`: an `OwenQuery` in the climb space whose OMPL goal is G' (a level or climbing
  problem the trees solve quickly); every raw path it returns gets the goal appended. When a
  direct chain is verified, a tree to the *lowest* lift leads rrtconnect_anytime's cycle (it finds
  the ways around the ridge's high part); otherwise trees to the lift just above the ridge and to
  the next lower one do (`GoalLifts.for_trees`).

Pure numpy except `LiftedQuery` (a thin subclass of the OMPL query). Not thread safe; blocking,
microseconds to a few milliseconds per call.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from onboard.lpp._ompl_backend import OwenQuery
from onboard.lpp.floor_grid import FloorGrid
from onboard.lpp.postprocess import FreeFn
from shared.flight import Envelope, FlightError
from shared.flight.dubins import dubins_airplane_path

FloatArray = NDArray[np.float64]
#: ``floor_m(xy (N, 2)) -> (N,)`` terrain + vertical margin, m AMSL (NaN outside the map)
FloorFn = Callable[[FloatArray], FloatArray]

#: arc flown on the goal's turning circle between the lifted pose and the goal (rad)
LEAD_ARC_RAD = math.pi / 2.0


def turn_height_m(env: Envelope) -> float:
    """Height lost in one full helix turn of radius R_min at the descent limit (m), ~103 m."""
    return 2.0 * math.pi * env.r_min_m * math.tan(-env.gamma_min_rad)


def lift_height_m(env: Envelope, turns: int, arc_rad: float = LEAD_ARC_RAD) -> float:
    """Height of the lifted pose above the goal for ``turns`` helix turns of radius R_min after
    the lead arc: the final leg's horizontal length is then exactly ``(arc + 2 pi turns) R`` at
    the descent limit, so `shared.flight.dubins` flies ``turns`` helix turns of radius R (its
    helix radius rule enlarges the radius only for a remainder; 1e-6 keeps rounding from
    dropping a turn, which would double the radius)."""
    r = env.r_min_m
    return (arc_rad + 2.0 * math.pi * turns) * r * math.tan(-env.gamma_min_rad) * (1.0 + 1e-6)


def lifted_pose(goal: FloatArray, env: Envelope, dz_m: float, side: int,
                arc_rad: float = LEAD_ARC_RAD) -> FloatArray:
    """The pose ``arc_rad`` back along the goal's turning circle on ``side`` (+1 right / clockwise,
    -1 left), ``dz_m`` above the goal. Headings clockwise from north (map frame: x east, y north)."""
    x, y, z, chi = (float(v) for v in goal)
    r = env.r_min_m
    # centre of the circle: right of the velocity (sin chi, cos chi) for side +1, left for -1
    cx, cy = x + side * r * math.cos(chi), y - side * r * math.sin(chi)
    chi0 = chi - side * arc_rad                       # heading a quarter turn earlier
    # position on the circle: the centre minus the right-normal at chi0
    px, py = cx - side * r * math.cos(chi0), cy + side * r * math.sin(chi0)
    return np.array([px, py, z + dz_m, chi0 % (2.0 * math.pi)])


@dataclass(frozen=True)
class GoalLift:
    """A lifted goal whose exact final leg to the goal is free: ``pose`` (4,), ``dz_m`` above the
    goal, ``side`` (+1 right, -1 left), ``turns`` = helix turns of ``turn_height_m``."""

    pose: FloatArray
    dz_m: float
    side: int
    turns: int


class GoalLifts:
    """The usable lifts of one query's goal (built per query; ~1-5 ms for a dozen lifts)."""

    def __init__(self, start: FloatArray, goal: FloatArray, env: Envelope, is_free: FreeFn,
                 grid: FloorGrid, floor_m: FloorFn, z_max_m: float, step_m: float,
                 max_turns: int, stop: Callable[[], bool] | None = None) -> None:
        self.start = np.asarray(start, dtype=np.float64)
        self.goal = np.asarray(goal, dtype=np.float64)
        self.env = env
        lifts: list[GoalLift] = []
        k_max = 0
        while k_max < max_turns and goal[2] + lift_height_m(env, k_max + 1) <= z_max_m:
            k_max += 1
        for side in (1, -1):
            if k_max == 0 or (stop is not None and stop()):
                break
            # The legs of all k share one circle and one slope and end at the goal, so the leg
            # of k turns is the lower part of the leg of k_max turns: one sampling finds the
            # lowest blocked altitude of the helix on this side (a filter only: every chain
            # built from a lift is verified exactly by the planner).
            top = lifted_pose(self.goal, env, lift_height_m(env, k_max), side)
            try:
                with np.errstate(invalid="ignore", divide="ignore"):
                    pts = dubins_airplane_path(top, self.goal, env).sample(step_m)
            except FlightError:
                continue
            blocked = ~np.asarray(is_free(pts[:, :3]), dtype=bool)
            z_block = float(np.min(pts[blocked, 2])) if blocked.any() else math.inf
            for k in range(1, k_max + 1):
                dz = lift_height_m(env, k)
                p = lifted_pose(self.goal, env, dz, side)
                if p[2] < z_block - 1.0 and grid.is_valid(float(p[0]), float(p[1]), float(p[2])):
                    lifts.append(GoalLift(p, dz, side, k))
        self.lifts = tuple(lifts)
        self._grid = grid
        self.needed_z_m = self._needed_altitude(floor_m, grid.cell_m)

    def _needed_altitude(self, floor_m: FloorFn, step_m: float) -> float:
        """The highest floor (terrain + vertical margin, m AMSL) under the straight start-goal
        line: a lift at or above it leaves the trees a level or climbing problem."""
        n = max(2, int(np.hypot(*(self.goal[:2] - self.start[:2])) / max(step_m, 1.0)) + 1)
        t = np.linspace(0.0, 1.0, n)
        xy = self.start[:2] + t[:, None] * (self.goal[:2] - self.start[:2])
        floor = np.asarray(floor_m(xy), dtype=np.float64)
        floor = floor[np.isfinite(floor)]
        return float(np.max(floor)) if floor.size else -math.inf

    @property
    def goal_in_hole(self) -> bool:
        """True when some lift is usable and the straight start-goal line crosses floor higher
        than the goal (a ridge before a goal in a valley: the class this module exists for)."""
        return bool(self.lifts) and self.needed_z_m > float(self.goal[2])

    def for_trees(self, n: int) -> list[GoalLift]:
        """Up to ``n`` lifts for OMPL trees: the lowest one at or above ``needed_z_m``, then the
        next lower ones (shorter helices), alternating sides."""
        if n <= 0 or not self.lifts:
            return []
        above = [g for g in self.lifts if g.pose[2] >= self.needed_z_m]
        below = [g for g in self.lifts if g.pose[2] < self.needed_z_m]
        ordered = sorted(above, key=lambda g: g.dz_m) + sorted(below, key=lambda g: -g.dz_m)
        out: list[GoalLift] = []
        for g in ordered:
            if not any(o.turns == g.turns for o in out):     # one side per height
                out.append(g)
            if len(out) == n:
                break
        return out

    def lowest(self) -> list[GoalLift]:
        """The lowest usable lift (one helix turn when its side is clear), as a list: a tree to it
        routes around the high part of the ridge and is the shortest lifted path when a direct
        chain over the ridge already exists (AdaptiveLPP1's first leg: median LEN 18.0 km
        instead of 22.6 km over the ridge)."""
        return [min(self.lifts, key=lambda g: g.dz_m)] if self.lifts else []

    def direct_paths(self) -> list[FloatArray]:
        """Vertex chains for the deterministic constructor: ``[start, G', goal]`` per lift, the
        lifts from one turn below ``needed_z_m`` upwards first, then the lower ones downwards
        (each chain still goes through the planner's smoothing and verification)."""
        z_min = self.needed_z_m - turn_height_m(self.env)
        up = sorted((g for g in self.lifts if g.pose[2] >= z_min), key=lambda g: g.dz_m)
        down = sorted((g for g in self.lifts if g.pose[2] < z_min), key=lambda g: -g.dz_m)
        return [np.vstack([self.start, g.pose, self.goal]) for g in up + down
                if self._grid_clear(self.start, g.pose)]

    def _grid_clear(self, a: FloatArray, b: FloatArray) -> bool:
        """Cheap pre-filter of a first leg on the floor grid (a conservative grid: a leg it
        blocks is skipped, so no exact verification is spent on it)."""
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                pts = dubins_airplane_path(a, b, self.env).sample(self._grid.cell_m * 0.5)
        except FlightError:
            return False
        return bool(np.all(self._grid.is_valid_many(pts[1:, :3])))


class LiftedQuery(OwenQuery):
    """An `OwenQuery` (climb space) from the start to a lifted goal; its raw paths end at the
    lifted pose and get the real goal appended, so the planner sees start -> ... -> G' -> goal."""

    def __init__(self, lift: GoalLift, goal: FloatArray, grid: FloorGrid, r_min_m: float,
                 gamma_min_rad: float, gamma_max_rad: float, start: FloatArray,
                 config: object, stop: Callable[[], bool], range_m: float | None = None) -> None:
        super().__init__(grid, r_min_m, gamma_min_rad, gamma_max_rad, start, lift.pose, config,  # type: ignore[arg-type]
                         stop=stop, descent_space=False, range_m=range_m)
        self.lift = lift
        self._goal = np.asarray(goal, dtype=np.float64)

    def poses_of(self, path: object) -> FloatArray:
        poses = super().poses_of(path)  # type: ignore[arg-type]
        poses[-1] = self.lift.pose                  # the tree's goal root is G' exactly
        return np.vstack([poses, self._goal[None]])
