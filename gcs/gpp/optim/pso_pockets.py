"""PSO over the whole space, then one PSO swarm per measurement-polygon pocket (``pso_pockets``).

Not one of the thesis's algorithms (those keep their Tab. 5.7 settings): built for issue 6's
quality target, the default's median COST within 2 % of the best COST any run found.

Why: in the AlgorithmsComparisonGPP cases the measurement polygon flies at 2400 m among the
Tatras, so only a few narrow pockets near the pollution peak let it clear the terrain, and which
pocket the polygon sits in decides the COST far more than the routing does (case 9: c_p 317
against 2193, COST 265 against 656). Swarms started uniformly or around the peak rarely find
the best pocket (PSO with three swarms: 1 seed in 3 in cases 6, 9 and 10). The pockets can be
found directly: the part of the cost that depends on the centre ``w^M`` alone (c_p and the
zigzag's own collisions, `GppProblem.polygon_centres`) is a shifted template, cheap to map.

Phases, on one evaluation budget ``max_evaluations`` (34,000: ~6 s of CPU at 0.18 ms per
candidate, so a plan with its MIL validation stays within 10 s):

1. ``global_swarms`` PSO swarm(s) over the whole space, seeded as PSO's (the planner's
   starting points), ``global_evaluations`` in all: the routing-dominated basins (cases 3, 6).
2. For each of the ``pockets`` best distinct centres, one PSO swarm with the centre's bounds
   narrowed to ``+- half_width_m`` around it, seeded with the starting points moved into the
   pocket (normal, sigma ``centre_sigma`` x the half width): ``probe_evaluations`` each.
3. The ``keep`` (1) pockets whose probes ended lowest share the rest of the budget: a new
   swarm in each, seeded as in 2 plus its probe's best point (keeping 1 rather than 2: 7 of 10
   cases within 2 % of the best known against 6, bench/gpp.py). With ``probe_evaluations = 0``
   phase 2 splits the whole rest equally and there is no phase 3. The pocket map ranks
   centres by their own cost only, and the routing to a pocket can cost more than it saves:
   probing finds out cheaply which pockets deserve the budget (case 2: the best pocket is the
   map's second).

The best point of all phases is returned. Without ``polygon_centres`` on the objective (or with
a zero pollution weight, no polygon) the budget goes to PSO swarms over the whole space.
The caller's `Termination` is polled after every batch of every phase.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import numpy as np

from gcs.gpp.optim.base import (Bounds, Objective, OptimResult, PhaseRun, Progress, StopReason,
                                Termination)
from gcs.gpp.optim.pso import Pso, PsoSettings


@runtime_checkable
class PocketObjective(Protocol):
    """An objective whose last two coordinates are the measurement polygon's centre."""

    def polygon_centres(self, k: int) -> np.ndarray: ...


@dataclass(frozen=True)
class PsoPocketsSettings:
    max_evaluations: int = 34_000       # the whole run's own budget (a stop rule)
    global_evaluations: int = 6_000     # phase 1
    global_swarms: int = 1
    pockets: int = 4                    # phase 2: this many pockets are probed
    half_width_m: float = 400.0         # pocket bounds of w^M: +- this around its centre
    centre_sigma: float = 0.2           # starting centres: normal, sigma this x half width
    probe_evaluations: int = 3_000      # > 0: each pocket first gets this many, then ...
    keep: int = 1                       # ... the best ``keep`` pockets share the rest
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
        stop: StopReason | None = None

        def over() -> bool:
            return stop in (StopReason.CANCELLED, StopReason.DEADLINE) or \
                run.cfe >= s.max_evaluations or termination.reason(run.cfe) is not None

        def phase(settings: PsoSettings, b: Bounds, own: int,
                  start: np.ndarray | None) -> OptimResult:
            nonlocal stop
            r = Pso(settings).minimize(f, b, rng, termination.phase(run.cfe, own),
                                       run.progress_for(progress), start)
            run.add(r)
            stop = r.stop_reason
            return r

        centres = (np.asarray(f.polygon_centres(s.pockets), dtype=float).reshape(-1, 2)
                   if isinstance(f, PocketObjective) and s.pockets > 0 else np.zeros((0, 2)))
        glob = min(s.global_evaluations if len(centres) else s.max_evaluations, s.max_evaluations)
        phase(replace(self._pso, swarms=max(1, s.global_swarms), first_seeded_swarm=1,
                      max_evaluations=max(1, glob)), bounds, glob, seeds)
        one = replace(self._pso, swarms=1, first_seeded_swarm=1)

        def pocket(c: np.ndarray, share: int, best: np.ndarray | None) -> OptimResult | None:
            share = min(share, s.max_evaluations - run.cfe)   # never past the own budget
            if over() or share <= 0:
                return None
            lo, hi = bounds.lo.copy(), bounds.hi.copy()
            lo[-2:] = np.maximum(lo[-2:], c - s.half_width_m)
            hi[-2:] = np.minimum(hi[-2:], c + s.half_width_m)
            b = Bounds(lo, hi)
            start = None
            if seeds is not None:
                start = seeds.copy()
                start[:, -2:] = c + rng.normal(0.0, s.centre_sigma * s.half_width_m,
                                               (len(start), 2))
                start = b.clip(start)
                if best is not None:
                    start[0] = best
            r = phase(replace(one, max_evaluations=max(1, share)), b, share, start)
            return r if r.cfe > 0 else None

        if s.probe_evaluations > 0 and len(centres) > s.keep:
            probes = [(pocket(c, s.probe_evaluations, None), c) for c in centres]
            done = sorted(((r.cost, i) for i, (r, _) in enumerate(probes) if r is not None))
            chosen = [i for _, i in done[:s.keep]]
            for j, i in enumerate(chosen):
                r, c = probes[i]
                assert r is not None
                pocket(c, (s.max_evaluations - run.cfe) // (len(chosen) - j), r.x)
        else:
            for i, c in enumerate(centres):
                pocket(c, (s.max_evaluations - run.cfe) // (len(centres) - i), None)
        return run.result(t0, run.reason(termination, s.max_evaluations, stop))
