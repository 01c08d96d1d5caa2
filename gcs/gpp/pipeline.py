"""Scenario -> plan -> MIL validation, the sequence the CLI and the benchmark run.

`plan_scenario` builds the map and the problem, solves it, flies the plan in the simulator and
returns everything (`PlanRun`); `plan_document` turns a run into the plan file document.
Blocking; pure apart from reading the SRTM tiles.

Repeatable: the optimizer stops by its evaluation budget and its own rules, never by the wall
clock unless a deadline is asked for (``timeout_s`` or the scenario's ``optimizer.timeout_s``), so
one seed on one input gives one plan file, bit for bit: the numba kernels are warmed up before
the optimizer starts (`gcs.gpp.kernels.warm_up`) and the file holds no run-specific figure (the
CT is in `PlanRun.summary`, not in the plan).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcs.gpp.build import BuiltMap, build_map, build_problem
from gcs.gpp.optim import Termination
from gcs.gpp.optim.base import Progress
from gcs.gpp.plan_document import make_plan
from gcs.gpp.planner import GlobalPathPlanner, GppResult
from gcs.gpp.problem import GppProblem
from gcs.gpp.scenario import Scenario
from gcs.gpp.validation import MilReport, validate
from shared.maps import MapBundle
from shared.plan import Plan



@dataclass(frozen=True)
class PlanRun:
    scenario: Scenario
    built: BuiltMap
    problem: GppProblem
    result: GppResult
    mil: MilReport | None
    wall_s: float

    def summary(self) -> dict[str, Any]:
        """The figures of ``plan --json``: the GPP's (status, the stop that fired, COST, CFE, CT)
        and the MIL validation's (None without it)."""
        m, r = self.mil, self.result
        return {"status": r.status.value, "stop_reason": r.stop_reason.value,
                "algorithm": r.algorithm, "seed": r.seed, "cost": r.cost, "cfe": r.cfe,
                "iterations": r.iterations, "ct_s": r.ct_s,
                "terrain_source": self.built.terrain_source,
                "map_bundle_id": self.built.bundle.bundle_id,
                "len_m": m.len_m if m else None, "eee_wh": m.eee_wh if m else None,
                "ft_s": m.ft_s if m else None, "ncol": m.ncol if m else None,
                "smoo": m.smoo if m else None, "mil": m.to_dict() if m else None}


def termination_for(sc: Scenario, max_cfe: int | None = None,
                    timeout_s: float | None = None) -> Termination:
    """The evaluation budget (``max_cfe``, else the scenario's, else the optimizer's own rules)
    and a wall-clock deadline only when one is asked for (``timeout_s``, else the scenario's)."""
    cfe = max_cfe if max_cfe is not None else sc.optimizer.max_cfe
    tmo = timeout_s if timeout_s is not None else sc.optimizer.timeout_s
    return Termination(max_cfe=cfe, deadline_s=None if tmo is None else time.monotonic() + tmo)


def mil_validate_path(sc: Scenario, bundle: MapBundle, local_path_m: np.ndarray,
                      waypoints_m: np.ndarray,
                      progress: Callable[[int, int], None] | None = None) -> MilReport:
    """MIL validation of a plan of ``sc`` (`gcs.gpp.validation.validate`) with the scenario's
    aircraft profile, FT bound and start time; ``progress(waypoint_index, n_waypoints)``."""
    return validate(local_path_m, waypoints_m, bundle, s_m=sc.success.ft_safety_factor,
                    ft_max_s=sc.success.ft_max_s, t0_s=sc.criteria.t0_s,
                    params=sc.kinematics.params(), progress=progress)


def mil_validate(sc: Scenario, built: BuiltMap, result: GppResult,
                 progress: Callable[[int, int], None] | None = None) -> MilReport:
    """Fly ``result``'s local path in the scenario's map (`mil_validate_path`)."""
    return mil_validate_path(sc, built.bundle, result.local_path, result.control_poses, progress)


def planner_for(sc: Scenario, algorithm: str | None = None,
                seed: int | None = None) -> GlobalPathPlanner:
    """The scenario's planner: its optimizer and settings (or ``algorithm``), its seed (or
    ``seed``), its local waypoint spacing."""
    algo = algorithm or sc.optimizer.algorithm
    return GlobalPathPlanner(algo, sc.optimizer.settings.get(algo),
                             seed=sc.optimizer.seed if seed is None else seed,
                             local_step_m=sc.optimizer.local_path_step_m)


def plan_scenario(sc: Scenario, *, srtm_dir: str | Path | None = None, algorithm: str | None = None,
                  seed: int | None = None, max_cfe: int | None = None,
                  timeout_s: float | None = None, progress: Progress | None = None,
                  built: BuiltMap | None = None, run_mil: bool = True,
                  problem: GppProblem | None = None) -> PlanRun:
    """Plan ``sc`` (its map ``built`` and ``problem`` when the caller has them) and validate the
    plan in the MIL simulation (``run_mil``). Blocking."""
    from gcs.gpp.kernels import warm_up
    t0 = time.perf_counter()
    built = built or build_map(sc, srtm_dir)
    problem = build_problem(sc, built.bundle) if problem is None else problem
    planner = planner_for(sc, algorithm, seed)
    warm_up(problem)                   # compiling the kernels is not the optimizer's time
    result = planner.solve(problem, termination_for(sc, max_cfe, timeout_s), progress)
    mil = mil_validate(sc, built, result) if run_mil else None
    return PlanRun(sc, built, problem, result, mil, time.perf_counter() - t0)


def plan_document(run: PlanRun) -> Plan:
    """The plan document of a run (`gcs.gpp.plan_document.make_plan`), without run-specific figures."""
    r, b = run.result, run.built.bundle
    gpp = {k: v for k, v in r.figures().items() if k != "ct_s"}     # CT: this run's, not the plan's
    gpp.update({"algorithm": r.algorithm, "seed": r.seed,
                "history": [[int(i), int(c), float(v)] for i, c, v in r.history]})
    return make_plan(scenario_id=run.scenario.full_id, bundle_id=b.bundle_id, checksum=b.checksum,
                     frame=b.frame, control_poses_m=r.control_poses, local_path_m=r.local_path,
                     criteria=r.criteria, mil_metrics=run.mil.to_dict() if run.mil else {},
                     gpp=gpp, scenario={"source": run.scenario.source, "case": run.scenario.case,
                                        "terrain_source": run.built.terrain_source})
