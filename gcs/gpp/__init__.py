"""Global Path Planner (dissertation 4.4, 5.5, 5.7): mission vector, five criteria, five
optimizers, model-in-the-loop validated plans. GCS only.

    sc = load_scenario("zywiec")                      # strict YAML schema (gcs.gpp.scenario)
    built = build_map(sc, srtm_dir)                   # MapBundle (SRTM or synthetic terrain)
    problem = build_problem(sc, built.bundle)         # decision vector + batch cost (4.4, 4.5)
    result = GlobalPathPlanner("pso", seed=1).solve(problem, Termination(max_cfe=20000))
    report = mil_validate(sc, built, result)          # fly it (shared.flight.simulate)

or all at once: ``plan_scenario(sc, srtm_dir=...)`` (`gcs.gpp.pipeline`).
"""

from gcs.gpp.build import BuiltMap, build_map, build_problem, for_case
from gcs.gpp.errors import GppError
from gcs.gpp.optim import ALGORITHMS, PlannerStatus, Termination
from gcs.gpp.pipeline import PlanRun, mil_validate, plan_scenario
from gcs.gpp.planner import GlobalPathPlanner, GppResult
from gcs.gpp.problem import Criteria, GppProblem
from gcs.gpp.scenario import Scenario, load_scenario, shipped_scenarios
from gcs.gpp.validation import MilReport

__all__ = ["ALGORITHMS", "BuiltMap", "Criteria", "GlobalPathPlanner", "GppError", "GppProblem",
           "GppResult", "MilReport", "PlanRun", "PlannerStatus", "Scenario", "Termination",
           "build_map", "build_problem", "for_case", "load_scenario", "mil_validate",
           "plan_scenario", "shipped_scenarios"]
