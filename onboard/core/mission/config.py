"""`CoreConfig`: the decision parameters of the mission core (units in the names)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shared.plan import MAX_MISSION_ITEMS, Waypoint
from onboard.core.mission.autopilot_params import ParamPolicy
from onboard.core.mission.faults import FaultPolicy


@dataclass(frozen=True)
class CoreConfig:
    """Decision parameters of the mission core. Invalid values raise `ValueError` naming the field."""

    home: Waypoint                       # home / landing approach pose (RTH goal)
    lookahead_s: float = 5.0             # plan from the pose this far ahead
    planner_budget_s: float = 10.0       # LPP time budget per request
    max_plan_attempts: int = 3           # failures before escalating (policy.ESCALATION)
    retry_s: float = 5.0                 # wait between planning attempts (holding meanwhile)
    goal_tolerance_m: float = 50.0       # an APPROXIMATE path ending this close counts as reaching
    deviation_m: float = 0.0             # re-plan if the cross-track error exceeds this (0 = off)
    replan_period_s: float = 0.0         # periodic re-plan to the same goal (0 = off)
    hold_min_alt_amsl_m: float = 0.0     # never hold below this altitude
    autopilot_retry_s: float = 2.0       # retry a failed autopilot action after this
    max_mission_items: int = MAX_MISSION_ITEMS   # what the autopilot holds (limits.max_mission_items)
    params: ParamPolicy = field(default_factory=ParamPolicy)   # autopilot parameters checked at connect
    faults: FaultPolicy = field(default_factory=FaultPolicy)   # GPS loss, frozen telemetry, energy reserve
    standby_rth: bool = True             # keep a verified return home ready (`standby`)

    def __post_init__(self) -> None:
        for name in ("lookahead_s", "planner_budget_s", "retry_s", "goal_tolerance_m", "autopilot_retry_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be a positive number, got {v!r}")
        for name in ("deviation_m", "replan_period_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be >= 0, got {v!r}")
        for name in ("max_plan_attempts", "max_mission_items"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"{name}: must be an integer >= 1, got {v!r}")
