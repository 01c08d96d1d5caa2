"""Values the mission core consumes and produces: vehicle state, events, actions, missions.

All frozen dataclasses, no I/O. Positions are `shared.plan` WGS84 points (AMSL metres).
"""

from __future__ import annotations

import enum
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from shared.plan import Command, GeoPoint, Plan, Pose, Reply, Waypoint, canonical_json
from shared.planning import PlannerStatus
from onboard.core.link import LinkState


class MissionState(enum.Enum):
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


AIRBORNE = frozenset({MissionState.MISSION, MissionState.REPLANNING, MissionState.GOTO,
                      MissionState.RTH_PLANNING, MissionState.RTH, MissionState.HOME, MissionState.HOLD,
                      MissionState.COMPLETE, MissionState.NAIVE_RTL})


class PlanKind(enum.Enum):
    REPLAN = "REPLAN"   # to the next reachable global waypoint, then the rest of the plan
    RTH = "RTH"         # to the home / landing approach pose
    GOTO = "GOTO"       # to an operator target, then loiter


class MissionKind(enum.Enum):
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

    def is_free(self, point: GeoPoint | Waypoint) -> bool: ...

    def min_safe_alt_m(self, point: GeoPoint | Pose) -> float:
        """The lowest safe altitude AMSL above ``point`` (terrain + vertical margin)."""


@dataclass(frozen=True)
class Mission:
    """A list of points the autopilot flies (MISSION_ITEM_INT, AMSL) and where it came from."""

    kind: MissionKind
    points: tuple[GeoPoint, ...]
    plan_id: str

    @property
    def mission_id(self) -> str:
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


# ---------------------------------------------------------------------------------------- events
@dataclass(frozen=True)
class PlanReceived:
    plan: Plan


@dataclass(frozen=True)
class MapUpdated:
    bundle_id: str
    checksum: str
    checker: PathChecker = field(compare=False)


@dataclass(frozen=True)
class LinkChanged:
    state: LinkState


@dataclass(frozen=True)
class Telemetry:
    vehicle: VehicleState


@dataclass(frozen=True)
class CommandReceived:
    command: Command


@dataclass(frozen=True)
class PlannerResult:
    request_id: int
    status: PlannerStatus               # shared.planning: EXACT, APPROXIMATE, TIMEOUT, INVALID_GOAL, ...
    path: tuple[GeoPoint, ...] = ()
    reason: str = ""


@dataclass(frozen=True)
class ActionDone:
    action_id: int
    ok: bool
    reason: str = ""


@dataclass(frozen=True)
class Tick:
    pass


Event = PlanReceived | MapUpdated | LinkChanged | Telemetry | CommandReceived | PlannerResult | ActionDone | Tick


# --------------------------------------------------------------------------------------- actions
@dataclass(frozen=True)
class UploadMission:
    """Upload ``mission`` (replacing the current one) and, if ``start``, fly it from item 0 at once.

    With ``start`` and an aircraft already in AUTO the swap has no gap: the autopilot keeps flying
    towards the first item (the pose a few seconds ahead) of the new list.
    """

    action_id: int
    mission: Mission
    start: bool
    current_seq: int = 0


@dataclass(frozen=True)
class EnsureMission:
    """After a restart: keep the autopilot's mission if it equals ``mission``, else upload it."""

    action_id: int
    mission: Mission
    current_seq: int
    start: bool


@dataclass(frozen=True)
class StartMission:
    action_id: int


@dataclass(frozen=True)
class HoldPosition:
    """Loiter here at ``alt_amsl_m`` (a safe altitude above the terrain under the aircraft)."""

    action_id: int
    alt_amsl_m: float | None


@dataclass(frozen=True)
class NaiveRtl:
    """The autopilot's own return to launch: straight line, not terrain aware. Last resort only."""

    action_id: int


@dataclass(frozen=True)
class RequestPlanning:
    request_id: int
    kind: PlanKind
    start: Waypoint
    goal: Waypoint
    budget_s: float


@dataclass(frozen=True)
class CancelPlanning:
    request_id: int


@dataclass(frozen=True)
class Persist:
    snapshot: dict[str, Any]


AutopilotAction = UploadMission | EnsureMission | StartMission | HoldPosition | NaiveRtl
Action = AutopilotAction | RequestPlanning | CancelPlanning | Persist


@dataclass(frozen=True)
class Transition:
    t_mono_ns: int
    from_state: MissionState
    to_state: MissionState
    cause: str
    reason: str


@dataclass(frozen=True)
class Step:
    """What one event produced: actions to execute, an optional reply, the transitions made."""

    actions: tuple[Action, ...] = ()
    reply: Reply | None = None
    transitions: tuple[Transition, ...] = ()
