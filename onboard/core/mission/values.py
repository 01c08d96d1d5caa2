"""The values the mission core's events and actions carry: the mission state, what a plan or
mission is for, the map's checks, the mission itself and the vehicle as the autopilot reports it.

All frozen (or enums / a protocol), no I/O; `model` re-exports them with the events and actions.
Positions are `shared.plan` WGS84 points (AMSL metres).
"""

from __future__ import annotations

import enum
import functools
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from shared.plan import GeoPoint, Plan, Pose, Waypoint, canonical_json


class MissionState(enum.Enum):
    """The mission state (`transitions` says what each reacts to)."""

    IDLE = "IDLE"                  # no plan
    READY = "READY"                # plan accepted and uploaded, waiting for "start"
    MISSION = "MISSION"            # flying the (possibly re-planned) plan
    REPLANNING = "REPLANNING"      # flying the mission while the LPP plans a detour / new goal
    GOTO = "GOTO"                  # flying a planned path to an operator target (then loiter)
    RTH_PLANNING = "RTH_PLANNING"  # planning the safe return home (still flying)
    RTH = "RTH"                    # flying the planned return path
    HOME = "HOME"                  # loitering at the end of the return path
    HOLD = "HOLD"                  # loitering (operator hold, or planner failure with retry)
    COMPLETE = "COMPLETE"          # mission flown to its end (autopilot loiters at the last item)
    NAIVE_RTL = "NAIVE_RTL"        # last resort: the autopilot's own straight-line RTL
    STOOD_DOWN = "STOOD_DOWN"      # the autopilot changed mode on its own (failsafe, operator): hands off


AIRBORNE = frozenset({MissionState.MISSION, MissionState.REPLANNING, MissionState.GOTO,
                      MissionState.RTH_PLANNING, MissionState.RTH, MissionState.HOME, MissionState.HOLD,
                      MissionState.COMPLETE, MissionState.NAIVE_RTL, MissionState.STOOD_DOWN})


class PlanKind(enum.Enum):
    """What a planning request is for."""

    REPLAN = "REPLAN"   # to the next reachable global waypoint, then the rest of the plan
    RTH = "RTH"         # to the home / landing approach pose
    GOTO = "GOTO"       # to an operator target, then loiter


class MissionKind(enum.Enum):
    """Where a mission came from: the GCS plan, a local re-plan (+ the rest of the plan), a return home, a goto."""

    PLAN = "PLAN"
    REPLAN = "REPLAN"
    RTH = "RTH"
    GOTO = "GOTO"


class PathChecker(Protocol):
    """Obstacle map + flight envelope checks (thread safe, pure). Built from a map bundle."""

    def check_plan(self, plan: Plan) -> str | None:
        """None when the plan is flyable, else a reason naming the offending field/index."""

    def first_collision(self, points: Sequence[GeoPoint]) -> int | None:
        """Index of the first point whose segment from its predecessor is not free, or None."""

    def is_free(self, point: GeoPoint | Waypoint) -> bool:
        """True when ``point`` is in free space (terrain and no-fly zones with their margins)."""

    def min_safe_alt_m(self, point: GeoPoint | Pose) -> float:
        """The lowest safe altitude AMSL above ``point`` (terrain + vertical margin)."""


@dataclass(frozen=True)
class Mission:
    """A list of points the autopilot flies (MISSION_ITEM_INT, AMSL) and where it came from."""

    kind: MissionKind
    points: tuple[GeoPoint, ...]
    plan_id: str

    @functools.cached_property
    def mission_id(self) -> str:
        """``m-`` + 16 hex digits of the SHA-256 of the canonical JSON of kind, plan and points."""
        return "m-" + hashlib.sha256(canonical_json(self.to_dict(with_id=False))).hexdigest()[:16]

    def to_dict(self, with_id: bool = True) -> dict[str, Any]:
        d: dict[str, Any] = {"kind": self.kind.value, "plan_id": self.plan_id,
                             "points": [p.to_dict() for p in self.points]}
        if with_id:
            d["mission_id"] = self.mission_id
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Mission:
        return cls(MissionKind(d["kind"]), tuple(GeoPoint.from_dict(p, f"mission.points[{i}]")
                                                 for i, p in enumerate(d["points"])), d["plan_id"])


@dataclass(frozen=True)
class VehicleState:
    """What the autopilot adapter reports (NaN-free: ``pose`` None until the first position)."""

    connected: bool = False
    pose: Pose | None = None
    flight_mode: str = "UNKNOWN"
    armed: bool = False
    in_air: bool = False
    mission_current_seq: int = -1
    mission_total: int = 0
    mission_finished: bool = False
    gps_ok: bool = True                   # a 3D fix (GPS_RAW_INT fix_type >= 3)
    autopilot_time_ms: int = -1           # the autopilot's time_boot_ms of its latest attitude (-1: none)
    battery_frac: float | None = None     # remaining charge 0..1 (None: not reported)
    autopilot_text: str = ""              # the autopilot's latest STATUSTEXT of severity WARNING or worse
    autopilot_restarts: int = 0           # reboots the adapter saw (its boot time went back), however brief
