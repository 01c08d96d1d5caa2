"""The end-to-end scenarios (5.6.5, 5.7): map + plan files and the timeline of ground actions.

GPP missions (``zywiec``, ``zywiec_linkloss``, ``kongsvegen``, ``kongsvegen_thesis``): the GCS plans the scenario of
`gcs/scenarios` with the GPP (in-process, as ``stratos-gcs plan`` does), saves the scenario's map
bundle and the plan file, and the daemon gets both over Zenoh. Home (the RTH goal) is the mission's
goal pose, the landing approach of Tabs. 5.24 / 5.27. ``kongsvegen_thesis`` is the simplified
static case of 5.7.3 (Tab. 5.28: steps 1, 2, 3 and 7) at the thesis's scale (~260 km, the
measurement area of `gcs/scenarios/kongsvegen_thesis.yaml`), flown to COMPLETE.

LPP missions (``adaptive_lpp1/2/3``, SPEC placements shipped in `shared.scenarios`, real SRTM
terrain): the thesis's LPP plans from the start pose to the goal. Our vehicle only flies plans it
accepted, so the GCS uploads a short *lead-in* plan (the start pose and a straight, checked
segment along its heading) and at flight time 0 sends ``set_goal GOAL``: the daemon's LPP plans
the path to the goal from the pose ahead, as in the thesis. Then the scenario's events follow:
LPP1 ``set_goal`` the second goal at 300 s; LPP2 ``replan`` every 900 s; LPP3 a new map bundle with
the storm-cell NFZ pushed at 150 s (the daemon re-plans because the path ahead is blocked).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from gcs.mission_runner.procs import RunError
from gcs.mission_runner.run import MissionSpec, TimedAction
from shared.plan import Waypoint

GPP_SCENARIOS = {"zywiec": "zywiec", "zywiec_linkloss": "zywiec", "kongsvegen": "kongsvegen",
                 "zywiec_gfs_linkloss": "zywiec", "kongsvegen_thesis": "kongsvegen_thesis"}
LPP_SCENARIOS = ("adaptive_lpp1", "adaptive_lpp2", "adaptive_lpp3")
ALL = ("adaptive_lpp1", "adaptive_lpp2", "adaptive_lpp3", "zywiec", "zywiec_linkloss", "kongsvegen",
       "zywiec_gfs_linkloss", "kongsvegen_thesis")
#: scenarios whose map carries the real GFS forecast (issue 21: the data folder's GRIB file,
#: imported by `gcs.importers.grib`, mission time 0 at its valid time) instead of the scenario's wind
GFS_WIND = {"zywiec_gfs_linkloss"}
GFS_FILE = "wind/gfs.t12z.pgrbf120.2p5deg.grib2"
GFS_LAUNCH_UTC = "2011-01-15T12:00Z"
#: choice: the GFS wind at the GPP's altitudes (450-1500 m AMSL, up to 16.4 m/s) widens its turns
#: to 1476 m; the 3000 m measurement polygon of Tab. 5.24 with those turns does not fit the box
GFS_MEASUREMENT_RADIUS_M = 2000.0
KONGSVEGEN_SITE2_M = (13000.0, -11000.0)   # choice: the second site, 4.5 km W of the first (at 21 km E the SIL flight was blown out of the box)
ZYWIEC_FT_MAX_S = 2964.0        # Tab. 5.24: "Total FT <= 2964 s" (static and link loss; see prepare_gpp)
KONGSVEGEN_FULL_S_M = 3.0       # 5.7.3: s_m of eq. (5.11) for the complete case (second site)
LINK_LOSS_T_S = 1800.0          # 5.7.2: the ground link is lost after 30 min of flight
THESIS_NAMES = {"adaptive_lpp1": "AdaptiveLPP1", "adaptive_lpp2": "AdaptiveLPP2",
                "adaptive_lpp3": "AdaptiveLPP3", "zywiec": "APPLowEmissionZywiec",
                "zywiec_linkloss": "APPLowEmissionZywiec+link loss",
                "kongsvegen": "APPBlackCarbonKongsvegen+re-plan+link loss",
                "zywiec_gfs_linkloss": "APPLowEmissionZywiec+GFS wind+link loss",
                "kongsvegen_thesis": "APPBlackCarbonKongsvegen at the thesis's scale (static)"}
#: SIL speed factor of the GPP missions that are not flown at the default x50: the thesis-scale
#: Kongsvegen flies ~15,000 s (about 2.5 min of wall at x100)
GPP_SPEED = {"kongsvegen_thesis": 100.0}


class FirstPlanFailed(RuntimeError):
    """The run's first (and only) GPP plan failed its model-in-the-loop validation: the operator
    would not send it, so the run is not flown and counts as a failure (5.7: every run counts once,
    on its first plan). ``gpp`` holds the plan's figures."""

    def __init__(self, message: str, gpp: dict[str, Any]) -> None:
        super().__init__(message)
        self.gpp = gpp


