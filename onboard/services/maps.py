"""`MapService`: makes a map bundle current: load + verify, install in the cache, give it to the
planner, build the obstacle checker and tell the mission core (`MapUpdated`).

Loading (zip + numpy, seconds for tens of MB) runs in a worker thread, within the daemon's
`shared.maps.BundleLimits` (sizes, member names, array headers, terrain nodes: nothing is
allocated for a bundle that would not fit). An uploaded bundle must also pass ``guard`` (the
supervisor's `onboard.core.checker.map_coverage_problem` on the current aircraft position and
home: a map of another place is refused in flight) before anything is installed or replaced.
A refused bundle from the ground (``guarded``) is also told to the mission core (`MapRejected`:
the operator's STATUSTEXT); the current map stays.
At start the latest valid bundle in the cache is used, else the configured fallback file; a bad
file is logged and skipped.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

from shared.flight import TWIN_STRATOS_ENVELOPE, Envelope
from shared.maps import MapBundle, MapError
from shared.maps.bundle import BundleLimits
from onboard.adapters.planner import Planner
from onboard.adapters.store import FileMapStore
from onboard.core import MapUpdated
from onboard.core.mission.model import MapRejected
from onboard.core.checker import ObstacleChecker
from onboard.core.mission.model import Event
from onboard.errors import StratosError

log = logging.getLogger(__name__)


class MapService:
    def __init__(self, store: FileMapStore, planner: Planner, post: Callable[[Event], None],
                 envelope: Envelope = TWIN_STRATOS_ENVELOPE, limits: BundleLimits | None = None,
                 guard: Callable[[MapBundle], str | None] | None = None) -> None:
        self.store = store
        self.planner = planner
        self._post = post
        self.envelope = envelope
        self.limits = limits or BundleLimits()
        self._guard = guard
        self.bundle: Any = None
        self._lock = asyncio.Lock()
        self._planner_started = asyncio.Event()

    async def start_planner(self) -> None:
        """Start the planner (the LPP worker process); maps are activated only after this."""
        await self.planner.start()
        self._planner_started.set()

    async def activate(self, path: Path, expect_bundle_id: str | None = None, install: bool = True,
                       guarded: bool = True) -> MapBundle:
        """Load ``path``, check it (and, when ``guarded``, the guard), install it and make it current;
        a refusal of a guarded (uploaded) bundle is posted as `MapRejected` before it is raised."""
        try:
            return await self._activate(path, expect_bundle_id, install, guarded)
        except (MapError, OSError, ValueError, RuntimeError) as exc:   # incl. LppError from the planner
            if guarded:
                self._post(MapRejected(expect_bundle_id or Path(path).name, str(exc)))
            raise

    async def _activate(self, path: Path, expect_bundle_id: str | None, install: bool, guarded: bool) -> MapBundle:
        await self._planner_started.wait()
        async with self._lock:
            bundle = await asyncio.to_thread(MapBundle.load, path, self.limits)
            if expect_bundle_id is not None and bundle.bundle_id != expect_bundle_id:
                raise MapError(f"map_begin.bundle_id: {expect_bundle_id!r} announced, but the file is "
                               f"bundle {bundle.bundle_id!r}")
            problem = self._guard(bundle) if guarded and self._guard is not None else None
            if problem is not None:
                raise MapError(problem)
            if install and Path(path).resolve() != self.store.bundle_path(bundle.bundle_id).resolve():
                if Path(path).parent.resolve() == self.store.transfers_dir.resolve():
                    final = await asyncio.to_thread(self.store.install_bundle_file, bundle.bundle_id, Path(path))
                else:
                    data = await asyncio.to_thread(Path(path).read_bytes)
                    final = await asyncio.to_thread(self.store.install_bundle_bytes, bundle.bundle_id, data)
            else:
                final = self.store.bundle_path(bundle.bundle_id) if install else Path(path)
            checker = await asyncio.to_thread(ObstacleChecker.from_bundle, bundle, self.envelope)
            await self.planner.update_map(final, bundle)
            if install:
                await asyncio.to_thread(self.store.set_current_bundle, bundle.bundle_id, bundle.checksum)
            self.bundle = bundle
            log.info("map %s active (%s)", bundle.bundle_id, final,
                     extra={"event": "map_active", "bundle_id": bundle.bundle_id, "path": str(final)})
            self._post(MapUpdated(bundle.bundle_id, bundle.checksum, checker))
            return bundle

    async def load_initial(self, fallback: Path | None) -> MapBundle | None:
        cur = await asyncio.to_thread(self.store.current_bundle)
        for path, install in ([(cur[0], False)] if cur else []) + ([(fallback, True)] if fallback else []):
            try:
                return await self.activate(path, install=install, guarded=False)
            except (MapError, OSError, StratosError) as exc:     # StoreError, PlannerError
                log.error("map %s unusable: %s", path, exc, extra={"event": "map_unusable", "path": str(path),
                                                                 "error": str(exc)})
        log.warning("no map bundle: plans are refused until one is uploaded", extra={"event": "no_map"})
        return None
