"""The dissertation's rules of measurement, as code, next to ours (``--rules thesis|ours``).

Our figures and the thesis's differ in how they are counted as much as in what is measured; this
module holds the thesis's side so that a comparison can apply it explicitly
(`apply_rules`, `bench/thesis.py`, ``stratos-gcs plan --rules thesis``):

* **Optimizer settings** (`THESIS_SETTINGS`): Tab. 5.7 exactly. ACO_R, GA and I-GWO already run
  with Tab. 5.7's values by default; PSO runs a swarm of 400 with a stall limit of 25 and one
  swarm, no restarts and no own evaluation budget beyond its 150 iterations (ours: three swarms
  of 300, stall 15, 24,000 evaluations). No wall-clock deadline: a run ends by its own rules.
* **Algorithm**: the thesis flew the APP missions with ACO_R (Tabs. 5.24, 5.27) and chose it in
  5.5.3; under thesis rules a scenario whose optimizer is not one of the thesis's four
  (`THESIS_ALGORITHMS`) is planned with ACO_R.
* **Success counting**: one run, one attempt; a plan that fails its criteria is a failure (the
  thesis counts 25/30 in Tab. 5.25), never re-planned with the next seed.
* **FT bounds** (`THESIS_FT_BOUND_S`): the tables' limits. The LPP scenarios use 5.6.5,
  FT <= s_m |w_s w_g| / v_a (Tabs. 5.18, 5.20, 5.22: 1024, 5185, 1535 s for s_m 2, 6, 3 over the
  start and the *first* goal); the APP missions eq. (5.11) over the thesis's own waypoints
  (Tab. 5.24: 2964 s; Tab. 5.27: 21125 s simplified, 26348 s with the second site), which the
  thesis does not publish, so the printed values are used as they stand. Ours: eq. (5.11) over
  our plan's own waypoints (`shared.flight.metrics.ft_bound_eq511_s`).
* **EEE**: the thesis's EEE is proportional to FT (`thesis_eee_wh`): EEE / FT is 103.9 W in every
  row of Tab. 5.25 (reference included) and 104.5-105.0 W in Tab. 5.28, i.e. the level-flight
  power of the energy criterion (eq. 4.13) times the flight time, whatever the path does. Ours
  integrates the plant's power along the simulated track, with bank and climb
  (`shared.flight.energy.power_required_w`). In 5.5.2 the thesis skipped the simulation: EEE is
  eq. (5.5) with zero wind over the *planned* path (footnote 5), and so are LEN, SMOO and NPTS
  (`planned_metrics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from gcs.gpp.errors import GppError
from gcs.gpp.scenario import Scenario
from shared.flight import TWIN_STRATOS, AircraftParams
from shared.flight.energy import eee_wh
from shared.flight.metrics import ft_bound_s, len_m, npts, smoo

RULES = ("thesis", "ours")
THESIS_ALGORITHMS = ("aco_r", "pso", "ga", "igwo")       # 5.5.2
THESIS_APP_ALGORITHM = "aco_r"                            # Tabs. 5.24, 5.27; chosen in 5.5.3

#: Tab. 5.7, every value of the table (bold = changed from the algorithm's default in the thesis).
TAB_5_7: dict[str, dict[str, float | int]] = {
    "igwo": {"max_iterations": 100, "search_agents": 100, "max_stall": 15,
             "function_tolerance": 1.0},
    "aco_r": {"max_iterations": 300, "archive_size": 50, "sample_size": 300,
              "intensification": 0.001, "deviation_ratio": 0.85, "max_stall": 15,
              "function_tolerance": 1.0},
    "pso": {"max_iterations": 150, "swarm_size": 400, "social_weight": 1.49,
            "self_weight": 1.49, "max_stall": 25, "min_neighbors_fraction": 0.5,
            "function_tolerance": 1.0},
    "ga": {"max_iterations": 3700, "population_size": 1500, "crossover_fraction": 0.8,
           "crossover_ratio": 1.2, "max_stall": 20, "function_tolerance": 1.0},
}

#: The overrides that make our optimizers run Tab. 5.7: the table's values, and for PSO one swarm
#: (MATLAB's ``particleswarm`` has no restarts) whose own evaluation limit cannot end it before
#: its 150 iterations ((150 + 1) x 400 evaluations, the first population included).
THESIS_SETTINGS: dict[str, dict[str, Any]] = {
    **{a: dict(v) for a, v in TAB_5_7.items()},
    "pso": {**TAB_5_7["pso"], "swarms": 1,
            "max_evaluations": (int(TAB_5_7["pso"]["max_iterations"]) + 1)
            * int(TAB_5_7["pso"]["swarm_size"])},
}

#: What stays different when our optimizers run Tab. 5.7 (implementation choices the thesis's
#: MATLAB code made otherwise or does not document), per algorithm.
REMAINING_OPTIMIZER_DIFFERENCES: dict[str, str] = {
    "pso": "velocities clamped to 0.2 of the box and the inertia also halved while stalling "
           "(gcs/gpp/optim/pso.py; MATLAB's particleswarm does neither); swarm seeded with the "
           "4.4.1 template",
    "ga": "Gaussian mutation shrinking with the generation instead of MATLAB's adaptfeasible line "
          "search; elite 5 % (gcs/gpp/optim/ga.py)",
    "aco_r": "none known (Socha & Dorigo's ACO_R as in Tab. 5.7)",
    "igwo": "neighbourhood distances in bounds-normalised units (gcs/gpp/optim/igwo.py)",
}


@dataclass(frozen=True)
class FtBound:
    """A thesis FT limit: seconds, where it is printed and how it was derived."""

    seconds: float
    source: str
    how: str


#: The FT limits of the thesis's tables, by scenario (our scenario / e2e names).
THESIS_FT_BOUND_S: dict[str, FtBound] = {
    "adaptive_lpp1": FtBound(1024.0, "Tab. 5.18", "5.6.5, s_m = 2 over start and first goal"),
    "adaptive_lpp2": FtBound(5185.0, "Tab. 5.20", "5.6.5, s_m = 6"),
    "adaptive_lpp3": FtBound(1535.0, "Tab. 5.22", "5.6.5, s_m = 3"),
    "zywiec": FtBound(2964.0, "Tab. 5.24", "eq. (5.11), s_m = 2.5, thesis waypoints"),
    "zywiec_linkloss": FtBound(2964.0, "Tab. 5.24", "eq. (5.11), s_m = 2.5, thesis waypoints"),
    "kongsvegen_static": FtBound(21125.0, "Tab. 5.27", "eq. (5.11), s_m = 2.5, simplified case"),
    "kongsvegen_thesis": FtBound(21125.0, "Tab. 5.27", "eq. (5.11), s_m = 2.5, simplified case"),
    "kongsvegen": FtBound(26348.0, "Tab. 5.27", "eq. (5.11), s_m = 3.0, full case"),
}

#: The thesis's start and first-goal poses of the LPP scenarios (Tabs. 5.18, 5.20, 5.22; ENU m)
#: with their s_m: `ft_bound_s` over them gives the printed limits.
THESIS_LPP_POSES: dict[str, tuple[tuple[float, float, float], tuple[float, float, float], float]] = {
    "adaptive_lpp1": ((12000.0, 2500.0, 2100.0), (770.0, 3300.0, 1900.0), 2.0),
    "adaptive_lpp2": ((3850.0, 4800.0, 5300.0), (22750.0, 6850.0, 5500.0), 6.0),
    "adaptive_lpp3": ((12000.0, 2500.0, 2100.0), (770.0, 3300.0, 1900.0), 3.0),
}

#: Scenario id (`Scenario.id`) -> key of `THESIS_FT_BOUND_S` for the static GPP + MIL case.
_STATIC_BOUND_BY_ID = {"APPLowEmissionZywiec": "zywiec",
                       "APPBlackCarbonKongsvegen": "kongsvegen_static"}

#: EEE / FT of the thesis's rows (W): Tab. 5.25 (every row and Ref: 103.92-103.99 W; row 1
#: 62.116 Wh / 2151.837 s) and Tab. 5.28 (row 1 506.069 Wh / 17426.153 s = 104.55 W; Ref
#: 104.96 W). 5.5.2 is different: there the thesis's EEE is the planned path's (`planned_metrics`).
THESIS_POWER_W: dict[str, float] = {"APPLowEmissionZywiec": 62.116 * 3600.0 / 2151.837,
                                    "APPBlackCarbonKongsvegen": 506.069 * 3600.0 / 17426.153}


def check_rules(rules: str) -> str:
    if rules not in RULES:
        raise GppError(f"--rules: {rules!r} is not one of {', '.join(RULES)}")
    return rules


def thesis_algorithm(sc: Scenario, algorithm: str | None = None) -> str:
    """The optimizer under thesis rules: ``algorithm`` if given (one of the thesis's four), else
    the scenario's when it is one of them, else ACO_R (Tabs. 5.24, 5.27)."""
    if algorithm is not None:
        if algorithm not in THESIS_ALGORITHMS:
            raise GppError(f"--algo: {algorithm!r} is not one of the thesis's algorithms "
                           f"({', '.join(THESIS_ALGORITHMS)}) under --rules thesis")
        return algorithm
    a = sc.optimizer.algorithm
    return a if a in THESIS_ALGORITHMS else THESIS_APP_ALGORITHM


def apply_rules(sc: Scenario, rules: str, algorithm: str | None = None) -> Scenario:
    """``sc`` as the rules measure it. ``ours``: unchanged. ``thesis``: the optimizer of
    `thesis_algorithm` with `THESIS_SETTINGS` replacing the scenario's settings, no deadline, no
    evaluation cap, and the table's FT limit for the APP missions (Tabs. 5.24, 5.27) as the
    explicit bound of the MIL check (the AlgorithmsComparisonGPP cases have none: eq. (5.11))."""
    if check_rules(rules) == "ours":
        return sc
    algo = thesis_algorithm(sc, algorithm)
    opt = replace(sc.optimizer, algorithm=algo, timeout_s=None, max_cfe=None,
                  settings={a: dict(v) for a, v in THESIS_SETTINGS.items()})
    key = _STATIC_BOUND_BY_ID.get(sc.id)
    succ = sc.success if key is None else replace(sc.success,
                                                  ft_max_s=THESIS_FT_BOUND_S[key].seconds)
    return replace(sc, optimizer=opt, success=succ)


def thesis_eee_wh(ft_s: float, scenario_id: str) -> float:
    """The thesis's EEE of a flight of ``ft_s`` seconds: `THESIS_POWER_W` x FT (Tabs. 5.25,
    5.28). KeyError names the scenario when the thesis gives no such ratio."""
    if scenario_id not in THESIS_POWER_W:
        raise KeyError(f"scenario {scenario_id!r}: the thesis gives no EEE / FT ratio "
                       f"(known: {', '.join(THESIS_POWER_W)})")
    if not (math.isfinite(ft_s) and ft_s >= 0.0):
        raise ValueError(f"ft_s: {ft_s!r} must be finite and >= 0")
    return THESIS_POWER_W[scenario_id] * float(ft_s) / 3600.0


def lpp_bound_check() -> dict[str, float]:
    """The LPP scenarios' FT limits recomputed by 5.6.5 from `THESIS_LPP_POSES` (s)."""
    return {k: ft_bound_s(np.array(s), np.array(g), sm, TWIN_STRATOS.va_cmd_mps)
            for k, (s, g, sm) in THESIS_LPP_POSES.items()}


def planned_metrics(local_path_m: np.ndarray, params: AircraftParams = TWIN_STRATOS,
                    smoo_step_m: float = 500.0) -> dict[str, float]:
    """LEN, SMOO, NPTS and EEE of the *planned* path as 5.5.2 measures them (no simulation):
    EEE eq. (5.5) with zero wind (v_g = v_a, footnote 5), SMOO on the path re-sampled about every
    ``smoo_step_m`` (as 5.6.5 does for the simulated paths; the thesis does not say for 5.5.2)."""
    p = np.asarray(local_path_m, dtype=float)[:, :3]
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    step = max(1, int(round(smoo_step_m / max(float(np.median(seg)), 1e-9)))) if len(seg) else 1
    thin = p[::step]
    if not np.allclose(thin[-1], p[-1]):
        thin = np.vstack([thin, p[-1:]])
    return {"len_m": len_m(p), "smoo": smoo(thin) if len(thin) >= 3 else 1.0, "npts": npts(p),
            "eee_wh": eee_wh(p, params, wind=None)}


__all__ = ["RULES", "THESIS_ALGORITHMS", "TAB_5_7", "THESIS_SETTINGS", "THESIS_FT_BOUND_S",
           "THESIS_POWER_W", "REMAINING_OPTIMIZER_DIFFERENCES", "FtBound", "apply_rules",
           "check_rules", "thesis_algorithm", "thesis_eee_wh", "lpp_bound_check",
           "planned_metrics"]
