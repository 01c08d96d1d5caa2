"""`FaultRig`: one vehicle of real processes on 127.0.0.1 whose parts can be killed, restarted,
silenced or starved, for the recovery tests (`test_daemon_recovery.py`) and `bench/faults.py`.

```
 SilProcess (stratos-sil --dataman FILE)  <- restart(keep_mission): SIGKILL + start again in place
      ^ MAVLink UDP (MAVSDK)
 stratos-onboard run (cache/ = its state)  <- kill(): SIGKILL of its process group; start() again
      ^ Zenoh TCP
 stratos-gcs link (signed heartbeats)      <- pause() / resume(): SIGSTOP = a silent radio loss
 ZenohUplink (signed requests), DaemonObserver (its status and mission reports, never its files)
```

The daemon's configuration is the mission runner's (`gcs.mission_runner.run.MissionRunner`:
fresh keys, ``trusted_time: system`` beside a sped-up SIL) with ``extra`` merged one level deep;
``wrap(argv)`` may put the daemon's command inside another (a mount namespace with a small
tmpfs as its cache, a stepped clock). ``on_status`` callbacks see every status as it arrives.
The SIL's event file is rewritten at every start, so the rig keeps the events of earlier boots
(`sil_events`); each daemon start logs to a file of its own (`daemon_events` reads them all).

Resource handling: `close()` (also ``with``) stops everything, daemon first. Blocking: every
method blocks the calling thread for at most its timeout.
"""

from __future__ import annotations

import asyncio
import json
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from gcs.mission_runner.observe import DaemonObserver
from gcs.mission_runner.procs import Child, RunError
from gcs.mission_runner.run import MissionRunner, MissionSpec, _read_jsonl, _script, free_port
from shared.plan import Command, Plan, Reply, Signer, Status, Waypoint, load_private_key
from sil import SilProcess

from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla


