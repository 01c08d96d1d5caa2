"""The fault-injection matrix (issue 15.7) against the real processes on 127.0.0.1.

    .venv/bin/python bench/faults.py [--quick] [--only NAME,...] [--speed X] [--json] [--out DIR]

Every fault runs on a vehicle of real processes (`tests/onboard/services/fault_rig.py`):
`stratos-sil` (with its dataman), `stratos-onboard run` (MAVSDK, the OMPL worker), the ground
side of `gcs.mission_runner` (`stratos-gcs link` holding the link, a signed uplink, the daemon
observed only through what it publishes), on the flat synthetic 20 x 20 km map with a straight
13 km eastbound plan. The faults:

| name | what is done |
|---|---|
| kill_in_states | SIGKILL of the daemon (and its worker) in IDLE, READY, MISSION, REPLANNING, GOTO, HOLD, RTH_PLANNING, RTH, HOME, then started again |
| sil_restart | SIGKILL + restart of the SIL mid-mission, with and without its dataman |
| link_flapping | the link holder SIGSTOPped / SIGCONTed, silences and up times uniform in 1-10 s, for 10 min of flight at x1 (``--quick``: 1 min) |
| flood_during_rth | during a return home: `flood_peer.py` (unsigned 14 MB, forged plans / maps / commands) and signed commands at 20 Hz |
| full_disk | the cache on a 96 MiB tmpfs of its own (a user + mount namespace, `unshare`), filled mid-mission, state changes, a map push, then freed |
| read_only | the same tmpfs remounted read-only mid-mission, state changes, then read-write again |
| corrupt_files | daemon killed, ``state.json``, ``replay.json`` and its mirror turned to garbage, started again |
| clock_step | the daemon's wall clock stepped +1 h, then -1 h, then back (an injected clock: `stepped_clock.py`) |

For each: whether the invariants held — the aircraft keeps a safe mission (the daemon's state
is the one it had or the documented fallback, the SIL flies or loiters, never crashed), no data
lost (plan, mission, map and replay protection as before the fault), no crash (the daemon never
exits unless killed), the daemon's RSS under 250 MB, the status loop never stalled over 1 s
(``stall``: one status period subtracted from the largest gap between the daemon's publication
times, its deliberate downtime excluded; ``rx gap``: the largest gap as received here, transport
and this process's scheduling included) — and the recovery time (defined per fault in its
docstring, shown in its ``detail``). Prints a table (stderr) and, with ``--json``, one
JSON document on stdout. Figures depend on the machine's load: the load average is printed
with them. ``--quick`` is a smoke run (a few minutes); the full matrix takes tens of minutes.
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (first: bench/onboard.py must not shadow the package)

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
SERVICES = ROOT / "tests" / "onboard" / "services"
sys.path.append(str(SERVICES))             # appended: tests/ must not shadow the packages
sys.path.append(str(ROOT / "tests" / "onboard" / "adapters"))

from gcs.mission_runner.run import MissionSpec  # noqa: E402
from shared.plan import Command, Status  # noqa: E402

from fault_rig import FaultRig, flat_plan, flat_spec, stepped_clock, tmpfs_cache, wait_until  # noqa: E402
from onboard_fixtures import CRUISE_M, flat_bundle, lla  # noqa: E402

RSS_LIMIT_MB = 250.0
STALL_LIMIT_S = 1.0
STATUS_PERIOD_S = 0.2                       # telemetry 5 Hz (the mission runner's config)
FLYING = frozenset({"MISSION", "REPLANNING", "GOTO", "RTH_PLANNING", "RTH", "HOME", "HOLD", "COMPLETE",
                    "NAIVE_RTL"})


@dataclass
class Row:
    fault: str
    held: bool
    recovery_s: float | None
    rss_max_mb: float
    stall_max_s: float
    detail: str
    recv_gap_max_s: float
    problems: list[str] = field(default_factory=list)


class Monitor:
    """Samples the daemon's RSS and the gaps between the statuses it publishes; ``down()`` marks
    a deliberate downtime (a kill) whose gap is not a stall. A stall is measured by the daemon's
    own publication times (``t_unix_ns``), so that this process's scheduling on a loaded machine
    does not count; a gap that differs from the one seen here by over a minute is a step of the
    daemon's wall clock (the clock_step fault) and the gap seen here is used instead. The gaps
    seen here (transport included) are kept as ``recv_gap_max``."""

    def __init__(self, rig: FaultRig) -> None:
        self.rig = rig
        self.rss_max = 0.0
        self.stall_max = 0.0
        self.recv_gap_max = 0.0
        self.states: list[tuple[float, str, str]] = []
        self._last: tuple[float, int] | None = None
        self._down = False
        self._stop = threading.Event()
        self._lock = threading.Lock()
        rig.on_status(self._on_status)
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _on_status(self, s: Status) -> None:
        now = time.monotonic()
        with self._lock:
            if self._last is not None and not self._down:
                recv = now - self._last[0]
                pub = (s.t_unix_ns - self._last[1]) / 1e9
                gap = recv if abs(pub - recv) > 60.0 else pub
                self.stall_max = max(self.stall_max, gap - STATUS_PERIOD_S)
                self.recv_gap_max = max(self.recv_gap_max, recv)
            self._last = (now, s.t_unix_ns)
            if not self.states or self.states[-1][1] != s.state:
                self.states.append((now, s.state, s.reason))

    def _sample(self) -> None:
        while not self._stop.wait(0.25):
            self.rss_max = max(self.rss_max, self.rig.daemon_rss_mb())

    def down(self) -> None:
        with self._lock:
            self._down, self._last = True, None

    def up(self) -> None:
        with self._lock:
            self._down, self._last = False, None

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2)


def run_fault(name: str, tmp: Path, spec: MissionSpec, body: Callable[[FaultRig, Monitor, list[str]], tuple[float | None, str]],
              **rig_kw: Any) -> Row:
    """Start a rig, run ``body`` (which returns the recovery time and a detail, appending broken
    invariants to its list), check the common invariants, stop the rig."""
    problems: list[str] = []
    rig = FaultRig(tmp / name, spec, **rig_kw)
    mon: Monitor | None = None
    recovery, detail = None, ""
    try:
        rig.start()
        mon = Monitor(rig)
        recovery, detail = body(rig, mon, problems)
    except AssertionError as exc:
        problems.append((str(exc).splitlines() or [repr(exc)])[0][:300])
    except Exception as exc:  # noqa: BLE001 - a broken run is a failed row, the matrix goes on
        problems.append(f"{type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''}")
    finally:
        if mon is not None:
            mon.stop()
        try:
            if rig.daemon is not None and not rig.daemon.alive() and rig.daemon.returncode() not in (None, -9):
                problems.append(f"the daemon exited with {rig.daemon.returncode()}")
            if rig.sil is not None and rig.sil_events("crash"):
                problems.append("the SIL aircraft crashed")
        finally:
            rig.close()
    rss, stall, recv = (mon.rss_max, mon.stall_max, mon.recv_gap_max) if mon is not None else (0.0, 0.0, 0.0)
    if rss >= RSS_LIMIT_MB:
        problems.append(f"RSS {rss:.0f} MB >= {RSS_LIMIT_MB:g} MB")
    if stall > STALL_LIMIT_S:
        problems.append(f"status stalled {stall:.2f} s")
    return Row(name, not problems, recovery, round(rss, 1), round(max(stall, 0.0), 3), detail, round(recv, 3), problems)


# ----------------------------------------------------------------------------------- the faults
def restart_and_wait(rig: FaultRig, mon: Monitor, pred: Callable[[Status], bool], what: str,
                     before: Callable[[], None] = lambda: None) -> float:
    mon.down()
    rig.kill_daemon()
    before()
    t0 = time.monotonic()
    rig.start_daemon()
    mon.up()
    rig.wait(lambda s: s.autopilot_connected and pred(s), 60, what)
    return time.monotonic() - t0


def start_after_restart(rig: FaultRig, timeout_s: float = 20.0) -> None:
    """``start`` once the restarted daemon has checked the autopilot's parameters (until then it
    refuses every start, by design: onboard.core.mission.autopilot_params)."""
    t_end = time.monotonic() + timeout_s
    while True:
        r = rig.command("start")
        if r.accepted or "parameters not checked yet" not in r.reason or time.monotonic() > t_end:
            break
        time.sleep(0.2)
    assert r.accepted, f"start refused: {r.reason}"


def kill_in_states(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
    """Kill in each state; recovery: from the new daemon's start to its first status in the
    expected state with the autopilot connected (and the same plan and mission). The planning
    states last less than a status period on the flat map, so the daemon is killed in them right
    after the request that started them was acknowledged (acknowledged = on disk: the state read
    back from ``state.json`` at the kill is checked); they resume as the state they fly in and
    plan again, so their recovery ends with the planned result flown (a new mission, RTH)."""
    plan = flat_plan(rig.spec)
    times: dict[str, float] = {}

    def kill(state: str, expect: Callable[[Status], bool] | None = None, request: str = "", resumes: str = "") -> None:
        if request:
            r = rig.command(request)
            assert r.accepted, r.reason
            on_disk = rig.durable_state()
            if on_disk != state:
                problems.append(f"{state}: {on_disk} on disk after {request!r} was acknowledged")
                return
            s0 = rig.status()
        else:       # killed once the state is on disk (a transition is persisted within ms)
            s0 = rig.wait(lambda s: s.state == state, 30, state)
            try:
                wait_until(lambda: rig.durable_state() == state, 5, f"{state} on disk")
            except AssertionError:
                problems.append(f"{state}: not on disk 5 s after it was published ({rig.durable_state()} there)")
                return
        want = expect or (lambda s: s.state == s0.state and s.plan_id == s0.plan_id and s.mission_id == s0.mission_id)
        try:        # a planning state's restored status is at once replaced by the planning itself
            times[state] = restart_and_wait(rig, mon, lambda s: want(s) and (bool(request) or s.reason.startswith(
                "restored")), f"{state} restored")
        except AssertionError as exc:
            problems.append(f"{state}: {str(exc).splitlines()[0]}")
            return
        restored = rig.daemon_events("restored", current=True)
        if request and (not restored or restored[0]["state"] != resumes):
            problems.append(f"{state}: restored as {restored[0]['state'] if restored else None}, not {resumes}")
    time.sleep(2.5)       # heartbeats are persisted every 2 s: earlier, the table is lost (a lock-out, by design)
    kill("IDLE", lambda s: s.state == "IDLE")
    from shared.maps import MapBundle
    r = rig.uplink.push_map(rig.spec.bundle_path, bundle_id=MapBundle.load(rig.spec.bundle_path).bundle_id)
    assert r.accepted, r.reason
    assert rig.uplink.send_plan(plan).accepted
    kill("READY")
    start_after_restart(rig)
    rig.wait(lambda s: s.state == "MISSION" and s.mission_current_seq >= 3, 60, "the mission flown")
    kill("MISSION")
    m0 = rig.status().mission_id
    kill("REPLANNING", lambda s: s.state == "MISSION" and s.mission_id != m0, request="replan",
         resumes="MISSION")                                     # resumes MISSION and plans again: a new mission
    target = lla(3000.0, 2000.0, CRUISE_M)
    assert rig.command(f"goto {target.lat_deg},{target.lon_deg},{CRUISE_M},90").accepted
    kill("GOTO")
    assert rig.command("hold").accepted
    kill("HOLD")
    kill("RTH_PLANNING", lambda s: s.state == "RTH", request="rth", resumes="HOLD")   # resumes HOLD, plans home
    kill("RTH")
    rig.wait(lambda s: s.state == "HOME", 240, "HOME")
    kill("HOME")
    missing = [st for st in ("IDLE", "READY", "MISSION", "REPLANNING", "GOTO", "HOLD", "RTH_PLANNING", "RTH", "HOME")
               if st not in times]
    if missing:
        problems.append(f"not recovered in {missing}")
    worst = max(times.values()) if times else None
    return worst, "restart -> restored state: " + ", ".join(f"{k} {v:.1f} s" for k, v in times.items())


def sil_restart(keep: bool) -> Callable[[FaultRig, Monitor, list[str]], tuple[float | None, str]]:
    def body(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
        """Recovery: from the SIL's restart to AUTO.MISSION again with the daemon following."""
        plan = flat_plan(rig.spec)
        rig.fly(plan)
        rig.wait(lambda s: s.mission_current_seq >= 8, 60, "progress")
        t0 = time.monotonic()
        rig.restart_sil(keep_mission=keep)
        k = max(e["seq"] for e in rig.sil_events("item_reached")) + 1
        wait_until(lambda: rig.sil_status()["mode"] == "AUTO.MISSION", 30, "the mission flown again", 0.1)
        dt = time.monotonic() - t0
        wait_until(lambda: rig.sil_events("item_reached", since_boot=True), 30, "an item reached")
        first = rig.sil_events("item_reached", since_boot=True)[0]["seq"]
        if first < k:
            problems.append(f"flew back to item {first} (was flying to {k})")
        s = rig.wait(lambda s: s.state == "MISSION" and s.mission_current_seq >= k, 20, "the daemon following")
        if s.plan_id != plan.plan_id:
            problems.append("plan changed")
        ups = len(rig.sil_events("mission_uploaded", since_boot=True))
        return dt, f"{'kept by the dataman' if keep else 'uploaded again'} ({ups} uploads), next item {first} >= {k}"
    return body


