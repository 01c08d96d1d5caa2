"""CMA-ES baseline through Hansen's ``cma`` package (ask/tell), in bounds-normalised [0, 1]^D.

Choices (the thesis did not use CMA-ES): start at a uniform random point of the box (seeded),
``sigma0`` 0.25 of the box, population 50 (larger than cma's default 4 + 3 ln D, for a
multimodal landscape), cma's own bound handling; the stall rule of `Tracker` (30 iterations,
tolerance 1) and cma's internal stop conditions both end the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Progress, Tracker
from shared.planning import PlannerStatus, Termination


@dataclass(frozen=True)
class CmaEsSettings:
    max_iterations: int = 1000
    population_size: int = 50
    sigma0: float = 0.25
    max_stall: int = 30
    function_tolerance: float = 1.0


class CmaEs:
    name = "cmaes"

    def __init__(self, settings: CmaEsSettings = CmaEsSettings()) -> None:
        self.settings = settings

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        import cma                     # here: cma imports scipy.stats, ~1 s that --help must not pay
        s = self.settings
        D = bounds.dim

        def fn(U: np.ndarray) -> np.ndarray:
            return f(bounds.lo + np.clip(U, 0.0, 1.0) * bounds.span)

        tr = Tracker(fn, termination, s.max_iterations, s.max_stall, s.function_tolerance, progress)
        u0 = rng.random(D) if x0 is None else np.clip((np.asarray(x0) - bounds.lo) / bounds.span, 0, 1)
        es = cma.CMAEvolutionStrategy(u0, s.sigma0, {
            "bounds": [0.0, 1.0], "popsize": s.population_size, "verbose": -9,
            "seed": int(rng.integers(1, 2 ** 31 - 1)), "maxiter": s.max_iterations,
            "tolfun": 0.0, "tolfunhist": 0.0, "tolstagnation": 10 ** 9,
        })
        tr.evaluate(u0[None, :])                       # the start point counts as one CFE
        while True:
            best_before = tr.best_cost
            m = tr.room(s.population_size)
            if m == 0:
                tr.end_iteration(best_before)
                break
            U = np.asarray(es.ask())
            c = tr.evaluate(U[:m])
            if m < s.population_size:                  # budget spent mid-generation
                tr.end_iteration(best_before)
                break
            es.tell(list(U), [float(v) if np.isfinite(v) else 1e300 for v in c])
            if tr.end_iteration(best_before):
                break
            if es.stop():                              # cma's own tolerances: a stall
                tr.stop_reason = PlannerStatus.CONVERGED
                break
        res = tr.result()
        assert res.x is not None
        return OptimResult(x=bounds.lo + np.clip(res.x, 0, 1) * bounds.span, cost=res.cost,
                           cfe=res.cfe, iterations=res.iterations, ct_s=res.ct_s,
                           stop_reason=res.stop_reason, history=res.history)
