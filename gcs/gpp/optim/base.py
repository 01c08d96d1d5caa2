"""What every GPP optimizer shares: bounds, the termination condition, the stall rule, results.

An optimizer minimises a *batch* objective ``f(X (P, D)) -> (P,)`` (one call per population)
inside box bounds. It polls the shared `shared.planning.Termination` (deadline, CFE budget, cancel
event) once per iteration, so cancelling is cooperative and never abandons a worker. Stopping on stall follows
Tab. 5.7: the run ends after ``max_stall`` consecutive iterations whose best cost improved by less
than ``function_tolerance``. Why a run ended is a `shared.planning.PlannerStatus`: CONVERGED (the
stall rule), ITERATION_LIMIT (the optimizer's own iteration / CFE limit), BUDGET_EXHAUSTED (the
termination's CFE budget), TIMEOUT (its deadline) or CANCELLED (its event).

Threading: an optimizer instance holds only its frozen settings; `minimize` keeps its state on the
stack and may run in any thread. Blocking: `minimize` runs to completion in the caller's thread.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any, Protocol, TypeVar

import numpy as np

from gcs.gpp.errors import GppError
from shared.config_reader import FieldReader
from shared.planning import PlannerStatus, Termination

Objective = Callable[[np.ndarray], np.ndarray]
_R = FieldReader(GppError, top="optimizer.settings")
Progress = Callable[[int, int, float], None]   # (iteration, cfe, best cost)


@dataclass(frozen=True)
class Bounds:
    """Box bounds Omega of the decision vector: ``lo <= x <= hi`` element-wise, shape (D,)."""

    lo: np.ndarray
    hi: np.ndarray

    def __post_init__(self) -> None:
        lo = np.asarray(self.lo, dtype=float)
        hi = np.asarray(self.hi, dtype=float)
        if lo.ndim != 1 or lo.shape != hi.shape or lo.size == 0:
            raise GppError(f"bounds: lo {lo.shape} and hi {hi.shape} must be equal non-empty 1-D")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise GppError("bounds: lo and hi must be finite")
        bad = np.flatnonzero(hi <= lo)
        if bad.size:
            i = int(bad[0])
            raise GppError(f"bounds[{i}]: hi {hi[i]!r} must exceed lo {lo[i]!r}")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @property
    def dim(self) -> int:
        return int(self.lo.size)

    @property
    def span(self) -> np.ndarray:
        return self.hi - self.lo

    def clip(self, x: np.ndarray) -> np.ndarray:
        return np.clip(x, self.lo, self.hi)

    def uniform(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.lo + rng.random((n, self.dim)) * self.span


@dataclass(frozen=True)
class OptimResult:
    """Outcome of one run: best point and cost, CFE, CT (wall s), stop reason and the history.

    ``history`` rows are ``(iteration, cfe, best_cost)`` after each iteration (convergence plot).
    """

    x: np.ndarray
    cost: float
    cfe: int
    iterations: int
    ct_s: float
    stop_reason: PlannerStatus
    history: np.ndarray = field(repr=False)


class PhaseRun:
    """Best-so-far and the joined history of the phases of a multi-phase run (`PsoCma`,
    `PsoPockets`): iterations and CFE run on across phases, the best cost never rises."""

    def __init__(self) -> None:
        self.x: np.ndarray | None = None
        self.cost = np.inf
        self.cfe = 0
        self.iterations = 0
        self.rows: list[tuple[int, int, float]] = []

    def add(self, r: OptimResult) -> None:
        h = r.history.copy()
        if len(h):
            h[:, 0] += self.iterations
            h[:, 1] += self.cfe
            h[:, 2] = np.minimum(h[:, 2], self.cost)
            self.rows.extend((int(a), int(b), float(c)) for a, b, c in h)
        self.iterations += r.iterations
        self.cfe += r.cfe
        if r.cost < self.cost:
            self.cost, self.x = float(r.cost), r.x.copy()

    def progress_for(self, progress: Progress | None) -> Progress | None:
        """The caller's progress callback for the next phase (offsets and best so far)."""
        if progress is None:
            return None
        it0, cfe0 = self.iterations, self.cfe
        return lambda it, cfe, best: progress(it0 + it, cfe0 + cfe, min(best, self.cost))

    def reason(self, term: Termination, own: int, last: PlannerStatus | None) -> PlannerStatus:
        """Why the whole run ended: the caller's condition first, then the run's own budget
        ``own``, else its last phase stalled."""
        r = term.reason(self.cfe)
        if r is not None:
            return r
        if last in (PlannerStatus.CANCELLED, PlannerStatus.TIMEOUT):
            return last
        if self.cfe >= own or last is PlannerStatus.BUDGET_EXHAUSTED:   # the own budget (the caller's is None)
            return PlannerStatus.ITERATION_LIMIT
        return PlannerStatus.CONVERGED

    def result(self, t0: float, reason: PlannerStatus) -> OptimResult:
        assert self.x is not None
        return OptimResult(x=self.x, cost=self.cost, cfe=self.cfe, iterations=self.iterations,
                           ct_s=time.perf_counter() - t0, stop_reason=reason,
                           history=np.asarray(self.rows, dtype=float).reshape(-1, 3))


