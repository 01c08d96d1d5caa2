"""LocalPlanner / PlannerWorker: a persistent process, maps loaded once, async, cancellable."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from lpp_testkit import GOAL, POCKET_GOAL, START

from onboard.lpp import LocalPlanner, LppError, PlannerConfig, PlannerStatus
from onboard.lpp.problem import LocalProblem


async def _ticker(gaps: list[float], stop: asyncio.Event) -> None:
    last = time.monotonic()
    while not stop.is_set():
        await asyncio.sleep(0.005)
        now = time.monotonic()
        gaps.append(now - last)
        last = now


async def test_plan_cancel_update_close(bundle_path: Path, blocked_bundle_path: Path) -> None:
    planner = LocalPlanner(PlannerConfig(), seed=3)
    await planner.start()
    try:
        with pytest.raises(LppError, match="no map loaded"):
            await planner.submit(LocalProblem(START, GOAL, 1.0))
        info = await planner.update_map(bundle_path)
        assert info["map_id"]

        # the event loop keeps running while the worker plans
        gaps: list[float] = []
        stop = asyncio.Event()
        tick = asyncio.create_task(_ticker(gaps, stop))
        handle = await planner.submit(LocalProblem(START, GOAL, 1.0))
        res = await handle
        stop.set()
        await tick
        assert res.status is PlannerStatus.EXACT, res.reason
        assert res.metrics.ncol == 0 and len(res.waypoints) > 10
        assert max(gaps) < 0.25          # no 1 s freeze (OMPL holds the GIL in the worker only)

        # cancel an unsolvable query with a long budget
        handle = await planner.submit(LocalProblem(START, POCKET_GOAL, 30.0))
        await asyncio.sleep(0.3)
        t = time.monotonic()
        handle.cancel()
        res = await handle
        assert time.monotonic() - t < 0.3
        assert res.status in (PlannerStatus.CANCELLED, PlannerStatus.APPROXIMATE)

        # queued requests run in order; a queued one can be cancelled before it starts
        h1 = await planner.submit(LocalProblem(START, GOAL, 0.3))
        h2 = await planner.submit(LocalProblem(START, GOAL, 0.3))
        h2.cancel()
        r1, r2 = await h1, await h2
        assert r1.status is PlannerStatus.EXACT and r2.status is PlannerStatus.CANCELLED

        # a map update replaces the map: the goal is now inside a new zone
        await planner.update_map(blocked_bundle_path)
        res = await planner.plan(LocalProblem(START, GOAL, 0.5))
        assert res.status is PlannerStatus.INVALID_GOAL and "covers GOAL" in res.reason
        with pytest.raises(LppError, match="MapError|No such file|not found|bundle"):
            await planner.update_map(bundle_path.parent / "missing.stratosmap")
    finally:
        await planner.close()
        await planner.close()                              # idempotent
    assert planner.closed
    with pytest.raises(LppError, match="closed"):
        await planner.submit(LocalProblem(START, GOAL, 1.0))


async def test_watchdog_restarts_a_stuck_worker(bundle_path: Path) -> None:
    planner = LocalPlanner(seed=1, watchdog_grace_s=0.2)
    await planner.start()
    try:
        await planner.update_map(bundle_path)
        handle = await planner.submit(LocalProblem(START, POCKET_GOAL, 0.5))
        assert planner._worker is not None
        planner._worker.process.kill()         # simulate a worker that died mid-query
        res = await asyncio.wait_for(handle.result(), 5.0)
        assert res.status is PlannerStatus.CRASH and "restarted" in res.reason
        for _ in range(200):                   # respawned, map re-sent, serving again
            if planner._worker is not None:
                break
            await asyncio.sleep(0.05)
        res = await asyncio.wait_for(planner.plan(LocalProblem(START, GOAL, 0.5)), 30.0)
        assert res.status is PlannerStatus.EXACT and planner.restarts == 1
    finally:
        await planner.close()
