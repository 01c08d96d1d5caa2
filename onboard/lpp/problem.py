"""The local planning problem (eq. 4.16), its termination condition and its result.

Poses are ``(x east m, y north m, z AMSL m, heading_rad clockwise from north)`` in the map frame of
`docs/interfaces.md`. Pure data: no OMPL, no I/O.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.errors import LppError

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
    verification); it must be positive and finite.
    """

    start: FloatArray
    goal: FloatArray
    budget_s: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _pose("start", self.start))
        object.__setattr__(self, "goal", _pose("goal", self.goal))
        b = self.budget_s
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) or b <= 0:
            raise LppError(f"budget_s: must be a positive finite number of seconds, got {b!r}")
        object.__setattr__(self, "budget_s", float(b))

    def to_dict(self) -> dict[str, Any]:
        return {"start": self.start.tolist(), "goal": self.goal.tolist(), "budget_s": self.budget_s}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LocalProblem:
        return cls(start=d["start"], goal=d["goal"], budget_s=d.get("budget_s", 1.0))


class PlanStatus(str, enum.Enum):
    """Outcome of a query. Only EXACT and APPROXIMATE carry a path, and that path is verified."""

    EXACT = "EXACT"                  # verified path to the goal
    APPROXIMATE = "APPROXIMATE"      # verified path to the closest reachable pose
    TIMEOUT = "TIMEOUT"              # no verified path within the budget
    CANCELLED = "CANCELLED"          # the cancel event was set before a verified path existed
    INVALID_START = "INVALID_START"  # start outside the map, in terrain margin or in an NFZ
    INVALID_GOAL = "INVALID_GOAL"    # goal likewise

    @property
    def has_path(self) -> bool:
        return self in (PlanStatus.EXACT, PlanStatus.APPROXIMATE)


class CancelEvent(Protocol):
    def is_set(self) -> bool: ...


class Termination:
    """Deadline OR cancel event, the planner's termination condition (OMPL's vocabulary).

    ``deadline_s`` is an absolute ``time.monotonic()`` instant. Calling the object returns True
    once the deadline passed or the event is set; the OMPL side polls it from its termination
    condition and from its motion validator, so it is honoured within one motion check.
    Thread/process safe as long as the event is (``threading.Event``, ``multiprocessing.Event``).
    """

    __slots__ = ("deadline_s", "event", "_clock")

    def __init__(self, deadline_s: float, event: CancelEvent | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not isinstance(deadline_s, (int, float)) or math.isnan(deadline_s):
            raise LppError(f"deadline_s: expected a monotonic time in seconds, got {deadline_s!r}")
        self.deadline_s = float(deadline_s)
        self.event = event
        self._clock = clock

    @classmethod
    def after(cls, budget_s: float, event: CancelEvent | None = None,
              clock: Callable[[], float] = time.monotonic) -> Termination:
        if isinstance(budget_s, bool) or not isinstance(budget_s, (int, float)) \
                or not math.isfinite(budget_s) or budget_s <= 0:
            raise LppError(f"budget_s: must be a positive finite number of seconds, got {budget_s!r}")
        return cls(clock() + float(budget_s), event, clock)

    def cancelled(self) -> bool:
        return self.event is not None and self.event.is_set()

    def expired(self) -> bool:
        return self._clock() >= self.deadline_s

    def __call__(self) -> bool:
        return self.cancelled() or self._clock() >= self.deadline_s

    def remaining_s(self) -> float:
        return self.deadline_s - self._clock()

    def sooner(self, deadline_s: float) -> Termination:
        """The same event with the earlier of the two deadlines."""
        return Termination(min(self.deadline_s, deadline_s), self.event, self._clock)

    def now(self) -> float:
        return self._clock()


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


@dataclass(frozen=True)
class LocalPlanResult:
    """Result of `plan_local`: a status, the verified path (if any) and the metrics.

    ``waypoints`` ``(N, 4)`` are the local waypoints every ``waypoint_spacing_m`` along the Dubins
    airplane path through ``vertices`` ``(K, 4)`` (poses after smoothing). Both are empty arrays
    when ``status.has_path`` is False. ``reason`` explains non-EXACT outcomes.
    """

    status: PlanStatus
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
            status=PlanStatus(d["status"]),
            metrics=PlanMetrics(**{k: d[k] for k in names if k in d}),
            waypoints=np.asarray(d.get("waypoints", []), dtype=np.float64).reshape(-1, 4),
            vertices=np.asarray(d.get("vertices", []), dtype=np.float64).reshape(-1, 4),
            reason=d.get("reason", ""), planner=d.get("planner", ""), seed=int(d.get("seed", 0)),
            goal_distance_m=float(d.get("goal_distance_m", float("nan"))),
        )
