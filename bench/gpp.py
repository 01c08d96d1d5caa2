"""GPP benchmark: the optimizer comparison of 5.5.2 (Tabs. 5.10, 5.11) and the Zywiec comparison
with a human reference path (Tab. 5.25).

    .venv/bin/python bench/gpp.py [--cases 10 --seeds 5] [--zywiec-seeds 30] [--json]

Per run: CT (wall s of the optimizer), CPU (process s), CFE, COST, LEN, SMOO, NPTS, EEE, FT and
NCOL; LEN/SMOO/EEE/FT/NCOL come from the model-in-the-loop simulation of the plan (the thesis
skipped it in 5.5.2 and computed EEE without wind). Statistics per algorithm as Tab. 5.10; the
point grading of Tab. 5.11 (eq. 5.10) with the thesis's metric weights, generalised to five
algorithms: the best of n gets n - 1 points, the worst 0.

Targets checked: mean CPU cost per evaluated candidate <= 0.2 ms (the optimizers' CPU over
every candidate of every run; per algorithm too, where CMA-ES's small batches and the ``cma``
library's ask/tell put it at ~0.6 ms), the default algorithm's plan (optimizer + MIL) within
10 s wall, NCOL = 0 in >= 98 % of runs (reported for all runs, for the plans the planner accepts,
i.e. not INFEASIBLE, and per algorithm), the default algorithm's median COST within 2 % of the
best COST any run found for each case, and on Zywiec the median EEE and FT of the GPP plans
better than the reference path. The targets are printed as a table on stderr.

The human reference for Zywiec (choice, documented): a mission planner would click the start,
the ends of the scenario's measurement lanes (8 vertices, 3000 m, 1500 m apart, 900 m AMSL)
entered at the lane end nearest the start, and the goal: no intermediate turn points, the
follower flies the corners (Fig. 5.31, top) and climbs as steeply as the aircraft may (2 deg).

"Best COST any run found" per case: the lower of this run's best and the stored reference
(``--reference``, default bench/gpp_reference.json: the COST, the decision vector and who found
it), whose decision vectors are re-evaluated first (a stale COST is reported and replaced).

Timings on the shared 2-core machine are pessimistic (other engineers' jobs run alongside).
The experiments that chose the optimizers' settings (on the inverted envelope, before issue 14)
are in docs/gpp-design.md.

Measured 2026-12-19 on the shared 2-core machine (load average 2-4 from other engineers' jobs),
right-way-round envelope (climb <= 2 deg, descent <= 15 deg), commit 2619836, ``--timeout-s
1000`` (evaluation-bound), best COSTs from bench/gpp_reference.json (230 runs, its note says
how). The lead re-runs these on an idle machine. ``pso_pockets`` ``--cases 10 --seeds 5
--zywiec-seeds 5``:

    case  best    pso_pockets COSTs (5 seeds, sorted)        median gap
    1      237.2   240.3   246.2   248.4   250.1   250.1      4.71 %
    2      425.0   425.1   425.1   425.1   425.3   426.9      0.02 %
    3      369.8   373.5   384.5   394.2   394.6   394.7      6.60 %
    4      328.4   328.6   328.6   328.6   397.8   439.3      0.06 %
    5      225.8   226.0   226.4   226.5   226.5   227.3      0.32 %
    6      326.8   328.0   328.2   328.4   328.5   328.9      0.48 %
    7      424.1   424.2   424.3   424.9   425.0   430.7      0.20 %
    8      262.2   279.4   279.5   282.6   283.6   283.7      7.81 %
    9      305.9   306.2   306.3   306.4   306.6   307.2      0.16 %
    10     362.4   371.9   384.9   392.5   400.2   464.4      8.33 %

NCOL = 0 and MIL passed in 50/50; 0.135 ms of optimizer CPU per candidate; CPU per plan
(optimizer + MIL) median 5.4 s, max 6.7 s (wall 6.2 / 11.9 s under the load). Issue 6's 2 %
target holds in 6 of 10 cases: the misses are the climbs. On this envelope every route to the
2400 m polygon climbs 400-1000 m at 2 deg (11-29 km of flight), so the routing decides as much
as the pocket: in cases 1 and 8 the runs split between a better centre with a longer route and
the reverse, in case 3 the best centre lies just outside the box around the basin the runs
choose, in case 10 the routings out of the start's valley stay 3-13 km longer than the best
(200,000 evaluations get cases 1 and 10 within 0.6 %, not 3 and 8). Tried and not kept: a
45,000 budget, larger block or zoom shares, a CMA-ES polish of the final points.
Zywiec, 5 seeds: FT 2100-2101 s, EEE 69.3-69.4 Wh, LEN 44.1 km, SMOO 0.906-0.909, NCOL 0, all
passed; the human reference path: FT 2079 s, EEE 72.2 Wh, LEN 43.6 km, SMOO 0.855, NCOL 2634
(median EEE better, FT not: the reference climbs straight at the lanes and reaches them low,
through the margins, while the GPP plans the 10.9 km the 382 m climb needs).

All seven, ``--cases 10 --seeds 1`` (the same conditions; "within 2 %": the single run's COST):

    algo         COST med  CFE med  CT s  CPU s  NCOL=0  MIL passed  within 2 %  lowest  ms/cand
    aco_r          612.0     9050   0.9    1.7   9/10    9/10        2/10       0     0.104
    pso            402.3    20100   2.8    3.2  10/10   10/10        4/10       1     0.114
    ga             402.3    57788   8.0    7.4  10/10   10/10        4/10       1     0.121
    igwo           432.5     7100   1.2    1.6  10/10   10/10        2/10       0     0.124
    cmaes          484.8     2476   1.1    2.5   8/10    8/10        2/10       0     0.610
    pso_cma        403.8    24000   4.0    4.1  10/10   10/10        4/10       0     0.149
    pso_pockets    328.4    34000   4.5    4.9  10/10   10/10        7/10       8     0.119

NCOL = 0 in 67/70 runs (95.7 %), in every plan the planner accepts (63; the others it marks
INFEASIBLE: ACO_R 1, CMA-ES 2 with collisions, and 4 whose planned path collided but whose
flight did not); mean 0.131 ms per candidate. Tab. 5.11 grading: pso_pockets 70 %, PSO 61 %,
I-GWO 51 %, pso_cma 47 %, GA 44 %, CMA-ES 44 %, ACO_R 34 %.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gcs.gpp.build import build_map, for_case  # noqa: E402
from gcs.gpp.optim import ALGORITHMS  # noqa: E402
from gcs.gpp.pipeline import plan_scenario  # noqa: E402
from gcs.gpp.scenario import DEFAULT_ALGORITHM, load_scenario  # noqa: E402
from shared.flight import simulate  # noqa: E402
from shared.flight.metrics import len_m, smoo  # noqa: E402
from shared.paths import srtm_dir  # noqa: E402

DEFAULT_ALGO = DEFAULT_ALGORITHM    # --default-algo replaces it
METRICS = ("ct_s", "cfe", "cost", "len_m", "smoo", "npts", "eee_wh", "ncol")
# Tab. 5.11: (metric, weight, higher is better)
GRADING = ((("median", "ct_s"), 7, False), (("median", "cfe"), 6, False),
           (("median", "cost"), 10, False), (("median", "smoo"), 8, True),
           (("median", "eee_wh"), 9, False), (("std", "ct_s"), 2, False),
           (("std", "cfe"), 1, False), (("std", "cost"), 5, False), (("std", "smoo"), 3, False),
           (("std", "eee_wh"), 4, False))


#: Optimizers whose own evaluation budget ``--budget`` replaces (``max_evaluations``).
BUDGETED = ("pso", "pso_cma", "pso_pockets")
#: The stored "best COST any run found" per AlgorithmsComparisonGPP case (see `load_reference`).
REFERENCE = Path(__file__).resolve().parent / "gpp_reference.json"


def with_budget(sc: Any, algo: str, budget: int | None) -> Any:
    """``sc`` with ``algo``'s own evaluation budget set to ``budget`` (None: unchanged)."""
    if budget is None or algo not in BUDGETED:
        return sc
    settings = dict(sc.optimizer.settings)
    settings[algo] = {**settings.get(algo, {}), "max_evaluations": int(budget)}
    return replace(sc, optimizer=replace(sc.optimizer, settings=settings))


