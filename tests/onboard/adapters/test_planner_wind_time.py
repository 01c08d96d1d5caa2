"""The daemon maps its trusted UTC onto the map's wind time axis (issue 17.3): a forecast map
is read at the hour the aircraft flies in, a map without a UTC base at its first time."""

from __future__ import annotations

import asyncio
from datetime import datetime, timezone
from typing import Any

import numpy as np

from onboard.adapters.planner import LppPlanner
from shared.geo import LocalFrame
from shared.maps import MapBundle, Terrain, WindMap
from shared.plan import Waypoint
from shared.planning import PlannerStatus

FR = LocalFrame(49.685, 19.19, 348.0)
BOX = (49.65, 19.13, 49.75, 19.28)
T0 = datetime(2011, 1, 15, 12, tzinfo=timezone.utc).timestamp()


def _bundle(t0_utc: str | None) -> MapBundle:
    t = Terrain.synthetic(FR, BOX, 500.0, seed=4)
    wind = WindMap(np.zeros(1), np.zeros(1), np.zeros(1), np.array([0.0, 3600.0, 7200.0]),
                   np.zeros((1, 1, 1, 3, 3)))
    return MapBundle(FR, BOX, t, wind=wind, wind_t0_utc=t0_utc)


def test_wind_time_of_a_utc_instant_is_held_within_the_forecast() -> None:
    b = _bundle("2011-01-15T12:00Z")
    assert b.wind_time_s(T0 + 1800.0) == 1800.0
    assert b.wind_time_s(T0 - 600.0) == 0.0           # before the first time: the first time
    assert b.wind_time_s(T0 + 9000.0) == 7200.0       # after the last: the last
    assert b.wind_time_s(None) == 0.0                 # no trusted UTC
    assert _bundle(None).wind_time_s(T0 + 1800.0) == 0.0   # no UTC time base


class _Result:
    ok, status, reason, waypoints = False, PlannerStatus.TIMEOUT, "test", np.zeros((0, 4))

    class metrics:  # noqa: N801
        ct_s = 0.1


class _Worker:
    def __init__(self) -> None:
        self.problems: list[Any] = []

    async def submit(self, problem: Any) -> Any:
        self.problems.append(problem)
        f = asyncio.get_running_loop().create_future()
        f.set_result(_Result())
        return f

    async def update_map(self, path: Any) -> None:
        pass


def test_the_planner_queries_at_the_wind_time_of_the_trusted_clock() -> None:
    async def run() -> list[float]:
        p = LppPlanner()
        p._lpp = _Worker()                              # type: ignore[assignment]
        await p.update_map("unused", _bundle("2011-01-15T12:00Z"))
        w = Waypoint(49.7, 19.2, 900.0, 0.0)
        out = []
        for now_ns in (None, int((T0 + 5400.0) * 1e9)):
            p.use_clock(lambda: now_ns)
            await p.plan(w, w, 1.0)
            out.append(p._lpp.problems[-1].t_s)        # type: ignore[attr-defined]
        return out
    assert asyncio.run(run()) == [0.0, 5400.0]
