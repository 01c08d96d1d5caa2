"""Values the mission core consumes and produces: events, actions, the step's result; the
mission state, missions and the vehicle state (`values`) are re-exported here, so the units
import every value from this one module.

All frozen dataclasses, no I/O. Positions are `shared.plan` WGS84 points (AMSL metres); times are
monotonic nanoseconds (``t_mono_ns``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from shared.plan import Command, GeoPoint, Plan, Reply, Waypoint
from shared.planning import PlannerStatus
from onboard.core.link import LinkState
from onboard.core.mission.values import (AIRBORNE, Mission, MissionKind, MissionState, PathChecker,  # re-exported
                                         PlanKind, VehicleState)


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
    """An autopilot action finished: ``ok``, or failed with ``reason``; ``autopilot_mode``: it was
    not carried out because the autopilot is in that mode, not set by the daemon (stand down); a
    `DownloadMission` carries the mission on board as ``downloaded`` (() when there is none or it
    is not a list of waypoints)."""

    action_id: int
    ok: bool
    reason: str = ""
    autopilot_mode: str = ""
    downloaded: tuple[GeoPoint, ...] | None = None


@dataclass(frozen=True)
class AutopilotParams:
    """Parameter values read from the autopilot (`ReadParams`, or after `SetParams`); ``missing``
    names the ones it does not have."""

    values: tuple[tuple[str, float], ...]
    missing: tuple[str, ...] = ()


@dataclass(frozen=True)
class MapRejected:
    """A map bundle from the ground was refused (the operator is told why)."""

    bundle_id: str
    reason: str


@dataclass(frozen=True)
class Tick:
    """Time passed (about every 0.2 s): retries and periodic re-planning fall due."""

    pass


Event = (PlanReceived | MapUpdated | LinkChanged | Telemetry | CommandReceived | PlannerResult | ActionDone | Tick
         | AutopilotParams | MapRejected)


# --------------------------------------------------------------------------------------- actions
@dataclass(frozen=True)
class UploadMission:
    """Upload ``mission`` (replacing the current one), make ``current_seq`` the current item and,
    if ``start``, fly it at once. The core chooses ``current_seq``; the adapter sets it as given.

    With ``start`` and an aircraft already in AUTO the swap has no gap: the autopilot keeps flying
    towards item ``current_seq`` (the first one still ahead) of the new list.
    ``expect_mode`` (on every mode-changing action): the flight mode the core saw when it decided;
    the adapter does not change the mode when the autopilot has meanwhile switched to another one
    on its own (None: take over whatever the mode, an operator's explicit command).
    """

    action_id: int
    mission: Mission
    start: bool
    current_seq: int = 0
    expect_mode: str | None = None
    first_part: int = 0     # > 0 with ``start``: its first items flown first, then all (`standby`)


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
    """Fly the uploaded mission from item ``seq`` (set explicitly first: PX4 does not fly a
    finished mission again on entering Mission mode), AUTO.MISSION."""

    action_id: int
    seq: int = 0
    expect_mode: str | None = None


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
    expect_mode: str | None = None


@dataclass(frozen=True)
class NaiveRtl:
    """The autopilot's own return to launch: straight line, not terrain aware. Last resort only."""

    action_id: int
    expect_mode: str | None = None


@dataclass(frozen=True)
class ReadParams:
    """Read these autopilot parameters (answered with `AutopilotParams`)."""

    action_id: int
    names: tuple[str, ...]


@dataclass(frozen=True)
class SetParams:
    """Set these autopilot parameters, then read them back (answered with `AutopilotParams`)."""

    action_id: int
    values: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class Notify:
    """Tell the operator (MAVLink STATUSTEXT through the autopilot): ``severity`` is a MAVLink
    MAV_SEVERITY name (``INFO``, ``NOTICE``, ``WARNING``, ``CRITICAL``, ...), ``text`` <= 50 characters."""

    severity: str
    text: str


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
                   | NaiveRtl | ReadParams | SetParams)
Action = AutopilotAction | RequestPlanning | CancelPlanning | Persist | Notify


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
