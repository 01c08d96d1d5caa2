"""What to believe when the daemon's own state is lost or the autopilot lost its mission (sans-I/O).

Two decisions, pure functions applied by `onboard.core.mission.reconnect`:

- `adopt_autopilot_truth`: the persisted mission state is missing or corrupt (issue 15 row 7).
  The autopilot's mode, armed / in-air flags and the mission downloaded from it are the truth:
  an airborne aircraft in AUTO.MISSION with a mission on board is flying *that* mission
  (state MISSION at the reported item, so a lost link still plans the return home); airborne in
  RTL it is returning (NAIVE_RTL); airborne otherwise, or in AUTO.MISSION with a mission that is
  not a list of waypoints, it is holding as far as the core knows (HOLD, so a lost link still
  returns home). On the ground it is IDLE, unless armed in AUTO.MISSION (taking off). Never IDLE
  in the air.
- `resume_after_reconnect`: the autopilot (re)connected or restarted (it may have forgotten its
  mission, or kept it and loiters: row 9) while the core has a mission. The mission is *ensured*
  (`EnsureMission`: kept when the autopilot still has it, else uploaded again); the states that
  fly it (`transitions.RESTART_FLIES`) start it again at the first item still ahead of the
  aircraft, never before the core's last known item; the others keep it on board unstarted.
  The adapter's ensure also keeps a later item the autopilot reports (it kept flying meanwhile).
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.plan import GeoPoint, Pose
from onboard.core.mission.goals import first_item
from onboard.core.mission.model import AIRBORNE, Mission, MissionKind, MissionState
from onboard.core.mission.transitions import RESTART_FLIES

S = MissionState
#: states whose mission is ensured on the autopilot after a (re)connection or restart
ENSURED = AIRBORNE | {S.READY}


@dataclass(frozen=True)
class AutopilotTruth:
    """The autopilot's report; ``mission_items`` as downloaded (() if none or not waypoints)."""

    flight_mode: str
    armed: bool
    in_air: bool
    mission_current_seq: int
    mission_items: tuple[GeoPoint, ...] = ()


@dataclass(frozen=True)
class Adoption:
    """The state to adopt, the mission the autopilot has (None: none the core can fly again)."""

    state: MissionState
    mission: Mission | None
    current_seq: int
    reason: str


def adopt_autopilot_truth(truth: AutopilotTruth) -> Adoption:
    """The mission state to adopt when the daemon has no trustworthy state of its own."""
    items = tuple(truth.mission_items)
    mission = Mission(MissionKind.PLAN, items, "") if items else None
    seq = min(max(truth.mission_current_seq, 0), len(items) - 1) if items else -1
    if not truth.in_air:
        if truth.armed and truth.flight_mode == "MISSION" and mission is not None:
            return Adoption(S.MISSION, mission, seq, "adopted: armed in AUTO.MISSION on the ground (taking off)")
        return Adoption(S.IDLE, None, -1, "adopted: on the ground; state lost, send a plan")
    if truth.flight_mode == "MISSION" and mission is not None:
        return Adoption(S.MISSION, mission, seq, f"adopted: airborne in AUTO.MISSION at item {seq} of the "
                                                 f"{len(items)} on the autopilot")
    if truth.flight_mode == "RETURN_TO_LAUNCH":
        return Adoption(S.NAIVE_RTL, mission, seq, "adopted: airborne in the autopilot's RTL")
    what = "a mission that is not a list of waypoints" if truth.flight_mode == "MISSION" else truth.flight_mode
    return Adoption(S.HOLD, mission, seq, f"adopted: airborne in {what}; holding (a lost link still returns home)")


@dataclass(frozen=True)
class Resume:
    """Ensure ``mission`` on the autopilot at ``current_seq`` (start it when ``start``)."""

    mission: Mission
    current_seq: int
    start: bool


def resume_after_reconnect(state: MissionState, mission: Mission | None, current_seq: int,
                           pose: Pose | None) -> Resume | None:
    """What the core must ensure on the autopilot after it (re)connected; None: nothing."""
    if mission is None or not mission.points or state not in ENSURED:
        return None
    start = state in RESTART_FLIES
    seq = min(max(current_seq, 0), len(mission.points) - 1)
    return Resume(mission, first_item(pose, mission.points, seq) if start else seq, start)