@dataclass
class Prepared:
    """One scenario ready to fly, plus what the analysis needs."""

    name: str
    spec: MissionSpec
    frame: Any
    bundles: dict[str, Path]                    # bundle_id -> file (every map the run uses)
    ft_bound_s: float | None                    # the scenario's FT bound (Tabs. 5.18-5.22, eq. 5.11)
    s_m: float
    gpp: dict[str, Any] = field(default_factory=dict)     # GPP figures (CT, LEN, ...)
    planned_m: np.ndarray | None = None          # the uploaded plan's local path, map frame
    goal_m: np.ndarray | None = None
    ct_max_s: float = 4.55                       # thesis criterion (100 m / 22 m/s)
    after_run: Callable[..., Any] | None = None


def _wp(frame: Any, pose_m: Any) -> Waypoint:
    p = np.asarray(pose_m, dtype=float)
    lat, lon, alt = frame.lla_from_map(p[None, :3])
    return Waypoint(float(lat[0]), float(lon[0]), float(alt[0]), math.degrees(float(p[3])) % 360.0)


def gfs_wind(bundle: Any) -> Any:
    """The GFS forecast of ``GFS_FILE`` (the shared data folder) as the `WindMap` of ``bundle``'s
    map (its frame, box and terrain grid), mission time 0 = ``GFS_LAUNCH_UTC``; MapError when
    the file is missing or does not cover the map."""
    from gcs.importers.grib import wind_from_gribs
    from shared.maps import MapError
    from shared.paths import shared_data_dir
    from shared.utc import parse_utc

    path = shared_data_dir() / GFS_FILE
    if not path.is_file():
        raise MapError(f"GFS wind: {path} is not there (STRATOS_DATA_DIR)")
    t = bundle.terrain
    wind, _ = wind_from_gribs([path], bundle.frame, tuple(bundle.box), t.bounds_m,
                              parse_utc(GFS_LAUNCH_UTC), ground_min_m=float(np.nanmin(t.elev_m)))
    return wind


def wind_time_factor(path_m: np.ndarray, wind: Any) -> float:
    """Flight time of the path (N, 3) in ``wind`` from mission time 0 (`shared.flight.wind_safe`:
    each segment at the ground speed of the wind triangle) over its still-air time LEN / v_a."""
    from shared.flight import TWIN_STRATOS
    from shared.flight.metrics import len_m
    from shared.flight.wind_safe import check_ground_track

    still_s = len_m(path_m) / TWIN_STRATOS.va_cmd_mps
    return check_ground_track(path_m, wind, 0.0, TWIN_STRATOS).ft_s / still_s


