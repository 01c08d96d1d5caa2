"""Scenario -> plan -> MIL validation, the sequence the CLI and the benchmark run.

`plan_scenario` builds the map and the problem, solves it, flies the plan in the simulator and
returns everything (`PlanRun`); `plan_document` turns a run into the plan file document.
Blocking; pure apart from reading the SRTM tiles.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcs.gpp.build import BuiltMap, build_map, build_problem
from gcs.gpp.optim import Termination
from gcs.gpp.optim.base import Progress
from gcs.gpp.planner import GlobalPathPlanner, GppResult
from gcs.gpp.problem import GppProblem
from gcs.gpp.scenario import Scenario
from gcs.gpp.validation import MilReport, validate
from shared.maps import MapBundle


#: Optimizer deadline (wall s) when neither the caller nor the scenario sets one: with the MIL
#: validation a plan takes <= 10 s (issue 6); unloaded, PSO's own budget (24,000 evaluations)
#: ends it first.
DEFAULT_TIMEOUT_S = 8.0


@dataclass(frozen=True)
class PlanRun:
    scenario: Scenario
    built: BuiltMap
    problem: GppProblem
    result: GppResult
    mil: MilReport | None
    wall_s: float

    def summary(self) -> dict[str, Any]:
        """The figures of ``plan --json``."""
        m = self.mil
        return {"cost": self.result.cost, "cfe": self.result.cfe, "ct_s": self.result.ct_s,
                "len_m": m.len_m if m else None, "eee_wh": m.eee_wh if m else None,
                "ft_s": m.ft_s if m else None, "ncol": m.ncol if m else None,
                "smoo": m.smoo if m else None}


def termination_for(sc: Scenario, max_cfe: int | None = None,
                    timeout_s: float | None = None) -> Termination:
    cfe = max_cfe if max_cfe is not None else sc.optimizer.max_cfe
    tmo = timeout_s if timeout_s is not None else sc.optimizer.timeout_s
    if tmo is None:
        tmo = DEFAULT_TIMEOUT_S
    return Termination(max_cfe=cfe, deadline_s=None if tmo is None else time.monotonic() + tmo)


def mil_validate_path(sc: Scenario, bundle: MapBundle, local_path_m: np.ndarray,
                      waypoints_m: np.ndarray) -> MilReport:
    """MIL validation of a plan of ``sc`` (`gcs.gpp.validation.validate`) with the scenario's
    aircraft profile, FT bound and start time."""
    return validate(local_path_m, waypoints_m, bundle, s_m=sc.success.ft_safety_factor,
                    ft_max_s=sc.success.ft_max_s, t0_s=sc.criteria.t0_s,
                    params=sc.kinematics.params())


def mil_validate(sc: Scenario, built: BuiltMap, result: GppResult) -> MilReport:
    return mil_validate_path(sc, built.bundle, result.local_path, result.control_poses)


def plan_scenario(sc: Scenario, *, srtm_dir: str | Path | None = None, algorithm: str | None = None,
                  seed: int | None = None, max_cfe: int | None = None,
                  timeout_s: float | None = None, progress: Progress | None = None,
                  built: BuiltMap | None = None, run_mil: bool = True) -> PlanRun:
    t0 = time.perf_counter()
    built = built or build_map(sc, srtm_dir)
    problem = build_problem(sc, built.bundle)
    algo = algorithm or sc.optimizer.algorithm
    planner = GlobalPathPlanner(algo, sc.optimizer.settings.get(algo),
                                seed=sc.optimizer.seed if seed is None else seed)
    result = planner.solve(problem, termination_for(sc, max_cfe, timeout_s), progress)
    mil = mil_validate(sc, built, result) if run_mil else None
    return PlanRun(sc, built, problem, result, mil, time.perf_counter() - t0)


def plan_document(run: PlanRun) -> Any:
    from gcs.adapters.plan_file import make_plan
    r, b = run.result, run.built.bundle
    gpp = dict(r.figures())
    gpp.update({"algorithm": r.algorithm, "seed": r.seed,
                "history": [[int(i), int(c), float(v)] for i, c, v in r.history]})
    return make_plan(scenario_id=run.scenario.full_id, bundle_id=b.bundle_id, checksum=b.checksum,
                     frame=b.frame, control_poses_m=r.control_poses, local_path_m=r.local_path,
                     criteria=r.criteria, mil_metrics=run.mil.to_dict() if run.mil else {},
                     gpp=gpp, scenario={"source": run.scenario.source, "case": run.scenario.case,
                                        "terrain_source": run.built.terrain_source})
