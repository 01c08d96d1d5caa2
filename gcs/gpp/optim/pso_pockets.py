"""PSO over the whole space, then PSO swarms in the best measurement-polygon pocket
(``pso_pockets``).

Not one of the thesis's algorithms (those keep their Tab. 5.7 settings): built for issue 6's
quality target, the default's median COST within 2 % of the best COST any run found
(bench/gpp.py has the figures; docs/gpp-design.md the experiments behind the settings).

Why: in the AlgorithmsComparisonGPP cases the measurement polygon flies at 2400 m among the
Tatras, so only a few narrow pockets near the pollution peak let it clear the terrain, and which
pocket the polygon sits in decides the COST far more than the routing does. Swarms started
uniformly or around the peak rarely find the best pocket. The pockets can be found directly: the
part of the cost that depends on the centre ``w^M`` alone (c_p and the zigzag's own collisions,
`GppProblem.polygon_centres`) is a shifted template, cheap to map. Inside a pocket the best
centre often sits against a terrain wall, and a swarm with room to spare drifts away from it.

Phases, on one evaluation budget ``max_evaluations`` (34,000, so that a plan with its MIL
validation stays within 10 s):

1. ``global_swarms`` PSO swarm(s) over the whole space, seeded as PSO's (the planner's
   starting points), ``global_evaluations`` in all.
2. Probes: for each of the ``pockets`` best distinct centres, one PSO swarm with the centre's
   bounds narrowed to ``+- half_width_m`` around it, seeded with the starting points moved into
   the pocket (normal, sigma ``centre_sigma`` x the half width): ``probe_evaluations`` each.
   The map ranks centres by their own cost only, and the routing to a pocket can cost more
   than it saves, so the probes find out cheaply which pocket deserves the budget. When the
   objective tells its collision penalty apart (`CollisionObjective`, the GPP's ``w_o c_o``),
   a probe whose best point still collides is continued from it, the best-ranked pocket first,
   ``probe_retries`` times in all.
3. The candidate with the lowest COST *without its collision penalty*, a probed pocket or the
   global phase's best, gets a swarm seeded with its best point until the swarm stalls: a
   collision is what the rest of the run resolves (climbing out of a valley at 2 deg needs the
   right routing, which a probe of 3,000 evaluations often has not found yet), while the COST
   of a collision-free candidate far from the pollution peak is what it is. The best point of
   all phases is returned, so a pocket that never stops colliding costs the budget, not the
   result. A candidate chosen despite its collisions first gets one round of the routing-block
   swarms of phase 4a: it is the routing that collides, and a swarm over the inbound block
   alone finds the climb out of a valley that a swarm over the whole pocket box misses. Its box:
   the pocket's, also when the global best lies inside a probed pocket's box (the global phase
   had twice a probe's budget, so it can win on a poorer centre); else around the global best's
   own centre (a basin can lie between two pockets). Phases 3 and 4
   refine the chosen candidate's best point, not the best point overall.
4. While budget remains, rounds of:
   a. for each routing block of the objective (`GppProblem.routing_blocks`: the outbound
      ``W^G, N_G``, then the inbound ``W^S, N_S``), a swarm of ``block_swarm_size`` over that
      block alone, everything else held at the chosen candidate's best point,
      ``block_evaluations`` each. With the centre and the other side fixed a block is a 13-D
      problem where another count of waypoints is within reach;
   b. a fresh swarm (starting points only) of ``zoom_evaluations`` in the narrower box
      ``+- zoom_half_width_m`` around the same centre, then a swarm seeded with its best until
      that stalls. The narrow box keeps the swarm at the wall.
   A round that spends nothing ends the run.

The best point of all phases is returned. Without ``polygon_centres`` on the objective (or with
a zero pollution weight, no polygon) the budget goes to PSO swarms over the whole space.
The caller's `Termination` is polled after every batch of every phase.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, PhaseRun, Progress
from shared.planning import PlannerStatus, Termination
from gcs.gpp.optim.pso import Pso, PsoSettings


@runtime_checkable
class PocketObjective(Protocol):
    """An objective whose last two coordinates are the measurement polygon's centre."""

    def polygon_centres(self, k: int) -> np.ndarray: ...


@runtime_checkable
class RoutingObjective(Protocol):
    """An objective whose routing splits into blocks of coordinates searched one at a time."""

    def routing_blocks(self) -> list[np.ndarray]: ...


