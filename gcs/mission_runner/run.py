"""Fly one mission end to end with the real processes: SIL autopilot, onboard daemon, GCS.

```
 MissionRunner.run(spec)                    run folder (everything the run wrote)
   keys + onboard.yaml  ------------------> keys/, onboard.yaml, cache/ (daemon state)
   stratos-sil --connect udpout:P  -------> sil.out/err, sil_events.jsonl, trajectory.csv
   stratos-onboard run --config    -------> daemon.out/err (JSON log lines)
   stratos-gcs link (signed heartbeats) --> link.out/err       <- SIGSTOP = silent link loss
   stratos-gcs map push / upload --start -> push*.out, upload.out
   timed actions (set_goal, replan, map push, link loss) by mission time of the SIL
```

Timing: actions are due at *flight time* (SIL simulation seconds since the mission started,
read from the SIL's ``status`` control line), so a run at x50 does what a real one does at x1.
Timed commands go through an in-process `ZenohUplink` (a ``stratos-gcs command`` subprocess
would add ~1-2 s of Python start-up, 50-100 s of flight at x50); set-up steps (map push, upload,
start) run the operator's CLI as subprocesses. The daemon's planning budget and look-ahead are in
wall seconds and simulation seconds respectively; `MissionSpec.lookahead_s` scales with the speed
so the LPP starts from a pose still ahead of the aircraft when its path arrives.

Observation: the daemon only through what it publishes (`observe.DaemonObserver`: its status
and the report of every mission it flies, over Zenoh; never its files), its JSON log for planner
outcomes (CT) and link transitions, the SIL's event file and trajectory log for the flown track.
Works after the ground link is silenced (the daemon keeps publishing; the observing session is
not the one that falls silent).

Resource handling: every child is stopped in ``finally`` (`ProcessSet`), also on Ctrl-C.
"""

from __future__ import annotations

import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from gcs.mission_runner.observe import DaemonObserver
from gcs.mission_runner.procs import Child, ProcessSet, RunError, python_cli
from shared.plan import Command, Plan, Status, Waypoint

END_STATES = frozenset({"COMPLETE", "HOME", "NAIVE_RTL"})


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _script(name: str) -> list[str]:
    """The console script of this venv (``stratos-gcs``), or the module run by this interpreter."""
    p = Path(sys.executable).parent / name
    if p.is_file() and os.access(p, os.X_OK):
        return [str(p)]
    module = {"stratos-gcs": "gcs.cli", "stratos-onboard": "onboard.cli", "stratos-sil": "sil"}[name]
    if name == "stratos-sil":
        return python_cli(module)
    return [sys.executable, "-c", f"import sys; from {module} import main; sys.exit(main())"]


@dataclass(frozen=True)
class TimedAction:
    """Something the ground does at ``t_s`` of flight (or when the mission reaches item ``at_seq``
    of plan ``plan_id``): ``set_goal`` / ``goto`` (target), ``replan``, ``rth``, ``push_map``
    (bundle path), ``link_loss`` (SIGSTOP the link holder) or ``gpp_replan`` (hold, re-plan with
    the GPP from the held pose via ``callback``, upload the new plan: it is flown at once)."""

    t_s: float
    kind: str
    target: Waypoint | None = None
    path: Path | None = None
    label: str = ""
    at_seq: int | None = None                # also due once the mission reached this item ...
    plan_id: str | None = None               # ... of this plan (None: any)
    callback: Callable[[dict[str, Any]], tuple[Path, list[TimedAction], dict[str, Any]]] | None = \
        field(default=None, compare=False)   # gpp_replan: pose -> (plan file, follow-ups, figures)