def prepare_gpp(name: str, out: Path, *, srtm_dir: str | Path | None = None, seed: int | None = None,
                speed: float = 50.0, progress: Callable[[str], None] | None = None,
                max_cfe: int | None = None) -> Prepared:
    """Plan a GPP scenario and write ``<out>/<name>.stmap`` and ``<out>/<name>.plan.json``."""
    from shared.plan import save_plan_file
    from gcs.gpp.build import build_map
    from gcs.gpp.pipeline import plan_document, plan_scenario
    from gcs.gpp.scenario import load_scenario

    say = progress or (lambda s: None)
    sc = load_scenario(GPP_SCENARIOS[name])
    if name in GFS_WIND:
        sc = replace(sc, measurement=replace(sc.measurement, radius_m=GFS_MEASUREMENT_RADIUS_M))
    out.mkdir(parents=True, exist_ok=True)
    built = build_map(sc, srtm_dir)
    if name in GFS_WIND:
        built = replace(built, bundle=built.bundle.replace(wind=gfs_wind(built.bundle)))
    for note in built.notes:
        say(f"note: {note}")
    bundle_path = built.bundle.save(out / f"{name}.stmap")
    s = sc.optimizer.seed if seed is None else seed
    # One plan per run, as the thesis counts its 30 runs: a plan that fails its model-in-the-loop
    # validation is never sent, and the run is a failure (no re-plan with another seed).
    say(f"GPP: planning {sc.id} with {sc.optimizer.algorithm} (seed {s}, {built.terrain_source} terrain)")
    run = plan_scenario(sc, seed=s, built=built, max_cfe=max_cfe)
    if run.mil is None or not run.mil.passed:
        r, m = run.result, run.mil
        figures = {"ct_s": r.ct_s, "cfe": r.cfe, "algorithm": r.algorithm, "seed": r.seed}
        if m is not None:
            figures.update(len_m=m.len_m, smoo=m.smoo, eee_wh=m.eee_wh, ft_s=m.ft_s, ncol=m.ncol,
                           ft_bound_s=m.ft_bound_s)
        raise FirstPlanFailed(f"GPP plan of {sc.id} (seed {s}) failed its MIL validation: {m}", figures)
    plan = plan_document(run)
    plan_path = save_plan_file(plan, out / f"{name}.plan.json")
    r, m = run.result, run.mil
    assert m is not None
    say(f"GPP: {r.status.value}, CT {r.ct_s:.1f} s, LEN {m.len_m / 1e3:.1f} km, MIL FT {m.ft_s:.0f} s "
        f"(bound {m.ft_bound_s:.0f} s), NCOL {m.ncol}")
    frame = built.bundle.frame
    start = plan.global_waypoints[0]
    goal = plan.global_waypoints[-1]
    actions: list[TimedAction] = []
    if name in ("zywiec_linkloss", "zywiec_gfs_linkloss"):
        actions.append(TimedAction(LINK_LOSS_T_S, "link_loss", label="ground link silenced (5.7.2)"))
    elif name == "kongsvegen":
        actions.append(_kongsvegen_replan(sc, built, run, out, say, max_cfe))
    spec = MissionSpec(name=name, bundle_path=bundle_path, plan_path=plan_path,
                       start=(start.lat_deg, start.lon_deg, start.alt_amsl_m, start.heading_deg),
                       home=goal, actions=tuple(actions),
                       end_states=frozenset({"COMPLETE"}) if not actions else frozenset({"HOME"}),
                       max_flight_s=3.0 * m.ft_bound_s, speed=speed, seed=seed or 1)
    gpp = {"ct_s": r.ct_s, "len_m": m.len_m, "smoo": m.smoo, "eee_wh": m.eee_wh, "ft_s": m.ft_s,
           "ncol": m.ncol, "cfe": r.cfe, "algorithm": r.algorithm, "seed": r.seed,
           "ft_bound_s": m.ft_bound_s}
    ft_bound, s_m = m.ft_bound_s, sc.success.ft_safety_factor
    if name in ("zywiec", "zywiec_linkloss"):
        # Tab. 5.24's own criterion. Eq. (5.11) over *our* plan's global waypoints gives about
        # 4610 s (s_m 2.5): our 3 km polygon's eight lane ends alone are 28.3 km of horizontal
        # legs, and a 2 deg climb counts 28.7 m per metre gained; the thesis's 2964 s is eq. (5.11)
        # over its own, unpublished waypoints (26.1 km of such legs). The MIL check keeps
        # eq. (5.11) (`gpp["ft_bound_s"]`); the flight is judged by the table's stricter bound.
        ft_bound = ZYWIEC_FT_MAX_S
    if name == "kongsvegen":
        # the whole mission with the second site: s_m 3.0 (5.7.3) over both plans' waypoints is
        # only known after the re-plan (analysis: the flight until the re-plan + eq. (5.11) of
        # the new plan at s_m 3.0)
        spec = replace(spec, max_flight_s=6.0 * m.ft_bound_s, speed=max(speed, 80.0))
    if name in GFS_WIND:
        # eq. (5.11) divides by v_a: the ground speed in still air. In the forecast wind every
        # metre of the plan takes the time its ground speed gives (eq. 2.2 along the plan)
        gpp["ft_bound_still_air_s"] = ft_bound
        ft_bound *= wind_time_factor(np.asarray(r.local_path, dtype=float)[:, :3],
                                     built.bundle.wind)
        gpp["ft_bound_s"] = ft_bound
        spec = replace(spec, max_flight_s=3.0 * ft_bound)
    return Prepared(name, spec, frame, {built.bundle.bundle_id: bundle_path},
                    ft_bound, s_m, gpp,
                    np.asarray(r.local_path, dtype=float)[:, :3],
                    np.asarray(r.control_poses, dtype=float)[-1])