@runtime_checkable
class CollisionObjective(Protocol):
    """An objective whose cost carries a collision penalty it can tell apart: ``(P,)`` >= 0,
    0 for the candidates that do not collide."""

    def collision_cost(self, X: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class PsoPocketsSettings:
    max_evaluations: int = 34_000       # the whole run's own budget (a stop rule)
    global_evaluations: int = 6_000     # phase 1
    global_swarms: int = 1
    pockets: int = 3                    # phase 2: this many pockets are probed
    half_width_m: float = 400.0         # pocket bounds of w^M: +- this around its centre
    centre_sigma: float = 0.2           # starting centres: normal, sigma this x half width
    probe_evaluations: int = 3_000      # phase 2, per pocket (0: no probes)
    probe_retries: int = 2              # phase 2: colliding probes continued, in all
    block_evaluations: int = 3_000      # phase 4a, per routing block (0: none)
    block_swarm_size: int = 100
    zoom_half_width_m: float = 200.0    # phase 4b: w^M within +- this around the chosen centre
    zoom_evaluations: int = 6_000       # phase 4b: each fresh swarm
    swarm_size: int = 300
    max_stall: int = 15
    function_tolerance: float = 1.0
    max_iterations: int = 150
    seeded_fraction: float = 0.25


class PsoPockets:
    name = "pso_pockets"

    def __init__(self, settings: PsoPocketsSettings = PsoPocketsSettings()) -> None:
        self.settings = s = settings
        self._pso = PsoSettings(max_iterations=s.max_iterations, swarm_size=s.swarm_size,
                                max_stall=s.max_stall, function_tolerance=s.function_tolerance,
                                seeded_fraction=s.seeded_fraction)
        self._block = max(1, int(round(s.swarm_size * s.seeded_fraction)))
        #: how many starting points the planner should pass as ``x0`` (the template first)
        self.starting_points = 1 + self._block * max(1, s.global_swarms)

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        """``x0``: ``(K, D)`` starting points, the template first. Blocking; polls
        ``termination``."""
        t0 = time.perf_counter()
        s = self.settings
        run = PhaseRun()
        seeds = None if x0 is None else bounds.clip(np.atleast_2d(np.asarray(x0, dtype=float)))
        stop: PlannerStatus | None = None

        def over() -> bool:
            return stop in (PlannerStatus.CANCELLED, PlannerStatus.TIMEOUT) or \
                run.cfe >= s.max_evaluations or termination.reason(run.cfe) is not None

        def phase(settings: PsoSettings, g: Objective, b: Bounds, own: int,
                  start: np.ndarray | None) -> OptimResult:
            nonlocal stop
            r = Pso(settings).minimize(g, b, rng, termination.phase(run.cfe, own),
                                       run.progress_for(progress), start)
            stop = r.stop_reason
            return r

        centres = (np.asarray(f.polygon_centres(s.pockets), dtype=float).reshape(-1, 2)
                   if isinstance(f, PocketObjective) and s.pockets > 0 else np.zeros((0, 2)))
        glob = min(s.global_evaluations if len(centres) else s.max_evaluations, s.max_evaluations)
        run.add(phase(replace(self._pso, swarms=max(1, s.global_swarms), first_seeded_swarm=1,
                              max_evaluations=max(1, glob)), f, bounds, glob, seeds))
        one = replace(self._pso, swarms=1, first_seeded_swarm=1)

        def pocket(c: np.ndarray, share: int, best: np.ndarray | None,
                   hw: float) -> OptimResult | None:
            """A swarm with ``w^M`` within ``+- hw`` of ``c``: starting points moved there,
            and ``best`` (clipped into the box) when given."""
            share = min(share, s.max_evaluations - run.cfe)   # never past the own budget
            if over() or share <= 0:
                return None
            lo, hi = bounds.lo.copy(), bounds.hi.copy()
            lo[-2:] = np.maximum(lo[-2:], c - hw)
            hi[-2:] = np.minimum(hi[-2:], c + hw)
            b = Bounds(lo, hi)
            start = None
            if seeds is not None:
                start = seeds.copy()
                start[:, -2:] = c + rng.normal(0.0, s.centre_sigma * hw, (len(start), 2))
                start = b.clip(start)
                if best is not None:
                    start[0] = b.clip(best[None])[0]
            r = phase(replace(one, max_evaluations=max(1, share)), f, b, share, start)
            run.add(r)
            return r if r.cfe > 0 else None

        def block(idx: np.ndarray, xb: np.ndarray) -> OptimResult | None:
            """A swarm over the coordinates ``idx`` alone, the rest held at ``xb``."""
            share = min(s.block_evaluations, s.max_evaluations - run.cfe)
            if over() or share <= 0:
                return None

            def g(Z: np.ndarray) -> np.ndarray:
                X = np.repeat(xb[None], len(Z), axis=0)
                X[:, idx] = Z
                return f(X)
            start = None
            if seeds is not None:
                start = seeds[:, idx].copy()
                start[0] = xb[idx]
            r = phase(replace(one, max_evaluations=max(1, share), swarm_size=s.block_swarm_size),
                      g, Bounds(bounds.lo[idx], bounds.hi[idx]), share, start)
            x = xb.copy()
            x[idx] = r.x
            full = replace(r, x=x)
            run.add(full)
            return full

        if run.x is None or len(centres) == 0 or over():
            return run.result(t0, run.reason(termination, s.max_evaluations, stop))
        cands = [(run.cost, run.x[-2:].copy(), run.x.copy())]      # the global phase's best
        probes: list[tuple[float, np.ndarray, np.ndarray]] = []
        if s.probe_evaluations > 0:
            for c in centres:
                r = pocket(c, s.probe_evaluations, None, s.half_width_m)
                if r is not None:
                    probes.append((r.cost, c, r.x))
        penalty = self._penalty(f, run, termination)
        if penalty is not None and probes:
            hit = list(penalty(np.stack([x for _, _, x in probes])) > 0.0)
            for _ in range(s.probe_retries):                       # the best centre first
                i = next((k for k, h in enumerate(hit) if h), None)
                if i is None:
                    break
                cost, c, x = probes[i]
                r = pocket(c, s.probe_evaluations, x, s.half_width_m)
                if r is None:
                    break
                if r.cost < cost:
                    probes[i] = (r.cost, c, r.x)
                hit[i] = bool(penalty(probes[i][2][None])[0] > 0.0)
        cands += probes
        score = np.array([t[0] for t in cands])
        if penalty is not None:                # a collision the rest of the run may resolve
            score -= penalty(np.stack([x for _, _, x in cands]))
        k = int(np.argmin(score))                                  # the first of equals
        focus_cost, c, focus = cands[k]    # the chosen pocket's best point, which phases 3-4 refine

        def keep(r: OptimResult | None) -> None:
            nonlocal focus_cost, focus
            if r is not None and r.cost < focus_cost:
                focus_cost, focus = float(r.cost), r.x.copy()

        near = np.max(np.abs(centres - c), axis=1)
        if near.min() <= s.half_width_m:                           # inside a probed pocket
            c = centres[int(np.argmin(near))]
        blocks = ([np.asarray(i) for i in f.routing_blocks()]
                  if isinstance(f, RoutingObjective) and s.block_evaluations > 0 else [])
        if score[k] < cands[k][0]:          # chosen despite collisions: the routing first
            for idx in blocks:
                keep(block(idx, focus.copy()))
        keep(pocket(c, s.max_evaluations - run.cfe, focus, s.half_width_m))
        while not over():
            spent = run.cfe
            for idx in blocks:
                keep(block(idx, focus.copy()))
            r = pocket(c, s.zoom_evaluations, None, s.zoom_half_width_m)
            keep(r)
            if r is not None:
                keep(pocket(c, s.max_evaluations - run.cfe, r.x, s.zoom_half_width_m))
            if run.cfe == spent:
                break
        return run.result(t0, run.reason(termination, s.max_evaluations, stop))

    def _penalty(self, f: Objective, run: PhaseRun,
                 termination: Termination) -> Callable[[np.ndarray], np.ndarray] | None:
        """``f.collision_cost`` counting its evaluations in the run's CFE (None if ``f`` has
        none); zeros, without evaluating, where the budgets have no room left for them."""
        if not isinstance(f, CollisionObjective):
            return None
        own = self.settings.max_evaluations

        def penalty(X: np.ndarray) -> np.ndarray:
            n = len(X)
            if run.cfe + n > own or termination.reason(run.cfe + n) is not None:
                return np.zeros(n)
            run.cfe += n
            return np.asarray(f.collision_cost(X), dtype=float).reshape(n)
        return penalty
