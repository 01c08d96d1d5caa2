"""Local Path Planner benchmark: the 10-random-pairs experiment of section 5.6.1 on the Western
Tatras (shared/scenarios/tatra_pairs.yaml: 6 pairs by the thesis's procedure, 4 climbing 400-900 m
to a goal behind a ridge), every planner, N seeds per pair.

    .venv/bin/python bench/lpp.py [--seeds 30] [--planners rrtstar,rrtconnect_anytime,...]
        [--budget 1.0] [--reference-budget 30] [--reference-json PATH | --no-reference]
        [--rebuild-reference] [--scenario NAME] [--set FIELD=VALUE] [--json]

Per planner: mean / stdev / min / max of CT, LEN, SMOO, NTREE, NRRT, NPTS, NCOL (Tab. 5.15; path
metrics over the successful runs, CT over all runs) and the success rate (a verified EXACT path);
then the point-based grading of Tab. 5.16 (weights CT 3, LEN 5, SMOO 4, NTREE 1, NRRT 2; the best
of k planners gets k-1 points per metric, the worst 0, so k = 3 reproduces the thesis's 2/1/0) and
the targets of the default planner, per pair: success 100 %, worst CT <= budget, NCOL = 0, median
LEN within 10 % of the best path a ``--reference-budget`` run of the default planner found for that
pair (or a shorter path seen in the bench itself).

The reference lengths are read from ``--reference-json`` (default bench/lpp_reference.json) when
it holds the same scenario, pairs and reference budget, else (or with ``--rebuild-reference``)
computed (pairs x reference-budget seconds) and written there with the date, the commit and the
load average. All queries run in this process, one after the other (OMPL is seeded once, so the
sequence is reproducible up to the timing of budget-bounded anytime planning; each query's
``seed`` field is recorded). CT is wall-clock and pessimistic when other jobs share the CPU: the
load average is printed with the figures. Needs the SRTM tile N49E019 (``shared.paths.srtm_dir()``).
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (first: bench/onboard.py must not shadow the onboard package)

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from shared import scenarios
from onboard.lpp.config import PlannerConfig, PlannerName
from onboard.lpp.planner import plan_local
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared.planning import PlannerStatus

METRICS = ("ct_s", "len_m", "smoo", "ntree", "nrrt", "npts", "ncol")
GRADE_WEIGHTS = {"ct_s": 3, "len_m": 5, "smoo": 4, "ntree": 1, "nrrt": 2}   # Tab. 5.16
HIGHER_IS_BETTER = {"smoo"}


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "stdev": None, "min": None, "max": None}
    return {"mean": statistics.fmean(values),
            "stdev": statistics.stdev(values) if len(values) > 1 else 0.0,
            "min": min(values), "max": max(values)}


def run_planner(world: PlanningWorld, pairs: list[tuple[np.ndarray, np.ndarray]], cfg: PlannerConfig,
                seeds: int, budget: float, log: Any) -> list[dict[str, Any]]:
    runs = []
    for seed in range(seeds):
        for i, (s, g) in enumerate(pairs):
            c = cfg.replace(seed=seed + 1)
            t = time.monotonic()
            r = plan_local(LocalProblem(s, g, budget), c, world=world)
            wall = time.monotonic() - t
            d = {"pair": i, "seed": seed + 1, "status": r.status, "wall_s": wall,
                 **{k: getattr(r.metrics, k) for k in METRICS},
                 "first_solution_s": r.metrics.first_solution_s, "reason": r.reason}
            runs.append(d)
        done = (seed + 1) * len(pairs)
        ok = sum(r["status"] is PlannerStatus.EXACT for r in runs)
        log(f"  {cfg.planner.value}: {done} queries, {ok} EXACT, worst CT "
            f"{max(r['wall_s'] for r in runs):.3f} s")
    return runs


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    good = [r for r in runs if r["status"] is PlannerStatus.EXACT]
    out: dict[str, Any] = {
        "queries": len(runs), "success_rate": len(good) / len(runs) if runs else 0.0,
        "statuses": {s.value: sum(r["status"] is s for r in runs) for s in PlannerStatus},
        "worst_wall_s": max(r["wall_s"] for r in runs),
        "not_exact": [{k: r[k] for k in ("pair", "seed", "status", "wall_s", "reason")}
                      for r in runs if r["status"] is not PlannerStatus.EXACT],
        "slowest": sorted(({k: r[k] for k in ("pair", "seed", "status", "wall_s")} for r in runs),
                          key=lambda r: -r["wall_s"])[:5],
        "first_solution_s": _stats([r["first_solution_s"] for r in good
                                    if math.isfinite(r["first_solution_s"])]),
    }
    for k in METRICS:
        vals = [float(r[k]) for r in (runs if k == "ct_s" else good)]
        out[k] = _stats(vals)
    return out


def grade(summaries: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Tab. 5.16 point grading over the mean metrics."""
    names = [n for n, s in summaries.items() if s["len_m"]["mean"] is not None]
    k = len(names)
    points: dict[str, dict[str, float]] = {n: {} for n in names}
    for m in GRADE_WEIGHTS:
        order = sorted(names, key=lambda n: summaries[n][m]["mean"],
                       reverse=m in HIGHER_IS_BETTER)              # best first
        for rank, n in enumerate(order):
            points[n][m] = float(k - 1 - rank)
    max_pts = (k - 1) * sum(GRADE_WEIGHTS.values()) if k > 1 else 1
    table = {n: {"grades": points[n],
                 "weighted_sum": sum(points[n][m] * w for m, w in GRADE_WEIGHTS.items()),
                 "max_points": max_pts} for n in names}
    for n in names:
        table[n]["fitness"] = table[n]["weighted_sum"] / max_pts
    return table


