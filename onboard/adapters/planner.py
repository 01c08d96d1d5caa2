"""The planner role: LLA start/goal poses in, a status and an LLA path out.

`LppPlanner` wraps the LPP worker process (`onboard.lpp.worker.LocalPlanner`, OMPL off the
event loop) and converts between WGS84 waypoints and the bundle's map frame (x east, y north, z
AMSL, heading clockwise from north). `FakePlanner` draws a straight line (or replays scripted
statuses) for tests. Both: ``await update_map(path, bundle)``, ``await plan(start, goal,
budget_s) -> PlanOutcome``, ``cancel()`` (the running query resolves CANCELLED soon after),
``await close()`` (idempotent), ``use_clock(utc_now_ns)``: the daemon's trusted UTC (None while
it has none), from which each query's wind time is taken (`MapBundle.wind_time_s`: a forecast
map is read at the hour the aircraft flies in, a map without a UTC time base at its first time).

``plan`` never raises for a planning outcome: ``PlanOutcome.status`` is a
`shared.planning.PlannerStatus` (the LPP's; CRASH when its worker died and was restarted;
ABORTED, with the reason, when the query could not run: no map loaded yet, the planner closed,
or the worker refused the request with an `LppError`).
"""

from __future__ import annotations

import asyncio
import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from shared.plan import GeoPoint, Waypoint
from shared.planning import PlannerStatus
from onboard.core.mission.geometry import distance_m
from onboard.errors import PlannerError


@dataclass(frozen=True)
class PlanOutcome:
    status: PlannerStatus
    path: tuple[GeoPoint, ...] = ()
    reason: str = ""
    ct_s: float = float("nan")


class Planner(Protocol):
    async def start(self) -> None: ...
    async def update_map(self, path: Path, bundle: Any) -> None: ...
    async def plan(self, start: Waypoint, goal: Waypoint, budget_s: float) -> PlanOutcome: ...
    def cancel(self) -> None: ...
    async def close(self) -> None: ...
    def use_clock(self, utc_now_ns: Callable[[], int | None]) -> None: ...


def _no_clock() -> int | None:
    return None


class LppPlanner:
    def __init__(self, seed: int = 1, config: Any = None) -> None:
        from onboard.lpp.worker import LocalPlanner
        self._lpp = LocalPlanner(config, seed=seed)
        self._frame: Any = None
        self._bundle: Any = None
        self._handle: Any = None
        self._utc_now_ns: Callable[[], int | None] = _no_clock

    def use_clock(self, utc_now_ns: Callable[[], int | None]) -> None:
        self._utc_now_ns = utc_now_ns

    def wind_time_s(self) -> float:
        """The wind-axis time of now for the loaded map (0.0 before a map or a trusted UTC)."""
        if self._bundle is None:
            return 0.0
        ns = self._utc_now_ns()
        return self._bundle.wind_time_s(None if ns is None else ns / 1e9)

    async def start(self) -> None:
        await self._lpp.start()

    async def update_map(self, path: Path, bundle: Any) -> None:
        """Load the map in the worker; `PlannerError` when the worker refuses it or fails."""
        from onboard.lpp.errors import LppError
        try:
            await self._lpp.update_map(path)
        except LppError as exc:
            raise PlannerError(str(exc)) from exc
        self._frame, self._bundle = bundle.frame, bundle

    def _pose(self, w: Waypoint) -> np.ndarray:
        p = self._frame.map_from_lla(w.lat_deg, w.lon_deg, w.alt_amsl_m)[0]
        return np.array([p[0], p[1], p[2], math.radians(w.heading_deg)], dtype=np.float64)

    async def plan(self, start: Waypoint, goal: Waypoint, budget_s: float) -> PlanOutcome:
        from onboard.lpp.errors import LppError
        from onboard.lpp.problem import LocalProblem
        if self._frame is None:
            return PlanOutcome(PlannerStatus.ABORTED, reason="no map loaded in the planner")
        try:
            problem = LocalProblem(self._pose(start), self._pose(goal), budget_s, t_s=self.wind_time_s())
            self._handle = await self._lpp.submit(problem)
            res = await self._handle
        except LppError as exc:
            return PlanOutcome(PlannerStatus.ABORTED, reason=str(exc))
        finally:
            self._handle = None
        path: tuple[GeoPoint, ...] = ()
        if res.ok and len(res.waypoints):
            lat, lon, alt = self._frame.lla_from_map(np.asarray(res.waypoints)[:, :3])
            path = tuple(GeoPoint(float(a), float(b), float(c)) for a, b, c in zip(lat, lon, alt))
        return PlanOutcome(res.status, path, res.reason, float(res.metrics.ct_s))

    def cancel(self) -> None:
        if self._handle is not None:
            self._handle.cancel()

    async def close(self) -> None:
        await self._lpp.close()


class FakePlanner:
    """Straight line start -> goal every ``spacing_m``; ``script`` statuses are returned first."""

    def __init__(self, spacing_m: float = 100.0, delay_s: float = 0.05,
                 script: Iterable[PlannerStatus] = ()) -> None:
        self.spacing_m = spacing_m
        self.delay_s = delay_s
        self.script: deque[PlannerStatus] = deque(script)
        self.requests: list[tuple[Waypoint, Waypoint, float]] = []
        self.maps: list[Path] = []
        self._cancel = asyncio.Event()
        self.closed = False
        self.utc_now_ns: Callable[[], int | None] = _no_clock

    def use_clock(self, utc_now_ns: Callable[[], int | None]) -> None:
        self.utc_now_ns = utc_now_ns

    async def start(self) -> None:
        pass

    async def update_map(self, path: Path, bundle: Any) -> None:
        self.maps.append(Path(path))

    async def plan(self, start: Waypoint, goal: Waypoint, budget_s: float) -> PlanOutcome:
        self.requests.append((start, goal, budget_s))
        self._cancel.clear()
        try:
            async with asyncio.timeout(min(self.delay_s, budget_s)):
                await self._cancel.wait()
            return PlanOutcome(PlannerStatus.CANCELLED, reason="cancelled")
        except TimeoutError:
            pass
        if self.script:
            return PlanOutcome(self.script.popleft(), reason="scripted")
        n = max(2, int(math.ceil(distance_m(start, goal) / self.spacing_m)) + 1)
        path = tuple(GeoPoint(start.lat_deg + (goal.lat_deg - start.lat_deg) * k / (n - 1),
                              start.lon_deg + (goal.lon_deg - start.lon_deg) * k / (n - 1),
                              start.alt_amsl_m + (goal.alt_amsl_m - start.alt_amsl_m) * k / (n - 1))
                     for k in range(n))
        return PlanOutcome(PlannerStatus.EXACT, path, ct_s=self.delay_s)

    def cancel(self) -> None:
        self._cancel.set()

    async def close(self) -> None:
        self.closed = True