def run_once(sc: Any, built: Any, algo: str, seed: int, max_cfe: int | None,
             timeout_s: float | None = None, budget: int | None = None) -> dict[str, Any]:
    c0 = time.process_time()
    run = plan_scenario(with_budget(sc, algo, budget), built=built, algorithm=algo, seed=seed,
                        max_cfe=max_cfe, timeout_s=timeout_s)
    cpu = time.process_time() - c0
    r, m = run.result, run.mil
    assert m is not None
    return {"case": sc.case, "algo": algo, "seed": seed, "budget": budget, "ct_s": r.ct_s,
            "cpu_s": cpu, "wall_s": run.wall_s, "cfe": r.cfe, "cost": r.cost, "len_m": m.len_m,
            "smoo": m.smoo, "npts": int(len(r.local_path)), "eee_wh": m.eee_wh, "ft_s": m.ft_s,
            "ncol": m.ncol, "passed": m.passed, "status": r.status.value,
            "x": [float(v) for v in r.x]}


def load_reference(path: Path, base: Any, built0: Any, case_ids: list[int]) -> dict[int, Any]:
    """The stored best decision vector of each case, re-evaluated with today's cost function.

    The file holds, per case, the COST, the decision vector ``x`` and who found it. A stored
    COST that the cost function no longer gives for its ``x`` (the maps, the criteria or the
    envelope changed) is reported as stale and replaced by the re-evaluated one: ``x`` is still
    a plan some run found, so its COST today is still achievable."""
    from gcs.gpp.build import build_problem
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    out: dict[int, Any] = {}
    for k in case_ids:
        ref = doc.get("cases", {}).get(str(k))
        if ref is None:
            continue
        sc = base.with_case(k)
        pr = build_problem(sc, for_case(built0, sc).bundle)
        x = np.asarray(ref["x"], dtype=float)
        if x.shape != (pr.dim,):
            print(f"reference case {k}: x has {x.size} values, the problem {pr.dim}: ignored",
                  file=sys.stderr)
            continue
        cost = float(pr.evaluate(x[None]).total[0])
        stale = not math.isclose(cost, float(ref["cost"]), rel_tol=1e-9, abs_tol=1e-9)
        if stale:
            print(f"reference case {k}: stored COST {ref['cost']:.4f} is {cost:.4f} today "
                  "(stale: the cost function changed)", file=sys.stderr)
        out[k] = {**ref, "cost": cost, "stored_cost": float(ref["cost"]), "stale": stale}
    return out


