"""`MissionStatus`: the frozen status the mission core publishes after every step.

It is the only view of the core that other tasks read (telemetry, the ground station's status,
systemd's STATUS= line); the core's own fields belong to the task that steps it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from shared.plan import Waypoint
from shared.planning import PlannerStatus
from onboard.core.link import LinkState
from onboard.core.mission.faults import with_faults
from onboard.core.mission.model import Mission, MissionKind, MissionState, PlanKind, VehicleState

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore


@dataclass(frozen=True)
class MissionStatus:
    """What the mission core knew and decided as of its last step (``t_mono_ns``)."""

    t_mono_ns: int
    state: MissionState
    reason: str
    vehicle: VehicleState                 # the autopilot's last report
    link: LinkState                       # the GCS link as the core last heard it
    plan_id: str                          # the active plan ("" before one is accepted)
    plan_version: int
    mission: Mission | None               # what the autopilot flies (or will get)
    current_seq: int                      # the mission item being flown to (-1: none)
    goal: Waypoint | None                 # the goal being planned to, else the next global waypoint
    planning: PlanKind | None             # the kind of the running planning request
    last_planner_status: PlannerStatus | None   # of the last planner result judged (None before one)
    map_bundle_id: str
    mission_map_bundle_id: str = ""       # the map active when `mission` was made ("": not known)

    @property
    def mission_kind(self) -> MissionKind | None:
        return None if self.mission is None else self.mission.kind

    @property
    def mission_id(self) -> str:
        return "" if self.mission is None else self.mission.mission_id


def status_of(core: MissionCore) -> MissionStatus:
    """The status of ``core`` now (built by the core at the end of every step)."""
    run = core.policy.running
    goal = run.request.goal if run is not None else core.tracker.ahead(core.current_seq)
    plan = core.plan
    return MissionStatus(core.now_ns, core.state, with_faults(core, core.reason), core.vehicle, core.link,
                         plan.plan_id if plan else "", plan.version if plan else 0, core.mission, core.current_seq,
                         goal, run.request.kind if run else None, core.policy.last_status, core.map_bundle_id,
                         core.mission_map_id)