def _lead_in_plan(sc: Any, bundle: Any, start_m: np.ndarray, length_m: float, out: Path) -> Path:
    """A straight segment from the start pose along its heading, 100 m spacing, checked free."""
    from gcs.gpp.plan_document import make_plan
    from shared.plan import save_plan_file
    chi = float(start_m[3])
    n = int(math.ceil(length_m / 100.0))
    s = np.linspace(0.0, length_m, n + 1)
    pts = np.column_stack([start_m[0] + s * math.sin(chi), start_m[1] + s * math.cos(chi),
                           np.full_like(s, start_m[2])])
    om = bundle.obstacle_map()
    hit = om.first_collision(pts, step_m=10.0)
    if hit is not None:
        raise RuntimeError(f"{sc.name}: the {length_m:.0f} m lead-in from the start is not free at "
                           f"{hit.point_m}")
    end = np.array([pts[-1, 0], pts[-1, 1], pts[-1, 2], chi])
    plan = make_plan(scenario_id=f"{sc.name}-lead-in", bundle_id=bundle.bundle_id, checksum=bundle.checksum,
                     frame=bundle.frame, control_poses_m=np.stack([start_m, end]), local_path_m=pts,
                     criteria={}, mil_metrics={}, gpp={"algorithm": "lead-in"},
                     scenario={"source": f"shared.scenarios:{sc.name}", "case": None,
                               "terrain_source": "srtm"})
    return save_plan_file(plan, out / f"{sc.name}.plan.json")


def prepare_lpp(name: str, out: Path, *, srtm_dir: str | Path | None = None, seed: int = 1,
                speed: float = 30.0, budget_s: float = 0.95) -> Prepared:
    from shared.scenarios import load as load_lpp
    from shared.flight.metrics import ft_bound_s

    sc = load_lpp(name)
    out.mkdir(parents=True, exist_ok=True)
    bundle = sc.build_bundle(srtm_dir)
    bundle_path = bundle.save(out / f"{name}.stmap")
    frame = bundle.frame
    start_m, goal_m = sc.pairs[0]
    spec0 = MissionSpec(name=name, bundle_path=bundle_path, plan_path=out / "x", start=(0, 0, 0, 0),
                        home=_wp(frame, goal_m), speed=speed, budget_s=budget_s, seed=seed)
    # Long enough that the LPP's start (the pose `lookahead` ahead) is still on the lead-in.
    lead = 22.0 * (spec0.effective_lookahead_s() + budget_s * speed) + 800.0
    plan_path = _lead_in_plan(sc, bundle, start_m, lead, out)
    actions = [TimedAction(0.0, "set_goal", _wp(frame, goal_m), label="set_goal to the goal (LPP plans)")]
    bundles = {bundle.bundle_id: bundle_path}
    final_goal = goal_m
    for ev in sc.events:
        if ev["kind"] == "goal_change":
            final_goal = ev["goal"]
            actions.append(TimedAction(float(ev["t_s"]), "set_goal", _wp(frame, ev["goal"]),
                                       label="goal changes (Tab. 5.18)"))
        elif ev["kind"] == "replan":
            for k in range(1, 10):
                actions.append(TimedAction(k * float(ev["period_s"]), "replan",
                                           label=f"cyclic re-plan #{k} (Tab. 5.20)"))
        elif ev["kind"] == "nfz_appears":
            b2 = sc.build_bundle(srtm_dir, include_events=True)
            p2 = b2.save(out / f"{name}_nfz.stmap")
            bundles[b2.bundle_id] = p2
            actions.append(TimedAction(float(ev["t_s"]), "push_map", path=p2,
                                       label=f"map with NFZ {ev['nfz']['id']} pushed (Tab. 5.22)"))
    crit = sc.extra.get("criteria", {})
    ft_max = float(crit.get("ft_max_s", 0.0)) or None
    s_m = {"adaptive_lpp1": 2.0, "adaptive_lpp2": 6.0, "adaptive_lpp3": 3.0}[name]
    if ft_max is None:
        ft_max = ft_bound_s(start_m, final_goal, s_m)
    # The SIL is parked at the thesis's start pose until the lead-in starts, so the flight (and
    # the first LPP request, on the lead-in) begins at that pose and heading, as in Tabs. 5.18-5.22
    # (from the start loiter the first request came from any heading: 34-350 deg in one bench).
    spec = replace(spec0, plan_path=plan_path, start=_wp_tuple(frame, start_m), park=True,
                   actions=tuple(actions), end_states=frozenset({"COMPLETE"}),
                   max_flight_s=2.0 * ft_max)
    return Prepared(name, spec, frame, bundles, ft_max, s_m, {}, None, np.asarray(final_goal, float),
                    float(crit.get("ct_max_s", 4.55)))