def _load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split(" ")[:3])
    except OSError:
        return "unknown"


def _commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def reference(world: PlanningWorld, sc: Any, pairs: list[tuple[np.ndarray, np.ndarray]],
              cfg: PlannerConfig, budget: float, path: Path | None, rebuild: bool,
              log: Any) -> list[float]:
    """The best verified LEN a ``budget`` s run of ``cfg`` finds per pair (from ``path`` when it
    holds this scenario's pairs at this budget, unless ``rebuild``)."""
    key = [[p.tolist() for p in pair] for pair in pairs]
    if path is not None and path.is_file() and not rebuild:
        doc = json.loads(path.read_text())
        if doc.get("budget_s") == budget and doc.get("scenario") == sc.name and doc.get("pairs") == key:
            log(f"reference LEN from {path} ({doc.get('date')}, {doc.get('commit')}, "
                f"load {doc.get('load_average')})")
            return [float(v) for v in doc["len_m"]]
    lens = []
    load0 = _load_average()
    for i, (s, g) in enumerate(pairs):
        r = plan_local(LocalProblem(s, g, budget), cfg.replace(post_reserve_s=2.0, max_candidates=64),
                       world=world)
        lens.append(r.metrics.len_m if r.status is PlannerStatus.EXACT else math.inf)
        log(f"  reference pair {i}: {r.status.value} LEN {lens[-1]:.0f} m")
    if path is not None:
        path.write_text(json.dumps({
            "scenario": sc.name, "budget_s": budget, "planner": cfg.planner.value,
            "date": time.strftime("%Y-%m-%d"), "commit": _commit(),
            "load_average": f"{load0} -> {_load_average()}", "len_m": lens, "pairs": key},
            indent=1) + "\n")
    return lens


def targets(runs: list[dict[str, Any]], ref: list[float], best_seen: list[float],
            budget: float) -> dict[str, Any]:
    """``ratio``: per-pair median LEN / the reference run's LEN (the target's definition);
    ``ratio_best_seen``: / the shortest verified path of any run (reference or bench)."""
    per_pair = []
    for i, r30 in enumerate(ref):
        lens = [r["len_m"] for r in runs if r["pair"] == i and r["status"] is PlannerStatus.EXACT]
        med = statistics.median(lens) if lens else math.inf
        per_pair.append({"pair": i, "median_len_m": med, "reference_len_m": r30,
                         "best_seen_len_m": best_seen[i],
                         "ratio": med / r30 if math.isfinite(r30) and r30 > 0 else math.inf,
                         "ratio_best_seen": med / best_seen[i] if best_seen[i] > 0 else math.inf})
    ok = [r for r in runs if r["status"] is PlannerStatus.EXACT]
    res = {
        "success_rate": len(ok) / len(runs),
        "worst_ct_s": max(r["wall_s"] for r in runs),
        "ncol_total": sum(int(r["ncol"]) for r in ok),
        "median_len_ratio_max": max(p["ratio"] for p in per_pair),
        "median_len_ratio_best_seen_max": max(p["ratio_best_seen"] for p in per_pair),
        "per_pair": per_pair,
    }
    res["met"] = {
        "success_100": res["success_rate"] == 1.0,
        "worst_ct_within_budget": res["worst_ct_s"] <= budget,
        "ncol_zero": res["ncol_total"] == 0,
        "median_len_within_10pct": res["median_len_ratio_max"] <= 1.10,
    }
    return res


