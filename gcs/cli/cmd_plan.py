"""``stratos-gcs plan SCENARIO -o PLAN.json``: run the Global Path Planner and validate the plan.

Real terrain comes from ``--srtm-dir`` or ``$STRATOS_SRTM_DIR``; without either a scenario that
wants SRTM terrain falls back to synthetic terrain and says so on stderr. ``--launch-utc`` records
the planned launch in the plan (mission time 0); with a forecast map (``map build --wind-grib``)
it must lie within the forecast, and the planner reads the wind at the launch's forecast time.
The exports (``--qgc``, ``--kml``, ``--waypoints``) carry the safety context
(`gcs.adapters.mission_export`). A progress bar on stderr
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
        raise CliError(str(exc)) from None
    try:
        offset = bundle.mission_time_offset_s(launch)
    except ValueError as exc:
        raise CliError(f"--launch-utc: {exc}") from None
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
        raise CliError(f"--home: expected LAT,LON,ALT_AMSL, got {text!r}") from None
    return lat, lon, alt


def write_exports(args: argparse.Namespace, run_: Any, plan: Any, sc: Any) -> None:
    """The QGC / KML / .waypoints exports of a plan with its safety context."""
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
    speed = float(sc.kinematics.airspeed_mps)
    if args.qgc:
        write_qgc_plan(args.qgc, local_path, home=ctx.home, cruise_speed_mps=speed, context=ctx)
    if args.kml:
        write_kml(args.kml, local_path, name=f"{sc.full_id} {plan.plan_id}", context=ctx)
    if args.waypoints:
        write_wpl(args.waypoints, local_path, home=ctx.home, cruise_speed_mps=speed)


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
    p.add_argument("--json", action="store_true", help="print the figures as JSON on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gcs.adapters.plan_file import write_plan
    from gcs.gpp.build import build_map
    from gcs.gpp.pipeline import plan_document, plan_scenario
    from gcs.gpp.planner import GppStatus
    from gcs.gpp.scenario import load_scenario
    if args.max_cfe is not None and args.max_cfe < 1:
        raise CliError(f"--max-cfe: {args.max_cfe!r} must be >= 1")
    sc = load_scenario(args.scenario)
    built = build_map(sc, srtm_dir_from(args))
    for note in built.notes:
        print(f"note: {note}", file=sys.stderr)
    launch, sc = launch_time(sc, built.bundle, args.launch_utc)
    bar = ProgressBar(args.max_cfe or sc.optimizer.max_cfe)
    try:
        run_ = plan_scenario(sc, algorithm=args.algo, seed=args.seed, max_cfe=args.max_cfe,
                             timeout_s=args.timeout, progress=bar, built=built,
                             run_mil=not args.no_mil)
    finally:
        bar.close()
    plan = with_launch(plan_document(run_), launch)
    if launch is not None and run_.mil is not None:
        end_note = mission_end_note(built.bundle, launch, run_.mil.ft_s)
        if end_note:
            print(f"note: {end_note}", file=sys.stderr)
    write_plan(args.output, plan)
    if args.qgc or args.kml or args.waypoints:
        write_exports(args, run_, plan, sc)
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
    ok = run_.result.status is not GppStatus.INFEASIBLE and (run_.mil is None or run_.mil.passed)
    return 0 if ok else 1