@dataclass(frozen=True)
class MissionSpec:
    name: str
    bundle_path: Path                        # the map pushed before the plan
    plan_path: Path                          # uploaded and started
    start: tuple[float, float, float, float]  # SIL airborne start: lat, lon, alt AMSL, heading deg
    home: Waypoint                           # the daemon's RTH goal (landing approach pose)
    park: bool = False                       # SIL held at `start` until the mission starts (--park)
    actions: tuple[TimedAction, ...] = ()
    end_states: frozenset[str] = END_STATES
    max_flight_s: float = 6000.0
    speed: float = 50.0
    budget_s: float = 0.95                   # LPP budget per request (wall s); our CT target 1.0 s
    lookahead_s: float | None = None         # sim s; default: covers the budget at this speed
    grace_s: float = 1.0                     # link LOST after this much silence (wall s)
    lease_ms: int = 500
    retry_s: float = 1.0
    max_attempts: int = 3
    vehicle_id: str = "ts1"
    seed: int = 1
    extra: dict[str, Any] = field(default_factory=dict)
    sil_args: tuple[str, ...] = ()           # more stratos-sil options (--param, --fault, --gcs-link, ...)
    daemon_config: dict[str, Any] = field(default_factory=dict)   # onboard.yaml sections merged one level deep

    def effective_lookahead_s(self) -> float:
        if self.lookahead_s is not None:
            return self.lookahead_s
        # The aircraft flies budget x speed simulated seconds while the LPP plans, plus the upload.
        return min(120.0, max(5.0, 1.5 * self.budget_s * self.speed + 5.0))   # config allows <= 120 s


@dataclass
class RunRecord:
    """What a run observed; `gcs.mission_runner.analysis` turns it into the thesis metrics."""

    spec: MissionSpec
    run_dir: Path
    ok: bool = False
    error: str = ""
    end_state: str = ""
    t_start_sim_s: float = math.nan          # SIL sim time when the mission started
    t_end_sim_s: float = math.nan
    wall_s: float = 0.0
    missions: list[dict[str, Any]] = field(default_factory=list)   # distinct missions seen
    actions_done: list[dict[str, Any]] = field(default_factory=list)
    states: list[tuple[float, str, str]] = field(default_factory=list)  # flight t, state, reason
    link_loss_wall: float | None = None       # unix time of the silence
    link_loss_sim_s: float | None = None
    crashed: bool = False

    def paths(self) -> dict[str, Path]:
        d = self.run_dir
        return {"events": d / "sil_events.jsonl", "trajectory": d / "trajectory.csv", "daemon_log": d / "daemon.err"}


