"""`onboard.errors`: the adapters refuse with errors under one root, and the services catch those."""

from __future__ import annotations

import asyncio
from pathlib import Path
from types import SimpleNamespace

import pytest

from onboard.errors import AdapterError, PlannerError, StoreError, StratosError


def test_a_snapshot_that_is_not_json_is_a_store_error(tmp_path: Path) -> None:
    """The persist service catches StoreError (and OSError) only: a snapshot holding NaN must be one."""
    from onboard.adapters.store import FileMapStore
    store = FileMapStore(tmp_path)
    with pytest.raises(StoreError, match=r"state.json: snapshot cannot be written as JSON") as err:
        store.save_state({"x": float("nan")})
    assert isinstance(err.value, AdapterError) and isinstance(err.value, StratosError)
    assert not (tmp_path / "state.json").exists()


def test_a_map_the_planner_worker_refuses_is_a_planner_error() -> None:
    """The map service catches StratosError: the LPP's own LppError arrives as a PlannerError."""
    from onboard.adapters.planner import LppPlanner
    from onboard.lpp.errors import LppError

    async def refuse(path: Path) -> None:
        raise LppError("map: terrain grid too large")
    planner = LppPlanner.__new__(LppPlanner)
    planner._lpp = SimpleNamespace(update_map=refuse)
    planner._frame = None
    with pytest.raises(PlannerError, match="map: terrain grid too large"):
        asyncio.run(planner.update_map(Path("m.bundle"), SimpleNamespace(frame=None)))
