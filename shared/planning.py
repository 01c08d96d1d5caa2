"""The planning vocabulary shared by every planner: one `Termination`, one `PlannerStatus`.

Both planners follow OMPL's protocol (``Planner.solve(problem, termination) -> status``): the
Local Path Planner (`onboard.lpp`), the Global Path Planner (`gcs.gpp`) and its optimizers, the
LPP worker process and the onboard mission core speak these two types. A status stays an enum
from the planner to the core and the log; it is turned into its ``value`` (a string) only where it
leaves the process (the worker pipe, a plan file, a JSON log line) and decoded back with
``PlannerStatus(value)`` where it comes in.

Pure: no I/O, no threads of its own; importable by the onboard core.
"""

from __future__ import annotations

import enum
import math
import numbers
import time
from collections.abc import Callable
from typing import Protocol


class PlanningError(ValueError):
    """A malformed termination condition (the message names the field and the value)."""


class PlannerStatus(enum.Enum):
    """The outcome of one planner run, or why it stopped.

    Solutions (``has_path``):

    * ``EXACT``: a solution that meets every hard constraint (LPP: a path to the goal verified
      against the exact obstacle map; GPP: a plan with no colliding sampled point), whatever
      stopped the run.
    * ``APPROXIMATE``: a verified path to the closest reachable pose, not to the goal (LPP).

    Why a run stopped (the GPP optimizers' stop reason; the LPP's status when nothing was found):

    * ``TIMEOUT``: the deadline passed. ``CANCELLED``: the cancel event was set.
    * ``BUDGET_EXHAUSTED``: the caller's evaluation budget (CFE) is spent.
    * ``CONVERGED``: the planner's own stall rule (no gain above the tolerance for a while).
    * ``ITERATION_LIMIT``: the planner's own iteration or evaluation limit.

    Failures:

    * ``INVALID_START`` / ``INVALID_GOAL``: the start or goal is outside the map, in terrain +
      margin or in a no-fly zone (the reason names which).
    * ``INFEASIBLE``: the best solution found violates a hard constraint (GPP: its plan collides);
      do not fly it.
    * ``CRASH``: the planner process died or stopped answering and was restarted; the query is
      lost (OMPL's CRASH).
    * ``ABORTED``: the query could not be run at all (no map loaded, the planner closed or the
      worker refused the request); the reason says why (OMPL's ABORT).
    """

    EXACT = "EXACT"
    APPROXIMATE = "APPROXIMATE"
    TIMEOUT = "TIMEOUT"
    CANCELLED = "CANCELLED"
    BUDGET_EXHAUSTED = "BUDGET_EXHAUSTED"
    CONVERGED = "CONVERGED"
    ITERATION_LIMIT = "ITERATION_LIMIT"
    INVALID_START = "INVALID_START"
    INVALID_GOAL = "INVALID_GOAL"
    INFEASIBLE = "INFEASIBLE"
    CRASH = "CRASH"
    ABORTED = "ABORTED"

    @property
    def has_path(self) -> bool:
        """True for the two statuses that carry a usable solution (EXACT, APPROXIMATE)."""
        return self in (PlannerStatus.EXACT, PlannerStatus.APPROXIMATE)

    def __str__(self) -> str:          # log lines and messages show the value: "EXACT"
        return self.value


class CancelEvent(Protocol):
    """What a cancel event must offer (`threading.Event`, `multiprocessing.Event`)."""

    def is_set(self) -> bool: ...


