"""The local planning problem (eq. 4.16) and its result.

The termination condition and the status are the shared planning vocabulary
(`shared.planning.Termination`, `shared.planning.PlannerStatus`). Poses are ``(x east m, y north m, z AMSL m, heading_rad clockwise from north)`` in the map frame of
`docs/interfaces.md`. Pure data: no OMPL, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.errors import LppError
from shared.planning import PlannerStatus

FloatArray = NDArray[np.float64]


def _pose(name: str, value: Any) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise LppError(f"{name}: expected (x_m, y_m, z_amsl_m, heading_rad), got {value!r}") from None
    if arr.shape != (4,):
        raise LppError(f"{name}: expected 4 values (x_m, y_m, z_amsl_m, heading_rad), got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise LppError(f"{name}: non-finite value in {arr.tolist()!r}")
    return arr


@dataclass(frozen=True)
class LocalProblem:
    """From the current pose to the next global waypoint (eq. 4.16), within ``budget_s`` seconds.

    ``start`` and ``goal`` are poses ``(x_m, y_m, z_amsl_m, heading_rad)``; heading is clockwise from
    true north. ``budget_s`` is the wall-clock budget of the whole query (planning + smoothing +
    verification); it must be positive and finite. ``t_s``: the mission time (s) at the start,
    where the ground track is checked against the wind map's time axis (eq. 3.9).
    """

    start: FloatArray
    goal: FloatArray
    budget_s: float = 1.0
    t_s: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _pose("start", self.start))
        object.__setattr__(self, "goal", _pose("goal", self.goal))
        b = self.budget_s
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) or b <= 0:
            raise LppError(f"budget_s: must be a positive finite number of seconds, got {b!r}")
        object.__setattr__(self, "budget_s", float(b))
        t = self.t_s
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
            raise LppError(f"t_s: must be a finite number of mission seconds, got {t!r}")
        object.__setattr__(self, "t_s", float(t))

    def to_dict(self) -> dict[str, Any]:
        return {"start": self.start.tolist(), "goal": self.goal.tolist(), "budget_s": self.budget_s,
                "t_s": self.t_s}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LocalProblem:
        return cls(start=d["start"], goal=d["goal"], budget_s=d.get("budget_s", 1.0),
                   t_s=d.get("t_s", 0.0))


@dataclass(frozen=True)
class PlanMetrics:
    """Thesis 5.2 metrics of one query: CT (s), LEN (5.1, m), SMOO (5.2), NTREE (5.7),
    NRRT (5.8), NPTS (5.3), NCOL (5.4). ``ft_s`` = LEN / airspeed."""

    ct_s: float
    len_m: float = float("nan")
    smoo: float = float("nan")
    ntree: int = 0
    nrrt: int = 0
    npts: int = 0
    ncol: int = 0
    ft_s: float = float("nan")
    first_solution_s: float = float("nan")   # time to the first raw OMPL path
    candidates: int = 0                      # raw paths post-processed
    rejected: int = 0                        # candidates that failed exact verification

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _status(value: Any) -> PlannerStatus:
    try:
        return PlannerStatus(value)
    except ValueError:
        raise LppError(f"status: unknown planner status {value!r}") from None


@dataclass(frozen=True)
class LocalPlanResult:
    """Result of `LocalPathPlanner.solve`: a status, the verified path (if any) and the metrics.

    ``waypoints`` ``(N, 4)`` are the local waypoints every ``waypoint_spacing_m`` along the Dubins
    airplane path through ``vertices`` ``(K, 4)`` (poses after smoothing). Both are empty arrays
    when ``status.has_path`` is False. ``reason`` explains non-EXACT outcomes. Statuses of the
    LPP: EXACT, APPROXIMATE, TIMEOUT, CANCELLED, INVALID_START, INVALID_GOAL (from the planner),
    CRASH and ABORTED (from the worker front, `onboard.lpp.worker`). ``to_dict`` carries the
    status's value; ``from_dict`` decodes it back to the enum (an unknown value raises LppError).
    """

    status: PlannerStatus
    metrics: PlanMetrics
    waypoints: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    vertices: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    reason: str = ""
    planner: str = ""
    seed: int = 0
    goal_distance_m: float = float("nan")   # from the path's end to the goal (APPROXIMATE)

    @property
    def ok(self) -> bool:
        return self.status.has_path

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status.value,
            "reason": self.reason,
            "planner": self.planner,
            "seed": self.seed,
            "goal_distance_m": self.goal_distance_m,
            **self.metrics.to_dict(),
            "waypoints": self.waypoints.tolist(),
            "vertices": self.vertices.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LocalPlanResult:
        names = PlanMetrics.__dataclass_fields__
        return cls(
            status=_status(d.get("status")),
            metrics=PlanMetrics(**{k: d[k] for k in names if k in d}),
            waypoints=np.asarray(d.get("waypoints", []), dtype=np.float64).reshape(-1, 4),
            vertices=np.asarray(d.get("vertices", []), dtype=np.float64).reshape(-1, 4),
            reason=d.get("reason", ""), planner=d.get("planner", ""), seed=int(d.get("seed", 0)),
            goal_distance_m=float(d.get("goal_distance_m", float("nan"))),
        )
