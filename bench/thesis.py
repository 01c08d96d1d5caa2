"""The dissertation's tables side by side with ours, measured under the thesis's rules and ours.

    .venv/bin/python bench/thesis.py [--quick] [--json] [--doc docs/thesis-comparison.md]
        [--cases N --seeds N --everest-cases N --zywiec-seeds N --kongsvegen-seeds N
         --lpp-seeds N --e2e-seeds N --e2e-scenarios A,B]

Rules (`gcs.gpp.thesis_rules`): ``thesis`` = Tab. 5.7 optimizer settings exactly, no deadline,
ACO_R for the APP missions, the tables' FT limits, one attempt per run, and the thesis's metric
definitions (5.5.2: LEN / SMOO / NPTS / EEE of the *planned* path with zero wind; 5.7: EEE
proportional to FT); ``ours`` = the scenario's optimizer and settings, eq. (5.11) over our own
waypoints, the metrics of the MIL-simulated track. Every run is measured both ways where both
definitions apply; a table the run did not measure is printed as "not measured" with the reason.

Tables: 5.10 / 5.11 (GPP optimizer comparison on our AlgorithmsComparisonGPP cases, and under
thesis rules on Tab. 5.6's Everest box with the SYNTHETIC TERRAIN of
`shared.maps.synthetic_everest`), 5.16 (LPP algorithm grading on the Tatra pairs, via
bench/lpp.py), 5.25 and 5.28 (Żywiec and Kongsvegen static, Kongsvegen at the thesis's scale:
GPP plans against the independent human-expert reference of `gcs.gpp.expert`, flown in the MIL,
"how many of N plans beat it"), and the SIL end-to-end ones 5.19 / 5.21 / 5.23 / 5.25 / 5.26 /
5.28 / 5.29 (via `gcs.mission_runner`, with ``--e2e-seeds N``: 45-200 s of wall per run).

Run sizes: `QUICK_SIZE` (``--quick``, no SIL runs) and `FULL_SIZE` (the default), each
overridden by its option; the full run is cut below the thesis's sizes (`THESIS_SIZE`) to fit
an hour, and its report says which. ``--doc PATH`` writes the Markdown comparison
(docs/thesis-comparison.md is generated so, never edited by hand); ``--from-json FILE``
re-renders a saved ``--json`` report without measuring. The measured wall times are in
docs/thesis-comparison.md's head (the run that generated it) and in the lead's report.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH.parent))
sys.path.insert(0, str(BENCH))

import _no_shadow  # noqa: E402,F401  (bench/onboard.py must not shadow the onboard package)

from gcs.gpp.build import build_map, for_case  # noqa: E402
from gcs.gpp.expert import expert_path, fly_expert  # noqa: E402
from gcs.gpp.pipeline import plan_scenario  # noqa: E402
from gcs.gpp.scenario import DEFAULT_ALGORITHM, load_scenario  # noqa: E402
from gcs.gpp.thesis_rules import (REMAINING_OPTIMIZER_DIFFERENCES, THESIS_ALGORITHMS,  # noqa: E402
                                  THESIS_FT_BOUND_S, THESIS_POWER_W, apply_rules,
                                  planned_metrics, thesis_eee_wh)
from shared.paths import srtm_dir  # noqa: E402

# ------------------------------------------------------------------ the thesis's printed figures
#: Tab. 5.10 medians (50 samples per algorithm); EEE in kWh as printed.
TAB_5_10 = {
    "igwo": {"ct_s": 232.707, "cfe": 11100, "cost": 4695.423, "len_m": 159921, "smoo": 0.750,
             "npts": 1604, "eee_kwh": 1.771, "ncol": 0},
    "aco_r": {"ct_s": 118.626, "cfe": 24200, "cost": 727.699, "len_m": 101784, "smoo": 0.792,
              "npts": 1023, "eee_kwh": 0.619, "ncol": 0},
    "pso": {"ct_s": 138.544, "cfe": 21800, "cost": 733.795, "len_m": 108130, "smoo": 0.788,
            "npts": 1085, "eee_kwh": 0.629, "ncol": 0},
    "ga": {"ct_s": 199.026, "cfe": 31500, "cost": 1991.016, "len_m": 164131, "smoo": 0.744,
           "npts": 1645, "eee_kwh": 2.201, "ncol": 0},
}
TAB_5_11_FITNESS_PCT = {"igwo": 31.52, "aco_r": 69.09, "pso": 64.24, "ga": 35.15}
TAB_5_16_FITNESS_PCT = {"rrt": 13.33, "rrtstar": 86.67, "rrtconnect": 50.00}   # BiRRT = RRTConnect
#: Tab. 5.25 (30 runs): medians of the GPP paths (text of 5.7.2), the reference row, counts.
TAB_5_25 = {"runs": 30, "success": 25, "median": {"ft_s": 2233.620, "len_m": 49005,
                                                  "eee_wh": 64.467, "smoo": 0.872},
            "reference": {"ft_s": 2488.966, "len_m": 54596, "smoo": 0.826, "eee_wh": 71.857,
                          "ncol": 0},
            "beat_ft_len_eee": 19, "smoother": 28}
#: Tab. 5.28 (30 runs): the reference row and what the text of 5.7.3 says of the 30 plans.
TAB_5_28 = {"runs": 30, "success": 30,
            "reference": {"ft_s": 16512.259, "len_m": 239218, "smoo": 0.803, "eee_wh": 481.414,
                          "ncol": 6312},
            "shorter_than_reference": 0, "beat_eee": 1, "ct_median_s": 28.119,
            "mean_len_vs_ref_pct": 12.06, "mean_eee_vs_ref_pct": 6.45,
            "row_1": {"ft_s": 17426.153, "len_m": 265305, "eee_wh": 506.069, "smoo": 0.771}}
#: SIL end-to-end tables: the thesis's success counts out of 30 (5.6.5, 5.7.2, 5.7.3).
E2E_THESIS = {"adaptive_lpp1": ("5.19", 24), "adaptive_lpp2": ("5.21", 20),
              "adaptive_lpp3": ("5.23", 25), "zywiec": ("5.25", 25),
              "zywiec_linkloss": ("5.26", 28), "kongsvegen_thesis": ("5.28", 30),
              "kongsvegen": ("5.29", 26)}
#: The GPP scenario of the Tab. 5.28 rows: Kongsvegen at the thesis's scale (~260 km)
KONGSVEGEN_STATIC = "kongsvegen_thesis"
#: The optimizer comparison's scenarios: our Tatra cases, and Tab. 5.6's Everest box on the
#: SYNTHETIC TERRAIN of shared/maps/synthetic_everest.py
GPP_SCENARIOS = {"gpp": "algorithms_comparison", "gpp_everest": "algorithms_comparison_everest"}

# ------------------------------------------------------------------ the settings that differ
DIFF = {
    "5.10": ("terrain: SRTM Western Tatras, 0.12 x 0.23 deg (the thesis's Everest tile N27E086 is not "
             "available; the Everest rows use Tab. 5.6's own box with a SYNTHETIC TERRAIN shaped like "
             "the massif, shared/maps/synthetic_everest.py, and our Tatra cases' positions since the "
             "thesis does not publish its cases); NFZs: our three prisms (the "
             "thesis's are not published); wind: synthetic 4 m/s field (thesis: a Meteomatics forecast); "
             "scaling factors s_f: ours (the thesis's 'adjusted empirically' are not published), so COST "
             "values compare only as ranks; our cost function is ~1000x faster than the thesis's MATLAB, "
             "so CT compares only as ranks; optimizer implementation: "
             + "; ".join(f"{a}: {t}" for a, t in REMAINING_OPTIMIZER_DIFFERENCES.items())),
    "5.16": ("pairs: the Tatra pairs of shared/scenarios/tatra_pairs.yaml made by the thesis's "
             "procedure on the SRTM tile (thesis: 10 Everest pairs, Tab. 5.12); planners: OMPL's RRT, RRT* and RRTConnect (BiRRT) in "
             "Dubins-airplane space with our climb-aware constructors and exact verification, each run "
             "to the scenario's budget (thesis: MATLAB's, first path + Algorithm 6 smoothing); CT is wall "
             "time on a shared machine"),
    "5.25": ("terrain: the same SRTM3 tile; measurement polygon: ours (8 vertices, 3 km, lanes 1500 m "
             "apart at 900 m AMSL; the thesis does not publish its own), so the thesis's 2964 s limit, "
             "eq. (5.11) over its own polygon, is applied to our longer pattern; city NFZ: our octagon; "
             "wind: synthetic 5 m/s (thesis: forecast); s_f: ours; expert reference: our rule "
             "(gcs/gpp/expert.py), not the thesis's expert's clicks"),
    "5.28": ("terrain: synthetic (SRTM does not cover Svalbard); the mission: gcs/scenarios/"
             "kongsvegen_thesis.yaml, the thesis's scale (~260 km): Tab. 5.27 publishes no measurement "
             "polygon, so ours (7.5 km disc, 12 lanes 1250 m apart) is sized so that eq. (5.11) over the "
             "plan's waypoints gives about Tab. 5.27's 21125 s; local waypoints every 300 m (the SIL "
             "autopilot holds 1000 mission items); wind: synthetic 10 m/s; s_f: ours"),
    "e2e": ("flown in the SIL with the real processes (stratos-sil, stratos-onboard, the GCS) instead "
            "of the thesis's MATLAB simulation; LPP: our default planner; terrain: the SPEC's Tatra "
            "placements (thesis: High Tatras N49E020 / Everest, not available)"),
}
GPP_METRICS = ("ct_s", "cfe", "cost", "len_m", "smoo", "npts", "eee_kwh", "ncol")

#: Run sizes (argparse dest -> runs). ``--quick`` stays under 10 minutes; the full run is cut to
#: fit an hour on the shared 2-core machine (measured: see the module doc), which the report
#: states next to the thesis's own sizes (`FULL_CUTS`).
QUICK_SIZE = {"cases": 2, "seeds": 1, "everest_cases": 1, "zywiec_seeds": 3, "kongsvegen_seeds": 1,
              "lpp_seeds": 1, "e2e_seeds": 0}
FULL_SIZE = {"cases": 10, "seeds": 1, "everest_cases": 10, "zywiec_seeds": 30,
             "kongsvegen_seeds": 5, "lpp_seeds": 3, "e2e_seeds": 1}
THESIS_SIZE = {"cases": 10, "seeds": 5, "everest_cases": 10, "zywiec_seeds": 30,
               "kongsvegen_seeds": 30, "lpp_seeds": 30, "e2e_seeds": 30}
FULL_CUTS = ("seeds", "kongsvegen_seeds", "lpp_seeds", "e2e_seeds")


# ------------------------------------------------------------------ helpers
def load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=BENCH, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def bench_module(name: str) -> Any:
    """Another bench script as a module (``bench/`` is off ``sys.path``, see bench/_no_shadow.py)."""
    import importlib.util
    key = f"bench_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, BENCH / f"{name}.py")
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules[key] = mod
        spec.loader.exec_module(mod)
    return sys.modules[key]


def median(values: list[float]) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(statistics.median(v)) if v else math.nan


def gpp_run(sc: Any, built: Any, seed: int, algorithm: str | None = None) -> dict[str, Any]:
    """One plan of ``sc`` (rules already applied), flown in the MIL: both metric definitions."""
    c0 = time.process_time()
    run = plan_scenario(sc, built=built, algorithm=algorithm, seed=seed)
    cpu = time.process_time() - c0
    r, m = run.result, run.mil
    assert m is not None
    planned = planned_metrics(r.local_path, sc.kinematics.params())
    row: dict[str, Any] = {
        "case": sc.case, "algo": r.algorithm, "seed": seed, "status": r.status.value,
        "ct_s": r.ct_s, "cpu_s": cpu, "cfe": r.cfe, "cost": r.cost,
        "planned": {**planned, "eee_kwh": planned["eee_wh"] / 1e3,
                    "ncol": int(r.criteria["planned_ncol"])},
        "mil": {**m.to_dict(), "eee_kwh": m.eee_wh / 1e3, "npts": int(len(r.local_path))}}
    if sc.id in THESIS_POWER_W:
        row["mil"]["eee_thesis_wh"] = thesis_eee_wh(m.ft_s, sc.id)
    return row


def gpp_table(rows: list[dict[str, Any]], which: str) -> dict[str, dict[str, float]]:
    """Median of each Tab. 5.10 metric per algorithm; LEN/SMOO/NPTS/EEE/NCOL from ``which``
    ("planned": the thesis's 5.5.2 definition, "mil": ours)."""
    out: dict[str, dict[str, float]] = {}
    for a in dict.fromkeys(r["algo"] for r in rows):
        rs = [r for r in rows if r["algo"] == a]
        out[a] = {k: median([r[k] for r in rs]) for k in ("ct_s", "cfe", "cost")}
        for k in ("len_m", "smoo", "npts", "eee_kwh", "ncol"):
            out[a][k] = median([float(r[which][k]) for r in rs])
    return out


def grade_tab_5_11(rows: list[dict[str, Any]], which: str) -> dict[str, float]:
    """Tab. 5.11 fitness (%) with bench/gpp.py's grading over this run's statistics."""
    bench_gpp = bench_module("gpp")
    algos = list(dict.fromkeys(r["algo"] for r in rows))
    if len(algos) < 2:
        return {}
    table = {}
    for a in algos:
        rs = [r for r in rows if r["algo"] == a]
        table[a] = {"ct_s": bench_gpp.stats([r["ct_s"] for r in rs]),
                    "cfe": bench_gpp.stats([r["cfe"] for r in rs]),
                    "cost": bench_gpp.stats([r["cost"] for r in rs]),
                    "smoo": bench_gpp.stats([r[which]["smoo"] for r in rs]),
                    "eee_wh": bench_gpp.stats([r[which]["eee_wh"] for r in rs])}
    return {a: round(v, 2) for a, v in bench_gpp.grade(table)["fitness_pct"].items()}


# ------------------------------------------------------------------ the sections
def section_gpp(tile: Path | None, case_ids: list[int], seeds: int, log: Any,
                rules: tuple[str, ...] = ("thesis", "ours"),
                scenario: str = GPP_SCENARIOS["gpp"]) -> dict[str, Any]:
    """Tab. 5.10 / 5.11 on ``scenario``'s cases ``case_ids`` x ``seeds``, under ``rules``."""
    base = load_scenario(scenario)
    built0 = build_map(base, tile)
    rows: dict[str, list[dict[str, Any]]] = {"thesis": [], "ours": []}
    ours_algos = list(THESIS_ALGORITHMS) + [DEFAULT_ALGORITHM] if "ours" in rules else []
    thesis_algos = THESIS_ALGORITHMS if "thesis" in rules else ()
    for k in case_ids:
        sc0 = base.with_case(k)
        built = for_case(built0, sc0)
        for seed in range(1, seeds + 1):
            for algo in thesis_algos:
                r = gpp_run(apply_rules(sc0, "thesis", algo), built, seed)
                rows["thesis"].append(r)
                log(f"5.10 {base.id} thesis case {k} seed {seed} {algo:11s} COST {r['cost']:8.1f} CFE "
                    f"{r['cfe']:6d} CT {r['ct_s']:5.1f} s NCOL planned {r['planned']['ncol']}")
            for algo in ours_algos:
                r = gpp_run(sc0, built, seed, algo)
                rows["ours"].append(r)
                log(f"5.10 {base.id} ours   case {k} seed {seed} {algo:11s} COST {r['cost']:8.1f} CFE "
                    f"{r['cfe']:6d} CT {r['ct_s']:5.1f} s NCOL MIL {r['mil']['ncol']}")
    return {"scenario": scenario, "case_ids": case_ids, "seeds": seeds,
            "terrain": built0.terrain_source, "rules": list(rules),
            "thesis_rules": gpp_table(rows["thesis"], "planned"),
            "thesis_rules_mil": gpp_table(rows["thesis"], "mil"),
            "ours": gpp_table(rows["ours"], "mil"),
            "tab_5_11_thesis_rules": grade_tab_5_11(rows["thesis"], "planned"),
            "tab_5_11_ours": grade_tab_5_11(rows["ours"], "mil"),
            "runs": rows}


def section_static(name: str, tile: Path | None, seeds: int, log: Any,
                   rule_sets: tuple[str, ...] = ("thesis", "ours")) -> dict[str, Any]:
    """Tab. 5.25 (``zywiec``) or 5.28 (``kongsvegen``: the thesis-scale `KONGSVEGEN_STATIC`): GPP
    plans against the expert's path."""
    sc = load_scenario(KONGSVEGEN_STATIC if name == "kongsvegen" else name)
    built = build_map(sc, tile)
    out: dict[str, Any] = {"seeds": seeds, "terrain": built.terrain_source, "scenario": sc.source}
    for rules in rule_sets:
        s = apply_rules(sc, rules)
        ref = fly_expert(s, built).to_dict()
        ref["eee_thesis_wh"] = thesis_eee_wh(ref["ft_s"], sc.id)
        straight = fly_expert(s, built, expert_path(s, built, loiters=False)).to_dict()
        straight["eee_thesis_wh"] = thesis_eee_wh(straight["ft_s"], sc.id)
        runs = []
        for seed in range(1, seeds + 1):
            r = gpp_run(s, built, seed)
            runs.append(r)
            m = r["mil"]
            log(f"{name} {rules:6s} seed {seed} {r['algo']} FT {m['ft_s']:.0f} s (bound "
                f"{m['ft_bound_s']:.0f}) LEN {m['len_m']:.0f} EEE {m['eee_wh']:.1f} Wh NCOL "
                f"{m['ncol']} {'passed' if m['passed'] else 'FAILED'}")
        mil = [r["mil"] for r in runs]
        eee_key = "eee_thesis_wh" if rules == "thesis" else "eee_wh"
        beat = {k: sum(m[k] < ref[k] for m in mil) for k in ("ft_s", "len_m")}
        beat["eee_wh"] = sum(m[eee_key] < ref[eee_key] for m in mil)
        beat["all_three"] = sum(m["ft_s"] < ref["ft_s"] and m["len_m"] < ref["len_m"]
                                and m[eee_key] < ref[eee_key] for m in mil)
        beat["smoother"] = sum(m["smoo"] > ref["smoo"] for m in mil)
        beat_straight = {k: sum(m[k] < straight[k] for m in mil) for k in ("ft_s", "len_m")}
        beat_straight["eee_wh"] = sum(m[eee_key] < straight[eee_key] for m in mil)
        beat_straight["all_three"] = sum(
            m["ft_s"] < straight["ft_s"] and m["len_m"] < straight["len_m"]
            and m[eee_key] < straight[eee_key] for m in mil)
        beat_straight["smoother"] = sum(m["smoo"] > straight["smoo"] for m in mil)
        out[rules] = {
            "algorithm": runs[0]["algo"] if runs else None, "ft_bound_s": mil[0]["ft_bound_s"] if mil else None,
            "success": sum(m["passed"] for m in mil), "runs": len(mil),
            "median": {k: median([m[k] for m in mil]) for k in ("ft_s", "len_m", "smoo", "eee_wh",
                                                                "eee_thesis_wh")}
                      | {"ct_s": median([r["ct_s"] for r in runs]),
                         "cfe": median([r["cfe"] for r in runs]),
                         "cost": median([r["cost"] for r in runs])},
            "reference": ref, "beat_reference": beat, "eee_definition": eee_key,
            "reference_straight": straight, "beat_reference_straight": beat_straight,
            "rows": [{"seed": r["seed"], "cost": r["cost"], "cfe": r["cfe"], "ct_s": r["ct_s"],
                      **{k: r["mil"][k] for k in ("ft_s", "len_m", "smoo", "eee_wh",
                                                  "eee_thesis_wh", "ncol", "passed")}}
                     for r in runs]}
    return out


def section_lpp(seeds: int, log: Any) -> dict[str, Any]:
    bench_lpp = bench_module("lpp")
    from onboard.lpp.config import PlannerConfig, PlannerName
    from onboard.lpp.world import PlanningWorld
    from shared import scenarios
    sc = scenarios.load("tatra_pairs")
    budget = float(sc.extra.get("budget_s", 1.0))
    world = PlanningWorld.from_bundle(sc.build_bundle())
    cfg = PlannerConfig()
    world.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
    names = [PlannerName.RRT, PlannerName.RRTSTAR, PlannerName.RRTCONNECT, cfg.planner]
    summ = {}
    for n in dict.fromkeys(names):
        runs = bench_lpp.run_planner(world, list(sc.pairs), cfg.replace(planner=n), seeds, budget,
                                     log)
        summ[n.value] = bench_lpp.summarise(runs)
    three = {k: v for k, v in summ.items() if k in TAB_5_16_FITNESS_PCT}
    g3 = bench_lpp.grade(three)
    gall = bench_lpp.grade(summ)
    return {"pairs": len(sc.pairs), "seeds": seeds, "budget_s": budget,
            "default_planner": cfg.planner.value,
            "fitness_pct_thesis_three": {k: round(100 * v["fitness"], 2) for k, v in g3.items()},
            "fitness_pct_with_ours": {k: round(100 * v["fitness"], 2) for k, v in gall.items()},
            "success_rate": {k: v["success_rate"] for k, v in summ.items()},
            "mean": {k: {m: v[m]["mean"] for m in ("ct_s", "len_m", "smoo", "ntree", "nrrt")}
                     for k, v in summ.items()}}


def thesis_judgement(name: str, m: Any, seed: int) -> list[str]:
    """Why run ``m`` of scenario ``name`` fails the thesis's criteria (empty: success): its
    end state and NCOL as ours, FT against the table's limit, LPP CT <= 4.55 s only (not our
    1.0 s), and the first GPP attempt only (a re-planned seed is a failure)."""
    out = [f for f in m.failures if not f.startswith("FT ") and "our " not in f]
    bound = THESIS_FT_BOUND_S[name].seconds
    if not (math.isfinite(m.ft_s) and m.ft_s <= bound):
        out.append(f"FT {m.ft_s:.0f} s > thesis bound {bound:.0f} s")
    used = m.gpp.get("seed") if m.gpp else None
    if used is not None and int(used) != seed:
        out.append(f"GPP re-planned (seed {used} flown, {seed} was the first attempt)")
    return out


def section_e2e(names: list[str], seeds: int, srtm: Path | None, log: Any) -> dict[str, Any]:
    import shutil
    import tempfile

    from gcs.mission_runner.analysis import analyse
    from gcs.mission_runner.run import MissionRunner
    from gcs.mission_runner.scenarios import prepare
    out: dict[str, Any] = {}
    tmp = Path(tempfile.mkdtemp(prefix="stratos-thesis-e2e-"))
    try:
        for name in names:
            rows = []
            for seed in range(1, seeds + 1):
                d = tmp / name / f"seed{seed:02d}"
                try:
                    prep = prepare(name, d / "prep", srtm_dir=srtm, seed=seed)
                except (RuntimeError, ValueError) as exc:
                    rows.append({"seed": seed, "ours": False, "thesis": False,
                                 "failures": [f"preparation failed: {exc}"]})
                    continue
                m = analyse(prep, MissionRunner().run(prep.spec, d / "run"))
                th = thesis_judgement(name, m, seed)
                rows.append({"seed": seed, "ours": m.success, "thesis": not th, "ft_s": m.ft_s,
                             "ft_bound_ours_s": m.ft_bound_s, "lpp_ct_max_s": m.lpp_ct_max_s,
                             "failures": m.failures, "thesis_failures": th})
                log(f"{name} seed {seed}: ours {'ok' if m.success else 'FAILED'}, thesis rules "
                    f"{'ok' if not th else 'FAILED ' + '; '.join(th)}")
            out[name] = {"runs": len(rows), "success_ours": sum(r["ours"] for r in rows),
                         "success_thesis_rules": sum(r["thesis"] for r in rows), "rows": rows}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


# ------------------------------------------------------------------ printing
def _f(v: Any, nd: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, float):
        if v.is_integer() and abs(v) < 1e6:
            return str(int(v))
        return f"{v:.{nd}f}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def md_table(head: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(_f(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def render(rep: dict[str, Any]) -> str:
    """The whole comparison as Markdown (also what the bench prints)."""
    s: list[str] = []
    meta = rep["meta"]
    s.append("# The dissertation's tables side by side with ours\n")
    s.append(f"Generated by `bench/thesis.py{' --quick' if meta['quick'] else ''}` "
             f"(do not edit by hand) on {meta['date']} at commit {meta['commit']}, "
             f"load average {meta['load_start']} at the start and {meta['load_end']} at the end "
             f"(the shared 2-core machine), {meta['wall_s']:.0f} s of wall. Run size: "
             f"{meta['size']}. The thesis's own sizes: Tab. 5.10 10 cases x 5 seeds, "
             "Tabs. 5.19-5.29 30 runs each."
             + (f" Cut to fit the hour: {meta['cuts']}." if meta.get("cuts") else "") + "\n")
    s.append("Two sets of rules (`gcs/gpp/thesis_rules.py`): **thesis** = Tab. 5.7 optimizer "
             "settings exactly (PSO: one swarm of 400, stall 25), no deadline, ACO_R for the APP "
             "missions, the tables' FT limits, one attempt per run, the thesis's metric definitions; "
             "**ours** = the scenario's optimizer (`pso_pockets`) and settings, eq. (5.11) over our own "
             "waypoints, metrics of the MIL-simulated track. Figures from a small run are indications, "
             "not the lead's final figures (those are measured on an idle machine).\n")
    g = rep.get("gpp")
    s.append("## Tab. 5.10 / 5.11: the GPP optimizers (AlgorithmsComparisonGPP)\n")
    if g is None:
        s.append("Ours not measured in this run: " + rep["skipped"].get("gpp", "") + "\n")
        g = {"thesis_rules": {}, "ours": {}, "tab_5_11_thesis_rules": {}, "tab_5_11_ours": {}}
    else:
        s.append(f"Our cases {g['case_ids']} x {g['seeds']} seed(s) ({g['terrain']} terrain), medians. "
                 "Under thesis rules LEN / SMOO / NPTS / EEE / NCOL are those of the planned path with "
                 "zero wind (5.5.2, footnote 5: the thesis skipped the simulation); under ours, of the "
                 "MIL flight. EEE in kWh as Tab. 5.10.\n")
    ge = rep.get("gpp_everest")
    if ge is None:
        s.append("Everest rows not measured in this run: " + rep["skipped"].get("gpp_everest", "")
                 + "\n")
        ge = {"thesis_rules": {}, "ours": {}, "tab_5_11_thesis_rules": {}, "tab_5_11_ours": {}}
    else:
        s.append(f"Everest rows: **SYNTHETIC TERRAIN** (not real ground) shaped like the thesis's "
                 f"Everest box (`shared/maps/synthetic_everest.py`: the massif's summits and ridges at "
                 f"their published positions and heights, Everest 8848 m) on Tab. 5.6's own box and "
                 f"origin, `gcs/scenarios/algorithms_comparison_everest.yaml`: cases {ge['case_ids']} x "
                 f"{ge['seeds']} seed(s) under {' and '.join(ge['rules'])} rules. The thesis does not "
                 "publish its ten cases; ours keep the Tatra cases' positions, 400 m above the ground "
                 "near them, the polygon at 7600 m.\n")
    head = ["algorithm", "column"] + list(GPP_METRICS)
    rows = []
    for a in THESIS_ALGORITHMS:
        rows.append([a, "thesis Tab. 5.10"] + [TAB_5_10[a][k] for k in GPP_METRICS])
        rows.append([a, "ours, thesis rules"] + [g["thesis_rules"].get(a, {}).get(k) for k in GPP_METRICS])
        rows.append([a, "ours, our rules"] + [g["ours"].get(a, {}).get(k) for k in GPP_METRICS])
        rows.append([a, "ours, synthetic Everest, thesis rules"]
                    + [ge["thesis_rules"].get(a, {}).get(k) for k in GPP_METRICS])
        if ge["ours"]:
            rows.append([a, "ours, synthetic Everest, our rules"]
                        + [ge["ours"].get(a, {}).get(k) for k in GPP_METRICS])
    rows.append([DEFAULT_ALGORITHM, "ours, our rules"]
                + [g["ours"].get(DEFAULT_ALGORITHM, {}).get(k) for k in GPP_METRICS])
    if ge["ours"]:
        rows.append([DEFAULT_ALGORITHM, "ours, synthetic Everest, our rules"]
                    + [ge["ours"].get(DEFAULT_ALGORITHM, {}).get(k) for k in GPP_METRICS])
    s.append(md_table(head, rows) + "\n")
    s.append("Tab. 5.11 fitness (eq. 5.10, the thesis's weights; the best of n gets n - 1 points):\n")
    rows = [[a, TAB_5_11_FITNESS_PCT[a], g["tab_5_11_thesis_rules"].get(a),
             g["tab_5_11_ours"].get(a), ge["tab_5_11_thesis_rules"].get(a)] for a in THESIS_ALGORITHMS]
    rows.append([DEFAULT_ALGORITHM, None, None, g["tab_5_11_ours"].get(DEFAULT_ALGORITHM), None])
    s.append(md_table(["algorithm", "thesis %", "ours, thesis rules %",
                       "ours, our rules (5 algorithms) %",
                       "ours, synthetic Everest, thesis rules %"], rows) + "\n")
    if ge["thesis_rules"]:
        rank_ev = sorted(THESIS_ALGORITHMS,
                         key=lambda a: ge["thesis_rules"].get(a, {}).get("cost", math.inf))
        s.append(f"COST ranking by median on the synthetic Everest box under thesis rules: "
                 f"{' < '.join(rank_ev)} (thesis: "
                 f"{' < '.join(sorted(THESIS_ALGORITHMS, key=lambda a: TAB_5_10[a]['cost']))}).\n")
    if g["thesis_rules"]:
        rank_th = sorted(THESIS_ALGORITHMS, key=lambda a: TAB_5_10[a]["cost"])
        rank_us = sorted(THESIS_ALGORITHMS,
                         key=lambda a: g["thesis_rules"].get(a, {}).get("cost", math.inf))
        cost = {a: g["thesis_rules"].get(a, {}).get("cost", math.inf) for a in THESIS_ALGORITHMS}
        n_runs = len(g["case_ids"]) * g["seeds"]
        s.append(f"COST ranking by median: thesis {' < '.join(rank_th)}; ours under thesis rules "
                 f"{' < '.join(rank_us)} ({n_runs} run(s) per algorithm).\n")
        best_th = cost[rank_th[0]]
        if best_th > 1.01 * cost[rank_us[0]]:
            s.append(f"Gap: under the same settings and no deadline the thesis's best "
                     f"({rank_th[0]}) has a median COST {100 * (best_th / cost[rank_us[0]] - 1):.1f} % "
                     f"above our best ({rank_us[0]}): the ranking then comes from the cost landscape "
                     "(our terrain, NFZs, scaling factors and the 2 deg climbs the routing needs to "
                     "reach the 2400 m polygon) and the implementations, not from the settings or the "
                     "deadline.\n")
        else:
            s.append(f"The thesis's best ({rank_th[0]}) is within 1 % of our best median COST under "
                     "the same settings and no deadline.\n")
        pso_ours = g["ours"].get("pso", {}).get("cost", math.inf)
        if cost["pso"] > 1.01 * pso_ours:
            s.append(f"PSO with Tab. 5.7's settings (one swarm of 400, stall 25): median COST "
                     f"{cost['pso']:.0f} against {pso_ours:.0f} with ours (three seeded swarms of 300): "
                     "our PSO's restarts and seeding, not the deadline, are what put it ahead.\n")
    s.append("Settings that still differ: " + DIFF["5.10"] + ".\n")
    s.append("## Tab. 5.16: LPP algorithm grading\n")
    lp = rep.get("lpp")
    if lp is None:
        s.append("Ours not measured in this run: " + rep["skipped"].get("lpp", "") + "\n")
        s.append(md_table(["planner", "thesis %", "ours"],
                          [[k, v, "not measured"] for k, v in TAB_5_16_FITNESS_PCT.items()]) + "\n")
    else:
        s.append(f"{lp['pairs']} Tatra pairs x {lp['seeds']} seed(s), budget {lp['budget_s']} s per "
                 "query; mean metrics of the verified paths; fitness by eq. (5.10) with Tab. 5.16's "
                 "weights (CT 3, LEN 5, SMOO 4, NTREE 1, NRRT 2).\n")
        rows = []
        for k in dict.fromkeys(list(TAB_5_16_FITNESS_PCT) + list(lp["mean"])):
            mn = lp["mean"].get(k, {})
            rows.append([k, TAB_5_16_FITNESS_PCT.get(k), lp["fitness_pct_thesis_three"].get(k),
                         lp["fitness_pct_with_ours"].get(k), lp["success_rate"].get(k),
                         mn.get("ct_s"), mn.get("len_m"), mn.get("smoo")])
        s.append(md_table(["planner", "thesis %", "ours, the thesis's three %",
                           f"ours, with {lp['default_planner']} %", "success", "CT s", "LEN m",
                           "SMOO"], rows) + "\n")
        s.append("Settings that still differ: " + DIFF["5.16"] + ".\n")
    for key, tab, thesis in (("zywiec", "5.25", TAB_5_25), ("kongsvegen", "5.28", TAB_5_28)):
        z = rep.get(key)
        title = "Żywiec" if key == "zywiec" else "Kongsvegen"
        s.append(f"## Tab. {tab}: {title}, static, GPP plans against the human-expert reference\n")
        if z is None:
            s.append("Ours not measured in this run: " + rep["skipped"].get(key, "") + "\n")
            z = {}
        else:
            s.append(f"{z['seeds']} GPP seed(s) per rule set ({z['terrain']} terrain); the expert's path "
                     "is written by rule (`gcs/gpp/expert.py`: a lawnmower over the predicted pollution "
                     "disc with the scenario's lane spacing, straight legs, climb loiters where a 2 deg "
                     "climb does not fit the leg; also without them, the brief's literal rule), flown in "
                     "the MIL. EEE (thesis) = the thesis's EEE / FT ratio x FT.\n")
        head = ["column", "algorithm", "success", "FT bound s", "FT s", "LEN m", "SMOO", "EEE Wh (ours)",
                "EEE Wh (thesis def.)", "NCOL"]
        ref = thesis["reference"]
        rows = []
        if key == "zywiec":
            rows.append(["thesis GPP (median)", "aco_r", f"{thesis['success']}/{thesis['runs']}",
                         THESIS_FT_BOUND_S["zywiec"].seconds, thesis["median"]["ft_s"],
                         thesis["median"]["len_m"], thesis["median"]["smoo"], None,
                         thesis["median"]["eee_wh"], 0])
        else:
            r1 = thesis["row_1"]
            rows.append(["thesis GPP (row 1)", "aco_r", f"{thesis['success']}/{thesis['runs']}",
                         THESIS_FT_BOUND_S["kongsvegen_static"].seconds, r1["ft_s"], r1["len_m"],
                         r1["smoo"], None, r1["eee_wh"], 0])
        rows.append(["thesis reference", "expert", None, None, ref["ft_s"], ref["len_m"], ref["smoo"],
                     None, ref["eee_wh"], ref["ncol"]])
        for rules in [r for r in ("thesis", "ours") if r in z]:
            o = z[rules]
            md = o["median"]
            lab_r = "thesis" if rules == "thesis" else "our"
            rows.append([f"ours, {lab_r} rules (median)", o["algorithm"], f"{o['success']}/{o['runs']}",
                         o["ft_bound_s"], md["ft_s"], md["len_m"], md["smoo"], md["eee_wh"],
                         md["eee_thesis_wh"], "-"])
            for lab, rk in (("", "reference"), (", straight legs only", "reference_straight")):
                rf = o.get(rk)
                if rf is None:
                    continue
                rows.append([f"our expert{lab}, {lab_r} rules", "expert",
                             "passed" if rf["passed"] else "FAILED", rf["ft_bound_s"], rf["ft_s"],
                             rf["len_m"], rf["smoo"], rf["eee_wh"], rf["eee_thesis_wh"], rf["ncol"]])
        s.append(md_table(head, rows) + "\n")
        if key == "zywiec":
            s.append(f"Plans better than the reference: thesis {thesis['beat_ft_len_eee']} of 30 in FT, LEN "
                     f"and EEE together, {thesis['smoother']} of 30 smoother.\n")
        else:
            s.append(f"Plans better than the reference: thesis {thesis['shorter_than_reference']} of 30 "
                     f"shorter, {thesis['beat_eee']} of 30 with lower EEE (mean LEN "
                     f"+{thesis['mean_len_vs_ref_pct']} %, EEE +{thesis['mean_eee_vs_ref_pct']} %).\n")
        for lab, rules in (("thesis rules", "thesis"), ("our rules", "ours")):
            if rules not in z:
                continue
            n = z[rules]["runs"]
            for which, bk in (("the expert", "beat_reference"),
                              ("the straight-leg expert", "beat_reference_straight")):
                b = z[rules].get(bk)
                if b is None:
                    continue
                s.append(f"Ours, {lab}, better than {which}: FT {b['ft_s']}/{n}, LEN {b['len_m']}/{n}, "
                         f"EEE {b['eee_wh']}/{n}, all three {b['all_three']}/{n}, smoother "
                         f"{b['smoother']}/{n}.\n")
        if any("reference_straight" in z[r] for r in ("thesis", "ours") if r in z):
            s.append("The straight-leg variant reaches neither the lanes' altitude nor the goal's where "
                     "a 2 deg climb does not fit its leg (the MIL's goal test is horizontal), so it is "
                     "shorter than a flight of the mission; the loiter variant is the like-for-like "
                     "reference.\n")
        ncol_ref = max((z[r]["reference"]["ncol"] for r in ("thesis", "ours") if r in z), default=0)
        if ncol_ref and ref["ncol"] == 0:
            s.append(f"Gap: our expert's path collides (NCOL {ncol_ref}) where the thesis's did not: "
                     "with no turn points at the lane ends the follower loops wide outside the "
                     "pattern, into the 200 m horizontal margin of the hills beside it; the "
                     "thesis's expert placed its own points (not published).\n")
        longer = [r for r in ("thesis", "ours") if r in z
                  and z[r]["median"]["len_m"] > z[r]["reference"]["len_m"]]
        if key == "kongsvegen" and longer:
            o = z[longer[0]]
            s.append(f"Gap: our plans are longer than our expert's path (median LEN "
                     f"{o['median']['len_m'] / 1e3:.0f} km against {o['reference']['len_m'] / 1e3:.0f} "
                     "km; the thesis: +12 % on the mean, every plan longer): the lanes are 1250 m apart "
                     "and the GPP plans with the wind-safe turn radius (about 1.5 km in this wind), so "
                     "each lane change is a Dubins loop outside the polygon, while the expert's corners "
                     "are left to the follower, which turns tighter in the wind it meets.\n")
        if "thesis" in z and z["thesis"]["success"] < z["thesis"]["runs"]:
            s.append("Gap: under thesis rules some plans fail the table's FT limit: it is eq. (5.11) "
                     "over the thesis's unpublished (smaller) pattern, our polygon's lanes alone are "
                     "longer than what it stands for.\n")
        s.append("Settings that still differ: " + DIFF[tab] + ".\n")
    s.append("## SIL end to end: Tabs. 5.19, 5.21, 5.23, 5.25, 5.26, 5.28, 5.29\n")
    e = rep.get("e2e")
    if e is None:
        s.append("not measured: " + rep["skipped"].get("e2e", "") + "\n")
        rows = [[f"Tab. {t}", n, f"{c}/30", "not measured", "not measured"]
                for n, (t, c) in E2E_THESIS.items()]
    else:
        rows = []
        for n, (t, c) in E2E_THESIS.items():
            rs = e.get(n, {}).get("rows", [])
            fts = [r["ft_s"] for r in rs if "ft_s" in r]
            rows.append([f"Tab. {t}", n, f"{c}/30",
                         f"{e[n]['success_thesis_rules']}/{e[n]['runs']}" if n in e else "not measured",
                         f"{e[n]['success_ours']}/{e[n]['runs']}" if n in e else "not measured",
                         THESIS_FT_BOUND_S[n].seconds, max(fts) if fts else None,
                         max((r["ft_bound_ours_s"] for r in rs if "ft_bound_ours_s" in r), default=None),
                         max((r["lpp_ct_max_s"] for r in rs if "lpp_ct_max_s" in r), default=None)])
        fails = [f"{n} seed {r['seed']}: {'; '.join(r.get('thesis_failures') or r['failures'])}"
                 for n, v in e.items() for r in v["rows"] if not r["thesis"]]
        if fails:
            s.append("Failures under thesis rules: " + " | ".join(fails) + ".\n")
    head = ["table", "scenario", "thesis success", "ours, thesis rules", "ours, our rules"]
    if e is not None:
        head += ["thesis FT limit s", "FT max s", "our FT bound s", "LPP CT max s"]
    s.append(md_table(head, rows) + "\n")
    s.append("Thesis rules here: the table's FT limit, NCOL = 0, LPP CT <= 4.55 s, the first GPP "
             "attempt only. Settings that still differ: " + DIFF["e2e"] + ".\n")
    s.append("## Not done\n")
    s.append("Tab. 5.29 (Kongsvegen with the global re-plan and link loss) is still flown on the small "
             "mission (`kongsvegen`, ~91 km and a second site 4.5 km away): the thesis-scale mission "
             "(`kongsvegen_thesis`, ~260 km) is flown in its static form only (Tab. 5.28). The thesis's "
             "ten AlgorithmsComparisonGPP cases and its Everest elevation data are not published / "
             "not available: the Everest rows are our cases on a synthetic massif. Run sizes are "
             "below the thesis's 30 runs (see the run size above).\n")
    return "\n".join(s)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a small run (under 10 minutes)")
    ap.add_argument("--rules", choices=("both", "thesis", "ours"), default="both",
                    help="which rules to plan under (default both; a SIL run is judged by both)")
    ap.add_argument("--cases", type=int, default=None, help="AlgorithmsComparisonGPP cases 1..N")
    ap.add_argument("--seeds", type=int, default=None, help="seeds per case and algorithm")
    ap.add_argument("--everest-cases", type=int, default=None,
                    help="cases 1..N of the synthetic Everest box (thesis rules only; 0: none)")
    ap.add_argument("--zywiec-seeds", type=int, default=None)
    ap.add_argument("--kongsvegen-seeds", type=int, default=None)
    ap.add_argument("--lpp-seeds", type=int, default=None)
    ap.add_argument("--e2e-seeds", type=int, default=None, help="SIL runs per scenario (0: none)")
    ap.add_argument("--e2e-scenarios", default=",".join(E2E_THESIS),
                    help=f"comma-separated SIL scenarios (default: {','.join(E2E_THESIS)})")
    ap.add_argument("--srtm-dir", default=None)
    ap.add_argument("--json", action="store_true", help="the report as JSON on stdout")
    ap.add_argument("--doc", default=None, help="also write the Markdown comparison here")
    ap.add_argument("--from-json", default=None, metavar="FILE",
                    help="measure nothing: render the report a --json run wrote to FILE")
    args = ap.parse_args(argv)
    if args.from_json:
        text = render(json.loads(Path(args.from_json).read_text()))
        if args.doc:
            Path(args.doc).write_text(text + "\n")
        print(text)
        return 0
    q = args.quick
    given = {k: getattr(args, k) for k in FULL_SIZE}
    size = {k: v if v is not None else (QUICK_SIZE if q else FULL_SIZE)[k] for k, v in given.items()}
    if any(v < 0 for v in size.values()):
        ap.error(f"run sizes must be >= 0, got {size}")

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    d = Path(args.srtm_dir) if args.srtm_dir else srtm_dir()
    tile = d if (d / "N49E019.hgt").is_file() else None
    rule_sets = ("thesis", "ours") if args.rules == "both" else (args.rules,)
    t0, load0 = time.monotonic(), load_average()
    rep: dict[str, Any] = {"skipped": {}}
    if size["cases"] and size["seeds"]:
        rep["gpp"] = section_gpp(tile, list(range(1, size["cases"] + 1)), size["seeds"], log,
                                 rule_sets)
    else:
        rep["skipped"]["gpp"] = "--cases 0 or --seeds 0"
    if size["everest_cases"] and size["seeds"] and "thesis" in rule_sets:
        rep["gpp_everest"] = section_gpp(None, list(range(1, size["everest_cases"] + 1)),
                                         size["seeds"], log, ("thesis",), GPP_SCENARIOS["gpp_everest"])
    else:
        rep["skipped"]["gpp_everest"] = "--everest-cases 0, --seeds 0 or --rules ours"
    if size["lpp_seeds"]:
        if tile is None:
            rep["skipped"]["lpp"] = f"the SRTM tile N49E019.hgt is not in {d}"
        else:
            rep["lpp"] = section_lpp(size["lpp_seeds"], log)
    else:
        rep["skipped"]["lpp"] = "--lpp-seeds 0"
    for key in ("zywiec", "kongsvegen"):
        n = size[f"{key}_seeds"]
        if n:
            rep[key] = section_static(key, tile, n, log, rule_sets)
        else:
            rep["skipped"][key] = f"--{key}-seeds 0"
    e2e_names = [n for n in args.e2e_scenarios.split(",") if n]
    bad = [n for n in e2e_names if n not in E2E_THESIS]
    if bad:
        ap.error(f"--e2e-scenarios: {bad[0]!r} is not one of {', '.join(E2E_THESIS)}")
    if size["e2e_seeds"]:
        from gcs.mission_runner.procs import exit_on_sigterm
        exit_on_sigterm()          # a `kill` of the bench stops the current SIL run's processes too
        rep["e2e"] = section_e2e(e2e_names, size["e2e_seeds"], tile, log)
    else:
        rep["skipped"]["e2e"] = ("SIL runs take 45-180 s of wall each (the --quick mode makes "
                                 "none); run with --e2e-seeds N")
    cuts = [] if q else [f"{k} {size[k]} (the thesis: {THESIS_SIZE[k]})" for k in FULL_CUTS
                         if size[k] == FULL_SIZE[k]]
    rep["meta"] = {"quick": q, "rules": list(rule_sets), "size": ", ".join(f"{k} {v}" for k, v in size.items()),
                   "cuts": "; ".join(cuts),
                   "sizes": size, "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                   "commit": commit(), "load_start": load0, "load_end": load_average(),
                   "wall_s": time.monotonic() - t0, "terrain_tile": str(tile) if tile else None}
    text = render(rep)
    if args.doc:
        Path(args.doc).write_text(text + "\n")
        log(f"wrote {args.doc}")
    if args.json:
        print(json.dumps(rep, default=lambda v: v.value if hasattr(v, "value") else str(v)))
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