class Termination:
    """When a planner must stop: an absolute deadline, a cancel event and an evaluation budget,
    each optional; polled by the planner (OMPL's PlannerTerminationCondition, cooperative
    cancellation: a planner never abandons a worker, it returns at its next poll).

    ``deadline_s`` is an absolute instant of ``clock()`` (monotonic seconds; None: no deadline);
    ``max_cfe`` a budget of cost-function evaluations (None: unlimited; planners that count no
    evaluations ignore it); ``event`` is set from another thread or process to cancel;
    ``clock`` is injectable for tests (a mock clock that jumps ahead).

    ``termination()`` is True once the event is set or the deadline passed (what an OMPL
    termination condition polls); ``reason(cfe)`` also counts the budget and says which one
    fired. Immutable; thread and process safe as far as the event is.
    """

    __slots__ = ("deadline_s", "max_cfe", "event", "clock")

    def __init__(self, *, deadline_s: float | None = None, max_cfe: int | None = None,
                 event: CancelEvent | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if deadline_s is not None and (isinstance(deadline_s, bool)
                                       or not isinstance(deadline_s, (int, float))
                                       or math.isnan(deadline_s)):
            raise PlanningError(f"deadline_s: expected a monotonic time in seconds or None, "
                                f"got {deadline_s!r}")
        if max_cfe is not None and (isinstance(max_cfe, bool)
                                    or not isinstance(max_cfe, numbers.Integral) or max_cfe < 1):
            raise PlanningError(f"max_cfe: expected an integer >= 1 or None, got {max_cfe!r}")
        self.deadline_s = None if deadline_s is None else float(deadline_s)
        self.max_cfe = None if max_cfe is None else int(max_cfe)
        self.event = event
        self.clock = clock

    @classmethod
    def after(cls, budget_s: float, *, event: CancelEvent | None = None, max_cfe: int | None = None,
              clock: Callable[[], float] = time.monotonic) -> Termination:
        """A deadline ``budget_s`` seconds from now (positive and finite)."""
        if isinstance(budget_s, bool) or not isinstance(budget_s, (int, float)) \
                or not math.isfinite(budget_s) or budget_s <= 0:
            raise PlanningError(f"budget_s: must be a positive finite number of seconds, "
                                f"got {budget_s!r}")
        return cls(deadline_s=clock() + float(budget_s), max_cfe=max_cfe, event=event, clock=clock)

    def now(self) -> float:
        return self.clock()

    def cancelled(self) -> bool:
        return self.event is not None and self.event.is_set()

    def expired(self) -> bool:
        return self.deadline_s is not None and self.clock() >= self.deadline_s

    def __call__(self) -> bool:
        return self.cancelled() or self.expired()

    def remaining_s(self) -> float:
        """Seconds to the deadline (negative once passed; inf without a deadline)."""
        return math.inf if self.deadline_s is None else self.deadline_s - self.clock()

    def reason(self, cfe: int = 0) -> PlannerStatus | None:
        """Why to stop now after ``cfe`` evaluations (CANCELLED, BUDGET_EXHAUSTED or TIMEOUT, in
        that order of precedence), or None to go on."""
        if self.cancelled():
            return PlannerStatus.CANCELLED
        if self.max_cfe is not None and cfe >= self.max_cfe:
            return PlannerStatus.BUDGET_EXHAUSTED
        if self.expired():
            return PlannerStatus.TIMEOUT
        return None

    def budget(self, cfe: int) -> int | None:
        """Evaluations still allowed after ``cfe`` (None: unlimited)."""
        return None if self.max_cfe is None else max(0, self.max_cfe - cfe)

    def sooner(self, deadline_s: float) -> Termination:
        """The same event, budget and clock with the earlier of the two deadlines."""
        d = deadline_s if self.deadline_s is None else min(self.deadline_s, deadline_s)
        return Termination(deadline_s=d, max_cfe=self.max_cfe, event=self.event, clock=self.clock)

    def phase(self, used: int, own: int) -> Termination:
        """This condition for one phase of a multi-phase run that has used ``used`` evaluations
        and may spend ``own`` more of its own: the same deadline and event, the evaluation budget
        the smaller of ``own`` and what is left of this one (at least 1)."""
        b = self.budget(used)
        cap = own if b is None else min(own, b)
        return Termination(deadline_s=self.deadline_s, max_cfe=max(1, cap), event=self.event,
                           clock=self.clock)