def link_flapping(flight_s: float) -> Callable[[FaultRig, Monitor, list[str]], tuple[float | None, str]]:
    def body(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
        """Recovery: the longest time from a silence to the return home being planned."""
        rng = random.Random(7)
        rig.fly(flat_plan(rig.spec))
        t_end = time.monotonic() + flight_s / rig.spec.speed
        n, reactions, silent_since = 0, [], None
        while time.monotonic() < t_end:
            rig.link.pause()
            silent_since, n = time.monotonic(), n + 1
            quiet = rng.uniform(1.0, 10.0)
            while time.monotonic() - silent_since < quiet:
                s = rig.status()
                if s is not None and s.state in ("RTH_PLANNING", "RTH") and not reactions:
                    reactions.append(time.monotonic() - silent_since)
                time.sleep(0.05)
            rig.link.resume()
            time.sleep(rng.uniform(1.0, 10.0))
            s = rig.status()
            if s is None or s.state not in FLYING:
                problems.append(f"state {s.state if s else None} while airborne")
        states = [st for _, st, _ in mon.states]
        if "RTH" not in states and "HOME" not in states:
            problems.append("no return home after the silences")
        return (reactions[0] if reactions else None), f"{n} silences over {flight_s:.0f} s of flight; states {dedupe(states)}"
    return body


def dedupe(xs: list[str]) -> list[str]:
    return [x for i, x in enumerate(xs) if i == 0 or xs[i - 1] != x]


def flood_during_rth(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
    """Recovery: none (nothing may be lost); the slowest signed command during the flood."""
    from shared.plan import key_id_of, load_private_key
    rig.fly(flat_plan(rig.spec))
    assert rig.command("rth").accepted
    rig.wait(lambda s: s.state == "RTH", 30, "RTH")
    peer = subprocess.Popen([sys.executable, str(SERVICES / "flood_peer.py"), rig.endpoint,
                             key_id_of(load_private_key(rig.key)), "15"], stdout=subprocess.PIPE, text=True)
    rtts = []
    end = time.monotonic() + 15
    while time.monotonic() < end:
        t0 = time.perf_counter()
        r = rig.uplink.send_command(Command("start"))           # verified, refused by the core (not READY)
        rtts.append(time.perf_counter() - t0)
        if "needs state READY" not in r.reason:
            problems.append(f"signed command answered {r.reason!r}")
            break
        time.sleep(0.05)
    out, _ = peer.communicate(timeout=60)
    s = rig.status()
    if s is None or s.state not in ("RTH", "HOME"):
        problems.append(f"state {s.state if s else None} after the flood")
    sent = json.loads(out.split("SENT ", 1)[1]) if "SENT " in out else {}
    return None, (f"{len(rtts)} signed commands, slowest {max(rtts) * 1e3:.0f} ms; flood sent {sent}; "
                  f"state {s.state if s else None}")


def disk_fault(kind: str) -> Callable[[FaultRig, Monitor, list[str]], tuple[float | None, str]]:
    def body(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
        """Recovery: from the disk usable again to the state changed meanwhile (HOLD) durable."""
        cache = rig.cache_dir
        rig.fly(flat_plan(rig.spec))
        if kind == "full":
            rig.in_daemon_ns(f'dd if=/dev/zero of="{cache}/filler" bs=64k 2>/dev/null; sync')
        else:
            rig.in_daemon_ns(f'mount -o remount,ro "{cache}"')
        assert rig.command("hold").accepted
        rig.wait(lambda s: s.state == "HOLD", 20, "HOLD")
        time.sleep(2.5)                                       # the persist service retries meanwhile
        if rig.durable_state() == "HOLD":
            problems.append(f"HOLD written to a {kind} disk?")
        other = flat_bundle(ground_m=450.0)                   # a new map: it must be written to be used
        opath = other.save(rig.run_dir / "other.bundle")
        r = rig.uplink.push_map(opath, bundle_id=other.bundle_id)
        if r.accepted:
            problems.append(f"a map accepted on a {kind} disk")
        s = rig.status()
        if s is None or s.map_bundle_id == other.bundle_id or s.state != "HOLD":
            problems.append("the map or the state changed")
        failures = len(rig.daemon_events("persist_failed", current=True))
        t0 = time.monotonic()
        rig.in_daemon_ns(f'rm -f "{cache}/filler"' if kind == "full" else f'mount -o remount,rw "{cache}"')
        wait_until(lambda: rig.durable_state() == "HOLD", 20, "the HOLD durable")
        dt = time.monotonic() - t0
        r2 = rig.uplink.push_map(opath, bundle_id=other.bundle_id)
        if not r2.accepted:
            problems.append(f"map refused once the disk is back: {r2.reason}")
        assert rig.command("resume").accepted
        rig.wait(lambda s: s.state == "MISSION", 20, "MISSION resumed")
        return dt, (f"{failures} failed writes logged, flying on; a map push while {kind}: "
                    f"{r.reason[:80]!r}; accepted once the disk was back")
    return body


def corrupt_files(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
    """Recovery: from the restart to the adopted state; then how long requests stay refused."""
    rig.fly(flat_plan(rig.spec))
    rig.wait(lambda s: s.mission_current_seq >= 5, 60, "progress")

    def garble() -> None:
        for name in ("state.json", "replay.json", "replay.mirror.json"):
            (rig.cache_dir / name).write_bytes(os.urandom(2000))
    mon.down()
    rig.kill_daemon()
    garble()
    t0 = time.monotonic()
    rig.start_daemon()
    mon.up()
    # the adopted state may never be published: with the link already lost (the replay lock-out
    # refuses heartbeats too) the same step plans the return home; the log says what was adopted
    wait_until(lambda: rig.daemon_events("adopted", current=True), 60, "the adoption")
    dt = time.monotonic() - t0
    adopted = rig.daemon_events("adopted", current=True)[0]
    if adopted["state"] != "MISSION":
        problems.append(f"adopted {adopted['state']}, not MISSION")
    s = rig.status()
    t0 = time.monotonic()
    r = rig.command("hold")
    refused = r.reason
    while not r.accepted and time.monotonic() - t0 < 90:
        time.sleep(1.0)
        r = rig.command("hold")
    lockout = time.monotonic() - t0
    if not r.accepted:
        problems.append("commands still refused after 90 s")
    after = [(st, why) for t, st, why in mon.states if t >= t0 - dt]
    if any(st in ("IDLE", "READY") and "asking the autopilot" not in why for st, why in after):
        problems.append(f"IDLE while airborne: {after}")        # "state corrupt: asking ..." is the wait
    states = dedupe([st for _, st, _ in mon.states])
    return dt, (f"adopted {adopted['state']}; first request refused ({refused[:40]}...), accepted again "
                f"after {lockout:.0f} s (replay lock-out); states {states}")


def clock_step(rig: FaultRig, mon: Monitor, problems: list[str]) -> tuple[float | None, str]:
    """Recovery: from the clock stepped back to the first signed request accepted again."""
    from shared.plan import Signer, load_private_key
    offset = rig.run_dir / "clock_offset"
    rig.fly(flat_plan(rig.spec))
    wire = Signer(load_private_key(rig.key), rig.spec.vehicle_id).sign(Command("start"))
    first = rig.send_raw("cmd", wire)                       # verified, refused by the core (not READY)
    notes = []
    for step in (3600, -3600):
        offset.write_text(str(step))
        time.sleep(0.6)
        r = rig.command("start")
        notes.append(f"{step:+d} s: {r.reason.split(':')[0]}")
        time.sleep(4.0)
        s = rig.status()
        notes.append(f"state {s.state if s else None}")
    offset.write_text("0")
    t0 = time.monotonic()
    wait_until(lambda: rig.command("start").reason.startswith("command.kind"), 30, "requests verified again", 0.2)
    dt = time.monotonic() - t0
    again = rig.send_raw("cmd", wire)
    if not first.startswith("command.kind") or not again.startswith("replayed_seq"):
        problems.append(f"captured command: first {first!r}, replayed {again!r}")
    s = rig.status()
    if s is None or s.state not in FLYING:
        problems.append(f"state {s.state if s else None}")
    return dt, "; ".join(notes) + f"; a command sent before the steps, replayed after: {again.split(':')[0]}"


# ----------------------------------------------------------------------------------- the matrix
def faults(quick: bool, speed: float) -> dict[str, Callable[[Path], Row]]:
    flap_s = 60.0 if quick else 600.0

    def with_rig(name: str, body: Any, speed_x: float = speed,
                 wrap: Callable[[Path], Callable[[list[str]], list[str]]] | None = None) -> Callable[[Path], Row]:
        """The row ``name``: ``body`` on a rig in ``tmp/name`` (``wrap(run_dir)`` wraps its daemon)."""
        return lambda tmp: run_fault(name, tmp, flat_spec(tmp, speed=speed_x), body,
                                     wrap=wrap(tmp / name) if wrap else None)

    def clock(run_dir: Path) -> Callable[[list[str]], list[str]]:
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "clock_offset").write_text("0")
        return stepped_clock(run_dir / "clock_offset")
    return {
        "kill_in_states": with_rig("kill_in_states", kill_in_states),
        "sil_restart_dataman": with_rig("sil_restart_dataman", sil_restart(True)),
        "sil_restart_no_dataman": with_rig("sil_restart_no_dataman", sil_restart(False)),
        "link_flapping": with_rig("link_flapping", link_flapping(flap_s), speed_x=1.0),
        "flood_during_rth": with_rig("flood_during_rth", flood_during_rth),
        "full_disk": with_rig("full_disk", disk_fault("full"), wrap=lambda d: tmpfs_cache(d.resolve() / "cache")),
        "read_only": with_rig("read_only", disk_fault("ro"), wrap=lambda d: tmpfs_cache(d.resolve() / "cache")),
        "corrupt_files": with_rig("corrupt_files", corrupt_files),
        "clock_step": with_rig("clock_step", clock_step, wrap=clock),
    }


def table(rows: list[Row]) -> str:
    out = [f"{'fault':<24} {'held':<5} {'recovery':>9} {'RSS MB':>7} {'stall s':>8} {'rx gap s':>8}  detail"]
    for r in rows:
        rec = f"{r.recovery_s:.1f} s" if r.recovery_s is not None else "-"
        out.append(f"{r.fault:<24} {'yes' if r.held else 'NO':<5} {rec:>9} {r.rss_max_mb:>7.0f} {r.stall_max_s:>8.2f} "
                   f"{r.recv_gap_max_s:>8.2f}  {r.detail}" + (f"  PROBLEMS: {'; '.join(r.problems)}" if r.problems else ""))
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smoke run: 1 min of link flapping instead of 10")
    ap.add_argument("--only", default="", help="comma-separated fault names (default: all)")
    ap.add_argument("--speed", type=float, default=10.0, help="SIL speed-up (default 10; link flapping runs at x1)")
    ap.add_argument("--json", action="store_true", help="one JSON document on stdout")
    ap.add_argument("--out", type=Path, help="keep the run folders here (default: a temporary folder)")
    args = ap.parse_args(argv)
    table_of = faults(args.quick, args.speed)
    names = [n for n in args.only.split(",") if n] or list(table_of)
    unknown = [n for n in names if n not in table_of]
    if unknown:
        print(f"--only: unknown fault(s) {unknown}; known: {', '.join(table_of)}", file=sys.stderr)
        return 2
    tmp = (args.out or Path(tempfile.mkdtemp(prefix="stratos-faults-"))).resolve()
    tmp.mkdir(parents=True, exist_ok=True)
    rows = []
    load0 = os.getloadavg()
    t0 = time.monotonic()
    try:
        for n in names:
            print(f"fault {n} ...", file=sys.stderr, flush=True)
            row = table_of[n](tmp)
            rows.append(row)
            print(table([row]).splitlines()[1], file=sys.stderr, flush=True)
    finally:
        if args.out is None:
            shutil.rmtree(tmp, ignore_errors=True)
    load1 = os.getloadavg()
    print(f"\nload average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} at start, {load1[0]:.2f} {load1[1]:.2f} "
          f"{load1[2]:.2f} at end; {time.monotonic() - t0:.0f} s; speed x{args.speed:g}{' (quick)' if args.quick else ''}",
          file=sys.stderr)
    print(table(rows), file=sys.stderr)
    if args.json:
        print(json.dumps({"load_avg": [load0, load1], "quick": args.quick, "speed": args.speed,
                          "rows": [asdict(r) for r in rows], "all_held": all(r.held for r in rows)}))
    return 0 if all(r.held for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
