"""Particle swarm optimisation with adaptive inertia and neighbourhood, settings of Tab. 5.7.

Velocity update (eq. B.1 with inertia): ``v <- W v + y1 u1 (p_i - x) + y2 u2 (g_i - x)`` where
``p_i`` is the particle's best, ``g_i`` the best of a random neighbourhood of ``N`` particles,
``u1, u2 ~ U(0, 1)`` per coordinate. The adaptation follows the description of MATLAB's
``particleswarm`` (whose defaults the thesis kept): ``N`` starts at ``max(2, floor(S * f_min))``;
after an iteration that improves the global best a counter ``c`` is decreased, ``N`` reset to the
minimum, and ``W`` doubled when ``c < 2`` or halved when ``c > 5`` (kept in ``inertia_range``);
otherwise ``c`` is increased and ``N`` grows by the minimum up to the swarm size. Particles that
leave the bounds are put back on them with that velocity component zeroed. Choices: neighbours
are drawn with replacement (one vectorised draw); velocities are clamped to
``max_velocity_fraction`` (0.2) of the box per coordinate, the ``v_max`` bound of Appendix B.3.2:
with the inertia held at 1.1 between improvements the unclamped swarm diverges and stalls; for
the same reason the inertia is also halved after more than 5 consecutive non-improving
iterations (MATLAB halves it only at the next improvement).

Restarts and seeding (issue 6): one swarm converged to a poor basin in half of the
AlgorithmsComparisonGPP cases, e.g. a measurement polygon kilometres from the pollution peak
whose c_p dominates the cost. So a run is up to ``swarms`` (3) independent swarms of
``swarm_size`` (300), a new one after each stall of ``max_stall`` (15) iterations, in
``max_evaluations`` (24,000) in all. The first swarm starts as before (uniform + the template);
from swarm ``first_seeded_swarm`` (2) on, each also gets its own block of the planner's starting
points (``seeded_fraction`` of the swarm: `gcs.gpp.problem.GppProblem.starting_points`, random
routings with the polygon near the pollution peak). Seeding every swarm was worse (the peak's
basin is not always the best), seeding none left some cases in far basins (figures:
docs/gpp-design.md). The best of all swarms is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.gpp.optim.base import Bounds, Objective, OptimResult, Progress, Tracker
from shared.planning import PlannerStatus, Termination


@dataclass(frozen=True)
class PsoSettings:
    max_iterations: int = 150
    swarm_size: int = 300
    social_weight: float = 1.49
    self_weight: float = 1.49
    min_neighbors_fraction: float = 0.5
    inertia_min: float = 0.1
    inertia_max: float = 1.1
    max_velocity_fraction: float = 0.2
    max_stall: int = 15
    function_tolerance: float = 1.0
    swarms: int = 3
    seeded_fraction: float = 0.25
    first_seeded_swarm: int = 2
    max_evaluations: int = 24_000


class Pso:
    name = "pso"

    def __init__(self, settings: PsoSettings = PsoSettings()) -> None:
        self.settings = settings
        #: how many starting points the planner should pass as ``x0``
        self.starting_points = settings.swarms * max(1, int(round(settings.swarm_size
                                                                  * settings.seeded_fraction)))

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult:
        """``x0``: ``(D,)`` or ``(K, D)`` starting points (`starting_points` of them: a block per
        swarm). After a stall a new swarm starts (up to ``swarms`` in all) from ``x0[0]``, its
        block and uniform points: independent swarms, so one stuck in a poor basin is not the
        end; the best of all is returned."""
        s = self.settings
        tr = Tracker(f, termination, s.max_iterations, s.max_stall, s.function_tolerance, progress,
                     s.max_evaluations)
        seeds = None if x0 is None else bounds.clip(np.atleast_2d(np.asarray(x0, dtype=float)))
        per = self.starting_points // s.swarms
        for k in range(s.swarms):
            start = None
            if seeds is not None:   # swarm k: x0[0] and its own block of the starting points
                block = seeds[max(1, k * per):(k + 1) * per]
                if k + 1 < s.first_seeded_swarm:
                    block = block[:0]
                start = np.vstack([seeds[:1], block])
            if k:
                tr.restart()
            if not self._swarm(tr, bounds, rng, start) or tr.stop_reason is not PlannerStatus.CONVERGED:
                break
        return tr.result()

    def _swarm(self, tr: Tracker, bounds: Bounds, rng: np.random.Generator,
               start: np.ndarray | None) -> bool:
        """One swarm until ``tr`` says stop; False when the budget left no room for it."""
        s = self.settings
        S, D = s.swarm_size, bounds.dim
        if tr.room(S) == 0:
            return False
        x = bounds.uniform(rng, S)
        if start is not None:
            x[:min(S, len(start))] = start[:S]
        v = (rng.random((S, D)) * 2.0 - 1.0) * bounds.span
        m0 = tr.room(S)
        fx = np.full(S, np.inf)
        fx[:m0] = tr.evaluate(x[:m0])
        p, fp = x.copy(), fx.copy()
        n_min = max(2, int(np.floor(S * s.min_neighbors_fraction)))
        n = n_min
        w = s.inertia_max
        c = 0
        while True:
            best_before = tr.best_cost
            m = tr.room(S)
            if m == 0:
                tr.end_iteration(best_before)
                break
            nb = rng.integers(0, S, size=(S, n))
            g = p[nb[np.arange(S), np.argmin(fp[nb], axis=1)]]
            u1, u2 = rng.random((S, D)), rng.random((S, D))
            v = w * v + s.self_weight * u1 * (p - x) + s.social_weight * u2 * (g - x)
            vmax = s.max_velocity_fraction * bounds.span
            v = np.clip(v, -vmax, vmax)
            x = x + v
            out = (x < bounds.lo) | (x > bounds.hi)
            x = bounds.clip(x)
            v[out] = 0.0
            fx = np.full(S, np.inf)
            fx[:m] = tr.evaluate(x[:m])
            better = fx < fp
            p[better], fp[better] = x[better], fx[better]
            if tr.best_cost < best_before:
                c = max(0, c - 1)
                n = n_min
                if c < 2:
                    w = 2.0 * w
                if c > 5:
                    w = w / 2.0
                w = float(np.clip(w, s.inertia_min, s.inertia_max))
            else:
                c += 1
                n = min(n + n_min, S)
                if c > 5:   # deviation: also calm the swarm while it stalls (see module doc)
                    w = max(s.inertia_min, w / 2.0)
            if tr.end_iteration(best_before):
                break
        return True
