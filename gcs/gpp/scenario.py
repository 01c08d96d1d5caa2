"""Mission scenarios: strict YAML schema -> frozen `Scenario` (4.4.1, Tabs. 5.6, 5.24, 5.27).

A scenario names the map (a saved bundle, or how to build one: box, origin, terrain source,
airspace, wind, pollution), the start and goal poses, the measurement polygon, the kinematic
constraints, the safety margins, the criteria weights and scaling factors, the optimizer and its
settings, and the success criteria. Every key is checked: unknown keys, missing fields, wrong
types and out-of-range values raise `GppError` naming the dotted key and the value. Checks that
need the map (start/goal inside terrain or an NFZ) happen when the problem is built
(`gcs.gpp.problem.build_problem`).

Poses: ``{lat_deg, lon_deg, alt_amsl_m, heading_deg}`` or, for the thesis's tables which give
map-frame metres, ``{x_m, y_m, alt_amsl_m, heading_deg}`` (x east, y north of the map origin);
headings in degrees clockwise from true north. A file may hold ``cases:`` (the 10 cases of
AlgorithmsComparisonGPP): each case overrides ``start``, ``goal`` and ``pollution_center``;
select one with ``NAME:K`` (1-based) or `load_scenario(..., case=K)`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from gcs.gpp.errors import GppError
from shared.bounded import YamlLimits
from shared.config_reader import FieldReader, load_config_yaml
from shared.flight import TWIN_STRATOS, AircraftParams, Envelope

SCENARIO_VERSION = 1
SCENARIO_LIMITS = YamlLimits(max_bytes=4 * 1024 * 1024, max_depth=32, max_nodes=1_000_000, max_aliases=0)
CRITERIA = ("obstacle", "length", "wind", "energy", "pollution")


# ------------------------------------------------------------------------------ value checks
_R = FieldReader(GppError, top="scenario")


# ------------------------------------------------------------------------------ spec types
@dataclass(frozen=True)
class PoseSpec:
    """A pose as written: geographic (lat/lon) or map-frame metres (x/y); altitude AMSL."""

    alt_amsl_m: float
    heading_deg: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    x_m: float | None = None
    y_m: float | None = None

    @classmethod
    def parse(cls, d: Any, where: str) -> PoseSpec:
        if not isinstance(d, dict):
            raise GppError(f"{where}: expected a mapping, got {d!r}")
        geo = "lat_deg" in d or "lon_deg" in d
        if geo:
            _R.section(d, where, required={"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"})
            return cls(_R.number(d, "alt_amsl_m", where, lo=-500, hi=30000),
                       _R.number(d, "heading_deg", where, lo=-360, hi=360),
                       lat_deg=_R.number(d, "lat_deg", where, lo=-90, hi=90),
                       lon_deg=_R.number(d, "lon_deg", where, lo=-180, hi=180))
        _R.section(d, where, required={"x_m", "y_m", "alt_amsl_m", "heading_deg"})
        return cls(_R.number(d, "alt_amsl_m", where, lo=-500, hi=30000),
                   _R.number(d, "heading_deg", where, lo=-360, hi=360),
                   x_m=_R.number(d, "x_m", where), y_m=_R.number(d, "y_m", where))


@dataclass(frozen=True)
class PointSpec:
    """A point (no heading): geographic or map-frame metres."""

    alt_amsl_m: float
    lat_deg: float | None = None
    lon_deg: float | None = None
    x_m: float | None = None
    y_m: float | None = None

    @classmethod
    def parse(cls, d: Any, where: str) -> PointSpec:
        if not isinstance(d, dict):
            raise GppError(f"{where}: expected a mapping, got {d!r}")
        if "lat_deg" in d or "lon_deg" in d:
            _R.section(d, where, required={"lat_deg", "lon_deg", "alt_amsl_m"})
            return cls(_R.number(d, "alt_amsl_m", where, lo=-500, hi=30000),
                       lat_deg=_R.number(d, "lat_deg", where, lo=-90, hi=90),
                       lon_deg=_R.number(d, "lon_deg", where, lo=-180, hi=180))
        _R.section(d, where, required={"x_m", "y_m", "alt_amsl_m"})
        return cls(_R.number(d, "alt_amsl_m", where, lo=-500, hi=30000),
                   x_m=_R.number(d, "x_m", where), y_m=_R.number(d, "y_m", where))


@dataclass(frozen=True)
class ZoneSpec:
    id: str
    name: str
    polygon: tuple[tuple[float, float], ...]      # (lat_deg, lon_deg) or (x_m, y_m)
    geographic: bool
    floor_m: float
    ceiling_m: float


@dataclass(frozen=True)
class MapSpec:
    """How to get the map bundle: a saved bundle file, or the recipe to build one."""

    bundle: str | None = None
    box: tuple[float, float, float, float] | None = None        # S, W, N, E degrees
    origin: tuple[float, float, float] | None = None            # lat, lon, alt AMSL
    terrain_source: str = "synthetic"          # "srtm" | "synthetic" | "synthetic_everest"
    terrain_spacing_m: float = 90.0
    terrain_seed: int = 1
    airspace_geojson: str | None = None
    zones: tuple[ZoneSpec, ...] = ()
    wind_model: str = "none"                                    # none | constant | synthetic
    wind_enu_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wind_speed_mps: float = 0.0
    wind_seed: int = 1
    wind_duration_s: float = 12 * 3600.0
    base_dir: str = "."


@dataclass(frozen=True)
class PollutionSpec:
    """Explicit linear pollution model (eq. 3.14): intensity falls by ``rate_per_m`` per metre."""

    center: PointSpec
    rate_per_m: float = 0.005


#: The flight-path limits of the inverted envelope earlier versions shipped (climb 15 deg, descend
#: 2 deg): a scenario that still carries them is rejected (`parse_scenario`).
INVERTED_GAMMA_DEG = (-2.0, 15.0)


@dataclass(frozen=True)
class Kinematics:
    """The scenario's explicit overrides of the aircraft profile (``kinematics:``; Tab. 5.5).

    ``None`` keeps the profile's value (`shared.flight.params.TWIN_STRATOS`: 22 m/s, roll pi/30,
    steepest descent -pi/12, steepest climb pi/90). `params` is the profile the plant, the
    energy model, eq. (5.11) and the MIL validation use; `envelope` the planner's constraints.
    """

    airspeed_mps: float | None = None
    roll_max_deg: float | None = None
    gamma_min_deg: float | None = None     # steepest descent (< 0)
    gamma_max_deg: float | None = None     # steepest climb (> 0)

    def params(self, base: AircraftParams = TWIN_STRATOS) -> AircraftParams:
        """``base`` with the given fields replaced (radians inside the profile)."""
        over: dict[str, float] = {}
        if self.airspeed_mps is not None:
            over["va_cmd_mps"] = self.airspeed_mps
        if self.roll_max_deg is not None:
            over["phi_max_rad"] = math.radians(self.roll_max_deg)
        if self.gamma_min_deg is not None:
            over["gamma_min_rad"] = math.radians(self.gamma_min_deg)
        if self.gamma_max_deg is not None:
            over["gamma_max_rad"] = math.radians(self.gamma_max_deg)
        return replace(base, **over) if over else base

    def envelope(self) -> Envelope:
        """The still-air planner envelope of `params` (R = v_a^2 / (g tan phi_max), 469.6 m)."""
        return self.params().envelope()


@dataclass(frozen=True)
class Margins:
    horizontal_m: float = 100.0
    vertical_m: float = 100.0
    # Added to the margins while planning (not in the MIL check): the simulated L1 follower
    # stays within ~50 m of the planned path with the wind-safe turn radius, so a plan that
    # keeps this much more away from obstacles validates with NCOL = 0 (choice: 60 m
    # horizontal, 20 m vertical; a start or goal inside the buffer would make every plan collide,
    # so scenarios whose poses sit just above an NFZ set the vertical buffer to 0).
    planning_buffer_h_m: float = 60.0
    planning_buffer_v_m: float = 20.0


@dataclass(frozen=True)
class MeasurementSpec:
    radius_m: float
    vertices: int
    alt_amsl_m: float
    lane_spacing_m: float
    lane_heading_deg: float = 90.0


@dataclass(frozen=True)
class DecisionSpec:
    """Bounds Omega of the decision vector (eq. 4.5)."""

    max_waypoints_start: int = 3
    max_waypoints_goal: int = 3
    alt_min_m: float = 0.0
    alt_max_m: float = 5000.0
    box_margin_m: float = 500.0


@dataclass(frozen=True)
class CriteriaSpec:
    weights: dict[str, float]
    scaling: dict[str, float]
    sample_step_m: float = 100.0
    energy_wind_aware: bool = True
    t0_s: float = 0.0


#: The default optimizer: ``pso_pockets`` (a global PSO swarm, then PSO swarms in the best
#: measurement-polygon pocket) has the lowest median COST in our reproduction of 5.5.2 and NCOL = 0
#: in every run (bench/gpp.py has the figures, docs/gpp-design.md why); of the thesis's
#: algorithms PSO is best, ACO_R (the thesis's choice, first in the Tab. 5.11 grading thanks to
#: its CT/CFE) stalls in local optima with the Tab. 5.7 settings. Kept here, the lightest module
#: that needs it (no optimizer imports): the scenario's default, `gcs.gpp.planner` and
#: bench/gpp.py take it from here.
DEFAULT_ALGORITHM = "pso_pockets"


@dataclass(frozen=True)
class OptimizerSpec:
    algorithm: str = DEFAULT_ALGORITHM
    seed: int = 1
    max_cfe: int | None = None
    timeout_s: float | None = None
    settings: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: spacing of the plan's local waypoints (5.6.4: 100 m); a long mission samples coarser so that
    #: its plan fits the autopilot's mission store (the SIL's holds 1000 items)
    local_path_step_m: float = 100.0


@dataclass(frozen=True)
class SuccessSpec:
    ft_safety_factor: float = 2.5          # s_m of eq. (5.11)
    ft_max_s: float | None = None          # an explicit bound overrides eq. (5.11)


@dataclass(frozen=True)
class CaseSpec:
    id: str
    start: PoseSpec
    goal: PoseSpec
    pollution_center: PointSpec


@dataclass(frozen=True)
class Scenario:
    id: str
    description: str
    map: MapSpec
    start: PoseSpec
    goal: PoseSpec
    measurement: MeasurementSpec
    pollution: PollutionSpec
    kinematics: Kinematics
    margins: Margins
    decision: DecisionSpec
    criteria: CriteriaSpec
    optimizer: OptimizerSpec
    success: SuccessSpec
    cases: tuple[CaseSpec, ...] = ()
    case: int | None = None
    source: str = ""

    def with_case(self, k: int) -> Scenario:
        """The scenario with case ``k`` (1-based) applied."""
        if not self.cases:
            raise GppError(f"case: {k!r} given but scenario {self.id!r} has no cases")
        if not 1 <= k <= len(self.cases):
            raise GppError(f"case: {k!r} is not in [1, {len(self.cases)}]")
        c = self.cases[k - 1]
        return replace(self, start=c.start, goal=c.goal,
                       pollution=replace(self.pollution, center=c.pollution_center), case=k)

    @property
    def full_id(self) -> str:
        return self.id if self.case is None else f"{self.id}:{self.case}"


# ------------------------------------------------------------------------------ parsing
_TOP_REQ = {"version", "id", "map", "start", "goal", "measurement", "pollution", "criteria"}
_TOP_OPT = {"description", "kinematics", "margins", "decision", "optimizer", "success", "cases"}


def _parse_map(d: Any, base_dir: str) -> MapSpec:
    w = "map"
    if isinstance(d, dict) and "bundle" in d:
        _R.section(d, w, required={"bundle"})
        return MapSpec(bundle=_R.string(d, "bundle", w), base_dir=base_dir)
    d = _R.section(d, w, {"airspace", "wind"}, required={"box", "origin", "terrain"})
    b = _R.section(d["box"], "map.box", required={"south_deg", "west_deg", "north_deg", "east_deg"})
    box = tuple(_R.number(b, k, "map.box", lo=-180, hi=180)
                for k in ("south_deg", "west_deg", "north_deg", "east_deg"))
    if not (box[0] < box[2]):
        raise GppError(f"map.box.north_deg: {box[2]!r} must exceed south_deg {box[0]!r}")
    if not (box[1] < box[3]):
        raise GppError(f"map.box.east_deg: {box[3]!r} must exceed west_deg {box[1]!r}")
    o = _R.section(d["origin"], "map.origin", required={"lat_deg", "lon_deg", "alt_m"})
    origin = (_R.number(o, "lat_deg", "map.origin", lo=-90, hi=90),
              _R.number(o, "lon_deg", "map.origin", lo=-180, hi=180),
              _R.number(o, "alt_m", "map.origin", lo=-500, hi=9000))
    t = _R.section(d["terrain"], "map.terrain", {"spacing_m", "seed"}, required={"source"})
    src = _R.string(t, "source", "map.terrain", choices=("srtm", "synthetic", "synthetic_everest"))
    spacing = _R.number(t, "spacing_m", "map.terrain", lo=10, hi=5000, default=90.0)
    tseed = _R.integer(t, "seed", "map.terrain", lo=0, default=1)
    geojson = None
    zones: list[ZoneSpec] = []
    if "airspace" in d:
        a = _R.section(d["airspace"], "map.airspace", {"geojson", "zones"})
        if "geojson" in a:
            geojson = _R.string(a, "geojson", "map.airspace")
        for i, z in enumerate(a.get("zones", []) or []):
            zw = f"map.airspace.zones[{i}]"
            geo = isinstance(z, dict) and "polygon_deg" in z
            key = "polygon_deg" if geo else "polygon_m"
            z = _R.section(z, zw, {"name"}, required={"id", key, "floor_m", "ceiling_m"})
            poly = z[key]
            if not isinstance(poly, list) or len(poly) < 3 or not all(
                    isinstance(p, list) and len(p) == 2 and all(
                        isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
                    for p in poly):
                raise GppError(f"{zw}.{key}: {poly!r} must be a list of >= 3 [a, b] number pairs")
            floor = _R.number(z, "floor_m", zw, lo=-500, hi=30000)
            ceiling = _R.number(z, "ceiling_m", zw, lo=-500, hi=30000)
            if ceiling <= floor:
                raise GppError(f"{zw}.ceiling_m: {ceiling!r} must exceed floor_m {floor!r}")
            zid = _R.string(z, "id", zw)
            zones.append(ZoneSpec(zid, str(z.get("name", zid)),
                                  tuple((float(p[0]), float(p[1])) for p in poly), geo, floor, ceiling))
    wind_model, vec, speed, wseed, wdur = "none", (0.0, 0.0, 0.0), 0.0, 1, 12 * 3600.0
    if "wind" in d:
        wd = d["wind"]
        ww = "map.wind"
        model = _R.string(wd if isinstance(wd, dict) else {}, "model", ww, choices=("none", "constant", "synthetic"))
        if model == "constant":
            wd = _R.section(wd, ww, {"speed_mps", "from_deg", "enu_mps"}, required={"model"})
            if "enu_mps" in wd:
                e = wd["enu_mps"]
                if not (isinstance(e, list) and len(e) == 3 and all(
                        isinstance(c, (int, float)) and not isinstance(c, bool) for c in e)):
                    raise GppError(f"{ww}.enu_mps: {e!r} must be [east, north, up] m/s")
                vec = (float(e[0]), float(e[1]), float(e[2]))
            else:
                sp = _R.number(wd, "speed_mps", ww, lo=0, hi=60)
                fr = math.radians(_R.number(wd, "from_deg", ww, lo=-360, hi=360))
                # meteorological "from" -> the vector the air moves towards
                vec = (-sp * math.sin(fr), -sp * math.cos(fr), 0.0)
        elif model == "synthetic":
            wd = _R.section(wd, ww, {"seed", "duration_s"}, required={"model", "speed_mps"})
            speed = _R.number(wd, "speed_mps", ww, lo=0, hi=60)
            wseed = _R.integer(wd, "seed", ww, lo=0, default=1)
            wdur = _R.number(wd, "duration_s", ww, lo=60, hi=7 * 86400, default=12 * 3600.0)
        else:
            _R.section(wd, ww, required={"model"})
        wind_model = model
    return MapSpec(box=box, origin=origin, terrain_source=src, terrain_spacing_m=spacing,  # type: ignore[arg-type]
                   terrain_seed=tseed, airspace_geojson=geojson, zones=tuple(zones),
                   wind_model=wind_model, wind_enu_mps=vec, wind_speed_mps=speed, wind_seed=wseed,
                   wind_duration_s=wdur, base_dir=base_dir)


def _parse_criteria(d: Any) -> CriteriaSpec:
    d = _R.section(d, "criteria", {"sample_step_m", "energy_wind_aware", "t0_s"}, required={"weights", "scaling"})
    wts = _R.section(d["weights"], "criteria.weights", set(CRITERIA))
    weights = {k: _R.number(wts, k, "criteria.weights", lo=0, default=0.0) for k in CRITERIA}
    if "obstacle" not in wts:
        raise GppError("criteria.weights.obstacle: missing required key (obstacle avoidance is "
                       "required, Tab. 4.1)")
    if weights["obstacle"] <= 0:
        raise GppError(f"criteria.weights.obstacle: {weights['obstacle']!r} must be > 0 "
                       "(obstacle avoidance is required, Tab. 4.1)")
    if all(v == 0 for v in weights.values()):
        raise GppError(f"criteria.weights: {weights!r} are all zero")
    sc = _R.section(d["scaling"], "criteria.scaling", set(CRITERIA))
    scaling = {k: _R.number(sc, k, "criteria.scaling", gt=0, default=1.0) for k in CRITERIA}
    return CriteriaSpec(weights=weights, scaling=scaling,
                        sample_step_m=_R.number(d, "sample_step_m", "criteria", lo=5, hi=2000, default=100.0),
                        energy_wind_aware=_R.boolean(d, "energy_wind_aware", "criteria", default=True),
                        t0_s=_R.number(d, "t0_s", "criteria", lo=0, default=0.0))


def _parse_kinematics(d: Any, source: str) -> Kinematics:
    w = "kinematics"
    k = _R.section(d, w, {"airspeed_mps", "roll_max_deg", "gamma_min_deg", "gamma_max_deg"})

    def opt(key: str, lo: float, hi: float) -> float | None:
        return _R.number(k, key, w, lo=lo, hi=hi) if key in k else None

    kin = Kinematics(opt("airspeed_mps", 5, 100), opt("roll_max_deg", 0.5, 60),
                     opt("gamma_min_deg", -45, -0.1), opt("gamma_max_deg", 0.1, 45))
    p = kin.params()
    pair = (round(math.degrees(p.gamma_min_rad), 9), round(math.degrees(p.gamma_max_rad), 9))
    if pair == INVERTED_GAMMA_DEG:
        raise GppError(
            f"{source}: kinematics.gamma_min_deg / gamma_max_deg: (-2, 15) is the inverted Twin "
            "Stratos envelope (climb at 15 deg, descend at 2 deg); the aircraft climbs at most 2 deg "
            "and descends at most 15 deg (Tab. 5.3 / 5.13): gamma_min_deg is the steepest descent "
            "and gamma_max_deg the steepest climb, so write (-15, 2), or leave both out to use the "
            "aircraft profile")
    return kin


def parse_scenario(doc: Any, source: str = "<scenario>", base_dir: str = ".") -> Scenario:
    """A `Scenario` from a parsed YAML document; strict (see the module doc)."""
    d = _R.section(doc, "scenario", _TOP_OPT, required=_TOP_REQ)
    ver = _R.integer(d, "version", "scenario", lo=1)
    if ver != SCENARIO_VERSION:
        raise GppError(f"scenario.version: {ver!r} is not supported (expected {SCENARIO_VERSION})")
    sid = _R.string(d, "id", "scenario")
    kin = _parse_kinematics(d.get("kinematics", {}) or {}, source)
    m = _R.section(d.get("margins", {}) or {}, "margins",
                   {"horizontal_m", "vertical_m", "planning_buffer_h_m", "planning_buffer_v_m"})
    margins = Margins(_R.number(m, "horizontal_m", "margins", lo=0, hi=10000, default=100.0),
                      _R.number(m, "vertical_m", "margins", lo=0, hi=10000, default=100.0),
                      _R.number(m, "planning_buffer_h_m", "margins", lo=0, hi=5000, default=60.0),
                      _R.number(m, "planning_buffer_v_m", "margins", lo=0, hi=5000, default=20.0))
    ms = _R.section(d["measurement"], "measurement", {"lane_heading_deg"},
                    required={"radius_m", "vertices", "alt_amsl_m", "lane_spacing_m"})
    meas = MeasurementSpec(_R.number(ms, "radius_m", "measurement", gt=0, hi=100000),
                           _R.integer(ms, "vertices", "measurement", lo=3, hi=64),
                           _R.number(ms, "alt_amsl_m", "measurement", lo=-500, hi=30000),
                           _R.number(ms, "lane_spacing_m", "measurement", gt=0, hi=50000),
                           _R.number(ms, "lane_heading_deg", "measurement", lo=-360, hi=360, default=90.0))
    p = _R.section(d["pollution"], "pollution", {"rate_per_m"}, required={"center"})
    poll = PollutionSpec(PointSpec.parse(p["center"], "pollution.center"),
                         _R.number(p, "rate_per_m", "pollution", gt=0, default=0.005))
    dv = _R.section(d.get("decision", {}) or {}, "decision",
                    {"max_waypoints_start", "max_waypoints_goal", "alt_min_m", "alt_max_m", "box_margin_m"})
    dec = DecisionSpec(_R.integer(dv, "max_waypoints_start", "decision", lo=0, hi=10, default=3),
                       _R.integer(dv, "max_waypoints_goal", "decision", lo=0, hi=10, default=3),
                       _R.number(dv, "alt_min_m", "decision", lo=-500, hi=30000, default=0.0),
                       _R.number(dv, "alt_max_m", "decision", lo=-500, hi=30000, default=5000.0),
                       _R.number(dv, "box_margin_m", "decision", lo=0, hi=50000, default=500.0))
    if dec.alt_max_m <= dec.alt_min_m:
        raise GppError(f"decision.alt_max_m: {dec.alt_max_m!r} must exceed alt_min_m {dec.alt_min_m!r}")
    o = _R.section(d.get("optimizer", {}) or {}, "optimizer",
                   {"algorithm", "seed", "max_cfe", "timeout_s", "settings", "local_path_step_m"})
    settings = o.get("settings", {}) or {}
    if not isinstance(settings, dict) or not all(isinstance(v, dict) for v in settings.values()):
        raise GppError(f"optimizer.settings: {settings!r} must map algorithm names to mappings")
    from gcs.gpp.optim import ALGORITHMS, make_optimizer
    for name, over in settings.items():
        make_optimizer(str(name), over)            # validates names and keys now
    opt = OptimizerSpec(_R.string(o, "algorithm", "optimizer", default=DEFAULT_ALGORITHM, choices=ALGORITHMS),
                        _R.integer(o, "seed", "optimizer", lo=0, default=1),
                        _R.integer(o, "max_cfe", "optimizer", lo=1) if "max_cfe" in o else None,
                        _R.number(o, "timeout_s", "optimizer", gt=0) if "timeout_s" in o else None,
                        {str(k): dict(v) for k, v in settings.items()},
                        _R.number(o, "local_path_step_m", "optimizer", lo=10, hi=1000, default=100.0))
    s = _R.section(d.get("success", {}) or {}, "success", {"ft_safety_factor", "ft_max_s"})
    succ = SuccessSpec(_R.number(s, "ft_safety_factor", "success", lo=1, hi=20, default=2.5),
                       _R.number(s, "ft_max_s", "success", gt=0) if "ft_max_s" in s else None)
    cases = []
    raw_cases = d.get("cases", []) or []
    if not isinstance(raw_cases, list):
        raise GppError(f"cases: {raw_cases!r} must be a list")
    for i, c in enumerate(raw_cases):
        cw = f"cases[{i}]"
        c = _R.section(c, cw, required={"id", "start", "goal", "pollution_center"})
        cases.append(CaseSpec(_R.string(c, "id", cw), PoseSpec.parse(c["start"], f"{cw}.start"),
                              PoseSpec.parse(c["goal"], f"{cw}.goal"),
                              PointSpec.parse(c["pollution_center"], f"{cw}.pollution_center")))
    return Scenario(id=sid, description=str(d.get("description", "")),
                    map=_parse_map(d["map"], base_dir), start=PoseSpec.parse(d["start"], "start"),
                    goal=PoseSpec.parse(d["goal"], "goal"), measurement=meas, pollution=poll,
                    kinematics=kin, margins=margins, decision=dec,
                    criteria=_parse_criteria(d["criteria"]), optimizer=opt, success=succ,
                    cases=tuple(cases), source=source)


# ------------------------------------------------------------------------------ shipped files
def _shipped_dir() -> Path:
    return Path(str(resources.files("gcs.scenarios")))


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario names -> YAML paths (package data of `gcs.scenarios`)."""
    return {p.stem: p for p in sorted(_shipped_dir().glob("*.yaml"))}