class Optimizer(Protocol):
    name: str

    def minimize(self, f: Objective, bounds: Bounds, rng: np.random.Generator,
                 termination: Termination, progress: Progress | None = None,
                 x0: np.ndarray | None = None) -> OptimResult: ...


class Tracker:
    """Best-so-far, CFE counting, stall rule and termination polling of one run."""

    def __init__(self, f: Objective, termination: Termination, max_iterations: int,
                 max_stall: int, function_tolerance: float, progress: Progress | None,
                 max_evaluations: int | None = None) -> None:
        self._f = f
        self.max_evaluations = max_evaluations   # the optimizer's own CFE limit (a stop rule)
        self.termination = termination
        self.max_iterations = max_iterations
        self._max_iterations0 = max_iterations
        self.max_stall = max_stall
        self.tol = function_tolerance
        self.progress = progress
        self.cfe = 0
        self.iteration = 0
        self.best_x: np.ndarray | None = None
        self.best_cost = np.inf
        self._stall = 0
        self._history: list[tuple[int, int, float]] = []
        self._t0 = time.perf_counter()
        self.stop_reason: PlannerStatus | None = None

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Cost of a population (one batch call), updating the best-so-far."""
        X = np.atleast_2d(X)
        c = np.asarray(self._f(X), dtype=float).reshape(-1)
        if c.shape[0] != X.shape[0]:
            raise GppError(f"objective: returned {c.shape[0]} costs for {X.shape[0]} candidates")
        c = np.where(np.isnan(c), np.inf, c)
        self.cfe += X.shape[0]
        i = int(np.argmin(c))
        if c[i] < self.best_cost:
            self.best_cost = float(c[i])
            self.best_x = X[i].copy()
        return c

    def room(self, n: int) -> int:
        """How many of ``n`` planned evaluations the budget still allows."""
        b = self.termination.budget(self.cfe)
        if self.max_evaluations is not None:
            own = max(0, self.max_evaluations - self.cfe)
            b = own if b is None else min(b, own)
        return n if b is None else min(n, b)

    def restart(self) -> None:
        """A new population after a stall: the stall count and the iteration limit start again
        (CFE, best-so-far and history carry on)."""
        self._stall = 0
        self.max_iterations = self.iteration + self._max_iterations0
        self.stop_reason = None

    def end_iteration(self, best_before: float) -> bool:
        """Record one iteration; True when the run must stop (sets ``stop_reason``)."""
        self.iteration += 1
        gain = best_before - self.best_cost
        self._stall = 0 if gain > self.tol else self._stall + 1
        self._history.append((self.iteration, self.cfe, self.best_cost))
        if self.progress is not None:
            self.progress(self.iteration, self.cfe, self.best_cost)
        reason = self.termination.reason(self.cfe)
        if reason is None and self._stall >= self.max_stall:
            reason = PlannerStatus.CONVERGED
        if reason is None and (self.iteration >= self.max_iterations or (
                self.max_evaluations is not None and self.cfe >= self.max_evaluations)):
            reason = PlannerStatus.ITERATION_LIMIT
        self.stop_reason = reason
        return reason is not None

    def result(self) -> OptimResult:
        assert self.best_x is not None
        return OptimResult(x=self.best_x, cost=self.best_cost, cfe=self.cfe,
                           iterations=self.iteration, ct_s=time.perf_counter() - self._t0,
                           stop_reason=self.stop_reason or PlannerStatus.ITERATION_LIMIT,
                           history=np.asarray(self._history, dtype=float).reshape(-1, 3))


S = TypeVar("S")


def with_overrides(settings: S, overrides: dict[str, Any] | None, where: str) -> S:
    """``settings`` with the given fields replaced, read by the shared field reader: unknown keys
    or wrong types raise GppError naming ``where.key`` and the value. The type of each field is the
    type of its current value: booleans, integers >= 1, numbers >= 0."""
    if not overrides:
        return settings
    d = _R.section(overrides, where, {f.name for f in fields(settings)})  # type: ignore[arg-type]
    out: dict[str, Any] = {}
    for key, value in d.items():
        current = getattr(settings, key)
        if isinstance(current, bool):
            value = _R.boolean(d, key, where)
        elif isinstance(current, int):
            value = _R.integer(d, key, where, lo=1)
        elif isinstance(current, float):
            value = _R.number(d, key, where, lo=0)
        out[key] = value
    return replace(settings, **out)  # type: ignore[type-var]