def write_reference(path: Path, refs: dict[int, Any], runs: list[dict[str, Any]],
                    note: str) -> None:
    """Keep, per case, the lower of the stored reference and this run's best (with its x)."""
    doc = json.loads(path.read_text()) if path.is_file() else {"cases": {}}
    doc["note"] = note or doc.get("note", "")
    for k in sorted({r["case"] for r in runs} | set(refs)):
        cand = [r for r in runs if r["case"] == k]
        best = min(cand, key=lambda r: r["cost"]) if cand else None
        ref = refs.get(k)
        if best is not None and (ref is None or best["cost"] < ref["cost"]):
            doc["cases"][str(k)] = {
                "cost": best["cost"], "ncol": best["ncol"], "x": best["x"],
                "found_by": f"{best['algo']} seed {best['seed']}"
                            + (f", budget {best['budget']}" if best.get("budget") else "")}
        elif ref is not None:
            doc["cases"][str(k)] = {kk: v for kk, v in ref.items()
                                    if kk not in ("stored_cost", "stale")}
    path.write_text(json.dumps(doc, indent=1) + "\n")


def stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "min": float(a.min()), "max": float(a.max()), "q1": float(np.percentile(a, 25)),
            "median": float(np.median(a)), "q3": float(np.percentile(a, 75))}


