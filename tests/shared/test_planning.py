"""shared.planning: the one Termination and the one PlannerStatus of every planner."""

from __future__ import annotations

import math

import pytest

from shared.planning import PlannerStatus, PlanningError, Termination


class _Event:
    flag = False

    def is_set(self) -> bool:
        return self.flag


def test_termination_fires_on_deadline_or_event() -> None:
    now = [0.0]
    ev = _Event()
    t = Termination(deadline_s=10.0, event=ev, clock=lambda: now[0])
    assert not t() and t.reason() is None
    ev.flag = True
    assert t() and t.cancelled() and not t.expired() and t.reason() is PlannerStatus.CANCELLED
    ev.flag = False
    now[0] = 10.0
    assert t() and t.expired() and t.reason() is PlannerStatus.TIMEOUT
    assert t.sooner(5.0).deadline_s == 5.0 and t.sooner(50.0).deadline_s == 10.0
    assert t.sooner(5.0).event is ev
    assert math.isclose(Termination(deadline_s=3.0, clock=lambda: 1.0).remaining_s(), 2.0)


def test_no_deadline_never_expires_and_sooner_adds_one() -> None:
    t = Termination()
    assert not t() and t.remaining_s() == math.inf and t.reason(10**9) is None
    assert t.sooner(5.0).deadline_s == 5.0


def test_evaluation_budget_and_phases() -> None:
    now = [0.0]
    ev = _Event()
    t = Termination(deadline_s=1.0, max_cfe=100, event=ev, clock=lambda: now[0])
    assert t.reason(99) is None and t.reason(100) is PlannerStatus.BUDGET_EXHAUSTED
    assert not t()                       # the callable form (OMPL's condition) counts no budget
    assert t.budget(30) == 70 and Termination().budget(30) is None
    ph = t.phase(used=80, own=50)
    assert ph.max_cfe == 20 and ph.deadline_s == 1.0 and ph.event is ev
    assert Termination().phase(used=0, own=50).max_cfe == 50
    ev.flag = True                       # precedence: cancel, budget, deadline
    now[0] = 2.0
    assert t.reason(100) is PlannerStatus.CANCELLED


def test_after_uses_the_injected_clock() -> None:
    t = Termination.after(2.5, clock=lambda: 100.0)
    assert t.deadline_s == 102.5


@pytest.mark.parametrize("budget", [0.0, -1.0, math.nan, math.inf, True, "1"])
def test_bad_budget_raises_naming_it(budget: object) -> None:
    with pytest.raises(PlanningError, match="budget_s"):
        Termination.after(budget)  # type: ignore[arg-type]


@pytest.mark.parametrize("kw,field", [({"deadline_s": math.nan}, "deadline_s"),
                                      ({"deadline_s": "soon"}, "deadline_s"),
                                      ({"max_cfe": 0}, "max_cfe"), ({"max_cfe": 2.5}, "max_cfe"),
                                      ({"max_cfe": True}, "max_cfe")])
def test_bad_fields_raise_naming_them(kw: dict[str, object], field: str) -> None:
    with pytest.raises(PlanningError, match=field):
        Termination(**kw)  # type: ignore[arg-type]


def test_status_is_an_enum_not_a_string() -> None:
    assert PlannerStatus.EXACT != "EXACT"                 # no silent string comparisons
    assert PlannerStatus("EXACT") is PlannerStatus.EXACT  # decoding at a boundary
    assert str(PlannerStatus.INVALID_GOAL) == "INVALID_GOAL"
    assert {s for s in PlannerStatus if s.has_path} == {PlannerStatus.EXACT, PlannerStatus.APPROXIMATE}