class MissionRunner:
    """Runs `MissionSpec`s; ``progress(line)`` receives human-readable progress lines and
    ``on_flight_s(t)`` the flight time (SIL seconds since the mission started) about every 0.1 s."""

    def __init__(self, progress: Callable[[str], None] | None = None, env: dict[str, str] | None = None,
                 on_flight_s: Callable[[float], None] | None = None) -> None:
        self.progress = progress or (lambda line: None)
        self.on_flight_s = on_flight_s or (lambda t: None)
        self.env = env

    # ------------------------------------------------------------------ set-up files
    @staticmethod
    def make_keys(run_dir: Path) -> tuple[Path, Path]:
        from shared.plan import generate_private_key, save_private_key, save_public_key
        kd = run_dir / "keys"
        kd.mkdir(parents=True, exist_ok=True)
        priv, pub = kd / "gcs_key.pem", kd / "gcs_key.pub.pem"
        if not priv.exists():
            key = generate_private_key()
            save_private_key(key, priv)
            save_public_key(key, pub)
        return priv, pub

    @staticmethod
    def write_daemon_config(spec: MissionSpec, run_dir: Path, pub: Path, mav_port: int,
                            zenoh_port: int) -> Path:
        h = spec.home
        doc = {"vehicle_id": spec.vehicle_id,
               "mavlink": {"url": f"udpin://127.0.0.1:{mav_port}", "connect_timeout_s": 10},
               "zenoh": {"listen": [f"tcp/127.0.0.1:{zenoh_port}"], "lease_ms": spec.lease_ms},
               "link": {"grace_s": spec.grace_s},
               # trusted_time system: the SIL's GPS time (SYSTEM_TIME) runs at the simulation
               # speed (x30-x100), not real UTC, while the ground station signs with the real clock.
               "security": {"trusted_keys": [{"path": str(pub)}], "replay_window_s": 30,
                            "trusted_time": "system"},
               "cache_dir": str(run_dir / "cache"),
               "home": {"lat_deg": h.lat_deg, "lon_deg": h.lon_deg, "alt_amsl_m": h.alt_amsl_m,
                        "heading_deg": h.heading_deg},
               "planner": {"budget_s": spec.budget_s, "lookahead_s": spec.effective_lookahead_s(),
                           "retry_s": spec.retry_s, "max_attempts": spec.max_attempts,
                           "goal_tolerance_m": 60.0},
               "telemetry": {"rate_hz": 5}, "log": {"level": "INFO"}}
        for k, v in spec.daemon_config.items():
            doc[k] = {**doc[k], **v} if isinstance(v, dict) and isinstance(doc.get(k), dict) else v
        p = run_dir / "onboard.yaml"
        p.write_text(yaml.safe_dump(doc, sort_keys=False))
        return p

    # ------------------------------------------------------------------ the run
    def run(self, spec: MissionSpec, run_dir: Path) -> RunRecord:
        run_dir = Path(run_dir).resolve()
        run_dir.mkdir(parents=True, exist_ok=True)
        rec = RunRecord(spec, run_dir)
        t0 = time.monotonic()
        procs = ProcessSet()
        self._uplink: Any = None
        try:
            self._run(spec, run_dir, rec, procs)
            rec.ok = rec.end_state in spec.end_states and not rec.crashed and not rec.error
            if not rec.ok and not rec.error:
                rec.error = f"ended in {rec.end_state or '?'} after {self._flight_t(rec):.0f} s of flight"
        except RunError as exc:
            rec.error = str(exc)
        finally:
            if self._uplink is not None:
                self._uplink.close()
                self._uplink = None
            procs.stop_all()
            rec.wall_s = time.monotonic() - t0
            if not rec.ok:
                tails = "\n".join(c.tail(12) for c in procs.children)
                rec.error = f"{rec.error}\n{tails}" if tails else rec.error
        return rec

    def _flight_t(self, rec: RunRecord) -> float:
        return (rec.t_end_sim_s - rec.t_start_sim_s) if math.isfinite(rec.t_end_sim_s) else math.nan

    def _run(self, spec: MissionSpec, run_dir: Path, rec: RunRecord, procs: ProcessSet) -> None:
        v = Vehicle(spec, run_dir, procs, env=self.env, progress=self.progress).start()
        self.progress(f"map push {spec.bundle_path.name}")
        v.cli("push_map", ["map", "push", str(spec.bundle_path), *v.vehicle_args()])
        # The session for timed commands is opened first so the first one (at 0 s) is not late.
        self._uplink = v.open_uplink()
        self.progress(f"upload {spec.plan_path.name} --start")
        # Not waited for here: the CLI's own exit (Zenoh teardown) can take a second, which is a
        # minute of flight at x50; the flight loop starts at once and checks its exit code.
        upload = v.cli("upload", ["upload", str(spec.plan_path), "--start", *v.vehicle_args()], wait=False)
        self._fly(spec, run_dir, rec, v, self._uplink, upload)

    # ------------------------------------------------------------------ flying
    def _sil_status(self, sil: Child, seen: list[int]) -> dict[str, Any]:
        sil.send_line("status")
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            text = sil.read("out")
            complete = text[:text.rfind("\n") + 1]          # the last line may be half written
            lines = [ln for ln in complete.splitlines() if ln.startswith("STATUS ")]
            if len(lines) > seen[0]:
                seen[0] = len(lines)
                return dict(json.loads(lines[-1][len("STATUS "):]))
            if not sil.alive():
                raise RunError(f"stratos-sil exited with {sil.returncode()}:\n{sil.tail()}")
            time.sleep(0.02)
        raise RunError("stratos-sil did not answer `status` in 10 s")

    def _fly(self, spec: MissionSpec, run_dir: Path, rec: RunRecord, v: Vehicle, uplink: Any,
             upload: Child | None = None) -> None:
        obs = v.observer()
        events_path = run_dir / "sil_events.jsonl"
        seen = [0]
        # Flight time 0 = the autopilot starting the uploaded mission.
        deadline = time.monotonic() + 60.0
        while not math.isfinite(rec.t_start_sim_s):
            for e in _read_jsonl(events_path):
                if e.get("event") == "mission_started":
                    rec.t_start_sim_s = float(e["t_sim_s"])
                    break
            if upload is not None and upload.returncode() not in (None, 0):
                raise RunError(f"`stratos-gcs upload --start` exited {upload.returncode()}:\n{upload.tail()}")
            if time.monotonic() > deadline:
                raise RunError("the SIL never started the mission (no mission_started event)")
            time.sleep(0.05)
        self.progress(f"mission started at t_sim {rec.t_start_sim_s:.0f} s; flying at x{spec.speed:g}")
        pending = sorted(spec.actions, key=lambda a: a.t_s)
        uplink.on_status()                     # the pose for a GCS re-plan (while the link is up)
        wall_limit = time.monotonic() + spec.max_flight_s / max(spec.speed * 0.5, 1.0) + 120.0
        try:
            self._flight_loop(spec, rec, v, obs, uplink, pending, seen, wall_limit)
        finally:
            self._fill_mission_points(rec, obs)

    def _flight_loop(self, spec: MissionSpec, rec: RunRecord, v: Vehicle, obs: DaemonObserver, uplink: Any,
                     pending: list[TimedAction], seen: list[int], wall_limit: float) -> None:
        sil, daemon, link = v.sil, v.daemon, v.link
        events_path = v.run_dir / "sil_events.jsonl"
        last_state, last_mid, last_print = "", "", -1e9
        finished_wall: float | None = None
        backlog = obs.take()[-1:]              # before the flight only the latest status counts
        while True:
            st = self._sil_status(sil, seen)
            t_flight = float(st["t_sim_s"]) - rec.t_start_sim_s
            self.on_flight_s(t_flight)
            if st.get("crashed"):
                rec.crashed = True
                rec.end_state = "CRASHED"
                rec.t_end_sim_s = float(st["t_sim_s"])
                raise RunError(f"the SIL aircraft crashed at {t_flight:.0f} s of flight")
            due = [a for a in pending if a.t_s <= t_flight or self._seq_due(a, obs.latest())]
            for a in due:
                pending.remove(a)
                pending.extend(self._do(a, spec, v.run_dir, rec, link, uplink, t_flight, st))
            fresh, backlog = backlog + obs.take(), []
            for s in fresh:                     # every status since the last look, in order
                if s.mission_id and s.mission_id != last_mid:
                    last_mid = s.mission_id
                    rec.missions.append({"t_s": t_flight, "mission_id": s.mission_id, "kind": s.mission_kind,
                                         "map_bundle_id": s.map_bundle_id, "points": None})
                if s.state != last_state:
                    rec.states.append((t_flight, s.state, s.reason))
                    self.progress(f"t {t_flight:7.0f} s  {s.state:<12} {s.reason}")
                    last_state = s.state
            if last_state in spec.end_states and t_flight > 1.0:
                rec.end_state = last_state
                rec.t_end_sim_s = float(st["t_sim_s"])
                break
            if not daemon.alive():
                raise RunError(f"stratos-onboard exited with {daemon.returncode()}")
            # The autopilot finished the latest mission but the daemon's state did not follow.
            ev = _read_jsonl(events_path)
            ups = [i for i, e in enumerate(ev) if e.get("event") == "mission_uploaded"]
            fin = [e for e in ev[ups[-1]:] if e.get("event") == "mission_finished"] if ups else []
            if fin and last_state in ("MISSION", "RTH", "GOTO") and last_state not in spec.end_states:
                if finished_wall is None:
                    finished_wall = time.monotonic()
                elif time.monotonic() - finished_wall > 10.0:
                    rec.end_state = last_state
                    rec.t_end_sim_s = float(st["t_sim_s"])
                    rec.error = (f"the autopilot finished its mission at {float(fin[0]['t_sim_s']) - rec.t_start_sim_s:.0f} s "
                                 f"of flight but the daemon still reports {last_state} 10 s later "
                                 "(missed mission-finished progress)")
                    break
            else:
                finished_wall = None
            if t_flight > spec.max_flight_s or time.monotonic() > wall_limit:
                rec.end_state = last_state
                rec.t_end_sim_s = float(st["t_sim_s"])
                rec.error = f"no end state after {t_flight:.0f} s of flight (state {last_state})"
                break
            if t_flight - last_print >= 300.0:
                last_print = t_flight
                alt_txt = f"alt {st['alt_amsl_m']:.0f} m" if st.get("alt_amsl_m") is not None else ""
                self.progress(f"t {t_flight:7.0f} s  {last_state:<12} {st.get('mode', '')} {alt_txt} "
                              f"(x{st.get('realtime_factor', 0):.0f} real time)")
            time.sleep(0.1)

    def _fill_mission_points(self, rec: RunRecord, obs: DaemonObserver, wait_s: float = 6.0) -> None:
        """The points of every mission seen, from the daemon's mission reports (each is sent
        with the status that first names it and again every 5 s: ``wait_s`` covers one period)."""
        end = time.monotonic() + wait_s
        while True:
            missing = [m for m in rec.missions if m["points"] is None and obs.report(m["mission_id"]) is None]
            if not missing or time.monotonic() > end:
                break
            time.sleep(0.05)
        for m in rec.missions:
            r = obs.report(m["mission_id"]) if m["points"] is None else None
            if r is not None:
                m["points"] = [[p.lat_deg, p.lon_deg, p.alt_amsl_m] for p in r.points]
                m["map_bundle_id"] = r.map_bundle_id
        lost = [m["mission_id"] for m in rec.missions if m["points"] is None]
        if lost:
            for m in rec.missions:
                m["points"] = m["points"] or []
            rec.error = (rec.error + "\n" if rec.error else "") + f"no mission report for {', '.join(lost)}"

    def _seq_due(self, a: TimedAction, s: Status | None) -> bool:
        """Due on the rising edge: the mission of the plan was seen *before* item ``at_seq`` first
        (a status published around a plan swap can still carry the old mission's progress)."""
        if a.at_seq is None or s is None:
            return False
        if a.plan_id is not None and (s.plan_id != a.plan_id or s.mission_kind != "PLAN"):
            return False
        seq = s.mission_current_seq
        armed: set[int] = getattr(self, "_armed", set())
        self._armed = armed
        if seq < a.at_seq:
            armed.add(id(a))
            return False
        return id(a) in armed

    def _gpp_replan(self, a: TimedAction, uplink: Any, entry: dict[str, Any], t_flight: float) -> list[TimedAction]:
        from shared.plan import load_plan_file
        assert a.callback is not None
        r = uplink.send_command(Command("hold"))
        if not r.accepted:
            raise RunError(f"gpp_replan at {t_flight:.0f} s: hold rejected: {r.reason}")
        time.sleep(0.5)                        # a status with the held pose
        s = uplink.latest_status
        if s is None or s.pose is None:
            raise RunError("gpp_replan: no vehicle status with a pose")
        pose = {"lat_deg": s.pose.lat_deg, "lon_deg": s.pose.lon_deg, "alt_amsl_m": s.pose.alt_amsl_m,
                "heading_deg": s.pose.heading_deg}
        self.progress(f"t {t_flight:7.0f} s  ground: holding; GPP re-plans from "
                      f"{pose['lat_deg']:.5f},{pose['lon_deg']:.5f} {pose['alt_amsl_m']:.0f} m")
        plan_path, follow, figures = a.callback(pose)
        plan = load_plan_file(plan_path)
        reply = uplink.send_plan(plan)
        entry.update(figures, plan_id=plan.plan_id, accepted=reply.accepted, reply=reply.reason)
        if not reply.accepted:
            raise RunError(f"re-planned plan rejected by the vehicle: {reply.reason}")
        return [replace(f, plan_id=plan.plan_id) if f.at_seq is not None and f.plan_id is None else f
                for f in follow]

    def _do(self, a: TimedAction, spec: MissionSpec, run_dir: Path, rec: RunRecord, link: Child,
            uplink: Any, t_flight: float, st: dict[str, Any]) -> list[TimedAction]:
        from gcs.adapters.uplink import UplinkError
        from shared.maps import MapBundle
        t_wall = time.time()
        entry: dict[str, Any] = {"t_s": t_flight, "kind": a.kind, "label": a.label, "t_wall": t_wall}
        follow: list[TimedAction] = []
        if a.kind == "gpp_replan":
            follow = self._gpp_replan(a, uplink, entry, t_flight)
        elif a.kind == "link_loss":
            link.pause()
            rec.link_loss_wall = t_wall
            rec.link_loss_sim_s = float(st["t_sim_s"])
            entry["reply"] = "link holder SIGSTOPped (silent loss: sockets stay open)"
        else:
            try:
                if a.kind == "push_map":
                    assert a.path is not None
                    b = MapBundle.load(a.path)
                    reply = uplink.push_map(a.path, bundle_id=b.bundle_id)
                    entry["bundle_id"] = b.bundle_id
                else:
                    text = a.kind
                    cmd = Command(a.kind, a.target) if a.target is not None else Command.parse(text)
                    reply = uplink.send_command(cmd)
            except UplinkError as exc:
                raise RunError(f"{a.kind} at {t_flight:.0f} s: {exc}") from None
            entry["accepted"] = reply.accepted
            entry["reply"] = reply.reason
            if not reply.accepted:
                raise RunError(f"{a.kind} at {t_flight:.0f} s rejected by the vehicle: {reply.reason}")
        rec.actions_done.append(entry)
        self.progress(f"t {t_flight:7.0f} s  ground: {a.label or a.kind}: {entry['reply']}")
        return follow


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError:
        return []
    out = []
    for line in text.splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue                      # a line being written
    return out


