"""`PlannerService`: runs the core's planning requests one at a time on the planner adapter.

A newer request or a `CancelPlanning` for the running one cancels it (the planner polls its
termination condition, so the worker is free again within one motion check); the result of every
request that ran is posted back as `PlannerResult` (the core ignores stale ones).
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable

from onboard.adapters.planner import Planner
from onboard.core import CancelPlanning, Event, PlannerResult, RequestPlanning

log = logging.getLogger(__name__)


class PlannerService:
    def __init__(self, planner: Planner, post: Callable[[Event], None]) -> None:
        self.planner = planner
        self._post = post
        self._queue: asyncio.Queue[RequestPlanning] = asyncio.Queue()
        self._running: int | None = None
        self._cancelled: set[int] = set()

    def submit(self, req: RequestPlanning) -> None:
        if self._running is not None:
            self.planner.cancel()      # the core only wants the newest request
        self._queue.put_nowait(req)

    def cancel(self, c: CancelPlanning) -> None:
        self._cancelled.add(c.request_id)
        if self._running == c.request_id:
            self.planner.cancel()

    async def run(self) -> None:
        while True:
            req = await self._queue.get()
            if req.request_id in self._cancelled or not self._queue.empty():
                self._cancelled.discard(req.request_id)
                continue                   # superseded before it started
            self._running = req.request_id
            try:
                out = await self.planner.plan(req.start, req.goal, req.budget_s)
            finally:
                self._running = None
            log.info("planner %s for request %d (%d points, ct %.2f s)", out.status, req.request_id,
                     len(out.path), out.ct_s, extra={"event": "planner_outcome", "request_id": req.request_id,
                                                       "status": out.status, "ct_s": out.ct_s,
                                                       "reason": out.reason})
            self._cancelled.discard(req.request_id)
            self._post(PlannerResult(req.request_id, out.status, out.path, out.reason))
