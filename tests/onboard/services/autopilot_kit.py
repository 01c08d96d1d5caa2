"""Real processes for the daemon-against-PX4-behaviour tests: `stratos-sil` (with the PX4 behaviour
injected: ``--param``, ``--fault``, stdin faults, a second link), `stratos-onboard run` and the
ground link holder, on a flat synthetic map (no SRTM); the MAVSDK ground station on the SIL's
second link is `mavsdk_gcs.GcsListener`."""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla

from gcs.mission_runner.procs import ProcessSet, RunError
from mavsdk_gcs import GcsListener
from gcs.mission_runner.run import MissionSpec, Vehicle, _read_jsonl, free_port
from shared.plan import Plan, Status, Waypoint
from shared.plan.codec import save_plan_file

SPEED = 30.0


def _first(hits: Callable[[], list[dict[str, Any]]], timeout_s: float, why: Callable[[], str]) -> dict[str, Any]:
    """The first of ``hits()`` once there is one, polled for ``timeout_s``; else AssertionError(why())."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        found = hits()
        if found:
            return found[0]
        time.sleep(0.1)
    raise AssertionError(why())


@dataclass
class Run:
    v: Vehicle
    uplink: Any
    plan: Plan
    bundle: Any
    out: Path
    extra: dict[str, Any] = field(default_factory=dict)

    # -------------------------------------------------------------------- what the processes say
    def sil_events(self, kind: str | None = None, after: float = -1.0) -> list[dict[str, Any]]:
        return [e for e in _read_jsonl(self.v.run_dir / "sil_events.jsonl")
                if (kind is None or e.get("event") == kind) and float(e.get("t_wall_s", 0.0)) > after]

    def daemon_events(self, kind: str | None = None, after: float = -1.0) -> list[dict[str, Any]]:
        out = []
        for line in self.v.daemon.read("err").splitlines():
            if line.startswith("{"):
                with contextlib.suppress(ValueError):
                    e = json.loads(line)
                    if (kind is None or e.get("event") == kind) and float(e.get("t", 0.0)) > after:
                        out.append(e)
        return out

    def wait_state(self, pred: Callable[[Status], bool], timeout_s: float, what: str) -> Status:
        try:
            return self.v.observer().wait(pred, timeout_s, what, self.v.daemon.alive)
        except RunError as exc:
            raise AssertionError(f"{exc}\n{self.v.daemon.tail(30)}") from None

    def wait_daemon(self, kind: str, timeout_s: float, after: float = -1.0,
                    pred: Callable[[dict[str, Any]], bool] = lambda e: True) -> dict[str, Any]:
        return _first(lambda: [e for e in self.daemon_events(kind, after) if pred(e)], timeout_s,
                      lambda: f"no daemon {kind!r} within {timeout_s} s\n{self.v.daemon.tail(30)}")

    def wait_sil(self, kind: str, timeout_s: float, after: float = -1.0,
                 pred: Callable[[dict[str, Any]], bool] = lambda e: True) -> dict[str, Any]:
        return _first(lambda: [e for e in self.sil_events(kind, after) if pred(e)], timeout_s,
                      lambda: f"no SIL {kind!r} within {timeout_s} s\n{self.v.sil.tail(20)}")

    def sil_mode(self) -> str:
        modes = self.sil_events("mode_changed")
        return modes[-1]["mode"] if modes else "AUTO.LOITER"

    def fault(self, line: str) -> float:
        """Inject a SIL fault now (its stdin control line); the wall time it was sent."""
        t = time.time()
        self.v.sil.send_line(line)
        return t

    def command(self, text: str) -> Any:
        from shared.plan import Command
        return self.uplink.send_command(Command.parse(text))

    def fly_plan(self, min_seq: int = 2) -> Status:
        r = self.uplink.send_plan(self.plan)
        assert r.accepted, r.reason
        r = self.command("start")
        assert r.accepted, r.reason
        return self.wait_state(lambda s: s.state == "MISSION" and s.mission_current_seq >= min_seq, 40,
                               f"MISSION at item {min_seq}")


@contextlib.contextmanager
def flying(tmp_path: Path, *, x1_m: float = 8000.0, sil_args: tuple[str, ...] = (),
           daemon_config: dict[str, Any] | None = None, push_map: bool = True, **spec: Any) -> Iterator[Run]:
    """SIL + daemon + link holder on the flat map, the map pushed; the plan (eastbound from
    x = -5 km to ``x1_m`` at 1000 m) is not sent yet."""
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "free.bundle")
    plan = east_plan(bundle, x0=-5000.0, x1=x1_m)
    ppath = tmp_path / "plan.json"
    save_plan_file(plan, ppath)
    start, home = lla(-6000.0, 0.0, CRUISE_M), lla(-8000.0, 0.0, CRUISE_M)
    ms = MissionSpec(name="autopilot", bundle_path=bpath, plan_path=ppath,
                     start=(start.lat_deg, start.lon_deg, CRUISE_M, 90.0),
                     home=Waypoint(home.lat_deg, home.lon_deg, CRUISE_M, 270.0), speed=SPEED,
                     budget_s=spec.pop("budget_s", 1.0), max_attempts=3, sil_args=sil_args,
                     daemon_config=daemon_config or {}, **spec)
    with ProcessSet() as procs:
        v = Vehicle(ms, tmp_path / "run", procs).start()
        uplink = v.open_uplink()
        uplink.on_status()
        try:
            if push_map:
                r = uplink.push_map(bpath, bundle_id=bundle.bundle_id)
                assert r.accepted, r.reason
            yield Run(v, uplink, plan, bundle, tmp_path)
        finally:
            uplink.close()


__all__ = ["GcsListener", "Run", "flying", "free_port"]