def resolve_scenario_path(name_or_path: str) -> tuple[Path, int | None]:
    """``NAME[:K]`` (shipped) or ``PATH[:K]`` -> (path, case)."""
    case: int | None = None
    text = name_or_path
    head, sep, tail = text.rpartition(":")
    if sep and tail.isdigit() and head:
        text, case = head, int(tail)
    ships = shipped_scenarios()
    if text in ships:
        return ships[text], case
    p = Path(text)
    if p.is_file():
        return p, case
    raise GppError(f"scenario: {name_or_path!r} is neither a shipped scenario "
                   f"({', '.join(ships)}) nor a file")


def load_scenario(name_or_path: str, case: int | None = None) -> Scenario:
    """Load and validate a shipped scenario (``zywiec``, ``algorithms_comparison:3``) or a file."""
    path, c = resolve_scenario_path(name_or_path)
    # bounded: size, no aliases (billion laughs), no key given twice, depth, finite numbers
    doc = load_config_yaml(path, GppError, SCENARIO_LIMITS, what=f"scenario {str(path)!r}")
    shipped = path.parent == _shipped_dir()
    sc = parse_scenario(doc, source=path.stem if shipped else str(path.resolve()),
                        base_dir=str(path.parent))
    k = case if case is not None else c
    if k is None and sc.cases:
        k = 1
    return sc.with_case(k) if k is not None else sc
