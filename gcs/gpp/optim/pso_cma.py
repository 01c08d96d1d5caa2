"""PSO swarms, then CMA-ES refinement, then more swarms while budget remains (``pso_cma``).

Not one of the thesis's algorithms (those keep their Tab. 5.7 settings, `gcs.gpp.optim`): a
portfolio built for issue 6's quality target, the default's median COST within 2 % of the best
COST any run found, at a declared evaluation budget (bench/gpp.py has the figures).

Why: the AlgorithmsComparisonGPP landscape has a few basins (which side of a ridge or a
no-fly zone the transit takes, how far the polygon must sit from the pollution peak, behind a
wall of c_o = 1000 per colliding sample) that differ widely in COST, and inside a basin a slow
last few percent (figures: docs/gpp-design.md). The stand-alone PSO stops when its swarms
stall: it leaves part of its budget unspent in most cases and ends a few percent above the floor
of the basin it found.

Phases, all on one evaluation budget ``max_evaluations``:

1. ``swarms`` (3) independent swarms of `gcs.gpp.optim.pso.Pso` (the same update and
   adaptation; ``swarm_size`` 300, stall after ``max_stall`` 15 iterations without a gain
   above ``function_tolerance``), each capped at an equal share of ``global_fraction`` (75 %)
   of the budget.
2. `gcs.gpp.optim.cmaes.CmaEs` with a small step (``local_sigma``, 2 % of each bound's span,
   population ``local_population``) from the best swarm result, then from the next-best
   *distinct* ones (normalised distance above ``distinct_fraction``) within ``refine_within``
   (25 %) of the best COST, at most ``local_starts``; each ends on its own stall rule
   (``local_max_stall`` generations without a gain above ``local_tolerance``).
3. While budget remains: one more swarm (seeded as swarm ``k mod swarms``), and its result is
   refined as in 2 when it is distinct and within ``refine_within`` of the best.

The best point of all phases is returned; CFE, iterations and the history run on across the
phases (history rows ``(iteration, cfe, best so far)``, as every optimizer's).

Evaluation budget: ``max_evaluations`` 24,000 by default, PSO's. The local phase's batches of
16 cost about twice the CPU per candidate of the swarms' batches of 300 (bench/gpp.py);
refining in larger or joined batches would cut that overhead (not done). The caller's
`Termination` (deadline, CFE budget, cancel event) is polled after every batch of every phase.

Seeding: ``x0`` as for PSO (``starting_points`` rows: the template first, then a block per
swarm; the planner passes `gcs.gpp.problem.GppProblem.starting_points`, random routings with
the polygon near the pollution peak). Every swarm starts with the template; swarms from
``first_seeded_swarm`` on also with ``seeded_fraction`` of their size in starting points, and,
with ``last_swarm_seeded_only``, the last one with starting points only (off by default; why:
docs/gpp-design.md). Deterministic for a seed whenever a budget,
not the deadline, ends the run: every phase draws from the one ``rng`` in a fixed order.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, PhaseRun, Progress
from shared.planning import PlannerStatus, Termination
from gcs.gpp.optim.cmaes import CmaEs, CmaEsSettings
from gcs.gpp.optim.pso import Pso, PsoSettings


@dataclass(frozen=True)
class PsoCmaSettings:
    max_evaluations: int = 24_000       # the whole run's own budget (a stop rule)
    global_fraction: float = 0.75       # share of it for the first ``swarms`` PSO swarms
    swarms: int = 3
    swarm_size: int = 300
    max_stall: int = 15                 # PSO stall rule per swarm (iterations)
    function_tolerance: float = 1.0     # PSO stall tolerance (COST units, as Tab. 5.7)
    max_iterations: int = 150           # per swarm
    seeded_fraction: float = 0.25
    first_seeded_swarm: int = 2
    last_swarm_seeded_only: bool = False  # the last swarm starts from starting points only
    local_sigma: float = 0.02           # CMA-ES step, fraction of each bound's span
    local_population: int = 16
    local_max_stall: int = 15
    local_tolerance: float = 0.05
    local_starts: int = 3               # at most this many distinct swarm results refined
    refine_within: float = 0.25         # ... and only those within 25 % of the best COST
    distinct_fraction: float = 0.05     # normalised distance below which two results are one


class PsoCma:
    name = "pso_cma"

    def __init__(self, settings: PsoCmaSettings = PsoCmaSettings()) -> None:
        self.settings = settings
        s = settings
        self._pso = Pso(PsoSettings(
            max_iterations=s.max_iterations, swarm_size=s.swarm_size, max_stall=s.max_stall,
            function_tolerance=s.function_tolerance, swarms=s.swarms,
            seeded_fraction=s.seeded_fraction, first_seeded_swarm=s.first_seeded_swarm,
            max_evaluations=max(1, int(s.max_evaluations * s.global_fraction))))
        n = max(1, int(round(s.swarm_size * s.seeded_fraction)))
        sizes = [0 if k + 1 < s.first_seeded_swarm else
                 s.swarm_size - 1 if s.last_swarm_seeded_only and k == s.swarms - 1 else n
                 for k in range(s.swarms)]
        self._blocks = np.concatenate([[1], 1 + np.cumsum(sizes)]).astype(int)
        #: how many starting points the planner should pass as ``x0``: the template, then a
        #: block per swarm
        self.starting_points = int(self._blocks[-1])

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        """``x0``: as `gcs.gpp.optim.pso.Pso.minimize`. Blocking; polls ``termination``."""
        t0 = time.perf_counter()
        s = self.settings
        run = PhaseRun()

        seeds = None if x0 is None else bounds.clip(np.atleast_2d(np.asarray(x0, dtype=float)))
        per_swarm = max(1, int(s.max_evaluations * s.global_fraction) // s.swarms)
        one = replace(self._pso.settings, swarms=1, first_seeded_swarm=1,
                      max_evaluations=per_swarm)
        local = CmaEs(CmaEsSettings(max_iterations=10_000, population_size=s.local_population,
                                    sigma0=s.local_sigma, max_stall=s.local_max_stall,
                                    function_tolerance=s.local_tolerance))
        ends: list[tuple[float, np.ndarray]] = []
        refined: list[np.ndarray] = []
        stop: PlannerStatus | None = None

        def over() -> bool:
            return stop in (PlannerStatus.CANCELLED, PlannerStatus.TIMEOUT) or \
                run.cfe >= s.max_evaluations or termination.reason(run.cfe) is not None

        def swarm(k: int) -> None:
            nonlocal stop
            start = None
            if seeds is not None:   # swarm k: x0[0] and its block (extra swarms: again)
                b = k % s.swarms
                start = np.vstack([seeds[:1], seeds[self._blocks[b]:self._blocks[b + 1]]])
            r = Pso(one).minimize(f, bounds, rng,
                                  termination.phase(run.cfe, s.max_evaluations - run.cfe),
                                  run.progress_for(progress), start)
            run.add(r)
            ends.append((r.cost, r.x))
            stop = r.stop_reason

        def refine(limit: int) -> None:
            """CMA-ES from the best swarm results not refined yet (distinct, within
            ``refine_within`` of the best), at most ``limit`` of them."""
            nonlocal stop
            for cost, x in sorted(ends, key=lambda e: e[0]):
                if limit <= 0 or over() or cost > run.cost * (1.0 + s.refine_within):
                    break
                u = (x - bounds.lo) / bounds.span
                if any(np.linalg.norm(u - (p - bounds.lo) / bounds.span) / np.sqrt(bounds.dim)
                       < s.distinct_fraction for p in refined):
                    continue
                refined.append(x)
                limit -= 1
                r = local.minimize(f, bounds, rng,
                                   termination.phase(run.cfe, s.max_evaluations - run.cfe),
                                   run.progress_for(progress), x)
                run.add(r)
                stop = r.stop_reason

        swarm(0)                              # always one swarm: a result even when cancelled
        for k in range(1, s.swarms):
            if over():
                break
            swarm(k)
        refine(s.local_starts)
        k = s.swarms
        while not over():                     # budget left: another swarm, refined if promising
            swarm(k)
            k += 1
            refine(1)
        return run.result(t0, run.reason(termination, s.max_evaluations, stop))
