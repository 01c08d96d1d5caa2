"""The time plan of one local planning query: deadlines, the post-processing reserve, phase caps
and the book of what each post-processing step has cost so far.

An anytime planner must return within its budget on a shared, preemptible CPU, so every step that
may not fit is checked against the worst cost of its kind seen in this query before it starts.
All instants are on the termination's clock (``time.monotonic`` unless injected). Not thread safe:
one `TimeBudget` per query, used by the thread that plans.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from onboard.lpp.config import PlannerConfig
from shared.planning import Termination

#: the cost kinds of the book and their initial worst guesses (s), before anything was measured
_INITIAL_S = {"verify": 0.01, "fit": 0.005, "candidate": 0.0, "check": 0.02, "gap": 0.0}


class TimeBudget:
    """Deadlines and costs of one query of ``budget_s`` seconds.

    * ``hard``: the hard deadline, the budget minus ``min(safety_margin_s, 10 % of it)`` (slack
      for preemption and the return path), combined with the caller's termination (its cancel
      event and any earlier deadline). Nothing starts after it.
    * ``plan``: the planning deadline, the hard one minus ``min(post_reserve_s, 40 %)``. The
      search (constructors and OMPL trees, including OMPL's motion-validator guard) stops there;
      the rest is the post-processing reserve.
    * phase caps: a tree turn without a solution is abandoned after ``tree_cap_s`` (planar route
      trees after ``route_cap_s``).
    * ``finish_s()``: kept for the last steps (one more verification, the waypoints, NCOL): 3 x the
      slowest verification seen, at least 40 ms, at most 25 % of the budget.
    * the cost book: ``with budget.timed(kind):`` records the worst duration per kind
      (``verify``, ``fit``, ``candidate``, ``check``); ``fits(cost_s)`` says whether a step whose
      worst cost is ``cost_s`` may still start (1.5 x it plus ``finish_s()`` before ``hard``).
    """

    def __init__(self, budget_s: float, config: PlannerConfig,
                 termination: Termination | None = None) -> None:
        clock: Callable[[], float] = termination.clock if termination is not None else Termination().clock
        self.clock = clock
        self.t0_s = clock()
        self.budget_s = float(budget_s)
        hard_s = self.t0_s + budget_s - min(config.safety_margin_s, 0.1 * budget_s)
        self.hard = (termination.sooner(hard_s) if termination is not None
                     else Termination(deadline_s=hard_s, clock=clock))
        reserve = min(config.post_reserve_s, 0.4 * budget_s)
        self.plan = self.hard.sooner(hard_s - reserve)
        self.tree_cap_s = config.restart_s
        self.route_cap_s = min(config.restart_s, 0.1)
        self.worst_s = dict(_INITIAL_S)
        self._last_poll = self.t0_s

    def elapsed_s(self) -> float:
        return self.clock() - self.t0_s

    def finish_s(self) -> float:
        return min(max(0.04, 3.0 * self.worst_s["verify"]), 0.25 * self.budget_s)

    def fits(self, cost_s: float) -> bool:
        """True while a step whose worst cost is ``cost_s`` may start before the hard deadline."""
        return not self.hard() and self.hard.remaining_s() >= 1.5 * cost_s + self.finish_s()

    @contextmanager
    def timed(self, kind: str) -> Iterator[None]:
        t = self.clock()
        try:
            yield
        finally:
            self.worst_s[kind] = max(self.worst_s[kind], self.clock() - t)

    def refine_stop(self) -> bool:
        """The stop condition of a refinement loop, polled between its steps: True once the next
        step (the larger of two exact checks and 1.5 x the widest gap between two polls seen)
        might not fit."""
        now = self.clock()
        self.worst_s["gap"] = max(self.worst_s["gap"], now - self._last_poll)
        self._last_poll = now
        w = self.worst_s
        return self.hard() or self.hard.remaining_s() < (max(2.0 * w["check"], 1.5 * w["gap"])
                                                        + self.finish_s())

    def start_refinement(self) -> None:
        """Reset the poll-gap clock before a refinement loop starts."""
        self._last_poll = self.clock()