def plan_from(path: Path) -> Plan:
    from shared.plan import load_plan_file
    return load_plan_file(path)


class Vehicle:
    """The vehicle side of a run, started: SIL, daemon (trusting a fresh GCS key) and the link
    holder (``stratos-gcs link``). `cli` runs a ``stratos-gcs`` command against it; `open_uplink`
    an in-process signed session; `status` / `observer` what the daemon publishes. Children
    belong to ``procs`` (stopped by its owner: the daemon first, then the others, last started
    first)."""

    def __init__(self, spec: MissionSpec, run_dir: Path, procs: ProcessSet, *,
                 env: dict[str, str] | None = None, progress: Callable[[str], None] | None = None,
                 hold_link: bool = True, onboard_cmd: Sequence[str] | None = None) -> None:
        self.spec = spec
        self.run_dir = Path(run_dir)
        self.procs = procs
        self.env = env
        self.progress = progress or (lambda line: None)
        self.hold_link = hold_link
        self.onboard_cmd = list(onboard_cmd or _script("stratos-onboard"))   # another venv's daemon
        self.endpoint = ""
        self.key = Path()
        self._n = 0
        self._observer: DaemonObserver | None = None

    def vehicle_args(self, vehicle_id: str | None = None, timeout_s: float = 20.0) -> list[str]:
        return ["--vehicle", vehicle_id or self.spec.vehicle_id, "--connect", self.endpoint,
                "--key", str(self.key), "--timeout", f"{timeout_s:g}"]

    def start(self) -> Vehicle:
        spec, run_dir = self.spec, self.run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        priv, pub = MissionRunner.make_keys(run_dir)
        self.key = priv
        mav_port, zenoh_port = free_port(), free_port(socket.SOCK_STREAM)
        cfg_path = MissionRunner.write_daemon_config(spec, run_dir, pub, mav_port, zenoh_port)
        self.endpoint = f"tcp/127.0.0.1:{zenoh_port}"
        h = spec.home
        lat, lon, alt, hdg = spec.start
        self.progress(f"starting stratos-sil (x{spec.speed:g}), stratos-onboard and the ground link "
                      f"on 127.0.0.1 (MAVLink udp {mav_port}, Zenoh tcp {zenoh_port})")
        self.sil = self.procs.start(Child(
            "sil", [*_script("stratos-sil"), "--connect", f"udpout:127.0.0.1:{mav_port}",
                    "--home", f"{h.lat_deg},{h.lon_deg},{h.alt_amsl_m}", "--start", f"{lat},{lon},{alt},{hdg}",
                    "--map", str(spec.bundle_path), "--speed", str(spec.speed),
                    "--events", str(run_dir / "sil_events.jsonl"), "--log", str(run_dir / "trajectory.csv"),
                    "--log-rate", "1", "--seed", str(spec.seed), *(["--park"] if spec.park else []),
                    *spec.sil_args],
            run_dir, env=self.env, stdin_pipe=True))
        self.sil.wait_for(lambda ln: ln.startswith("READY "), 30, "the READY line", which="out")
        self.daemon = self.procs.start(Child("daemon", [*self.onboard_cmd, "run", "--config",
                                                        str(cfg_path)], run_dir, env=self.env))
        # Stopped before the ground side: the link holder's exit must not be a link loss (and a
        # return-home plan) to a daemon that is still running.
        self.procs.on_stop(self.daemon.stop)
        self.daemon.wait_for(lambda ln: '"event": "ready"' in ln, 60, "daemon ready", which="err")
        if self.hold_link:
            self.link = self.procs.start(Child("link", [*_script("stratos-gcs"), "link", *self.vehicle_args()],
                                               run_dir, env=self.env))
            self.link.wait_for(lambda ln: ln.startswith("holding the ground link"), 60, "the link holder",
                               which="err")
        self.daemon.wait_for(lambda ln: '"event": "autopilot_connected"' in ln, 60, "autopilot connection",
                             which="err")
        self.observer().wait(lambda s: s.autopilot_connected, 20, "a status from the daemon", self.daemon.alive)
        return self

    def cli(self, name: str, argv: Sequence[str], timeout_s: float = 60.0, check: bool = True,
            wait: bool = True) -> Child:
        """Run ``stratos-gcs ARGV`` to completion (or only start it); RunError on a non-zero exit
        when ``check``."""
        self._n += 1
        c = self.procs.start(Child(f"{name}-{self._n}", [*_script("stratos-gcs"), *argv], self.run_dir,
                                   env=self.env))
        assert c.proc is not None
        if not wait:
            return c
        try:
            c.proc.wait(timeout_s)
        except Exception:
            c.stop()
            raise RunError(f"`stratos-gcs {' '.join(argv[:2])}` did not finish in {timeout_s:g} s") from None
        c.stop()
        if check and c.proc.returncode != 0:
            raise RunError(f"`stratos-gcs {' '.join(map(str, argv))}` exited {c.proc.returncode}:\n{c.tail()}")
        return c

    def open_uplink(self) -> Any:
        from gcs.adapters.uplink import UplinkConfig, ZenohUplink
        from shared.plan import Signer, load_private_key
        uplink = ZenohUplink(UplinkConfig(self.spec.vehicle_id, (self.endpoint,), timeout_s=20.0),
                             Signer(load_private_key(self.key), self.spec.vehicle_id))
        if not uplink.wait_connected(10.0):
            uplink.close()
            raise RunError(f"in-process uplink: no Zenoh peer at {self.endpoint}")
        return uplink

    def observer(self) -> DaemonObserver:
        """What the daemon publishes (status, mission reports), observed from a session of its
        own that is closed with the processes (opened on first use)."""
        if self._observer is None:
            from gcs.adapters.uplink import UplinkConfig, ZenohUplink
            uplink = ZenohUplink(UplinkConfig(self.spec.vehicle_id, (self.endpoint,), timeout_s=20.0), None)
            if not uplink.wait_connected(10.0):
                uplink.close()
                raise RunError(f"observer: no Zenoh peer at {self.endpoint}")
            self._observer = DaemonObserver(uplink)
            self.procs.on_stop(self._observer.close)
        return self._observer

    def status(self) -> Status | None:
        """The daemon's latest published status (None before the first one)."""
        return self.observer().latest()