def _wp_tuple(frame: Any, pose_m: Any) -> tuple[float, float, float, float]:
    w = _wp(frame, pose_m)
    return (w.lat_deg, w.lon_deg, w.alt_amsl_m, w.heading_deg)


#: SIL speed factor per LPP scenario. The daemon plans from the pose `lookahead` ahead, and at xN
#: the aircraft flies N times farther while the LPP plans in wall time than it would at x1. A goal
#: change (AdaptiveLPP1) pays that commitment twice (out and back), which at x30 alone added about
#: 100 s to an FT bound of 1024 s; x10 keeps it near the real-time figure.
LPP_SPEED = {"adaptive_lpp1": 10.0, "adaptive_lpp2": 30.0, "adaptive_lpp3": 30.0}


def prepare(name: str, out: Path, *, srtm_dir: str | Path | None = None, seed: int = 1,
            speed: float | None = None, progress: Callable[[str], None] | None = None) -> Prepared:
    if name in LPP_SCENARIOS:
        if srtm_dir is None:
            from shared.paths import srtm_dir as default_srtm
            srtm_dir = default_srtm()
        return prepare_lpp(name, out, srtm_dir=srtm_dir, seed=seed, speed=speed or LPP_SPEED[name])
    if name in GPP_SCENARIOS:
        return prepare_gpp(name, out, srtm_dir=srtm_dir, seed=seed,
                           speed=speed or GPP_SPEED.get(name, 50.0), progress=progress)
    raise ValueError(f"scenario: unknown name {name!r} (known: {', '.join(ALL)})")


def prepare_synthetic_lead_in(out: Path, *, terrain_seed: int = 1, speed: float = 20.0,
                              name: str = "synthetic_lead_in") -> Prepared:
    """A small synthetic map (no data needed) and a straight 5 km lead-in plan 500 m above its
    highest point: the vehicle set-up of the bad-input tests and of quick smoke runs."""
    from types import SimpleNamespace

    from shared.geo import LocalFrame
    from shared.maps import MapBundle, Terrain

    out.mkdir(parents=True, exist_ok=True)
    frame = LocalFrame(49.70, 19.20, 0.0)
    box = (49.65, 19.10, 49.75, 19.30)
    terrain = Terrain.synthetic(frame, box, 120.0, terrain_seed)
    bundle = MapBundle(frame=frame, box=box, terrain=terrain, spacing_m=120.0, margin_h_m=100.0,
                       margin_v_m=100.0)
    bundle_path = bundle.save(out / f"{name}.stmap")
    z = float(terrain.elev_m.max()) + 500.0
    start_m = np.array([-3000.0, 0.0, z, math.pi / 2])
    plan_path = _lead_in_plan(SimpleNamespace(name=name), bundle, start_m, 5000.0, out)
    home = _wp(frame, [0.0, 0.0, z, 0.0])
    spec = MissionSpec(name=name, bundle_path=bundle_path, plan_path=plan_path,
                       start=_wp_tuple(frame, start_m), home=home, speed=speed,
                       end_states=frozenset({"COMPLETE"}), max_flight_s=600.0)
    return Prepared(name, spec, frame, {bundle.bundle_id: bundle_path}, None, 2.0)


