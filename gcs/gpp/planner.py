"""The Global Path Planner: ``GlobalPathPlanner.solve(problem, termination) -> GppResult``.

The same protocol as the LPP (`onboard.lpp`): the problem is data, the termination condition
(`shared.planning.Termination`: deadline, CFE budget, cancel event) is polled once per optimizer
iteration, and the expected outcomes are a `shared.planning.PlannerStatus`, not exceptions. Seeds
make runs reproducible: the optimizer's generator is ``numpy.random.default_rng(seed)``.

Outcomes (``GppResult.status``; the best plan so far is returned in every case):

* ``EXACT``: the best plan has no colliding sampled point;
* ``INFEASIBLE``: the best plan found still collides (c_o > 0): do not fly it.

``GppResult.stop_reason`` says why the optimizer stopped: ``CONVERGED`` (its stall rule),
``ITERATION_LIMIT`` (its own iteration limit), ``BUDGET_EXHAUSTED`` (the termination's CFE
budget), ``TIMEOUT`` (the deadline) or ``CANCELLED`` (the event).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcs.gpp.optim import OptimResult, make_optimizer
from gcs.gpp.optim.base import Progress
from gcs.gpp.problem import GppProblem
from gcs.gpp.scenario import DEFAULT_ALGORITHM
from shared.planning import PlannerStatus, Termination

log = logging.getLogger(__name__)

LOCAL_PATH_STEP_M = 100.0      # local waypoint spacing of 5.6.4 (500 m was too sparse)


@dataclass(frozen=True)
class GppResult:
    """A solved GPP problem: the decision vector, its criteria, the plan and the run's figures.

    ``control_poses`` (K, 4) are the global waypoints (map frame, heading rad); ``local_path``
    (M, 4) the dense initial local path every <= 100 m; ``history`` rows (iteration, cfe, best).
    """

    status: PlannerStatus               # EXACT or INFEASIBLE (module docstring)
    algorithm: str
    seed: int
    x: np.ndarray
    cost: float
    criteria: dict[str, float]
    cfe: int
    ct_s: float
    iterations: int
    stop_reason: PlannerStatus          # why the optimizer stopped
    control_poses: np.ndarray
    local_path: np.ndarray
    history: np.ndarray = field(repr=False)

    def figures(self) -> dict[str, Any]:
        return {"cost": self.cost, "cfe": self.cfe, "ct_s": self.ct_s,
                "iterations": self.iterations, "stop_reason": self.stop_reason.value,
                "status": self.status.value}


class GlobalPathPlanner:
    """Plans with one optimizer of `gcs.gpp.optim` (``pso`` by default, see bench/gpp.py)."""

    def __init__(self, algorithm: str = DEFAULT_ALGORITHM, settings: dict[str, Any] | None = None,
                 seed: int = 1, local_step_m: float = LOCAL_PATH_STEP_M,
                 use_template: bool = True) -> None:
        self.optimizer = make_optimizer(algorithm, settings)
        self.algorithm = algorithm
        self.seed = int(seed)
        self.local_step_m = float(local_step_m)
        self.use_template = bool(use_template)

    def evaluation_budget(self, termination: Termination | None = None) -> int | None:
        """The most evaluations one run may use, for progress displays: the smaller of the
        termination's ``max_cfe`` and the optimizer's own ``max_evaluations``; without either,
        its ``max_iterations`` x its population. None when it has no such limit."""
        st = getattr(self.optimizer, "settings", None)
        own = getattr(st, "max_evaluations", None)
        if own is None:
            pop = next((getattr(st, k) for k in ("swarm_size", "population_size", "sample_size",
                                                 "search_agents") if hasattr(st, k)), None)
            its = getattr(st, "max_iterations", None)
            own = its * pop if its and pop else None
        cap = termination.max_cfe if termination is not None else None
        return min(v for v in (own, cap) if v is not None) if (own or cap) else None

    def solve(self, problem: GppProblem, termination: Termination | None = None,
              progress: Progress | None = None, x0: np.ndarray | None = None) -> GppResult:
        """Optimise ``problem``; blocking, in the caller's thread; polls ``termination``.

        ``x0`` (default: ``problem.template()``, the expert template of 4.4.1, unless the planner
        was built with ``use_template=False``) joins the first population; an optimizer with a
        ``starting_points`` count above 1 (PSO) gets ``problem.starting_points`` (the template
        first) instead."""
        term = termination or Termination()
        rng = np.random.default_rng(self.seed)
        if x0 is None and self.use_template:
            n = getattr(self.optimizer, "starting_points", 1)
            x0 = problem.template() if n <= 1 else problem.starting_points(
                n, np.random.default_rng([self.seed, 1]))
        t0 = time.perf_counter()
        res: OptimResult = self.optimizer.minimize(problem, problem.bounds, rng, term, progress, x0)
        crit = problem.evaluate(res.x[None, :]).row(0)
        poses = problem.control_poses(res.x)
        local = problem.path(res.x, self.local_step_m)
        ct = time.perf_counter() - t0
        status = PlannerStatus.INFEASIBLE if crit["planned_ncol"] > 0 else PlannerStatus.EXACT
        log.info("gpp solved scenario=%s algo=%s seed=%d status=%s stop=%s cost=%.3f cfe=%d ct=%.2fs",
                 problem.scenario_id, self.algorithm, self.seed, status, res.stop_reason, res.cost,
                 res.cfe, ct)
        return GppResult(status=status, algorithm=self.algorithm, seed=self.seed, x=res.x,
                         cost=float(res.cost), criteria=crit, cfe=res.cfe, ct_s=ct,
                         iterations=res.iterations, stop_reason=res.stop_reason,
                         control_poses=poses, local_path=local, history=res.history)