def grade(table: dict[str, dict[str, dict[str, float]]]) -> dict[str, Any]:
    algos = list(table)
    n = len(algos)
    rows, total = [], {a: 0 for a in algos}
    for (stat, metric), weight, higher in GRADING:
        vals = {a: table[a][metric][stat] for a in algos}
        if stat == "std":
            order = sorted(algos, key=lambda a: vals[a])
        else:
            order = sorted(algos, key=lambda a: -vals[a] if higher else vals[a])
        pts = {a: n - 1 - i for i, a in enumerate(order)}
        for a in algos:
            total[a] += weight * pts[a]
        rows.append({"stat": stat, "metric": metric, "weight": weight, "grades": pts})
    max_pts = sum(w for _, w, _ in GRADING) * (n - 1)
    return {"rows": rows, "weighted_sum": total, "max_points": max_pts,
            "fitness_pct": {a: 100.0 * total[a] / max_pts for a in algos}}


def zywiec_reference(sc: Any, built: Any) -> dict[str, Any]:
    from gcs.gpp.build import build_problem
    pr = build_problem(sc, built.bundle)
    assert pr.polygon is not None
    center = pr.template()[-2:]
    best = None
    for v in range(4):
        lanes = pr.polygon.lane_poses(v)[:, :3].copy()
        lanes[:, :2] += center
        d = np.linalg.norm(lanes[0, :2] - pr.start[:2]) + np.linalg.norm(lanes[-1, :2] - pr.goal[:2])
        if best is None or d < best[0]:
            best = (d, lanes)
    assert best is not None
    wps = np.vstack([pr.start[None, :3], best[1], pr.goal[None, :3]])
    traj = simulate(wps, wind=built.bundle.wind, t0_s=sc.criteria.t0_s)
    pos = traj.pos_m
    thin = np.vstack([pos[::500], pos[-1:]])
    return {"waypoints_m": wps.round(1).tolist(), "ft_s": traj.ft_s, "len_m": len_m(pos),
            "smoo": smoo(thin), "eee_wh": traj.energy_wh,
            "ncol": int(built.bundle.obstacle_map().count_collisions(pos)),
            "reached_goal": bool(traj.reached_goal)}


