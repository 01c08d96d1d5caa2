"""The planner in a persistent worker process, with an asyncio API for the daemon.

Why a process: OMPL's ``solve()`` holds the GIL for the whole budget (ompl.md: the event loop froze),
so planning never runs on the event-loop thread or an executor thread. The worker is spawned once,
loads the map once (`update_map` sends a bundle path or a bundle object; a later update replaces
it) and then serves one query at a time.

Cancellation: one `multiprocessing.Event` shared with the worker at spawn; the worker's
`Termination` polls it from OMPL's termination condition and from the motion validator, so a
cancel is honoured within one motion check (measured < 50 ms, tests/onboard/lpp/test_worker.py).
The parent sends the next request only after the previous reply, clearing the event in between,
so the single event always refers to the query in flight.

Resource handling: `LocalPlanner` owns the process. `close()` is idempotent, stops the worker (kills
it if it does not exit within 2 s) and fails pending handles with `LppError`; a closed planner
raises on use. A watchdog kills and respawns a worker that has not answered a query within its
budget + ``watchdog_grace_s``; a worker whose pipe closes (it died) is respawned the same way.

Outcomes: a query resolves with a `LocalPlanResult` whose status is a
`shared.planning.PlannerStatus`: the planner's own, CANCELLED for a query cancelled before it
started, CRASH when the worker died or missed the watchdog (it is restarted and the last map
re-sent; a worker crash is a status, not an error, because the daemon must go on). Misuse is an
error: a closed or unstarted planner, no map loaded, or a request the worker refused (it replies
with the error and keeps serving) raise `LppError` from the call or from the handle.

Wire format (a `multiprocessing` pipe, parent and worker of the same build): tuples
``(kind, request_id, payload...)``; a result travels as ``LocalPlanResult.to_dict()`` (the status
as its value) and is decoded back to the enum by ``LocalPlanResult.from_dict``.

Threading: all `LocalPlanner` methods must be called from the event-loop thread that started it.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import multiprocessing as mp
import os
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from onboard.lpp.config import PlannerConfig
from onboard.lpp.errors import LppError
from onboard.lpp.problem import LocalPlanResult, LocalProblem, PlanMetrics
from shared.planning import PlannerStatus, Termination

log = logging.getLogger(__name__)


# ------------------------------------------------------------------------------------------------
# Worker process side
# ------------------------------------------------------------------------------------------------

def _serve(conn: Connection, cancel: Any, seed: int) -> None:  # pragma: no cover - child process
    """Worker main loop: map / plan / close messages in, replies out."""
    from onboard.lpp._ompl_backend import quiet_ompl, seed_process
    from onboard.lpp.planner import LocalPathPlanner
    from onboard.lpp.world import PlanningWorld

    quiet_ompl()
    seed_process(seed)
    world: PlanningWorld | None = None
    conn.send(("ready", 0, None))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        kind, rid = msg[0], msg[1]
        try:
            if kind == "close":
                conn.send(("closed", rid, None))
                conn.close()
                # skip interpreter finalisation: nanobind would print OMPL "leak" reports for
                # objects alive in module caches at shutdown, noise in the daemon's log
                os._exit(0)
            if kind == "map":
                src = msg[2]
                t = time.monotonic()
                world = PlanningWorld.load(src) if isinstance(src, (str, Path)) else \
                    PlanningWorld.from_bundle(src)
                cfg = PlannerConfig.from_mapping(msg[3]) if msg[3] else PlannerConfig()
                world.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)   # the grids, now
                conn.send(("ok", rid, {"map_id": world.map_id, "load_s": time.monotonic() - t}))
            elif kind == "plan":
                if world is None:
                    raise LppError("no map loaded: call update_map() first")
                problem = LocalProblem.from_dict(msg[2])
                cfg = PlannerConfig.from_mapping(msg[3])
                term = Termination(deadline_s=time.monotonic() + problem.budget_s, event=cancel)
                res = LocalPathPlanner(world, cfg).solve(problem, term)
                conn.send(("result", rid, res.to_dict()))
            else:
                raise LppError(f"worker: unknown message kind {kind!r}")
        except Exception as exc:  # reply, keep serving
            conn.send(("error", rid, f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"))


class PlannerWorker:
    """The worker process and its pipe (synchronous, low level; `LocalPlanner` is the async face).

    ``seed`` seeds OMPL's RNG once at process start (OMPL honours only the first seed of a
    process); a sequence of queries is reproducible given the seed and the query order, up to the
    timing of budget-bounded anytime planning.
    """

    def __init__(self, seed: int = 1, start_timeout_s: float = 60.0) -> None:
        ctx = mp.get_context("spawn")
        self.cancel_event = ctx.Event()
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(target=_serve, args=(child, self.cancel_event, int(seed)),
                                   name="stratos-lpp-worker", daemon=True)
        self.process.start()
        child.close()
        if not self.conn.poll(start_timeout_s):
            self.kill()
            raise LppError(f"planner worker did not start within {start_timeout_s} s")
        kind = self.conn.recv()[0]
        if kind != "ready":
            self.kill()
            raise LppError(f"planner worker sent {kind!r} instead of 'ready'")

    def send(self, msg: tuple[Any, ...]) -> None:
        self.conn.send(msg)

    def fileno(self) -> int:
        return self.conn.fileno()

    def alive(self) -> bool:
        return self.process.is_alive()

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=2.0)
        self.conn.close()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Ask the worker to exit; kill it if it does not within ``timeout_s``."""
        try:
            self.cancel_event.set()
            self.conn.send(("close", 0, None))
        except (OSError, ValueError):
            pass
        self.process.join(timeout=timeout_s)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=2.0)
        self.conn.close()


