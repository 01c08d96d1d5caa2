"""Values the mission core consumes and produces: vehicle state, events, actions, missions.

All frozen dataclasses, no I/O. Positions are `shared.plan` WGS84 points (AMSL metres); times are
monotonic nanoseconds (``t_mono_ns``).
"""

from __future__ import annotations

import enum
import functools
import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from shared.plan import Command, GeoPoint, Plan, Pose, Reply, Waypoint, canonical_json
from shared.planning import PlannerStatus
from onboard.core.link import LinkState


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


AIRBORNE = frozenset({MissionState.MISSION, MissionState.REPLANNING, MissionState.GOTO,
                      MissionState.RTH_PLANNING, MissionState.RTH, MissionState.HOME, MissionState.HOLD,
                      MissionState.COMPLETE, MissionState.NAIVE_RTL})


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
    autopilot_restarts: int = 0        # reboots the adapter saw (its boot time went back), however brief


# ---------------------------------------------------------------------------------------- events
@dataclass(frozen=True)
class PlanReceived:
    """A verified plan from the GCS (answered with a `Reply`)."""

    plan: Plan


@dataclass(frozen=True)
class MapUpdated:
    """A map bundle became current; ``checker`` answers obstacle questions on it."""

    bundle_id: str
    checksum: str
    checker: PathChecker = field(compare=False)


@dataclass(frozen=True)
class LinkChanged:
    """The GCS link monitor changed state (`onboard.core.link`)."""

    state: LinkState


@dataclass(frozen=True)
class Telemetry:
    """The autopilot adapter's latest report."""

    vehicle: VehicleState


@dataclass(frozen=True)
class CommandReceived:
    """A verified operator command (answered with a `Reply`)."""

    command: Command


@dataclass(frozen=True)
class PlannerResult:
    """The planner's answer to `RequestPlanning` ``request_id``."""

    request_id: int
    status: PlannerStatus               # shared.planning: EXACT, APPROXIMATE, TIMEOUT, INVALID_GOAL, ...
    path: tuple[GeoPoint, ...] = ()
    reason: str = ""


@dataclass(frozen=True)
class ActionDone:
    """An autopilot action finished: ``ok``, or failed with ``reason``; a `DownloadMission` carries
    the mission on board as ``downloaded`` (() when there is none or it is not a list of waypoints)."""

    action_id: int
    ok: bool
    reason: str = ""
    downloaded: tuple[GeoPoint, ...] | None = None


@dataclass(frozen=True)
class Tick:
    """Time passed (about every 0.2 s): retries and periodic re-planning fall due."""

    pass


Event = PlanReceived | MapUpdated | LinkChanged | Telemetry | CommandReceived | PlannerResult | ActionDone | Tick


# --------------------------------------------------------------------------------------- actions
@dataclass(frozen=True)
class UploadMission:
    """Upload ``mission`` (replacing the current one), make ``current_seq`` the current item and,
    if ``start``, fly it at once. The core chooses ``current_seq``; the adapter sets it as given.

    With ``start`` and an aircraft already in AUTO the swap has no gap: the autopilot keeps flying
    towards item ``current_seq`` (the first one still ahead) of the new list.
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
class DownloadMission:
    """Read the mission on the autopilot (the answer is `ActionDone.downloaded`)."""

    action_id: int


@dataclass(frozen=True)
class StartMission:
    """Continue the uploaded mission from the autopilot's current item (AUTO.MISSION)."""

    action_id: int


@dataclass(frozen=True)
class SetCurrentItem:
    """Make ``seq`` the current item of the mission on the autopilot (MISSION_SET_CURRENT)."""

    action_id: int
    seq: int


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
    """Plan ``kind`` from ``start`` to ``goal`` within ``budget_s`` (wall seconds); newer requests supersede it."""

    request_id: int
    kind: PlanKind
    start: Waypoint
    goal: Waypoint
    budget_s: float


@dataclass(frozen=True)
class CancelPlanning:
    """The core no longer wants the result of request ``request_id``."""

    request_id: int


@dataclass(frozen=True)
class Persist:
    """Write ``snapshot`` (`snapshot.Snapshot.to_dict`) to disk, latest wins."""

    snapshot: dict[str, Any]


AutopilotAction = (UploadMission | EnsureMission | DownloadMission | StartMission | SetCurrentItem | HoldPosition
                   | NaiveRtl)
Action = AutopilotAction | RequestPlanning | CancelPlanning | Persist


@dataclass(frozen=True)
class Transition:
    """One change of `MissionState` and why (``cause``: the event kind, ``reason``: for the operator)."""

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