def rss_mb(pid: int) -> float:
    """Resident memory of process ``pid`` in MB (0 when it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def _merge(doc: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    for k, v in extra.items():
        doc[k] = {**doc[k], **v} if isinstance(v, dict) and isinstance(doc.get(k), dict) else v
    return doc


class FaultRig:
    def __init__(self, run_dir: Path, spec: MissionSpec, *, extra: dict[str, Any] | None = None,
                 env: dict[str, str] | None = None, wrap: Callable[[list[str]], list[str]] | None = None) -> None:
        self.run_dir = Path(run_dir).resolve()
        self.spec = spec
        self.extra = extra or {}
        self.env = env
        self.wrap = wrap or (lambda argv: argv)
        self.sil: SilProcess | None = None
        self.daemon: Child | None = None
        self.link: Child | None = None
        self.uplink: Any = None
        self.observer: DaemonObserver | None = None
        self.cache_dir = self.run_dir / "cache"
        self._daemons: list[Child] = []
        self._old_sil_events: list[dict[str, Any]] = []
        self._sil_err: Any = None

    # ------------------------------------------------------------------ start and stop
    def start(self) -> FaultRig:
        run_dir, spec = self.run_dir, self.spec
        run_dir.mkdir(parents=True, exist_ok=True)
        self.key, pub = MissionRunner.make_keys(run_dir)
        self.mav_port, zenoh_port = free_port(), free_port(socket.SOCK_STREAM)
        self.endpoint = f"tcp/127.0.0.1:{zenoh_port}"
        self.config = MissionRunner.write_daemon_config(spec, run_dir, pub, self.mav_port, zenoh_port)
        self.config.write_text(yaml.safe_dump(_merge(yaml.safe_load(self.config.read_text()), self.extra),
                                              sort_keys=False))
        h = spec.home
        lat, lon, alt, hdg = spec.start
        self._sil_err = open(run_dir / "sil.err", "a", encoding="utf-8")
        self.sil = SilProcess(["--connect", f"udpout:127.0.0.1:{self.mav_port}",
                               "--home", f"{h.lat_deg},{h.lon_deg},{h.alt_amsl_m}", "--start", f"{lat},{lon},{alt},{hdg}",
                               "--map", str(spec.bundle_path), "--speed", str(spec.speed), "--seed", str(spec.seed),
                               "--events", str(run_dir / "sil_events.jsonl"), "--dataman", str(run_dir / "dataman.json")],
                              stderr=self._sil_err, env=self.env, ready_timeout_s=60.0).start()
        self.start_daemon()
        self.link = Child("link", [*_script("stratos-gcs"), "link", "--vehicle", spec.vehicle_id, "--connect",
                                   self.endpoint, "--key", str(self.key), "--timeout", "20"], run_dir, env=self.env).start()
        self.link.wait_for(lambda ln: ln.startswith("holding the ground link"), 60, "the link holder", which="err")
        from gcs.adapters.uplink import UplinkConfig, ZenohUplink
        self.uplink = ZenohUplink(UplinkConfig(spec.vehicle_id, (self.endpoint,), timeout_s=20.0),
                                  Signer(load_private_key(self.key), spec.vehicle_id))
        watcher = ZenohUplink(UplinkConfig(spec.vehicle_id, (self.endpoint,), timeout_s=20.0), None)
        if not (self.uplink.wait_connected(10.0) and watcher.wait_connected(10.0)):
            watcher.close()
            raise RunError(f"no Zenoh peer at {self.endpoint}")
        self.observer = DaemonObserver(watcher)
        self.watcher = watcher
        self.wait(lambda s: s.autopilot_connected, 60, "a status with the autopilot connected")
        return self

    def start_daemon(self, wait_ready: bool = True) -> Child:
        """Start ``stratos-onboard run`` on the rig's config and cache (again after a kill)."""
        n = len(self._daemons)
        argv = self.wrap([*_script("stratos-onboard"), "run", "--config", str(self.config)])
        self.daemon = Child(f"daemon{n}", argv, self.run_dir, env=self.env).start()
        self._daemons.append(self.daemon)
        if wait_ready:
            self.daemon.wait_for(lambda ln: '"event": "ready"' in ln, 60, "daemon ready", which="err")
            for session in (self.uplink, getattr(self, "watcher", None)):   # back in touch after a restart
                if session is not None and not session.wait_connected(20.0):
                    raise RunError(f"no Zenoh peer at {self.endpoint} after the daemon's start")
        return self.daemon

    def kill_daemon(self) -> int | None:
        """SIGKILL the daemon and its LPP worker (a crash, a power cut of the companion computer)."""
        d = self.daemon
        assert d is not None and d.proc is not None
        d.signal_group(signal.SIGKILL)
        d.proc.wait(10)
        return d.stop()

    def restart_sil(self, keep_mission: bool) -> None:
        """SIGKILL the SIL and start it again in place, with or without its dataman."""
        assert self.sil is not None
        self._old_sil_events += _read_jsonl(self.run_dir / "sil_events.jsonl")
        self.sil.restart(keep_mission=keep_mission)

    def close(self) -> None:
        for close in (self.uplink.close if self.uplink else None, self.observer.close if self.observer else None):
            if close is not None:
                try:
                    close()
                except Exception as exc:  # noqa: BLE001 - keep stopping the others
                    print(f"warning: closing failed: {exc!r}", file=sys.stderr)
        for child in [*reversed(self._daemons), self.link]:
            if child is not None:
                child.stop()
        if self.sil is not None:
            self.sil.stop()
        if self._sil_err is not None:
            self._sil_err.close()

    def __enter__(self) -> FaultRig:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ the ground side
    def fly(self, plan: Plan) -> Status:
        """Push the spec's map, upload ``plan``, start it; the status once the mission flies."""
        from shared.maps import MapBundle
        r = self.uplink.push_map(self.spec.bundle_path, bundle_id=MapBundle.load(self.spec.bundle_path).bundle_id)
        assert r.accepted, r.reason
        r = self.uplink.send_plan(plan)
        assert r.accepted, r.reason
        r = self.command("start")
        assert r.accepted, r.reason
        return self.wait(lambda s: s.state == "MISSION" and s.mission_current_seq >= 1, 60, "the mission flown")

    def command(self, text: str) -> Reply:
        return self.uplink.send_command(Command.parse(text))

    # ------------------------------------------------------------------ what can be observed
    def status(self) -> Status | None:
        assert self.observer is not None
        return self.observer.latest()

    def wait(self, pred: Callable[[Status], bool], timeout_s: float, what: str) -> Status:
        """The daemon's first published status for which ``pred`` holds (AssertionError with the
        daemon's log tail otherwise)."""
        assert self.observer is not None and self.daemon is not None
        try:
            return self.observer.wait(pred, timeout_s, what, self.daemon.alive)
        except RunError as exc:
            raise AssertionError(f"{exc}\n{self.daemon.tail(25)}") from None

    def sil_status(self) -> dict[str, Any]:
        assert self.sil is not None
        return self.sil.status()

    def sil_events(self, name: str | None = None, since_boot: bool = False) -> list[dict[str, Any]]:
        """The SIL's records (of every boot, or of the current one), optionally of one kind."""
        evs = ([] if since_boot else list(self._old_sil_events)) + _read_jsonl(self.run_dir / "sil_events.jsonl")
        return [e for e in evs if name is None or e.get("event") == name]

    def daemon_events(self, name: str | None = None, current: bool = False) -> list[dict[str, Any]]:
        """The daemon's JSON log records (of every start, or of the current one)."""
        out: list[dict[str, Any]] = []
        for d in ([self.daemon] if current else self._daemons):
            if d is None:
                continue
            for line in d.read("err").splitlines():
                if line.startswith("{"):
                    try:
                        e = json.loads(line)
                    except ValueError:
                        continue
                    if name is None or e.get("event") == name:
                        out.append(e)
        return out

    def on_status(self, callback: Callable[[Status], None]) -> None:
        """Call ``callback(status)`` (on a Zenoh thread) for every status the daemon publishes."""
        self.watcher.on_status(callback)

    def daemon_rss_mb(self) -> float:
        return rss_mb(self.daemon.pid) if self.daemon is not None and self.daemon.alive() else 0.0

    def durable_state(self) -> str | None:
        """The state in the daemon's ``state.json`` as a restart would read it (through the
        daemon's own mount namespace, where a `tmpfs_cache` lives), None when unreadable."""
        assert self.daemon is not None
        try:
            doc = json.loads(Path(f"/proc/{self.daemon.pid}/root{self.cache_dir}/state.json").read_text())
            return str(doc["snapshot"]["state"])
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def in_daemon_ns(self, script: str) -> None:
        """Run the shell ``script`` in the daemon's user + mount namespace (see `tmpfs_cache`)."""
        assert self.daemon is not None
        subprocess.run(["nsenter", "--target", str(self.daemon.pid), "--user", "--mount", "sh", "-c", script],
                       check=True, timeout=30, capture_output=True)

    def send_raw(self, kind: str, wire: bytes) -> str:
        """The reason of the vehicle's reply to the envelope ``wire`` sent on ``kind`` as it is (a replay)."""
        from zenoh_gcs_client import ZenohGcs

        async def go() -> str:
            gcs = await asyncio.to_thread(ZenohGcs, self.spec.vehicle_id, self.endpoint)
            try:
                return str(json.loads(await gcs.request(kind, wire, timeout_s=15))["reason"])
            finally:
                await gcs.close()
        return asyncio.run(go())