def measurement_end_index(local_path_m: np.ndarray, center_xy: np.ndarray, radius_m: float) -> int:
    """Index of the last point of the longest run of local-path points inside the measurement
    circle: where the zigzag ends (the legs to and from it only cross the circle)."""
    inside = np.linalg.norm(np.asarray(local_path_m)[:, :2] - np.asarray(center_xy)[:2], axis=1) <= radius_m + 1.0
    best_len, best_end, run_len = 0, len(inside) - 1, 0
    for i, v in enumerate(inside):
        run_len = run_len + 1 if v else 0
        if run_len > best_len:
            best_len, best_end = run_len, i
    return int(best_end)


def _kongsvegen_replan(sc: Any, built: Any, run: Any, out: Path, say: Callable[[str], None],
                       max_cfe: int | None) -> TimedAction:
    """5.7.3 complete case: after the first measurement the GCS holds the aircraft, plans again with
    the GPP from the held pose to a second site and the goal, uploads it (flown at once); after the
    second measurement the ground link is lost and the daemon flies home by itself."""
    from shared.plan import save_plan_file
    from gcs.gpp.pipeline import plan_document, plan_scenario
    from gcs.gpp.scenario import PointSpec, PoseSpec

    frame = built.bundle.frame
    radius = float(sc.measurement.radius_m)
    end1 = measurement_end_index(run.result.local_path, run.result.x[-2:], radius)

    def replan(pose: dict[str, Any]) -> tuple[Path, list[TimedAction], dict[str, Any]]:
        p = frame.map_from_lla(pose["lat_deg"], pose["lon_deg"], pose["alt_amsl_m"])[0]
        start = PoseSpec(float(pose["alt_amsl_m"]), float(pose["heading_deg"]) % 360.0,
                         x_m=float(p[0]), y_m=float(p[1]))
        sx, sy = KONGSVEGEN_SITE2_M
        pol = replace(sc.pollution, center=PointSpec(sc.pollution.center.alt_amsl_m, x_m=sx, y_m=sy))
        sc2 = replace(sc, start=start, pollution=pol, id=sc.id)
        # one re-plan, counted like the first plan: a re-plan that fails its MIL validation ends
        # the run as a failure (never retried with another seed)
        seed2 = run.result.seed + 100
        run2 = plan_scenario(sc2, seed=seed2, built=built, max_cfe=max_cfe)
        m2 = run2.mil
        if m2 is None or not m2.passed:
            raise RunError(f"the GPP re-plan of the second measurement (seed {seed2}) failed its MIL "
                           f"validation: {m2}")
        path = save_plan_file(plan_document(run2), out / "kongsvegen_replan.plan.json")
        say(f"GPP re-plan: CT {run2.result.ct_s:.1f} s, LEN {m2.len_m / 1e3:.1f} km, MIL FT {m2.ft_s:.0f} s")
        end2 = measurement_end_index(run2.result.local_path, run2.result.x[-2:], radius)
        follow = [TimedAction(math.inf, "link_loss", at_seq=end2 + 1,
                              label="ground link lost after the second measurement")]
        # eq. (5.11) is linear in s_m: the re-plan's bound at the complete case's s_m 3.0
        bound2 = m2.ft_bound_s * KONGSVEGEN_FULL_S_M / sc.success.ft_safety_factor
        return path, follow, {"gpp_ct_s": run2.result.ct_s, "gpp_len_m": m2.len_m,
                              "gpp_ft_bound_s": bound2, "gpp_mil_ft_s": m2.ft_s}

    return TimedAction(math.inf, "gpp_replan", at_seq=end1 + 1, callback=replan,
                       label="global re-plan after the first measurement (5.7.3)")