def _fmt(v: Any, nd: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}f}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--planners", default=",".join(p.value for p in PlannerName))
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds per query (default: the scenario's budget_s, else 1.0)")
    ap.add_argument("--reference-budget", type=float, default=30.0)
    ap.add_argument("--reference-json", type=Path,
                    default=Path(__file__).resolve().parent / "lpp_reference.json",
                    help="read/write the reference lengths here (skip the 30 s runs when present)")
    ap.add_argument("--rebuild-reference", action="store_true", help="run the reference again")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--scenario", default="tatra_pairs")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override a PlannerConfig field for every planner (repeatable)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    sc = scenarios.load(args.scenario)
    if args.budget is None:
        args.budget = float(sc.extra.get("budget_s", 1.0))
    if args.seeds < 1 or not args.budget > 0:
        ap.error("--seeds must be >= 1 and --budget > 0")
    names = [PlannerName.parse(n) for n in args.planners.split(",") if n.strip()]

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    world = PlanningWorld.from_bundle(sc.build_bundle())
    pairs = list(sc.pairs)
    overrides: dict[str, Any] = {}
    for item in args.set:
        key, _, val = item.partition("=")
        overrides[key.strip()] = (val.strip().lower() == "true") if val.strip().lower() in (
            "true", "false") else (int(val) if val.strip().lstrip("-").isdigit() else float(val))
    default = PlannerConfig.from_mapping({**PlannerConfig().to_dict(), **overrides})
    world.prepare(default.grid_cell_m, default.grid_extra_margin_m)
    log(f"{sc.name}: {len(pairs)} pairs, {args.seeds} seeds, budget {args.budget} s, "
        f"planners {[n.value for n in names]}")
    results: dict[str, Any] = {}
    all_runs: dict[str, list[dict[str, Any]]] = {}
    load0 = _load_average()
    for n in names:
        runs = run_planner(world, pairs, default.replace(planner=n), args.seeds, args.budget, log)
        all_runs[n.value] = runs
        results[n.value] = summarise(runs)
    out: dict[str, Any] = {"scenario": sc.name, "pairs": len(pairs), "seeds": args.seeds,
                           "overrides": overrides, "load_average": f"{load0} -> {_load_average()}",
                           "budget_s": args.budget, "default_planner": default.planner.value,
                           "planners": results, "grading_tab_5_16": grade(results)}
    if not args.no_reference:
        ref = reference(world, sc, pairs, default, args.reference_budget, args.reference_json,
                        args.rebuild_reference, log)
        best = [min([r["len_m"] for runs in all_runs.values() for r in runs
                     if r["pair"] == i and r["status"] is PlannerStatus.EXACT] + [ref[i]]) for i in range(len(pairs))]
        out["reference_len_m"] = ref
        out["best_seen_len_m"] = best
        out["targets"] = {n: targets(all_runs[n], ref, best, args.budget) for n in all_runs}
    if args.json:
        print(json.dumps(out, indent=1, default=lambda v: None if isinstance(v, float) else str(v)))
        return 0
    cols = ["planner", "succ"] + [f"{m}" for m in METRICS]
    print("  ".join(f"{c:>18}" for c in cols))
    for n, s in results.items():
        row = [n, f"{100 * s['success_rate']:.1f}%"]
        row += [f"{_fmt(s[m]['mean'])}±{_fmt(s[m]['stdev'])}" for m in METRICS]
        print("  ".join(f"{c:>18}" for c in row))
        print("  ".join(f"{'':>18}" for _ in range(2)) + "  " + "  ".join(
            f"{'[' + _fmt(s[m]['min']) + ', ' + _fmt(s[m]['max']) + ']':>18}" for m in METRICS))
    print(f"\nload average {out['load_average']} (CT is wall time on a shared machine)")
    print("\nTab. 5.16 grading (fitness):")
    for n, g in out["grading_tab_5_16"].items():
        print(f"  {n:>20}: {g['weighted_sum']:.0f} / {g['max_points']:.0f} = {100 * g['fitness']:.1f} %")
    if "targets" in out:
        print("\nper pair (default planner): median / min / max LEN, reference LEN, median / reference:")
        t = out["targets"].get(default.planner.value)
        if t is not None:
            runs = all_runs[default.planner.value]
            for p in t["per_pair"]:
                lens = [r["len_m"] for r in runs if r["pair"] == p["pair"] and r["status"] is PlannerStatus.EXACT]
                cts = [r["wall_s"] for r in runs if r["pair"] == p["pair"]]
                print(f"  pair {p['pair']}: {p['median_len_m']:.0f} / {min(lens, default=math.inf):.0f} / "
                      f"{max(lens, default=math.inf):.0f} m, reference {p['reference_len_m']:.0f} m, "
                      f"ratio {p['ratio']:.3f} (best seen {p['ratio_best_seen']:.3f}), "
                      f"EXACT {len(lens)}/{len(cts)}, CT max {max(cts):.3f} s")
            print(f"  not EXACT: {results[default.planner.value]['not_exact']}")
            print(f"  slowest: {results[default.planner.value]['slowest']}")
        print("\ntargets (success 100 %, worst CT <= budget, NCOL 0, median LEN <= 1.10 x reference):")
        for n, t in out["targets"].items():
            print(f"  {n:>20}: success {100 * t['success_rate']:.1f} %, worst CT {t['worst_ct_s']:.3f} s, "
                  f"NCOL {t['ncol_total']}, max median/reference LEN {t['median_len_ratio_max']:.3f} "
                  f"(/best seen {t['median_len_ratio_best_seen_max']:.3f}) "
                  f"-> {'ALL MET' if all(t['met'].values()) else t['met']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