def flat_spec(tmp: Path, name: str = "faults", speed: float = 10.0, budget_s: float = 1.0) -> MissionSpec:
    """The rigs' mission: the flat 20 x 20 km map (saved once in ``tmp``), the aircraft 6 km west
    of the origin at cruise heading east, home 8 km west; `flat_plan` is flown on it."""
    bpath = tmp / "free.bundle"
    if not bpath.exists():
        flat_bundle().save(bpath)
    start, home = lla(-6000.0, 0.0, CRUISE_M), lla(-8000.0, 0.0, CRUISE_M)
    return MissionSpec(name=name, bundle_path=bpath, plan_path=tmp / "unused.json",
                       start=(start.lat_deg, start.lon_deg, CRUISE_M, 90.0),
                       home=Waypoint(home.lat_deg, home.lon_deg, CRUISE_M, 270.0), speed=speed, budget_s=budget_s)


def flat_plan(spec: MissionSpec, spacing: float = 100.0) -> Plan:
    """A straight 13 km eastbound plan on the spec's map (x -5 km to 8 km)."""
    from shared.maps import MapBundle
    return east_plan(MapBundle.load(spec.bundle_path), x0=-5000.0, x1=8000.0, spacing=spacing)


def tmpfs_cache(cache: Path, size: str = "96m") -> Callable[[list[str]], list[str]]:
    """A ``wrap`` running the daemon in a user + mount namespace of its own with a ``size`` tmpfs
    mounted on ``cache`` (a real file system that can be filled or remounted read-only)."""
    return lambda argv: ["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
                         'mkdir -p "$2" && mount -t tmpfs -o size="$1" tmpfs "$2" && shift 2 && exec "$@"',
                         "sh", size, str(cache), *argv]


def namespaces_work() -> bool:
    """Whether `tmpfs_cache` can work here (unshare/nsenter, unprivileged user namespaces)."""
    if not (shutil.which("unshare") and shutil.which("nsenter")):
        return False
    r = subprocess.run(["unshare", "--user", "--map-root-user", "--mount", "sh", "-c",
                        "mount -t tmpfs -o size=1m tmpfs /tmp"], capture_output=True, timeout=10)
    return r.returncode == 0


def stepped_clock(offset_file: Path) -> Callable[[list[str]], list[str]]:
    """A ``wrap`` running the daemon with a wall clock offset by the seconds in ``offset_file``
    (`stepped_clock.py`)."""
    script = str(Path(__file__).resolve().parent / "stepped_clock.py")
    return lambda argv: [sys.executable, script, str(Path(offset_file).resolve()), *argv[argv.index("run"):]]


def wait_until(pred: Callable[[], bool], timeout_s: float, what: str, period_s: float = 0.05) -> None:
    end = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > end:
            raise AssertionError(f"no {what} within {timeout_s:g} s")
        time.sleep(period_s)


__all__ = ["FaultRig", "flat_plan", "flat_spec", "namespaces_work", "rss_mb", "stepped_clock", "tmpfs_cache", "wait_until"]
