"""ACO_R: ant colony optimisation for continuous domains (Socha & Dorigo 2008), settings of Tab. 5.7.

A solution archive of ``archive_size`` ranked solutions defines a Gaussian kernel: solution ``l``
(rank ``l - 1``) has weight ``omega_l = exp(-(l-1)^2 / (2 q^2 k^2)) / (q k sqrt(2 pi))``; each of
``sample_size`` new ants picks a guide ``l`` with probability ``omega_l / sum(omega)`` and samples
every coordinate from ``N(s_l, sigma_l)`` with ``sigma_l = xi * sum_e |s_e - s_l| / (k - 1)``
(``xi`` = deviation distance ratio). The archive keeps the ``k`` best of old and new solutions.
With q = 0.001 (Tab. 5.7) the kernel is practically the best solution alone: a strongly
intensifying search whose spread shrinks with the diversity of the archive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Progress, Tracker
from shared.planning import Termination


@dataclass(frozen=True)
class AcoRSettings:
    max_iterations: int = 300
    archive_size: int = 50
    sample_size: int = 300
    intensification: float = 0.001      # q
    deviation_ratio: float = 0.85       # xi (zeta)
    max_stall: int = 15
    function_tolerance: float = 1.0


class AcoR:
    name = "aco_r"

    def __init__(self, settings: AcoRSettings = AcoRSettings()) -> None:
        self.settings = settings

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        s = self.settings
        k, D = s.archive_size, bounds.dim
        tr = Tracker(f, termination, s.max_iterations, s.max_stall, s.function_tolerance, progress)
        archive = bounds.uniform(rng, k)
        if x0 is not None:
            archive[0] = bounds.clip(np.asarray(x0, dtype=float))
        cost = tr.evaluate(archive)
        order = np.argsort(cost, kind="stable")
        archive, cost = archive[order], cost[order]
        rank = np.arange(k, dtype=float)
        qk = s.intensification * k
        # log-weights, normalised in log space: exp(-200) underflows harmlessly to 0
        logw = -rank ** 2 / (2.0 * qk ** 2)
        p = np.exp(logw - logw.max())
        p /= p.sum()
        while True:
            best_before = tr.best_cost
            m = tr.room(s.sample_size)
            if m == 0:
                tr.end_iteration(best_before)
                break
            # sigma_l^i = xi * mean_e |s_e^i - s_l^i|   (k, D)
            sigma = s.deviation_ratio * np.abs(archive[None, :, :] - archive[:, None, :]).sum(1) / (k - 1)
            guide = rng.choice(k, size=m, p=p)
            X = archive[guide] + sigma[guide] * rng.standard_normal((m, D))
            X = bounds.clip(X)
            c = tr.evaluate(X)
            allx = np.concatenate([archive, X])
            allc = np.concatenate([cost, c])
            keep = np.argsort(allc, kind="stable")[:k]
            archive, cost = allx[keep], allc[keep]
            if tr.end_iteration(best_before):
                break
        return tr.result()