# ------------------------------------------------------------------------------------------------
# Parent (asyncio) side
# ------------------------------------------------------------------------------------------------

@dataclass
class PlanHandle:
    """One submitted query. ``await handle`` (or ``await handle.result()``) gives the
    `LocalPlanResult`; ``cancel()`` ends it early (the best verified path so far is still
    returned, else status CANCELLED)."""

    request_id: int
    problem: LocalProblem
    _future: asyncio.Future[LocalPlanResult]
    _owner: LocalPlanner = field(repr=False)
    submitted_mono_s: float = field(default_factory=time.monotonic)

    def cancel(self) -> None:
        self._owner._cancel(self)

    def done(self) -> bool:
        return self._future.done()

    async def result(self) -> LocalPlanResult:
        return await asyncio.shield(self._future)

    def __await__(self) -> Any:
        return self.result().__await__()


@dataclass
class _Job:
    kind: str
    rid: int
    payload: tuple[Any, ...]
    future: asyncio.Future[Any]
    budget_s: float = 0.0
    handle: PlanHandle | None = None


class LocalPlanner:
    """Async local planner for the daemon: ``await start()``, ``await update_map(bundle)``,
    ``handle = await submit(problem)``, ``handle.cancel()``, ``await handle``, ``await close()``.

    Requests run one at a time in submission order. ``config`` is the default `PlannerConfig`
    of `submit`.
    """

    def __init__(self, config: PlannerConfig | None = None, seed: int = 1,
                 watchdog_grace_s: float = 2.0) -> None:
        self.config = config if config is not None else PlannerConfig()
        self.seed = int(seed)
        self.watchdog_grace_s = float(watchdog_grace_s)
        self._worker: PlannerWorker | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ids = itertools.count(1)
        self._queue: deque[_Job] = deque()
        self._inflight: _Job | None = None
        self._map_msg: tuple[Any, ...] | None = None
        self._closed = False
        self._watchdog: asyncio.TimerHandle | None = None
        self._respawn_task: asyncio.Task[None] | None = None
        self.restarts = 0

    # -- lifecycle ------------------------------------------------------------------------------

    async def start(self) -> LocalPlanner:
        if self._closed:
            raise LppError("LocalPlanner is closed")
        if self._worker is not None:
            return self
        self._loop = asyncio.get_running_loop()
        self._worker = await self._loop.run_in_executor(None, PlannerWorker, self.seed)
        self._loop.add_reader(self._worker.fileno(), self._on_readable)
        return self

    async def __aenter__(self) -> LocalPlanner:
        return await self.start()

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def close(self) -> None:
        """Idempotent. Stops the worker and fails every pending handle with `LppError`."""
        if self._closed:
            return
        self._closed = True
        if self._watchdog is not None:
            self._watchdog.cancel()
        err = LppError("LocalPlanner closed")
        jobs = list(self._queue) + ([self._inflight] if self._inflight else [])
        self._queue.clear()
        self._inflight = None
        for j in jobs:
            if not j.future.done():
                j.future.set_exception(err)
        if self._respawn_task is not None and not self._respawn_task.done():
            try:
                await self._respawn_task          # it stops the new worker itself when closed
            except Exception:  # noqa: BLE001 - logged by _respawn
                pass
        w, self._worker = self._worker, None
        if w is not None and self._loop is not None:
            self._loop.remove_reader(w.fileno())
            await self._loop.run_in_executor(None, w.stop)

    @property
    def closed(self) -> bool:
        return self._closed

    # -- API ------------------------------------------------------------------------------------

    async def update_map(self, source: str | Path | Any, config: PlannerConfig | None = None) -> dict[str, Any]:
        """Load (or replace) the map in the worker: a MapBundle path or a MapBundle object.
        Queued behind a running query. Returns ``{"map_id", "load_s"}``; a bad map raises LppError."""
        self._check_open()
        src = str(source) if isinstance(source, Path) else source
        cfg = (config or self.config).to_dict()
        fut = self._enqueue("map", (src, cfg), 0.0)
        info: dict[str, Any] = await fut
        self._map_msg = (src, cfg)
        return info

    async def submit(self, problem: LocalProblem, config: PlannerConfig | None = None) -> PlanHandle:
        """Queue a query; returns at once with its handle."""
        self._check_open()
        if not isinstance(problem, LocalProblem):
            raise LppError(f"problem: expected a LocalProblem, got {type(problem).__name__}")
        if self._map_msg is None and not any(j.kind == "map" for j in self._queue):
            raise LppError("no map loaded: call update_map() first")
        cfg = config if config is not None else self.config
        if not isinstance(cfg, PlannerConfig):
            raise LppError(f"config: expected a PlannerConfig, got {type(cfg).__name__}")
        assert self._loop is not None
        fut: asyncio.Future[LocalPlanResult] = self._loop.create_future()
        rid = next(self._ids)
        handle = PlanHandle(rid, problem, fut, self)
        self._queue.append(_Job("plan", rid, (problem.to_dict(), cfg.to_dict()), fut,
                                problem.budget_s, handle))
        self._pump()
        return handle

    async def plan(self, problem: LocalProblem, config: PlannerConfig | None = None) -> LocalPlanResult:
        return await (await self.submit(problem, config))

    def cancel(self) -> None:
        """Cancel the query in flight (if any) and every queued one."""
        for j in list(self._queue):
            if j.handle is not None:
                self._cancel(j.handle)
        if self._inflight is not None and self._inflight.handle is not None:
            self._cancel(self._inflight.handle)

    # -- internals ------------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise LppError("LocalPlanner is closed")
        if self._worker is None:
            raise LppError("LocalPlanner not started: await start() first")

    def _enqueue(self, kind: str, payload: tuple[Any, ...], budget_s: float) -> asyncio.Future[Any]:
        assert self._loop is not None
        fut: asyncio.Future[Any] = self._loop.create_future()
        self._queue.append(_Job(kind, next(self._ids), payload, fut, budget_s))
        self._pump()
        return fut

    def _cancel(self, handle: PlanHandle) -> None:
        if handle.done():
            return
        if self._inflight is not None and self._inflight.handle is handle:
            assert self._worker is not None
            self._worker.cancel_event.set()
            return
        for j in list(self._queue):
            if j.handle is handle:
                self._queue.remove(j)
                j.future.set_result(LocalPlanResult(
                    status=PlannerStatus.CANCELLED, metrics=PlanMetrics(ct_s=0.0),
                    reason="cancelled before it started"))
                return

    def _pump(self) -> None:
        if self._inflight is not None or not self._queue or self._worker is None:
            return
        job = self._queue.popleft()
        self._inflight = job
        self._worker.cancel_event.clear()
        self._worker.send((job.kind, job.rid, *job.payload))
        if job.kind == "plan":
            assert self._loop is not None
            self._watchdog = self._loop.call_later(job.budget_s + self.watchdog_grace_s,
                                                   self._on_watchdog, job.rid)

    def _on_readable(self) -> None:
        w = self._worker
        if w is None:
            return
        try:
            while w.conn.poll():
                kind, rid, payload = w.conn.recv()
                self._on_reply(kind, rid, payload)
        except (EOFError, OSError):
            self._on_worker_died("worker pipe closed")

    def _on_reply(self, kind: str, rid: int, payload: Any) -> None:
        job = self._inflight
        if job is None or job.rid != rid:
            log.warning("lpp worker: stray reply %s for request %s", kind, rid)
            return
        if self._watchdog is not None:
            self._watchdog.cancel()
            self._watchdog = None
        self._inflight = None
        if not job.future.done():
            if kind == "result":
                job.future.set_result(LocalPlanResult.from_dict(payload))
            elif kind == "ok":
                job.future.set_result(payload)
            else:
                job.future.set_exception(LppError(str(payload).split("\n")[0]))
        self._pump()

    def _on_watchdog(self, rid: int) -> None:
        job = self._inflight
        if job is None or job.rid != rid or self._worker is None:
            return
        log.error("lpp worker: no answer %.1f s after the budget of request %d; restarting it",
                  self.watchdog_grace_s, rid)
        self._restart_worker(f"worker did not answer within budget + {self.watchdog_grace_s} s")

    def _on_worker_died(self, why: str) -> None:
        if not self._closed:
            self._restart_worker(why)

    def _restart_worker(self, why: str) -> None:
        assert self._loop is not None
        job, self._inflight = self._inflight, None
        old, self._worker = self._worker, None
        if old is not None:
            self._loop.remove_reader(old.fileno())
            old.kill()
        if job is not None and not job.future.done():
            if job.kind == "plan":
                job.future.set_result(LocalPlanResult(
                    status=PlannerStatus.CRASH, metrics=PlanMetrics(ct_s=job.budget_s),
                    reason=f"{why}; worker restarted"))
            else:
                job.future.set_exception(LppError(why))
        self.restarts += 1
        self._respawn_task = self._loop.create_task(self._respawn())   # owned: awaited on close

    async def _respawn(self) -> None:
        assert self._loop is not None
        try:
            w = await self._loop.run_in_executor(None, PlannerWorker, self.seed + self.restarts)
        except LppError as exc:
            log.error("lpp worker respawn failed: %s", exc)
            return
        if self._closed:
            w.stop()
            return
        self._worker = w
        self._loop.add_reader(w.fileno(), self._on_readable)
        if self._map_msg is not None:
            fut: asyncio.Future[Any] = self._loop.create_future()
            self._queue.appendleft(_Job("map", next(self._ids), self._map_msg, fut, 0.0))
            fut.add_done_callback(lambda f: f.exception())   # logged by the caller-less future
        self._pump()