def main(argv: list[str] | None = None) -> int:
    global DEFAULT_ALGO
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=2, help="AlgorithmsComparisonGPP cases 1..N (10)")
    ap.add_argument("--case-ids", default=None,
                    help="comma-separated case numbers instead of 1..--cases (e.g. 3,4,8)")
    ap.add_argument("--seeds", type=int, default=2, help="seeds per case and algorithm (5)")
    ap.add_argument("--algos", default=",".join(ALGORITHMS))
    ap.add_argument("--default-algo", default=DEFAULT_ALGO,
                    help="the algorithm whose targets are checked and flown on Zywiec")
    ap.add_argument("--zywiec-seeds", type=int, default=3, help="GPP runs on Zywiec (30)")
    ap.add_argument("--max-cfe", type=int, default=None)
    ap.add_argument("--timeout-s", type=float, default=None,
                    help="optimizer deadline (default: none, the optimizer's own evaluation budget "
                         "ends the run, independent of load)")
    ap.add_argument("--srtm-dir", default=None)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--out", default=None, help="also write the JSON report here")
    ap.add_argument("--budget", type=int, default=None,
                    help=f"the own evaluation budget of {', '.join(BUDGETED)} (long reference "
                         "runs); the other optimizers keep theirs")
    ap.add_argument("--reference", default=str(REFERENCE),
                    help="the stored best COST of each case, joined to this run's in 'best of "
                         "any run' (re-evaluated first; default bench/gpp_reference.json)")
    ap.add_argument("--ref-best", action="append", default=[],
                    help="a JSON report of an earlier run: its per-case best COSTs join this "
                         "run's in 'best of any run' (repeatable)")
    ap.add_argument("--write-reference", default=None,
                    help="write the per-case best (stored reference or this run) with its x here")
    ap.add_argument("--note", default="", help="with --write-reference: how the runs were made")
    args = ap.parse_args(argv)
    DEFAULT_ALGO = args.default_algo
    d = Path(args.srtm_dir) if args.srtm_dir else srtm_dir()
    tile = d if (d / "N49E019.hgt").is_file() else None
    algos = [a for a in args.algos.split(",") if a]
    log = sys.stderr
    report: dict[str, Any] = {"terrain": "srtm" if tile else "synthetic (no SRTM tile found)",
                              "cases": args.cases, "seeds": args.seeds, "runs": []}
    case_ids = ([int(c) for c in args.case_ids.split(",") if c] if args.case_ids
                else list(range(1, args.cases + 1)))
    report["case_ids"] = case_ids
    base = load_scenario("algorithms_comparison")
    built0 = build_map(base, tile)
    for k in case_ids:
        sc = base.with_case(k)
        built = for_case(built0, sc)
        for seed in range(1, args.seeds + 1):
            for algo in algos:
                row = run_once(sc, built, algo, seed, args.max_cfe, args.timeout_s, args.budget)
                report["runs"].append(row)
                print(f"case {k:2d} seed {seed} {algo:6s} cost {row['cost']:10.2f} cfe "
                      f"{row['cfe']:6d} ct {row['ct_s']:6.2f}s cpu {row['cpu_s']:6.2f}s "
                      f"ncol {row['ncol']} eee {row['eee_wh']:.1f} Wh", file=log, flush=True)
    runs = report["runs"]
    if runs:
        table = {a: {m: stats([r[m] for r in runs if r["algo"] == a]) for m in METRICS + ("cpu_s",)}
                 for a in algos}
        report["table_5_10"] = table
        if len(algos) > 1:
            report["table_5_11"] = grade(table)
    best_case = {k: min(r["cost"] for r in runs if r["case"] == k) for k in case_ids}
    refs = load_reference(Path(args.reference), base, built0, case_ids) if args.reference else {}
    ref_runs = [r for f in args.ref_best for r in json.loads(Path(f).read_text())["runs"]]
    for k in best_case:
        ref = [r["cost"] for r in ref_runs if r["case"] == k]
        if k in refs:
            ref.append(refs[k]["cost"])
        if ref:
            best_case[k] = min(best_case[k], min(ref))
    report["best_cost_by_case"] = best_case
    report["reference"] = {k: {kk: v for kk, v in r.items() if kk != "x"} for k, r in refs.items()}
    report["ref_best_files"] = args.ref_best
    if args.write_reference:
        write_reference(Path(args.write_reference), refs, runs, args.note)
    gaps = {}
    for k in best_case:
        med = statistics.median(r["cost"] for r in runs if r["case"] == k and r["algo"] == DEFAULT_ALGO) \
            if DEFAULT_ALGO in algos else math.nan
        gaps[k] = 100.0 * (med - best_case[k]) / abs(best_case[k])
    def ms_per_candidate(rs: list[dict[str, Any]]) -> float:
        """The optimizers' CPU (MIL excluded: the CT share of the plan's CPU) over their CFE."""
        return 1e3 * sum(r["cpu_s"] * r["ct_s"] / max(r["wall_s"], 1e-9) for r in rs) \
            / max(1, sum(r["cfe"] for r in rs))
    ms_per = {a: ms_per_candidate([r for r in runs if r["algo"] == a]) for a in algos}
    # the target's "mean cost per evaluated candidate": over every candidate of every run
    ms_mean = ms_per_candidate(runs)
    default_wall = [r["wall_s"] for r in runs if r["algo"] == DEFAULT_ALGO] or [0.0]
    accepted = [r for r in runs if r["status"] != "infeasible"]   # plans the planner would send
    report["targets"] = {
        "cpu_ms_per_candidate": ms_per,
        "cpu_ms_per_candidate_mean": ms_mean,
        "cpu_ms_per_candidate_ok": ms_mean <= 0.2,
        "default_plan_wall_s_median": statistics.median(default_wall) if default_wall else None,
        "default_plan_wall_s_max": max(default_wall) if default_wall else None,
        "ncol0_fraction": sum(r["ncol"] == 0 for r in runs) / max(1, len(runs)),
        "ncol0_fraction_accepted": sum(r["ncol"] == 0 for r in accepted) / max(1, len(accepted)),
        "runs_accepted": len(accepted),
        "ncol0_fraction_by_algo": {a: sum(r["ncol"] == 0 for r in runs if r["algo"] == a)
                                   / max(1, sum(r["algo"] == a for r in runs)) for a in algos},
        "default_median_cost_gap_pct": gaps,
        "default_within_2pct": all(g <= 2.0 for g in gaps.values()),
        "gap_pct_by_algo": {a: {k: 100.0 * (statistics.median(
            r["cost"] for r in runs if r["case"] == k and r["algo"] == a) - best_case[k])
            / abs(best_case[k]) for k in best_case} for a in algos},
    }
    if args.zywiec_seeds > 0:
        zs = load_scenario("zywiec")
        zb = build_map(zs, tile)
        ref = zywiec_reference(zs, zb)
        zr = [run_once(zs, zb, DEFAULT_ALGO, s, args.max_cfe, args.timeout_s, args.budget)
              for s in range(1, args.zywiec_seeds + 1)]
        for r in zr:
            print(f"zywiec seed {r['seed']} cost {r['cost']:.2f} ft {r['ft_s']:.0f} s eee "
                  f"{r['eee_wh']:.2f} Wh len {r['len_m']:.0f} smoo {r['smoo']:.3f} ncol {r['ncol']}",
                  file=log, flush=True)
        med = {m: statistics.median(r[m] for r in zr) for m in ("ft_s", "len_m", "smoo", "eee_wh", "ct_s", "cfe", "cost")}
        report["zywiec_table_5_25"] = {
            "runs": zr, "median": med, "reference": ref,
            "median_eee_better": med["eee_wh"] < ref["eee_wh"],
            "median_ft_better": med["ft_s"] < ref["ft_s"],
            "success_rate": sum(r["passed"] for r in zr) / len(zr)}
    t = report["targets"]
    rows = [("CPU ms per evaluated candidate (mean)", f"{t['cpu_ms_per_candidate_mean']:.3f}",
             t["cpu_ms_per_candidate_ok"]),
            ("NCOL = 0: all runs / accepted plans",
             f"{t['ncol0_fraction']:.3f} / {t['ncol0_fraction_accepted']:.3f}",
             t["ncol0_fraction_accepted"] >= 0.98)]
    if DEFAULT_ALGO in algos:                  # the default's own targets, when it ran
        rows += [(f"{DEFAULT_ALGO} NCOL = 0", f"{t['ncol0_fraction_by_algo'][DEFAULT_ALGO]:.3f}",
                  t["ncol0_fraction_by_algo"][DEFAULT_ALGO] >= 0.98),
                 (f"{DEFAULT_ALGO} plan wall s median / max",
                  f"{t['default_plan_wall_s_median']:.2f} / {t['default_plan_wall_s_max']:.2f}",
                  t["default_plan_wall_s_max"] <= 10.0),
                 (f"{DEFAULT_ALGO} median COST within 2 % (worst gap)",
                  f"{max(t['default_median_cost_gap_pct'].values()):.2f} %",
                  t["default_within_2pct"])]
    for name, value, ok in rows:
        print(f"target  {name:48s} {value:>24s}  {'met' if ok else 'MISSED'}", file=log)
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=1))
    if args.json:
        print(json.dumps(report))
    else:
        print(json.dumps({k: v for k, v in report.items() if k != "runs"}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
