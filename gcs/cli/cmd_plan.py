"""``stratos-gcs plan SCENARIO -o PLAN.json``: run the Global Path Planner and validate the plan.

Real terrain comes from ``--srtm-dir`` or ``$STRATOS_SRTM_DIR``; without either a scenario that
wants SRTM terrain falls back to synthetic terrain and says so on stderr. A progress bar on stderr
shows the optimizer's iterations, CFE and best cost. Exit 0 when the plan is collision free and
passes the MIL validation, 1 otherwise (the plan file is written either way).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

from shared.cli import CliError


class ProgressBar:
    """A one-line stderr progress bar (CFE against the budget, or iterations)."""

    def __init__(self, total_cfe: int | None, stream: Any = None, width: int = 30) -> None:
        stream = sys.stderr if stream is None else stream
        self.total, self.stream, self.width = total_cfe, stream, width
        self.t0 = time.monotonic()
        self.enabled = stream.isatty() or os.environ.get("STRATOS_PROGRESS") == "1"

    def __call__(self, iteration: int, cfe: int, best: float) -> None:
        if not self.enabled:
            return
        if self.total:
            frac = min(1.0, cfe / self.total)
            bar = "#" * int(frac * self.width)
            head = f"[{bar:<{self.width}}] {100 * frac:5.1f}%"
        else:
            head = f"[{'#' * (iteration % (self.width + 1)):<{self.width}}]"
        self.stream.write(f"\r{head} it {iteration:4d}  cfe {cfe:7d}  best {best:12.3f}  "
                          f"{time.monotonic() - self.t0:6.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def srtm_dir_from(args: argparse.Namespace) -> str | None:
    return args.srtm_dir or os.environ.get("STRATOS_SRTM_DIR") or None


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from gcs.gpp.optim import ALGORITHMS
    p = sub.add_parser("plan", help="plan a mission with the GPP and validate it (MIL)", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="examples:\n  stratos-gcs plan zywiec --srtm-dir ../shared/data/srtm -o zywiec.plan.json --plot zywiec.png\n"
                              "  stratos-gcs plan algorithms_comparison:3 --algo aco_r --seed 2 -o p.json --qgc p.plan --json")
    p.add_argument("scenario", help="shipped scenario name (zywiec, kongsvegen, "
                                    "algorithms_comparison:K) or a YAML path")
    p.add_argument("--algo", choices=ALGORITHMS, help="optimizer (default: the scenario's)")
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--max-cfe", type=int, help="budget of cost-function evaluations")
    p.add_argument("--timeout", type=float, help="optimizer deadline in seconds")
    p.add_argument("--srtm-dir", help="folder with SRTM .hgt tiles (else $STRATOS_SRTM_DIR)")
    p.add_argument("-o", "--output", required=True, help="plan file to write (JSON)")
    p.add_argument("--plot", help="also write a PNG: top view and altitude profile")
    p.add_argument("--qgc", metavar="FILE.plan",
                   help="also write the local path as a QGroundControl plan (AMSL waypoints)")
    p.add_argument("--kml", metavar="FILE.kml", help="also write the local path as KML (Google Earth)")
    p.add_argument("--no-mil", action="store_true", help="skip the model-in-the-loop validation")
    p.add_argument("--json", action="store_true", help="print the figures as JSON on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gcs.adapters.plan_file import write_plan
    from gcs.gpp.build import build_map
    from gcs.gpp.pipeline import plan_document, plan_scenario
    from shared.planning import PlannerStatus
    from gcs.gpp.scenario import load_scenario
    if args.max_cfe is not None and args.max_cfe < 1:
        raise CliError(f"--max-cfe: {args.max_cfe!r} must be >= 1")
    sc = load_scenario(args.scenario)
    built = build_map(sc, srtm_dir_from(args))
    for note in built.notes:
        print(f"note: {note}", file=sys.stderr)
    bar = ProgressBar(args.max_cfe or sc.optimizer.max_cfe)
    try:
        run_ = plan_scenario(sc, algorithm=args.algo, seed=args.seed, max_cfe=args.max_cfe,
                             timeout_s=args.timeout, progress=bar, built=built,
                             run_mil=not args.no_mil)
    finally:
        bar.close()
    plan = plan_document(run_)
    write_plan(args.output, plan)
    if args.qgc or args.kml:
        from gcs.adapters.mission_export import write_kml, write_qgc_plan
        local_path = [p.to_dict() for p in plan.local_path]
        if args.qgc:
            write_qgc_plan(args.qgc, local_path)
        if args.kml:
            write_kml(args.kml, local_path, name=f"{sc.full_id} {plan.plan_id}")
    if args.plot:
        from gcs.adapters.plan_plot import plot_plan
        plot_plan(args.plot, run_.built.bundle, run_.result.local_path,
                  run_.result.control_poses, run_.problem.polygon,
                  run_.result.x[-2:] if run_.problem.polygon is not None else None,
                  title=f"{sc.full_id}  {run_.result.algorithm} seed {run_.result.seed}  "
                        f"cost {run_.result.cost:.1f}")
    summary = run_.summary()
    if args.json:
        print(json.dumps(summary))
    else:
        r, m = run_.result, run_.mil
        print(f"{sc.full_id}: {r.status.value} with {r.algorithm} (seed {r.seed}): "
              f"cost {r.cost:.3f}, CFE {r.cfe}, CT {r.ct_s:.2f} s, stop {r.stop_reason.value}")
        if m is not None:
            print(f"MIL: FT {m.ft_s:.1f} s (bound {m.ft_bound_s:.1f} s), LEN {m.len_m:.0f} m, "
                  f"SMOO {m.smoo:.3f}, EEE {m.eee_wh:.2f} Wh, NCOL {m.ncol}: "
                  f"{'passed' if m.passed else 'FAILED'}")
        print(f"plan written to {args.output}")
    ok = run_.result.status is not PlannerStatus.INFEASIBLE and (run_.mil is None or run_.mil.passed)
    return 0 if ok else 1
