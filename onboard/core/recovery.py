"""What to believe when the daemon's own state is lost or the autopilot lost its mission (sans-I/O).

Two decisions, pure functions of what the autopilot reports (`AutopilotTruth`):

- `adopt_autopilot_truth`: the persisted mission state is missing or corrupt (issue 15 row 7).
  The autopilot's mode, armed / in-air flags and the mission downloaded from it are the truth:
  an airborne aircraft in AUTO.MISSION with a mission on board is flying *that* mission
  (state MISSION at the reported item, so a lost link still plans the return home); airborne in
  RTL it is returning (NAIVE_RTL); airborne otherwise it is holding (HOLD, so a lost link still
  returns home); on the ground with nothing to fly it is IDLE. Never IDLE in the air.
  `adoption_snapshot` turns the decision into the snapshot `MissionCore.restore` takes.
- `resume_after_reconnect`: the autopilot reconnected (it may have restarted and forgotten its
  mission: row 9) while the core flies a mission. The core's mission is ensured again (kept if
  the autopilot still has it, else uploaded) at the right item: the autopilot's own current item
  when it still flies this mission (it kept going meanwhile), else the core's last known item,
  and the mission is started again unless the core is loitering.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from shared.plan import GeoPoint
from onboard.core import Mission, MissionKind, MissionState

S = MissionState
#: states in which the core has the autopilot fly its mission (restarted after a reconnect)
FLYING_MISSION = frozenset({S.MISSION, S.REPLANNING, S.GOTO, S.RTH, S.RTH_PLANNING})
#: states in which a mission is on board but the aircraft loiters (kept, not restarted)
LOITERING = frozenset({S.HOLD, S.HOME, S.COMPLETE, S.READY})


@dataclass(frozen=True)
class AutopilotTruth:
    """The autopilot's report after (re)connecting; ``mission_items`` as downloaded (() if none)."""

    flight_mode: str
    armed: bool
    in_air: bool
    mission_current_seq: int
    mission_items: tuple[GeoPoint, ...] = ()


@dataclass(frozen=True)
class Adoption:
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
    return Adoption(S.HOLD, mission, seq, f"adopted: airborne in {truth.flight_mode}; holding "
                                          "(a lost link still returns home)")


def adoption_snapshot(a: Adoption, map_bundle_id: str = "", map_checksum: str = "") -> dict[str, Any]:
    """The `MissionCore.snapshot` form of an adoption (no plan, no goals: a replan goes home)."""
    return {"state": a.state.value, "reason": a.reason, "plan": None,
            "mission": None if a.mission is None else a.mission.to_dict(), "goals": [],
            "current_seq": a.current_seq, "map_bundle_id": map_bundle_id, "map_checksum": map_checksum}


@dataclass(frozen=True)
class Resume:
    """Ensure ``mission`` on the autopilot at ``current_seq`` (start it when ``start``)."""

    mission: Mission
    current_seq: int
    start: bool


def _same(items: Sequence[GeoPoint], points: Sequence[GeoPoint], tol_deg: float = 1e-7, tol_m: float = 0.05) -> bool:
    return len(items) == len(points) and all(
        abs(a.lat_deg - b.lat_deg) <= tol_deg and abs(a.lon_deg - b.lon_deg) <= tol_deg
        and abs(a.alt_amsl_m - b.alt_amsl_m) <= tol_m for a, b in zip(items, points))


def resume_after_reconnect(state: MissionState, mission: Mission | None, current_seq: int,
                           truth: AutopilotTruth) -> Resume | None:
    """What the core must ensure on the autopilot after it reconnected; None: nothing to do."""
    if mission is None or not mission.points or state not in FLYING_MISSION | LOITERING:
        return None
    n = len(mission.points)
    has_ours = _same(truth.mission_items, mission.points)
    seq = max(current_seq, 0)
    if has_ours and truth.mission_current_seq >= seq:
        seq = truth.mission_current_seq              # it kept flying while we were apart
    seq = min(seq, n - 1)
    start = state in FLYING_MISSION
    if has_ours and (truth.flight_mode == "MISSION") == start and seq == truth.mission_current_seq:
        return None                                  # nothing lost
    return Resume(mission, seq, start)
