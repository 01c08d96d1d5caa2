"""Goal tracking: the global waypoints still ahead, where each lies in the flown mission, which
mission item the aircraft should fly first, and the reactions to progress and to a new map.

A *goal* is a global waypoint of the active plan (or the operator's ``set_goal`` target) with the
index of the mission item nearest to it. A re-plan flies to the next goal that is free on the
current map (the local problem of eq. (4.16) ends there); a new mission re-maps every goal onto its points, in order
(`geometry.nearest_indices`), so a path that passes a waypoint twice maps it to the pass in sequence.

Reactions (called by `MissionCore.step`):

- ``on_progress``: the autopilot's current item of our mission becomes the core's; a finished
  mission moves the state along `transitions.ON_FINISHED`; a cross-track error above
  ``deviation_m`` re-plans (else returns home). (A mission started on the autopilot in READY is
  `autopilot_events`' concern: a mode change.)
- ``on_map``: when the path still to fly is blocked on the new map, re-plan to the next free
  goal beyond the blocked item (a return home or goto plans again to its own goal; READY only
  says so: the operator sends a new plan).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import TYPE_CHECKING

from shared.plan import GeoPoint, Pose, Waypoint
import onboard.core.mission.geometry as geo
from onboard.core.mission.model import (AIRBORNE, MapUpdated, Mission, MissionKind, MissionState, PathChecker,
                                        PlanKind, VehicleState)
from onboard.core.mission.policy import Request
from onboard.core.mission.transitions import MAP_CHECKED, ON_FINISHED

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

S = MissionState

log = logging.getLogger(__name__)


class GoalTracker:
    """The remaining goals as ``(waypoint, mission index)`` pairs, in flight order."""

    def __init__(self, goals: Sequence[tuple[Waypoint, int]] = ()) -> None:
        self.goals: list[tuple[Waypoint, int]] = list(goals)

    def reset(self, waypoints: Sequence[Waypoint]) -> None:
        """A new plan: its global waypoints, not yet mapped onto a mission."""
        self.goals = [(w, 0) for w in waypoints]

    def retarget(self, target: Waypoint, end_index: int) -> None:
        """The operator's new goal replaces every remaining one (AdaptiveLPP1's goal change)."""
        self.goals = [(target, end_index)]

    def clear(self) -> None:
        self.goals = []

    def keep_from(self, k: int) -> None:
        """Drop the goals before entry ``k`` (reached by a re-planned path)."""
        self.goals = self.goals[k:]

    def remap(self, points: Sequence[GeoPoint]) -> None:
        """Map every goal onto ``points`` of a new mission (monotonic nearest points)."""
        ws = [w for w, _ in self.goals]
        self.goals = list(zip(ws, geo.nearest_indices(points, ws)))

    def mission_index(self, k: int) -> int | None:
        """The mission item of goal ``k``, or None past the end."""
        return self.goals[k][1] if 0 <= k < len(self.goals) else None

    def ahead(self, current_seq: int) -> Waypoint | None:
        """The first goal mapped at or after item ``current_seq`` (free or not), or None."""
        return next((w for w, i in self.goals if i >= current_seq), None)

    def next(self, floor_seq: int, checker: PathChecker | None, after: int | None = None) -> tuple[Waypoint, int] | None:
        """The first goal ahead that is free on the map, as ``(waypoint, goal index)``.

        Ahead means mapped to a mission item above ``floor_seq``, or, with ``after``, listed after
        goal ``after``. Goals that are not free are skipped (and logged).
        """
        for k, (w, i) in enumerate(self.goals):
            if (after is None and i <= floor_seq) or (after is not None and k <= after):
                continue
            if checker is not None and not checker.is_free(w):
                log.info("global waypoint %d is not free, skipping", k,
                         extra={"event": "goal_skipped", "goal_index": k})
                continue
            return w, k
        return None


def first_item(pose: Pose | None, points: Sequence[GeoPoint], at_least: int = 0) -> int:
    """The mission item to fly first: the first one still ahead of an aircraft at ``pose``
    (`geometry.first_index_ahead`), never before ``at_least``; ``at_least`` without a pose."""
    if pose is None or not points:
        return at_least
    return max(at_least, geo.first_index_ahead(pose, points))


def goal_of(mission: Mission, pose: Pose | None) -> Waypoint:
    """The end of ``mission`` as a goal pose (heading: the aircraft's, 0 without a pose)."""
    p = mission.points[-1]
    return Waypoint(p.lat_deg, p.lon_deg, p.alt_amsl_m, pose.heading_deg if pose else 0.0)


def first_blocked_item(points: Sequence[GeoPoint], current_seq: int, pose: Pose | None,
                       checker: PathChecker) -> int | None:
    """The mission item at which the path still to fly first leaves free space, or None.

    The path still to fly is the leg into item ``current_seq`` (from ``pose`` when given, else from
    the previous item) and every item after it.
    """
    first = max(current_seq - 1, 0)
    ahead = list(points[first:])
    if pose is not None:
        ahead.insert(0, GeoPoint(pose.lat_deg, pose.lon_deg, pose.alt_amsl_m))
    hit = checker.first_collision(ahead) if len(ahead) >= 2 else None
    if hit is None:
        return None
    return first + hit - (1 if pose is not None else 0)


# -------------------------------------------------------------------------------------- reactions
def on_progress(core: MissionCore, v: VehicleState, m: Mission) -> None:
    """Telemetry from a connected autopilot while ``m`` is the core's mission."""
    if v.mission_total == len(m.points) and v.mission_current_seq >= 0:
        seq = v.mission_current_seq
        if seq != core.current_seq and core.state in AIRBORNE:
            if seq > core.current_seq:
                log.info("waypoint %d reached", seq - 1,
                         extra={"event": "waypoint_reached", "seq": seq - 1, "mission_id": m.mission_id})
            core.current_seq = seq
            core.touch()
        if v.mission_finished and core.state in ON_FINISHED:
            new, reason = ON_FINISHED[core.state]
            core.go(new, "finished", reason)
    seq = core.current_seq
    if core.cfg.deviation_m > 0 and core.state is S.MISSION and v.pose is not None and 1 <= seq < len(m.points):
        xt = geo.cross_track_m(v.pose, m.points[seq - 1], m.points[seq])
        if xt > core.cfg.deviation_m:
            log.warning("deviation %.0f m from the path", xt, extra={"event": "deviation", "cross_track_m": xt})
            if not core.replan_next("deviation"):
                core.rth("deviation")


def on_map(core: MissionCore, ev: MapUpdated) -> None:
    """A map bundle became current (the checker and identity of the map are the core's first)."""
    changed = (ev.bundle_id, ev.checksum) != (core.map_bundle_id, core.map_checksum)
    core.checker, core.map_bundle_id, core.map_checksum = ev.checker, ev.bundle_id, ev.checksum
    core.touch()
    log.info("map %s loaded", ev.bundle_id,
             extra={"event": "map_updated", "bundle_id": ev.bundle_id, "checksum": ev.checksum, "changed": changed})
    m = core.mission
    if m is None or core.state not in MAP_CHECKED:
        return
    pose = core.vehicle.pose if core.state is not S.READY else None
    hit = first_blocked_item(m.points, core.current_seq, pose, ev.checker)
    if hit is None:
        log.info("path ahead still free on the new map", extra={"event": "path_free"})
        return
    log.warning("path ahead blocked at mission item %d on the new map", hit,
                extra={"event": "path_blocked", "index": hit})
    if core.state is S.READY:
        core.go(S.READY, "map", f"uploaded path blocked by map {ev.bundle_id} at point {hit}; send a new plan")
    elif core.state in (S.RTH, S.RTH_PLANNING) or m.kind is MissionKind.RTH:
        core.rth("map")
    elif m.kind is MissionKind.GOTO:
        core.plan_to(Request(PlanKind.GOTO, goal_of(m, core.vehicle.pose), None, 0), "map")
    elif not core.replan_next("map", beyond_seq=max(hit, core.current_seq)):
        core.rth("map")
