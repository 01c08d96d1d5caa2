"""`MissionService`: the one owner of the mission core and the link monitor.

Every other service posts into its inbox (``post`` for events, ``ask`` for requests awaiting the
core's `Reply`); it steps the cores with the monotonic clock, ticks them every ``tick_s``, and hands
each action to the service that executes it (autopilot, planner, persistence), in the order the
core emitted them. After every step it publishes the core's frozen `MissionStatus` as ``status``
(and sets ``changed`` when the state or the mission changed): the only view of the core other
tasks read. It does no I/O itself, so the decisions stay in `onboard.core`.

Error handling: an exception from the core is logged and answered as a rejected request; the
daemon keeps running with the core's last consistent state.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from typing import Any

from shared.plan import Reply
from onboard.core import (Action, CancelPlanning, Event, LinkChanged, LinkEvent, LinkMonitor, MissionCore,
                          MissionStatus, Persist, RequestPlanning, Step, Tick)

log = logging.getLogger(__name__)


class MissionService:
    def __init__(self, core: MissionCore, monitor: LinkMonitor, *,
                 on_autopilot: Callable[[Action], None], on_planning: Callable[[RequestPlanning], None],
                 on_cancel_planning: Callable[[CancelPlanning], None], on_persist: Callable[[dict[str, Any]], None],
                 clock_ns: Callable[[], int] = time.monotonic_ns, tick_s: float = 0.2) -> None:
        self.core = core
        self.monitor = monitor
        self._on_autopilot = on_autopilot
        self._on_planning = on_planning
        self._on_cancel = on_cancel_planning
        self._on_persist = on_persist
        self._clock = clock_ns
        self._tick_s = tick_s
        self._inbox: asyncio.Queue[tuple[Event | LinkEvent, asyncio.Future[Reply | None] | None]] = asyncio.Queue()
        self._status = core.status
        self._changed = asyncio.Event()

    @property
    def status(self) -> MissionStatus:
        """The frozen status the core published after its last step (read it from any task)."""
        return self._status

    @property
    def changed(self) -> asyncio.Event:
        """Set when a step changed the published state or mission (readers clear it)."""
        return self._changed

    def post(self, event: Event | LinkEvent) -> None:
        self._inbox.put_nowait((event, None))

    async def ask(self, event: Event) -> Reply:
        fut: asyncio.Future[Reply | None] = asyncio.get_running_loop().create_future()
        self._inbox.put_nowait((event, fut))
        reply = await fut
        return reply if reply is not None else Reply.ok()

    async def run(self) -> None:
        loop = asyncio.get_running_loop()
        next_tick = loop.time() + self._tick_s
        while True:
            item: tuple[Event | LinkEvent, asyncio.Future[Reply | None] | None] | None = None
            # asyncio.timeout, not wait_for: 3.11's wait_for can swallow a cancellation.
            try:
                async with asyncio.timeout(max(0.0, next_tick - loop.time())):
                    item = await self._inbox.get()
            except TimeoutError:
                pass
            if item is not None:
                self._process(*item)
            if loop.time() >= next_tick:          # ticks keep their rate however busy the inbox is
                next_tick = loop.time() + self._tick_s
                self._process(Tick(), None)

    def _process(self, event: Event | LinkEvent, fut: asyncio.Future[Reply | None] | None) -> None:
        try:
            reply = self._handle(event)
        except Exception as exc:          # a core bug must not kill the daemon; say what happened
            log.exception("mission core failed on %s", type(event).__name__,
                          extra={"event": "core_error", "input": type(event).__name__})
            reply = Reply.reject(f"internal error: {exc}")
        old, self._status = self._status, self.core.status
        if (old.state, old.mission_id) != (self._status.state, self._status.mission_id):
            self._changed.set()
        if fut is not None and not fut.done():
            fut.set_result(reply)

    def _handle(self, event: Event | LinkEvent) -> Reply | None:
        now = self._clock()
        if isinstance(event, LinkEvent):
            st = self.monitor.step(now, event)
            if st.changed:
                self._dispatch(self.core.step(now, LinkChanged(st.state)))
            return None
        if isinstance(event, Tick):
            st = self.monitor.step(now)
            if st.changed:
                self._dispatch(self.core.step(now, LinkChanged(st.state)))
        step = self.core.step(now, event)
        self._dispatch(step)
        return step.reply

    def _dispatch(self, step: Step) -> None:
        for a in step.actions:
            if isinstance(a, RequestPlanning):
                self._on_planning(a)
            elif isinstance(a, CancelPlanning):
                self._on_cancel(a)
            elif isinstance(a, Persist):
                self._on_persist(a.snapshot)
            else:
                self._on_autopilot(a)
