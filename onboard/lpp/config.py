"""Local Path Planner parameters (Tabs. 5.13 and 5.17), declared with their ranges and defaults.

Every numeric field carries its allowed closed range in the dataclass field metadata
(``PlannerConfig.ranges()`` lists them); ``__post_init__`` rejects a value outside it with an
`LppError` naming the field and the value, so a config is valid once constructed.

Thesis parameters and how they map onto OMPL (section 5.6.3, Tab. 5.13; tuning 5.6.4, Tab. 5.17):

- ``goal_bias`` (GB, Tab. 5.13 #5): probability of sampling the goal; 0.3 won Tab. 5.17.
- ``max_connection_distance_m`` (MCD, #7): OMPL's ``range`` (longest tree edge, measured in the
  Owen Dubins-airplane distance). 5.6.4 bounds it below by two full turns (3000 m); Tab. 5.17 picked
  10 km but 5.6.5 then lowered it to 5 km because 10 km produced long detours (Fig. 5.26).
- ``rewire_radius_m`` (ball radius, #2): OMPL's RRT* shrinks its rewiring ball as
  ``r = min(range, r_rrg (log n / n)^(1/d))`` and exposes only the factor of ``r_rrg``; we choose the
  factor so the ball equals ``rewire_radius_m`` at ``n = REWIRE_REFERENCE_VERTICES`` vertices
  (the thesis's mean tree is about 17 vertices, Tab. 5.15), documented in `_ompl_backend`.
- ``goal_tolerance_m`` (#6): the goal threshold of OMPL's ProblemDefinition (Owen distance, m).
- ``waypoint_spacing_m`` (#3): local waypoint step; 100 m after 5.6.5 found 500 m too sparse.
- Max iterations / max vertices (#8, #9) are replaced by the time budget (anytime planning, the
  improvement 5.6.6 asks for): the planner stops on a deadline or a cancel event.

The default planner and its settings are the ones `bench/lpp.py` measured best against the
targets (success 100 %, worst CT <= 1 s with a 1 s budget, NCOL = 0, median LEN within 10 % of a
30 s run); the figures and the tuning history are in `docs/lpp.md`.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from shared.config_reader import FieldReader
from onboard.lpp.errors import LppError


class PlannerName(str, enum.Enum):
    """The planners selectable by name."""

    RRTSTAR = "rrtstar"                      # Karaman & Frazzoli RRT*, the thesis's choice (Tab. 5.16)
    RRT = "rrt"                              # LaValle RRT (Algorithm 5)
    RRTCONNECT = "rrtconnect"                # BiRRT: one RRTConnect solve, its first path
    INFORMED_RRTSTAR = "informed_rrtstar"    # Gammell et al. Informed RRT* (rejection sampling here)
    BITSTAR = "bitstar"                      # Batch Informed Trees
    RRTCONNECT_ANYTIME = "rrtconnect_anytime"  # portfolio in time: RRTConnect restarts, best kept

    @classmethod
    def parse(cls, value: str | PlannerName) -> PlannerName:
        if isinstance(value, PlannerName):
            return value
        try:
            return cls(str(value).strip().lower())
        except ValueError:
            names = ", ".join(p.value for p in cls)
            raise LppError(f"planner: unknown planner name {value!r} (choose one of {names})") from None


_R = FieldReader(LppError, top="planner config")


def _rng(lo: float, hi: float, doc: str) -> Any:
    return {"range": (lo, hi), "doc": doc}


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of one local planning query (immutable, validated on construction)."""

    planner: PlannerName = PlannerName.RRTCONNECT_ANYTIME
    goal_bias: float = field(default=0.3, metadata=_rng(
        0.0, 1.0, "probability of sampling the goal (Tab. 5.13 #5, Tab. 5.17)"))
    max_connection_distance_m: float = field(default=4000.0, metadata=_rng(
        1000.0, 50000.0, "longest tree edge, OMPL range (Tab. 5.13 #7; >= 2 turns, 5.6.4)"))
    rewire_radius_m: float = field(default=1000.0, metadata=_rng(
        50.0, 50000.0, "RRT* rewiring ball at the reference tree size (Tab. 5.13 #2)"))
    goal_tolerance_m: float = field(default=10.0, metadata=_rng(
        0.01, 1000.0, "goal reached when the Owen distance is below this (Tab. 5.13 #6)"))
    waypoint_spacing_m: float = field(default=100.0, metadata=_rng(
        5.0, 2000.0, "spacing of the returned local waypoints (Tab. 5.13 #3, 5.6.5)"))
    verify_step_m: float = field(default=15.0, metadata=_rng(
        1.0, 50.0, "sampling step of the final exact verification of the Dubins path"))
    grid_cell_m: float = field(default=100.0, metadata=_rng(
        10.0, 2000.0, "cell of the conservative floor grid the OMPL validity checker reads"))
    grid_extra_margin_m: float = field(default=20.0, metadata=_rng(
        0.0, 500.0, "extra vertical margin of the floor grid over the obstacle-map margins"))
    z_headroom_m: float = field(default=600.0, metadata=_rng(
        10.0, 10000.0, "samples span min(start, goal) - this .. max(start, goal) + this (m)"))
    post_reserve_s: float = field(default=0.25, metadata=_rng(
        0.0, 60.0, "part of the budget kept for smoothing + verification (at most 40 %)"))
    safety_margin_s: float = field(default=0.07, metadata=_rng(
        0.0, 10.0, "internal deadline = budget - this (at most 10 %): slack for preemption"))
    construct_share: float = field(default=0.4, metadata=_rng(
        0.0, 1.0, "share of the planning time the deterministic constructors may use at most"))
    chunk_s: float = field(default=0.05, metadata=_rng(
        0.001, 10.0, "anytime slice: a candidate path is collected after each slice"))
    long_range_m: float = field(default=10000.0, metadata=_rng(
        1000.0, 50000.0, "rrtconnect_anytime: range of the long-range ramp tree (Tab. 5.17's MCD)"))
    restart_s: float = field(default=0.3, metadata=_rng(
        0.005, 60.0, "rrtconnect_anytime: a restart without a solution is abandoned after this"))
    altitude_clearance_m: float = field(default=20.0, metadata=_rng(
        0.0, 500.0, "profile.fit_altitudes: clearance over terrain + margins it keeps (m): room "
        "for the follower's altitude error (docs/lpp.md)"))
    follow_buffer_m: float = field(default=15.0, metadata=_rng(
        0.0, 500.0, "verified paths stay this much above terrain + margins too, except near the "
        "start and goal: room for the follower's altitude error (m)"))
    max_candidates: int = field(default=8, metadata=_rng(
        1, 1000, "distinct raw paths kept for post-processing, shortest first"))
    ramp_chains: int = field(default=8, metadata=_rng(
        0, 64, "climb.ramp_chains: start -> via -> goal ramps a steep goal needs, tried first"))
    loiter_points: int = field(default=6, metadata=_rng(
        1, 64, "profile.fit_altitudes: route samples tried for a loiter climb, per fit"))
    loiter_sites: int = field(default=4, metadata=_rng(
        0, 64, "climb.LoiterSites: loiter sites off the straight route tried (x 2 sides)"))
    direct_fit: bool = True          # the straight start-goal route fitted (with loiters) first
    simplify_ompl: bool = True       # reduceVertices + collapseCloseVertices (safe ones, ompl.md)
    smooth_algorithm6: bool = True   # Algorithm 6 with exact Dubins checks
    refine_headings: bool = True     # re-choose intermediate headings (postprocess.refine_headings)
    refine_positions: bool = True    # local descent on vertex positions in the remaining reserve
    fit_altitudes: bool = True       # re-profile altitudes over the route (profile.fit_altitudes)
    route_queries: bool = True       # rrtconnect_anytime: planar route trees (RouteQuery) too
    seed: int = field(default=1, metadata=_rng(0, 2**31 - 1, "seed of OMPL's RNG and of restarts"))

    def __post_init__(self) -> None:
        object.__setattr__(self, "planner", PlannerName.parse(self.planner))
        for f in dataclasses.fields(self):       # read by the shared field reader (dotted names)
            value = getattr(self, f.name)
            if f.type == "bool":
                _R.boolean({f.name: value}, f.name, "")
                continue
            if "range" not in f.metadata:
                continue
            lo, hi = f.metadata["range"]
            if isinstance(lo, int) and isinstance(hi, int):      # an integer; 3.0 is accepted as 3
                if isinstance(value, float) and value.is_integer():
                    value = int(value)
                    object.__setattr__(self, f.name, value)
                _R.check_integer(value, f.name, lo=lo, hi=hi)
            else:
                _R.check_number(value, f.name, lo=lo, hi=hi)

    @classmethod
    def ranges(cls) -> dict[str, tuple[float, float, Any, str]]:
        """``name -> (low, high, default, description)`` of every ranged parameter."""
        out: dict[str, tuple[float, float, Any, str]] = {}
        for f in dataclasses.fields(cls):
            if "range" in f.metadata:
                lo, hi = f.metadata["range"]
                out[f.name] = (lo, hi, f.default, f.metadata["doc"])
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> PlannerConfig:
        """Build from a YAML/JSON mapping; an unknown key raises naming it."""
        d = _R.section(data, "", {f.name for f in dataclasses.fields(cls)})
        return cls(**dict(d))

    def replace(self, **changes: Any) -> PlannerConfig:
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["planner"] = self.planner.value
        return d
