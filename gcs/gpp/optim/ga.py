"""Real-coded genetic algorithm in the style of MATLAB's ``ga``, settings of Tab. 5.7.

Each generation keeps ``elite_fraction`` of the population unchanged, makes
``crossover_fraction`` of the rest by heuristic crossover ``child = p2 + R (p1 - p2)`` (``p1`` the
fitter parent, ``R`` = crossover ratio 1.2) and the remainder by Gaussian mutation. Parents come
from stochastic universal sampling on rank-scaled fitness (expectation proportional to
``1 / sqrt(rank)``). Choices where the thesis and MATLAB's defaults leave room: elite 5 % (MATLAB's
``0.05 * PopulationSize``); mutation ``sigma = mutation_scale * span * (1 - gen / max_generations)``
with ``mutation_scale`` 0.1 (MATLAB's bounded default ``adaptfeasible`` is a line search we do not
reproduce); children are clipped to the bounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Progress, Tracker
from shared.planning import Termination


@dataclass(frozen=True)
class GaSettings:
    max_iterations: int = 3700          # max generations
    population_size: int = 1500
    crossover_fraction: float = 0.8
    crossover_ratio: float = 1.2
    elite_fraction: float = 0.05
    mutation_scale: float = 0.1
    max_stall: int = 20
    function_tolerance: float = 1.0


def _sus(expectation: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Stochastic universal sampling: ``n`` indices with equally spaced pointers."""
    cum = np.cumsum(expectation / expectation.sum())
    ptr = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(cum, ptr), expectation.size - 1)


class Ga:
    name = "ga"

    def __init__(self, settings: GaSettings = GaSettings()) -> None:
        self.settings = settings

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        s = self.settings
        P, D = s.population_size, bounds.dim
        n_elite = max(1, int(np.ceil(s.elite_fraction * P)))
        n_x = int(round(s.crossover_fraction * (P - n_elite)))
        n_m = P - n_elite - n_x
        tr = Tracker(f, termination, s.max_iterations, s.max_stall, s.function_tolerance, progress)
        pop = bounds.uniform(rng, P)
        if x0 is not None:
            pop[0] = bounds.clip(np.asarray(x0, dtype=float))
        cost = tr.evaluate(pop)
        while True:
            best_before = tr.best_cost
            order = np.argsort(cost, kind="stable")
            pop, cost = pop[order], cost[order]
            expectation = 1.0 / np.sqrt(np.arange(1, P + 1))
            parents = _sus(expectation, 2 * n_x + n_m, rng)
            rng.shuffle(parents)
            a, b = parents[:n_x], parents[n_x:2 * n_x]
            p1 = np.where((a < b)[:, None], pop[a], pop[b])     # sorted: lower index = fitter
            p2 = np.where((a < b)[:, None], pop[b], pop[a])
            kids_x = p2 + s.crossover_ratio * (p1 - p2)
            shrink = max(0.0, 1.0 - tr.iteration / s.max_iterations)
            mparents = pop[parents[2 * n_x:]]
            kids_m = mparents + rng.standard_normal((n_m, D)) * (s.mutation_scale * shrink * bounds.span)
            kids = bounds.clip(np.concatenate([kids_x, kids_m]))
            m = tr.room(kids.shape[0])
            if m == 0:
                tr.end_iteration(best_before)
                break
            kc = np.full(kids.shape[0], np.inf)
            kc[:m] = tr.evaluate(kids[:m])
            pop = np.concatenate([pop[:n_elite], kids])
            cost = np.concatenate([cost[:n_elite], kc])
            if tr.end_iteration(best_before):
                break
        return tr.result()
