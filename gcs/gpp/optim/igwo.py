"""I-GWO: improved grey wolf optimizer with dimension learning-based hunting (Nadimi-Shahraki et
al. 2021; Algorithm 11), settings of Tab. 5.7.

Per iteration ``t`` with ``a = 2 (1 - t / t_max)``: the GWO candidate is the mean of
``X_l - A |C X_l - X|`` over the leaders alpha, beta, delta (``A = 2 a r1 - a``, ``C = 2 r2``);
the neighbourhood radius is ``R_i = ||X_i - X_GWO,i||`` and the neighbours of wolf ``i`` are the
wolves within ``R_i`` of ``X_i``; the DLH candidate is
``X_i,d + rand (X_n,d - X_r,d)`` with a random neighbour ``n`` and a random wolf ``r`` per
dimension. The better candidate replaces the wolf if it improves it (greedy). Two evaluations
per wolf and iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Progress, Tracker
from shared.planning import Termination


@dataclass(frozen=True)
class IGwoSettings:
    max_iterations: int = 100
    search_agents: int = 100
    max_stall: int = 15
    function_tolerance: float = 1.0


class IGwo:
    name = "igwo"

    def __init__(self, settings: IGwoSettings = IGwoSettings()) -> None:
        self.settings = settings

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        s = self.settings
        N, D = s.search_agents, bounds.dim
        tr = Tracker(f, termination, s.max_iterations, s.max_stall, s.function_tolerance, progress)
        X = bounds.uniform(rng, N)
        if x0 is not None:
            X[0] = bounds.clip(np.asarray(x0, dtype=float))
        fx = tr.evaluate(X)
        # distances are measured in bounds-normalised units so x/y metres do not drown headings
        scale = bounds.span
        while True:
            best_before = tr.best_cost
            if tr.room(2 * N) < 2 * N:
                tr.end_iteration(best_before)
                break
            a = 2.0 * (1.0 - tr.iteration / s.max_iterations)
            leaders = X[np.argsort(fx, kind="stable")[:3]]              # (3, D)
            r1 = rng.random((3, N, D))
            r2 = rng.random((3, N, D))
            A = 2.0 * a * r1 - a
            C = 2.0 * r2
            Xl = leaders[:, None, :] - A * np.abs(C * leaders[:, None, :] - X[None])
            x_gwo = bounds.clip(Xl.mean(axis=0))
            Xn = X / scale
            radius = np.linalg.norm(Xn - x_gwo / scale, axis=1)          # R_i
            dist = np.linalg.norm(Xn[:, None, :] - Xn[None, :, :], axis=2)
            nbr = dist <= radius[:, None]                              # includes i itself
            # a random neighbour per (i, d): rank random keys, masked to the neighbourhood
            keys = np.where(nbr[:, :, None], rng.random((N, N, D)), -1.0)
            n_idx = np.argmax(keys, axis=1)                            # (N, D)
            r_idx = rng.integers(0, N, size=(N, D))
            d_idx = np.arange(D)[None, :]
            x_dlh = bounds.clip(X + rng.random((N, D)) * (X[n_idx, d_idx] - X[r_idx, d_idx]))
            c = tr.evaluate(np.concatenate([x_gwo, x_dlh]))
            c_gwo, c_dlh = c[:N], c[N:]
            use_gwo = c_gwo < c_dlh
            cand = np.where(use_gwo[:, None], x_gwo, x_dlh)
            cc = np.where(use_gwo, c_gwo, c_dlh)
            better = cc < fx
            X[better], fx[better] = cand[better], cc[better]
            if tr.end_iteration(best_before):
                break
        return tr.result()
