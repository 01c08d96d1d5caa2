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
the ends of the same measurement lanes (8 vertices, 3000 m, 1000 m apart, 750 m AMSL) entered at
the lane end nearest the start, and the goal: no intermediate turn points, the follower flies the
corners (Fig. 5.31, top).

Timings on the shared 2-core machine are pessimistic (other engineers' jobs run alongside).

Measured 2026-12-13 on the real tile, loaded machine. All five, ``--cases 10 --seeds 1``
(medians; before the map-edge buffer fix):

    algo   COST   CFE    CT s  SMOO   EEE Wh  NCOL=0  cases within 2 % of the best COST
    aco_r  672    8000   6.3   0.928  60.2    9/10    3/10
    pso    383    23600  20.9  0.918  61.5    10/10   6/10 (median gap 0.3 %)
    ga     378    51375  63.0  0.932  62.0    10/10   5/10
    igwo   408    10600  11.4  0.919  63.5    10/10   1/10
    cmaes  570    2901   8.5   0.924  70.7    9/10    0/10

Tab. 5.11 grading: ACO_R 66 %, GA 51 %, I-GWO 47 %, PSO 45 %, CMA-ES 41 % (the CT and CFE
weights favour the fast-stalling ACO_R, as in the thesis). We choose PSO as the default: COST is
the metric the thesis weights most, and ACO_R with the Tab. 5.7 settings (q = 0.001: it samples
around the best solution only) stalls in a local optimum in most cases (COST > 2x the best).
PSO alone, ``--cases 10 --seeds 2`` after the fix: COST median 491, CFE 20200, CT 9.6 s, CPU 8.0 s
per plan, SMOO 0.920, EEE 60.0 Wh, NCOL = 0 and MIL passed in 20/20 runs; 0.37 ms CPU per
evaluated candidate; median COST within 2 % of the best of any run in 4/10 cases.
Zywiec (lanes at 900 m), 5 PSO seeds: median FT 2037 s, EEE 58.2 Wh, LEN 42.7 km, SMOO 0.907,
all passed; reference path FT 2087 s, EEE 67.8 Wh, LEN 43.7 km, SMOO 0.853 and NCOL 2634 (the
follower's corner loops leave the margins).

Issue 6 speed-ups and PSO restarts (2026-12-13, loaded machine, PSO ``--cases 10 --seeds 2``):

    run                         ms/cand  wall med/max s  CFE med  COST med  NCOL=0  within 2 %
    before (1 swarm of 400)     0.40     10.8 / 26.3     20200    491       20/20   5/10
    after, 8 s deadline         0.34     9.1 / 12.9      18900    400       20/20   4/10
    after, --timeout-s 1000     0.29     7.3 / 10.0      24000    387       20/20   6/10

The cost function itself, timed on the same 36,000 candidates of PSO populations (cases 1, 4,
8): 0.47 -> 0.32 ms CPU each, criteria equal to 1e-14; the Dubins medium-altitude solver is
now about half of it. The deadline run was under heavier load (fewer CFE: case 1 at 6-9k
evaluations gave COST 266-401 against 216). Still outside 2 %: cases 3, 4, 8 (one seed of two in
another basin), 6 (5 %).

PSO + CMA-ES portfolio ``pso_cma`` (gcs/gpp/optim/pso_cma.py: 3 PSO swarms of 300 on 75 % of
24,000 evaluations, CMA-ES sigma 2 % from the best distinct results, more swarms with the rest),
2026-12-13, machine busy with the real-time e2e benchmark (all runs at nice 19), so bound by
evaluations: ``--timeout-s 1000``. "Best" = the best COST of any run: the five thesis algorithms
``--seeds 1`` (``--ref-best``) plus every ``pso_cma`` run (and, for case 4, an earlier pso_cma
draft's run in the same bench). ``pso_cma`` ``--seeds 3`` (case 9: 1, case 10 not finished):

    case  best (found by)   pso_cma COSTs by seed      median  gap    PSO seed 1 gap
    1     214.8 (GA)        217.6  254.6  330.5        254.6   18.6 %   0.7 %
    2     624.5 (ACO_R)     626.3  626.9  626.6        626.6    0.3 %   0.0 %
    3     398.2 (ACO_R)     399.8  456.7  403.7        403.7    1.4 %   0.0 %
    4     284.0 (draft)     289.8  284.4  721.4        289.8    2.1 %  20.6 %
    5     209.3 (GA)        212.4  210.5  211.2        211.2    0.9 %   0.1 %
    6     247.8 (PSO)       274.9  274.6  274.3        274.6   10.8 %   0.0 %
    7     376.3 (ACO_R)     376.9  378.0  377.0        377.0    0.2 %   0.1 %
    8     261.0 (pso_cma)   261.0  331.8  301.8        301.8   15.6 %  52.1 %  (GA 317.0)
    9     326.7 (pso_cma)   326.7                      326.7    0.0 %   101 %  (GA 612.1)

Within 2 %: 4 of the 8 cases with three seeds (2, 3, 5, 7), and case 9 on one seed. Every run
used its 24,000 evaluations and flew NCOL = 0 (25/25); of the 45 thesis-algorithm runs, CMA-ES
case 2 (NCOL 777) and ACO_R case 9 (331) did not (78/80 = 97.5 % of all runs, under 98 %).
It finds basins the five did not (cases 4, 8, 9: its median beats every thesis run there), yet
is 11-19 % above in cases 1 and 6 where PSO's single swarm run found the best basin. Inside a basin the refinement works (cases 2, 3, 5, 7 within
0.3-1.4 %), but the gaps that remain are the choice of basin: seed 3 of case 4 and seed 2 of
case 3 end in another basin, case 1's seeds in three, case 6's in one 11 % above PSO's. So the
default stays PSO (its single seed-1 runs are no proof either: 0.0-0.7 % in 7 of 9 cases, but
earlier seeds left it outside 2 % in 4-6). CPU per plan (optimizer + MIL) under this load:
median 12.7 s (9.8-15.8) for pso_cma against 8.9 s (6.8-11.7, 18,900-24,000 CFE) for PSO: the local phase's batches of 16 cost about
twice the CPU per candidate of batches of 300 (case 1, 1200 candidates: 1.17 against 0.58 ms
loaded), so on the idle machine (PSO: 7.3 s wall) ``pso_cma`` would need about 8.7 s of
optimizer CPU and the 8 s deadline would cut its local phase; at 0.2 ms per candidate it fits.

Fourth session (2026-12-13): the compiled cost function (numba kernels; bench/gpp_cost.py 0.18
ms per candidate, was 0.30) and the ``pso_pockets`` default. All seven, ``--seeds 1``, 8 s
deadline, two benches side by side on the 2-core machine:

    algo         COST med  CFE med  CT s  NCOL=0  lowest of the seven in
    aco_r        661       7550     1.2   9/10    1 case
    pso          387       24000    3.3   10/10   2
    ga           425       42825    8.0   10/10   0
    igwo         631       7200     1.2   10/10   0
    cmaes        535       2976     1.7   9/10    0
    pso_cma      308       24000    4.8   10/10   2
    pso_pockets  314       33900    5.5   10/10   5     (keeping 2 probed pockets)

``pso_pockets`` (keeping the best probed pocket) ``--seeds 5``, the same conditions: NCOL = 0
and MIL passed in 50/50, plan wall (optimizer + MIL) median 6.2 s, max 8.9 s, 0.18 ms per
candidate; median COST within 2 % of the best COST of ~580 runs of every configuration tried
(the experiments of the issue 6 note) in 7/10 cases; outside: case 3 (2.1 %: 403-406 against
the 398 basin PSO's global swarms find), 6 (11.9 %: 274 against 245, which any configuration
finds in about 1 run of 5), 8 (5.1 %). Against PSO alone (evaluation-bound, 3-5 seeds) the
median COST is 28-60 % lower in cases 2, 8, 9, 10.
Zywiec, 5 seeds: FT 2037 s, EEE 58.2 Wh (reference path 2087 s, 67.8 Wh).

Fifth session (2026-12-13): ``pso_pockets`` as it is now (pocket centres refined on a 25 m grid,
3 probed pockets, the global best competing with the probes, then routing-block swarms and
fresh swarms within +-200 m; gcs/gpp/optim/pso_pockets.py). ``--seeds 5``, 8 s deadline, two
benches side by side (``--case-ids 1,2,3,4,5`` and ``6,7,8,9,10``), "best" = the best COST of
1,272 runs (every configuration tried, ``--ref-best``):

    case  best    pso_pockets COSTs (5 seeds)            median gap   before (4th session)
    1     214.0   214.9  214.9  215.0  215.6  216.0      0.46 %       0.7 %
    2     446.9   447.0  447.1  447.3  447.7  447.8      0.10 %       0.1 %
    3     398.2   398.2  398.4  398.9  413.9  432.7      0.17 %       2.1 %
    4     280.7   280.7  280.7  280.8  280.8  280.8      0.04 %       1.0 %
    5     209.2   209.2  209.2  209.2  209.2  209.2      0.01 %       0.1 %
    6     244.8   244.8  244.9  245.0  245.0  245.2      0.08 %       11.9 %
    7     376.1   376.3  376.3  376.3  376.3  376.3      0.05 %       0.0 %
    8     243.1   243.1  244.4  244.4  250.8  267.7      0.55 %       5.1 %
    9     264.3   264.3  264.6  264.6  264.7  264.9      0.10 %       0.3 %
    10    349.0   349.0  350.7  351.4  381.4  381.5      0.71 %       0.6 %

Within 2 %: 10/10 (was 7/10). NCOL = 0 and MIL passed in 50/50; every run used its 34,000
evaluations (the deadline cut none); plan wall (optimizer + MIL) median 6.85 / 7.10 s, max
8.34 s; 0.174-0.178 ms per candidate. Against PSO (the third session's default, 3 seeds,
evaluation-bound) the median COST is 28-60 % lower in cases 2, 8, 9, 10 and 8-11 % in 4 and 6.
All seven, ``--seeds 1``, the same conditions:

    algo         COST med  CFE med  CT s  NCOL=0  lowest of the seven in
    aco_r        661       7550     1.1   9/10    0 cases
    pso          387       24000    3.6   10/10   1
    ga           425       42825    8.1   10/10   0
    igwo         631       7200     1.2   10/10   0
    cmaes        535       2976     1.3   9/10    0
    pso_cma      308       24000    4.3   10/10   0
    pso_pockets  273       34000    6.0   10/10   9

NCOL = 0 in 68/70 runs (97 %): one ACO_R and one CMA-ES run, the thesis settings' own.
Zywiec, 5 seeds: FT 2037 s, EEE 58.2 Wh, all passed (reference path 2087 s, 67.8 Wh).

The full bench, all seven ``--cases 10 --seeds 5`` (350 runs, the same two-lane conditions):

    algo         COST med  CFE med  CT s  NCOL=0  within 2 % (cases)  ms/cand
    aco_r        713       7550     1.1   43/50   1                    0.14-0.17
    pso          377       23700    3.5   50/50   4                    0.15-0.16
    ga           428       41400    8.1   50/50   1                    0.17
    igwo         624       7000     1.4   49/50   0                    0.17-0.18
    cmaes        611       2301     1.3   40/50   0                    0.60-0.63
    pso_cma      377       24000    5.0   50/50   3                    0.21
    pso_pockets  274       34000    6.3   50/50   10                   0.18

Mean CPU per evaluated candidate over all 7.05 million: 0.185 ms. NCOL = 0 in 332/350 runs
(94.9 %); all 18 with collisions are plans the planner itself marks INFEASIBLE (the optimizer's
best still collides: ACO_R 7, CMA-ES 10, I-GWO 1), so every accepted plan (330) flew NCOL = 0.
Default plan wall median 7.25-7.36 s, max 9.10 s. Tab. 5.11 grading, cases 1-5 / 6-10:
pso_pockets 62 / 71 %, PSO 67 / 65 %, ACO_R 43 / 60 %, pso_cma 52 / 49 %, I-GWO 48 / 43 %,
GA 42 / 28 %, CMA-ES 35 / 34 % (the CT and CFE medians carry 13 of the 55 weight points, and
pso_pockets spends its whole budget by design).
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
