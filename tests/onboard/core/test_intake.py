"""Admission before any work (issue 15.1): size per key first, lanes, budgets; forged traffic pays more."""

from __future__ import annotations

import pytest

from onboard.core.intake import Intake, IntakeLimits, Lane, LaneQueue, Shed, TokenBucket

LIM = IntakeLimits(max_bytes={"cmd": 8192, "heartbeat": 1024, "plan": 12 << 20, "map": 6 << 20},
                   bulk_bytes_per_s=10 << 20, bulk_burst_bytes=20 << 20,
                   max_pending={Lane.SMALL: 8, Lane.BULK: 2}, failure_cost=4.0)


def test_size_limit_first_then_lane_depth() -> None:
    it = Intake(LIM, 0.0)
    a = it.admit("cmd", 8193, pending=0, now_s=0.0)
    assert (a.ok, a.shed) == (False, Shed.TOO_LARGE) and a.reason.startswith("too_large: 8193 bytes on cmd")
    assert it.admit("plan", 14 << 20, pending=0, now_s=0.0).shed is Shed.TOO_LARGE     # row 3's 14 MB
    assert it.admit("plan", 100, pending=2, now_s=0.0).shed is Shed.BUSY
    assert it.admit("cmd", 100, pending=99, now_s=0.0).ok          # the small lane drops its oldest instead
    assert it.admit("teleport", 1, pending=0, now_s=0.0).shed is Shed.UNKNOWN_KEY
    ok = it.admit("plan", 1 << 20, pending=0, now_s=0.0)
    assert ok.ok and ok.lane is Lane.BULK
    assert it.admit("heartbeat", 300, pending=0, now_s=0.0).lane is Lane.SMALL


def test_bulk_budget_bounds_pre_authentication_work() -> None:
    it = Intake(LIM, 0.0)
    admitted = sum(it.admit("plan", 11 << 20, 0, 0.0).ok for _ in range(20))
    assert admitted == 1                                          # 20 MiB burst: one 11 MiB envelope
    assert it.admit("plan", 11 << 20, 0, 1.0).ok                  # refilled at 10 MiB/s


def test_failed_bulk_traffic_exhausts_the_budget_good_traffic_is_refunded() -> None:
    good, bad = Intake(LIM, 0.0), Intake(LIM, 0.0)
    t, n_good, n_bad = 0.0, 0, 0
    for _ in range(40):                       # 40 x 2 MiB in 4 s against 10 MiB/s with a burst of 20 MiB
        t += 0.1
        a = good.admit("map", 2 << 20, 0, t)
        n_good += a.ok
        if a.ok:
            good.settle("map", 2 << 20, True, t)
        a = bad.admit("map", 2 << 20, 0, t)
        n_bad += a.ok
        if a.ok:
            bad.settle("map", 2 << 20, False, t)
    assert n_good == 40
    assert n_bad < 20                          # each failure costs 4x: the budget is gone first
    assert bad.shed_counts[Shed.BUSY] == 40 - n_bad


def test_small_lane_newest_first_drops_the_oldest() -> None:
    q = LaneQueue(Lane.SMALL, 3)
    assert [q.push(i) for i in range(5)] == [None, None, None, 0, 1]
    assert [q.pop() for _ in range(3)] == [4, 3, 2]
    b = LaneQueue(Lane.BULK, 3)
    for i in range(3):
        b.push(i)
    assert [b.pop() for _ in range(3)] == [0, 1, 2]


def test_token_bucket_debt_and_refill() -> None:
    b = TokenBucket(10.0, 5.0, 0.0)
    assert b.take(5, 0.0) and not b.take(1, 0.0)
    b.charge(100, 0.0)
    assert b.level == -5.0                     # debt is bounded by the burst
    assert not b.take(1, 0.5) and b.take(1, 0.7)


def test_limits_validated() -> None:
    with pytest.raises(ValueError, match="max_bytes.cmd"):
        IntakeLimits(max_bytes={"cmd": 1, "heartbeat": 1024, "plan": 1 << 20, "map": 1 << 20})
    with pytest.raises(ValueError, match="bulk_burst_bytes"):
        IntakeLimits(bulk_burst_bytes=1024)
