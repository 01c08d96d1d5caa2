"""Local Path Planner (dissertation 4.5, 5.6): climb-aware constructors and RRT-family planners
from OMPL in Dubins-airplane space, bounded in time, cancellable, every returned path verified
with our own Dubins sampling against the exact obstacle map. The only package that imports ompl
(in `_ompl_backend`). How it works and why: `docs/lpp.md`.

Entry points: `LocalPathPlanner(world, config).solve(problem, termination)` and its one-call
wrapper `plan_local` (synchronous, in-process, for the CLI and the bench), and `LocalPlanner`
(asyncio front of the persistent `PlannerWorker` process, for the daemon).
"""

from onboard.lpp.config import PlannerConfig, PlannerName
from onboard.lpp.errors import LppError
from onboard.lpp.problem import LocalPlanResult, LocalProblem, PlanMetrics
from shared.planning import PlannerStatus, Termination

__all__ = [
    "LocalPathPlanner", "LocalPlanResult", "LocalPlanner", "LocalProblem", "LppError", "PlanHandle",
    "PlanMetrics",
    "PlannerConfig", "PlannerStatus", "PlannerName", "PlannerWorker", "PlanningWorld", "Termination",
    "plan_local",
]


def __getattr__(name: str) -> object:
    # Lazy: importing the package must not import OMPL / numpy-heavy modules until needed.
    if name in ("plan_local", "LocalPathPlanner"):
        from onboard.lpp import planner
        return getattr(planner, name)
    if name in ("LocalPlanner", "PlannerWorker", "PlanHandle"):
        from onboard.lpp import worker
        return getattr(worker, name)
    if name == "PlanningWorld":
        from onboard.lpp.world import PlanningWorld
        return PlanningWorld
    raise AttributeError(name)
