"""``stratos-gcs plan SCENARIO -o PLAN.json``: run the Global Path Planner and validate the plan.

Phases, on stderr (a bar with ETA on a terminal, one line each otherwise):

1. map: the scenario's map bundle. Real terrain comes from ``--srtm-dir`` or
   ``$STRATOS_SRTM_DIR``; without either a scenario that wants SRTM terrain falls back to
   synthetic terrain and says so;
2. kernels: the cost function's numba kernels, loaded from numba's cache, or compiled on the first
   run after an install (~20 s of CPU; ``stratos-gcs warmup`` does it ahead); never inside the plan's
   CT;
3. optimizing: the optimizer against its evaluation budget (``--max-cfe``, else the scenario's,
   else the optimizer's own);
4. MIL validation: the plan flown in the model-in-the-loop simulation (``--no-mil`` skips it).

``--launch-utc`` records the planned launch in the plan (mission time 0); with a forecast map
(``map build --wind-grib``) it must lie within the forecast, and the planner reads the wind at the
launch's forecast time. The exports (``--qgc``, ``--kml``, ``--waypoints``) carry the safety
context (`gcs.adapters.mission_export`).

Repeatable: the optimizer stops by its evaluation budget or its own stall rule, never by the
clock unless ``--timeout S`` asks for a deadline, so one seed on one input gives the same plan
file, bit for bit (the file holds no run-specific figure: CT is only printed). The summary names
the stop that fired and every file written. ``--json`` prints ``{"scenario", "plan_id",
"status", "stop_reason", "algorithm", "seed", "cost", "cfe", "iterations", "ct_s",
"budget_cfe", "timeout_s", "terrain_source", "map_bundle_id", "len_m", "eee_wh", "ft_s", "ncol",
"smoo", "mil", "passed", "kernels", "files"}``.

Exit 0 when the plan is collision free and passes the MIL validation, 1 otherwise (the plan file
is written either way), 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import replace
from typing import Any

from shared.cli import CliError, LazyChoices, add_json
from shared.cli.progress import Progress
from shared.cli.values import integer, number, seed

MAX_CFE = 10_000_000           # evaluation budgets above this are typos (~1 h of CPU per 10^7)
MAX_TIMEOUT_S = 86_400.0

#: What each optimizer stop means, for the summary line.
STOPS = {"BUDGET_EXHAUSTED": "the evaluation budget", "ITERATION_LIMIT": "the optimizer's own budget",
         "CONVERGED": "converged (no gain within the stall window)", "TIMEOUT": "the --timeout deadline",
         "CANCELLED": "cancelled"}


def srtm_dir_from(args: argparse.Namespace) -> str | None:
    return args.srtm_dir or os.environ.get("STRATOS_SRTM_DIR") or None


def launch_time(sc: Any, bundle: Any, text: str | None) -> tuple[Any, Any]:
    """``(launch datetime or None, scenario)``: the launch from ``--launch-utc`` (default: the
    map's wind t = 0), checked against the map's forecast window, and the scenario with its
    criteria's ``t0_s`` moved to the wind time of the launch (mission time 0 = launch)."""
    import dataclasses
    from shared.utc import parse_utc
    if text is None:
        return bundle.wind_t0(), sc
    try:
        launch = parse_utc(text, "--launch-utc")
    except ValueError as exc:
        raise CliError(str(exc), "--launch-utc") from None
    try:
        offset = bundle.mission_time_offset_s(launch)
    except ValueError as exc:
        raise CliError(f"--launch-utc: {exc}", "--launch-utc") from None
    if bundle.wind_t0_utc is None and bundle.wind is not None:
        print(f"note: map {bundle.bundle_id} has no UTC time base (synthetic or file wind): the "
              "launch time is recorded but not checked against it", file=sys.stderr)
    if offset:
        sc = dataclasses.replace(sc, criteria=dataclasses.replace(
            sc.criteria, t0_s=sc.criteria.t0_s + offset))
    return launch, sc


def with_launch(plan: Any, launch: Any) -> Any:
    """The plan with ``launch_utc`` set (its content id recomputed)."""
    if launch is None:
        return plan
    from shared.plan.schemas import Plan
    from shared.utc import format_utc
    doc = plan.to_dict()
    doc.pop("plan_id", None)
    doc["launch_utc"] = format_utc(launch)
    return Plan.from_dict(doc)


def mission_end_note(bundle: Any, launch: Any, ft_s: float) -> str | None:
    """A note when the mission outlasts the map's forecast (its wind is then held)."""
    from datetime import timedelta
    from shared.utc import format_utc
    window = bundle.wind_valid_utc()
    if window is None or launch + timedelta(seconds=ft_s) <= window[1]:
        return None
    return (f"the mission ends at {format_utc(launch + timedelta(seconds=ft_s))}, after the map's "
            f"forecast ({format_utc(window[1])}); the wind after it is held at the last step")


def _home_arg(text: str | None) -> tuple[float, float, float] | None:
    if text is None:
        return None
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise CliError(f"--home: expected LAT,LON,ALT_AMSL, got {text!r}", "--home") from None
    return lat, lon, alt


def write_exports(args: argparse.Namespace, run_: Any, plan: Any, sc: Any) -> dict[str, str]:
    """The QGC / KML / .waypoints exports of a plan with its safety context; ``{kind: path}``."""
    from gcs.adapters.mission_export import safety_context, write_kml, write_qgc_plan, write_wpl
    b = run_.built.bundle
    poly = None
    if run_.problem.polygon is not None:
        poly = run_.problem.polygon.vertices(run_.result.x[-2:])
    ctx = safety_context(b, run_.result.local_path, run_.result.control_poses,
                         home_lla=_home_arg(args.home), measurement_polygon_m=poly,
                         measurement_alt_amsl_m=float(sc.measurement.alt_amsl_m),
                         loiter_radius_m=float(run_.problem.env.r_min_m))
    for w in ctx.warnings:
        print(f"warning: {w}", file=sys.stderr)
    local_path = [p.to_dict() for p in plan.local_path]
    speed = float(sc.kinematics.params().va_cmd_mps)
    files: dict[str, str] = {}
    if args.qgc:
        write_qgc_plan(args.qgc, local_path, home=ctx.home, cruise_speed_mps=speed, context=ctx)
        files["qgc"] = str(args.qgc)
    if args.kml:
        write_kml(args.kml, local_path, name=f"{sc.full_id} {plan.plan_id}", context=ctx)
        files["kml"] = str(args.kml)
    if args.waypoints:
        write_wpl(args.waypoints, local_path, home=ctx.home, cruise_speed_mps=speed)
        files["waypoints"] = str(args.waypoints)
    return files


def _algorithms() -> tuple[str, ...]:
    from gcs.gpp.optim import ALGORITHMS
    return ALGORITHMS


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("plan", help="plan a mission with the GPP and validate it (MIL)",
                       description=__doc__,
                       epilog="examples:\n  stratos-gcs plan zywiec --srtm-dir ../shared/data/srtm -o zywiec.plan.json --plot zywiec.png\n"
                              "  stratos-gcs plan algorithms_comparison:3 --algo aco_r --seed 2 -o p.json --qgc p.plan --json")
    p.add_argument("scenario", help="shipped scenario name (zywiec, kongsvegen, "
                                    "algorithms_comparison:K) or a YAML path")
    p.add_argument("--algo", choices=LazyChoices(_algorithms), metavar="NAME",
                   help="optimizer, one of %(choices)s (default: the scenario's)")
    p.add_argument("--seed", type=seed(), help="random seed, 0-2^31 (default: the scenario's)")
    p.add_argument("--max-cfe", type=integer(lo=1, hi=MAX_CFE), metavar="N",
                   help="budget of cost-function evaluations (default: the scenario's, else the "
                        "optimizer's own)")
    p.add_argument("--timeout", type=number(lo=0.0, lo_open=True, hi=MAX_TIMEOUT_S), metavar="S",
                   help="wall-clock deadline of the optimizer, seconds (default: none; with one the "
                        "plan depends on the machine's speed and load: the summary says which "
                        "stop fired)")
    p.add_argument("--srtm-dir", help="folder with SRTM .hgt tiles (else $STRATOS_SRTM_DIR)")
    p.add_argument("-o", "--output", required=True, help="plan file to write (JSON)")
    p.add_argument("--plot", help="also write a PNG: top view and altitude profile")
    p.add_argument("--qgc", metavar="FILE.plan",
                   help="also write a QGroundControl plan: AMSL waypoints, cruise speed, home, "
                        "no-fly geofences, rally point")
    p.add_argument("--kml", metavar="FILE.kml",
                   help="also write KML (Google Earth): path, no-fly prisms, home, start, goal, "
                        "control waypoints, measurement polygon")
    p.add_argument("--waypoints", metavar="FILE.waypoints",
                   help="also write an ArduPilot / Mission Planner mission (QGC WPL 110, AMSL)")
    p.add_argument("--home", metavar="LAT,LON,ALT_AMSL",
                   help="home / launch point of the exports (default: the ground under the start)")
    p.add_argument("--launch-utc", metavar="TIME",
                   help="planned launch, e.g. 2011-01-15T12:00Z (default: the map's wind t = 0); "
                        "must lie within the map's forecast")
    p.add_argument("--no-mil", action="store_true", help="skip the model-in-the-loop validation")
    p.add_argument("--rules", choices=("ours", "thesis"), default="ours",
                   help="ours (default) or thesis: Tab. 5.7 settings, ACO_R unless --algo names "
                        "one of the thesis's four, no deadline, the table's FT limit "
                        "(gcs/gpp/thesis_rules.py)")
    add_json(p, "the plan's figures and files")
    p.set_defaults(func=run)


def kernels_phase(progress: Progress, problem: Any) -> dict[str, Any]:
    """Phase: compile or load the GPP kernels (`gcs.gpp.kernels.warm_up`); its report."""
    from gcs.gpp.kernels import warm_up
    progress.phase("kernels: loading the compiled GPP kernels (the first run after an install "
                   "compiles them: ~20 s of CPU)")
    w = warm_up(problem)
    how = (f"compiled {len(w.compiled)} kernels in {w.seconds:.1f} s (cached for the next runs)"
           if w.compiled else f"ready in {w.seconds:.1f} s")
    progress.end(how)
    return {**w.to_dict(), "note": how}


def mil_phase(progress: Progress, sc: Any, built: Any, result: Any) -> Any:
    """Phase: the MIL validation of ``result`` with a bar over the plan's waypoints."""
    from gcs.gpp.pipeline import mil_validate
    n = len(result.local_path)
    progress.phase("MIL validation", total=n, unit="waypoints")
    mil = mil_validate(sc, built, result, progress=lambda i, _n: progress.update(i))
    progress.update(n)
    progress.end(f"{'passed' if mil.passed else 'FAILED'}, NCOL {mil.ncol}")
    return mil


def run(args: argparse.Namespace) -> int:
    from shared.plan import save_plan_file
    from gcs.gpp.build import build_map, build_problem
    from gcs.gpp.pipeline import plan_document, plan_scenario, planner_for, termination_for
    from shared.planning import PlannerStatus
    from gcs.gpp.scenario import load_scenario
    from gcs.gpp.thesis_rules import apply_rules
    sc = load_scenario(args.scenario)
    if args.rules == "thesis":
        if args.timeout is not None:
            raise CliError(f"--timeout: {args.timeout!r}: the thesis's rules have no deadline "
                           "(leave --timeout out with --rules thesis)", "--timeout")
        sc = apply_rules(sc, "thesis", args.algo)
    with Progress(phases=3 if args.no_mil else 4) as progress:
        progress.phase(f"map: {sc.full_id}")
        built = build_map(sc, srtm_dir_from(args))
        launch, sc = launch_time(sc, built.bundle, args.launch_utc)
        problem = build_problem(sc, built.bundle)
        progress.end(f"{built.terrain_source} terrain, bundle {built.bundle.bundle_id}")
        for note in built.notes:
            progress.line(f"note: {note}")
        kernels = kernels_phase(progress, problem)
        budget = planner_for(sc, args.algo, args.seed).evaluation_budget(
            termination_for(sc, args.max_cfe, None))
        progress.phase(f"optimizing with {args.algo or sc.optimizer.algorithm}", total=budget,
                       unit="CFE")
        run_ = plan_scenario(sc, algorithm=args.algo, seed=args.seed, max_cfe=args.max_cfe,
                             timeout_s=args.timeout, progress=progress.gpp_callback(), built=built,
                             problem=problem, run_mil=False)
        r = run_.result
        progress.update(r.cfe)
        progress.end(f"COST {r.cost:.3f}, stop: {STOPS.get(r.stop_reason.value, r.stop_reason.value)}")
        if not args.no_mil:
            run_ = replace(run_, mil=mil_phase(progress, sc, built, r))
        if launch is not None and run_.mil is not None:
            end_note = mission_end_note(built.bundle, launch, run_.mil.ft_s)
            if end_note:
                progress.line(f"note: {end_note}")
    plan = with_launch(plan_document(run_), launch)
    files: dict[str, str] = {"plan": str(save_plan_file(plan, args.output))}
    if args.qgc or args.kml or args.waypoints:
        files.update(write_exports(args, run_, plan, sc))
    if args.plot:
        from gcs.adapters.plan_plot import plot_plan
        plot_plan(args.plot, run_.built.bundle, r.local_path, r.control_poses, run_.problem.polygon,
                  r.x[-2:] if run_.problem.polygon is not None else None,
                  title=f"{sc.full_id}  {r.algorithm} seed {r.seed}  cost {r.cost:.1f}")
        files["plot"] = str(args.plot)
    m = run_.mil
    ok = r.status is not PlannerStatus.INFEASIBLE and (m is None or m.passed)
    if args.json:
        print(json.dumps({"scenario": sc.full_id, "plan_id": plan.plan_id, **run_.summary(),
                          "budget_cfe": budget, "timeout_s": args.timeout, "passed": ok,
                          "kernels": kernels, "files": files}))
    else:
        print(f"{sc.full_id}: {r.status.value} with {r.algorithm} (seed {r.seed}): "
              f"COST {r.cost:.3f}, CFE {r.cfe}, CT {r.ct_s:.2f} s, stop {r.stop_reason.value} "
              f"({STOPS.get(r.stop_reason.value, '?')})")
        if m is not None:
            print(f"MIL: FT {m.ft_s:.1f} s (bound {m.ft_bound_s:.1f} s), LEN {m.len_m:.0f} m, "
                  f"SMOO {m.smoo:.3f}, EEE {m.eee_wh:.2f} Wh, NCOL {m.ncol}: "
                  f"{'passed' if m.passed else 'FAILED'}")
        print(f"plan {plan.plan_id} ({run_.built.terrain_source} terrain); wrote:")
        for kind, path in files.items():
            print(f"  {kind:<5} {path}")
    return 0 if ok else 1


__all__ = ["kernels_phase", "mil_phase", "register", "run", "srtm_dir_from"]
