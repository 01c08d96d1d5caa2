"""`DaemonObserver`: what a mission run knows about the onboard daemon, which is only what the
daemon publishes: its `Status` (state, reason, progress, plan, map, mission id and kind; at the
telemetry rate and on every state or mission change) and a `MissionReport` of each mission it
flies (`shared.plan.keys`), received over Zenoh by an unsigned `ZenohUplink` that holds no link
token and sends nothing. The daemon's files (``cache/state.json``) are its own and never read.

Both streams keep coming after the ground link is silenced: the daemon publishes whether or not
a ground station listens, and this session is not the one whose silence is the link loss.

Threading: the callbacks run on Zenoh threads and only append under one lock; the readers
(`latest`, `take`, `report`, `wait`) run on the orchestrator's thread. ``close()`` is idempotent.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from gcs.mission_runner.procs import RunError
from shared.plan import Status
from shared.plan.schemas import MissionReport


class DaemonObserver:
    """Statuses and mission reports of one vehicle, as they arrive."""

    def __init__(self, uplink: Any) -> None:
        self._uplink = uplink
        self._lock = threading.Lock()
        self._latest: Status | None = None
        self._fresh: list[Status] = []
        self._reports: dict[str, MissionReport] = {}
        uplink.on_status(self._on_status)
        uplink.on_mission(self._on_mission)

    def _on_status(self, s: Status) -> None:
        with self._lock:
            self._latest = s
            self._fresh.append(s)
            del self._fresh[:-10_000]          # nobody taking: keep the recent ones only

    def _on_mission(self, r: MissionReport) -> None:
        with self._lock:
            self._reports[r.mission_id] = r

    def latest(self) -> Status | None:
        """The newest status (None before the first one)."""
        with self._lock:
            return self._latest

    def take(self) -> list[Status]:
        """Every status received since the last call, in arrival order."""
        with self._lock:
            out, self._fresh = self._fresh, []
        return out

    def report(self, mission_id: str) -> MissionReport | None:
        """The report of mission ``mission_id`` (None until it arrived)."""
        with self._lock:
            return self._reports.get(mission_id)

    def wait_report(self, mission_id: str, timeout_s: float = 6.0) -> MissionReport:
        """The report of mission ``mission_id``, waiting up to ``timeout_s`` (it is published
        with the status that first names the mission, and again every 5 s)."""
        end = time.monotonic() + timeout_s
        while (r := self.report(mission_id)) is None:
            if time.monotonic() > end:
                raise RunError(f"no report of mission {mission_id} within {timeout_s:g} s")
            time.sleep(0.02)
        return r

    def wait(self, pred: Callable[[Status], bool], timeout_s: float, what: str,
             alive: Callable[[], bool] | None = None) -> Status:
        """The first latest status for which ``pred`` holds; `RunError` after ``timeout_s``
        (or at once when ``alive()`` says the daemon is gone)."""
        end = time.monotonic() + timeout_s
        s = self.latest()
        while time.monotonic() < end:
            s = self.latest()
            if s is not None and pred(s):
                return s
            if alive is not None and not alive():
                break
            time.sleep(0.05)
        last = f"{s.state}: {s.reason}" if s is not None else "no status"
        raise RunError(f"no {what} within {timeout_s:g} s (last status {last})")

    def close(self) -> None:
        self._uplink.close()
