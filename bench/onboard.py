"""Onboard daemon benchmark (issues 7, 18): reaction times, idle CPU, memory and install size of
`stratos-onboard run` as installed on the aircraft.

    .venv/bin/python bench/onboard.py [--runs 30] [--speed 10] [--idle-s 10] [--json] [--out DIR]
                                      [--onboard-venv DIR | --this-venv]

The aircraft's install first: a fresh venv with ``stratos-app[onboard]`` only (or ``--onboard-venv``,
an existing one, e.g. /opt/stratos/.venv; ``--this-venv`` skips it and runs this venv's daemon),
built by `gcs.mission_runner.venv.make_venv`; its size on disk (du) with pip and setuptools and
without them (``lean``, the last step of deploy/README.md's install), and the daemon below runs
from it. Then real separate processes on 127.0.0.1 with free ports, started by
`gcs.mission_runner.run.Vehicle` (the orchestration the end-to-end runs use): `stratos-sil` (flat
40 x 40 km map), `stratos-onboard run --config <generated yaml>` with the real LPP worker, and the
GCS liveliness token held by a `stratos-gcs link` process; maps, plans and commands go through an
in-process `gcs.adapters.uplink.ZenohUplink`. Every child is stopped in ``finally``.

Each run:
1. push the free map and upload a straight plan (9 km from the aircraft's pose; the first run
   waits in READY for the idle measurement, then ``start``; later runs are flown at once);
2. **replan**: push a signed map whose no-fly zone lies across the path 3 km ahead; the figure is
   the time from the push's final reply (the daemon has the map) to the replanned mission running
   on the autopilot (the SIL's ``mission_uploaded`` event while in AUTO.MISSION, or its switch to
   AUTO.MISSION after the upload);
3. **RTH**: SIGSTOP the link holder (radio loss: sockets stay open, the Zenoh lease expires);
   the figure is the time from the daemon's ``link_state -> lost`` log record (lease + grace
   already elapsed) to the RTH mission running on the autopilot (same SIL criterion);
4. SIGCONT, wait for the daemon's ``link_up``.

A replan or RTH the daemon could not plan (LPP timeouts until it holds, flies the remaining
plan's RTH or falls back to the autopilot's naive RTL) is listed under ``failures`` with the
daemon's reason; the percentiles are over the planned ones (``replan_ok`` / ``rth_ok`` of
``runs``), so read them together.

Timestamps: the daemon's JSON log ``t`` and the SIL's ``t_wall_s`` are both the unix clock of
this machine (ms resolution; the SIL writes events once per loop iteration, <= 50 ms late).
Idle CPU: utime + stime from /proc of the daemon's main process (and separately of its children:
the LPP worker) over ``--idle-s`` wall seconds, in READY with the plan loaded and the SIL
connected, as % of one core, measured first with its own processes and the SIL at
``--idle-speed`` (default x1, real time: at xN the SIL sends every telemetry stream N times as
often in wall time, up to its 50 Hz cap, which no aircraft does). Memory: peak RSS (VmHWM) of the daemon's main process and of its
largest child (the LPP worker, a separate process) at the end of all runs.

Targets: rth_reaction_p95_s <= 1.5, replan_reaction_p95_s <= 1.5, idle_cpu_pct <= 3 (issue 18; was
5), rss_mb <= 120 (issue 18; was 250), venv_lean_mb <= 200 (``rss_mb`` is the daemon's main process;
``worker_rss_mb`` the LPP worker; MB = 10^6 bytes, ``*_mib`` = 2^20 as ``du -sm`` prints).
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (first: bench/onboard.py must not shadow the onboard package)

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from gcs.mission_runner.procs import ProcessSet, RunError
from gcs.mission_runner.run import MissionSpec, Vehicle, _read_jsonl
from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, NoFlyZone, Terrain
from shared.plan import Command, GeoPoint, Plan, Waypoint

FRAME = LocalFrame(49.2, 19.8, 0.0)
GROUND_M, CRUISE_M = 500.0, 1000.0
HALF_M = 20_000.0                  # map: x, y in [-20, 20] km
TARGETS = {"rth_reaction_p95_s": 1.5, "replan_reaction_p95_s": 1.5, "idle_cpu_pct": 3.0, "rss_mb": 120.0,
           "venv_lean_mb": 200.0}


# ------------------------------------------------------------------------------ maps and plans
def make_bundle(zone_xy: np.ndarray | None = None, name: str = "free") -> MapBundle:
    x = np.arange(-HALF_M, HALF_M + 1.0, 500.0)
    terrain = Terrain(x, x.copy(), np.full((len(x), len(x)), GROUND_M, dtype=np.float32), source=f"bench-{name}")
    zones = () if zone_xy is None else (NoFlyZone(f"nfz-{name}", name, zone_xy, 0.0, 5000.0),)
    lat, lon, _ = FRAME.lla_from_map(np.array([[-HALF_M + 500, -HALF_M + 500, 0.0], [HALF_M - 500, HALF_M - 500, 0.0]]))
    return MapBundle(frame=FRAME, box=(float(lat[0]), float(lon[0]), float(lat[1]), float(lon[1])),
                     terrain=terrain, airspace=Airspace(zones), margin_h_m=100.0, margin_v_m=100.0)


def lla(p: np.ndarray) -> GeoPoint:
    lat, lon, alt = FRAME.lla_from_map(np.array([[p[0], p[1], CRUISE_M]]))
    return GeoPoint(float(lat[0]), float(lon[0]), float(alt[0]))


def plan_ahead(bundle: MapBundle, xy: np.ndarray, heading_deg: float, version: int) -> tuple[Plan, np.ndarray, np.ndarray]:
    """A straight 9 km plan starting 300 m ahead of ``xy`` along the heading (towards the map
    centre if that would leave the map). Returns (plan, start xy, unit direction)."""
    u = np.array([math.sin(math.radians(heading_deg)), math.cos(math.radians(heading_deg))])
    if np.max(np.abs(xy + 9500.0 * u)) > HALF_M - 2000.0:
        u = -xy / max(float(np.hypot(*xy)), 1.0)
    hdg = math.degrees(math.atan2(u[0], u[1])) % 360.0
    a = xy + 300.0 * u
    pts = [lla(a + s * u) for s in np.arange(0.0, 9000.0 + 1e-6, 100.0)]
    gws = [Waypoint(p.lat_deg, p.lon_deg, p.alt_amsl_m, hdg) for p in pts[::20]]
    if gws[-1].lon_deg != pts[-1].lon_deg or gws[-1].lat_deg != pts[-1].lat_deg:
        gws.append(Waypoint(pts[-1].lat_deg, pts[-1].lon_deg, pts[-1].alt_amsl_m, hdg))
    plan = Plan.from_dict({"version": version, "scenario_id": "bench-onboard",
                           "map": {"bundle_id": bundle.bundle_id, "checksum": bundle.checksum},
                           "global_waypoints": [w.to_dict() for w in gws],
                           "local_path": [p.to_dict() for p in pts]})
    return plan, a, u


def nfz_across(a: np.ndarray, u: np.ndarray, along_m: float, depth_m: float = 400.0,
               half_width_m: float = 600.0) -> np.ndarray:
    n = np.array([u[1], -u[0]])
    c0, c1 = a + along_m * u, a + (along_m + depth_m) * u
    return np.array([c0 - half_width_m * n, c1 - half_width_m * n, c1 + half_width_m * n, c0 + half_width_m * n])


# ------------------------------------------------------------------------------ observation
def daemon_records(v: Vehicle) -> list[dict[str, Any]]:
    return [r for r in (json.loads(ln) for ln in v.daemon.read("err").splitlines() if ln.startswith("{"))
            if isinstance(r, dict)]


def wait_record(v: Vehicle, pred: Any, after_t: float, timeout_s: float, what: str) -> dict[str, Any]:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for r in daemon_records(v):
            if float(r.get("t", 0.0)) >= after_t and pred(r):
                return r
        if not v.daemon.alive():
            raise RunError(f"the daemon exited before {what}:\n{v.daemon.tail()}")
        time.sleep(0.02)
    raise RunError(f"no {what} within {timeout_s:g} s:\n{v.daemon.tail()}")


def mission_running_after(v: Vehicle, t0: float, timeout_s: float, what: str) -> float:
    """Unix time at which a mission uploaded after ``t0`` runs on the SIL (see the docstring)."""
    path = v.run_dir / "sil_events.jsonl"
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        mode, t_up = "AUTO.LOITER", None
        for e in _read_jsonl(path):
            t = float(e.get("t_wall_s", 0.0))
            if e.get("event") == "mode_changed":
                mode = str(e.get("mode"))
                if t_up is not None and mode == "AUTO.MISSION":
                    return t
            elif e.get("event") == "mission_uploaded" and e.get("mission_type") == "mission" and t >= t0 \
                    and t_up is None:
                t_up = t
                if mode == "AUTO.MISSION":
                    return t
        if not v.daemon.alive():
            raise RunError(f"the daemon exited before {what}:\n{v.daemon.tail()}")
        time.sleep(0.02)
    raise RunError(f"no {what} on the SIL within {timeout_s:g} s:\n{v.daemon.tail()}")


def wait_on_line(uplink: Any, a: np.ndarray, u: np.ndarray, timeout_s: float, what: str) -> np.ndarray:
    """Wait until the aircraft flies along the plan (within 100 m of its line, course within
    20 deg): the replanned start pose is then ahead on the path, as in flight. Returns its xy."""
    hdg = math.degrees(math.atan2(u[0], u[1]))
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        st = uplink.latest_status
        if st is not None and st.pose is not None:
            xy = FRAME.map_from_lla(st.pose.lat_deg, st.pose.lon_deg, st.pose.alt_amsl_m)[0][:2]
            r = xy - a
            cross = abs(float(r[0] * u[1] - r[1] * u[0]))
            dh = abs((st.pose.heading_deg - hdg + 180.0) % 360.0 - 180.0)
            if cross < 100.0 and dh < 20.0:
                return np.asarray(xy, dtype=float)
        time.sleep(0.05)
    raise RunError(f"{what}: the aircraft did not settle on the plan's line within {timeout_s:g} s")


def _ticks(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children(pid: int) -> list[int]:
    out: list[int] = []
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            with open(f"/proc/{pid}/task/{tid}/children") as f:
                out += [int(x) for x in f.read().split()]
    except OSError:
        pass
    return out


def peak_rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace").strip()
    except OSError:
        return "?"


def pct(xs: list[float], q: float) -> float:
    return float(np.percentile(xs, q)) if xs else math.nan


# ------------------------------------------------------------------------------ the benchmark
def onboard_install(out_dir: Path, venv: Path | None, progress: Any) -> tuple[list[str], dict[str, Any]]:
    """The daemon's command from the aircraft's install and the install's figures."""
    from gcs.mission_runner.venv import disk_usage_mb, make_venv, remove_install_tools
    if venv is None:
        venv = out_dir / "onboard-venv"
        shutil.rmtree(venv, ignore_errors=True)
        t0 = time.monotonic()
        make_venv(venv, "onboard")
        full = disk_usage_mb(venv)
        remove_install_tools(venv)
        figs = {"venv_install_s": round(time.monotonic() - t0, 1), "venv_full_mb": round(full, 1)}
    else:
        figs = {}
    lean = disk_usage_mb(venv)
    figs.update(venv=str(venv), venv_lean_mb=round(lean, 1), venv_lean_mib=round(lean * 1e6 / 2**20, 1))
    progress(f"onboard venv {venv}: {lean:.1f} MB on disk"
             + (f" ({figs['venv_full_mb']:.1f} MB with pip and setuptools)" if "venv_full_mb" in figs else ""))
    return [str(venv / "bin" / "stratos-onboard")], figs


def ready_vehicle(spec: MissionSpec, plan0: Plan, free: MapBundle, free_path: Path, run_dir: Path,
                  procs: ProcessSet, progress: Any, onboard_cmd: list[str] | None) -> tuple[Vehicle, Any]:
    """The SIL, the daemon and the link holder started, the free map and ``plan0`` accepted, the
    daemon in READY."""
    shutil.rmtree(run_dir, ignore_errors=True)       # a fresh daemon cache (no restored state)
    t0 = time.monotonic()
    v = Vehicle(spec, run_dir, procs, progress=progress, onboard_cmd=onboard_cmd).start()
    uplink = v.open_uplink()
    uplink.on_status()
    progress(f"processes up in {time.monotonic() - t0:.2f} s (SIL x{spec.speed:g})")
    r = uplink.push_map(free_path, bundle_id=free.bundle_id)
    if not r.accepted:
        raise RunError(f"free map rejected: {r.reason}")
    t_plan = time.time()
    r = uplink.send_plan(plan0)
    if not r.accepted:
        raise RunError(f"plan rejected: {r.reason}")
    wait_record(v, lambda x: x.get("event") == "transition" and x.get("to") == "READY", t_plan - 0.05, 20, "READY")
    return v, uplink


def measure_idle(spec: MissionSpec, plan0: Plan, free: MapBundle, free_path: Path, idle_s: float, run_dir: Path,
                 progress: Any, onboard_cmd: list[str] | None) -> tuple[float, float]:
    """CPU of the daemon's main process and of its children, % of one core, over ``idle_s`` wall
    seconds in READY (plan loaded, SIL connected, nothing to do)."""
    procs = ProcessSet()
    uplink = None
    try:
        v, uplink = ready_vehicle(spec, plan0, free, free_path, run_dir, procs, progress, onboard_cmd)
        time.sleep(1.0)                                  # past the connection's parameter checks
        pid = v.daemon.pid
        kids = children(pid)
        c0, k0, w0 = _ticks(pid), sum(_ticks(k) for k in kids), time.monotonic()
        time.sleep(idle_s)
        c1, k1, w1 = _ticks(pid), sum(_ticks(k) for k in kids), time.monotonic()
    finally:
        if uplink is not None:
            uplink.close()
        procs.stop_all()
    cpu, cpu_kids = 100.0 * (c1 - c0) / (w1 - w0), 100.0 * (k1 - k0) / (w1 - w0)
    progress(f"idle CPU {cpu:.2f} % of a core (children {cpu_kids:.2f} %) over {w1 - w0:.1f} s, SIL x{spec.speed:g}")
    return cpu, cpu_kids


def run_bench(runs: int, speed: float, idle_s: float, out_dir: Path, progress: Any,
              onboard_cmd: list[str] | None = None, idle_speed: float = 1.0) -> dict[str, Any]:
    out_dir.mkdir(parents=True, exist_ok=True)
    free = make_bundle()
    free_path = free.save(out_dir / "free.bundle")
    plan0, a0, u0 = plan_ahead(free, np.array([-3000.0, 0.0]), 90.0, 1)
    plan0_path = out_dir / "plan0.json"
    from shared.plan.codec import save_plan_file
    save_plan_file(plan0, plan0_path)
    home = lla(np.array([0.0, 0.0]))
    start = lla(np.array([-3000.0, 0.0]))
    spec = MissionSpec(name="bench-onboard", bundle_path=free_path, plan_path=plan0_path,
                       start=(start.lat_deg, start.lon_deg, CRUISE_M, 90.0),
                       home=Waypoint(home.lat_deg, home.lon_deg, CRUISE_M, 270.0), speed=speed)
    rth: list[float] = []
    replan: list[float] = []
    detect: list[float] = []
    failures: list[dict[str, Any]] = []      # runs without a replanned / planned-RTH mission
    extra: dict[str, Any] = {}
    idle_cpu, idle_cpu_children = measure_idle(replace(spec, speed=idle_speed), plan0, free, free_path,
                                               idle_s, out_dir / "idle", progress, onboard_cmd)
    procs = ProcessSet()
    uplink = None
    try:
        t_setup = time.monotonic()
        v, uplink = ready_vehicle(spec, plan0, free, free_path, out_dir / "run", procs, progress, onboard_cmd)
        extra["setup_s"] = round(time.monotonic() - t_setup, 2)
        t_plan0 = time.time()
        r = uplink.send_command(Command("start"))
        if not r.accepted:
            raise RunError(f"start rejected: {r.reason}")
        plan, a, u = plan0, a0, u0
        t_plan = t_plan0
        for k in range(runs):
            if k > 0:
                st = uplink.latest_status
                if st is None or st.pose is None:
                    raise RunError("no vehicle status with a pose")
                xy = FRAME.map_from_lla(st.pose.lat_deg, st.pose.lon_deg, st.pose.alt_amsl_m)[0][:2]
                r = uplink.push_map(free_path, bundle_id=free.bundle_id)
                if not r.accepted:
                    raise RunError(f"run {k}: free map rejected: {r.reason}")
                plan, a, u = plan_ahead(free, xy, st.pose.heading_deg, k + 1)
                t_plan = time.time()
                r = uplink.send_plan(plan)
                if not r.accepted:
                    raise RunError(f"run {k}: plan rejected: {r.reason}")
            mission_running_after(v, t_plan - 0.05, 20, f"run {k}: the plan's mission")
            xy = wait_on_line(uplink, a, u, 60.0 / max(speed, 1.0) * 10.0, f"run {k}")
            # --- replan: an NFZ across the path ahead (not over home)
            along = float(np.dot(xy - a, u)) + 2500.0
            if float(np.hypot(*(a + (along + 200.0) * u))) < 1500.0:
                along += 2000.0
            nfz = make_bundle(nfz_across(a, u, along), name=f"run{k}")
            npath = nfz.save(out_dir / f"nfz{k}.bundle")
            t_push = time.time()
            r = uplink.push_map(npath, bundle_id=nfz.bundle_id)
            t_map = time.time()
            if not r.accepted:
                raise RunError(f"run {k}: NFZ map rejected: {r.reason}")
            verdict = wait_record(v, lambda x: x.get("event") in ("path_blocked", "path_free"), t_push - 0.01, 10,
                                  f"run {k}: path check on the NFZ map")
            extra.setdefault("map_push_s", []).append(round(t_map - t_push, 3))
            if verdict["event"] == "path_free":
                failures.append({"run": k, "what": "replan", "outcome": "path ahead not blocked (skipped)"})
            else:
                end = wait_record(v, lambda x: x.get("event") == "transition" and (
                    (x.get("from") == "REPLANNING" and x.get("to") == "MISSION")
                    or x.get("to") in ("RTH_PLANNING", "RTH", "NAIVE_RTL")), t_map - 0.01, 30,
                    f"run {k}: the replan outcome")
                if end.get("to") == "MISSION":
                    replan.append(mission_running_after(v, t_map - 0.01, 20, f"run {k}: the replanned mission") - t_map)
                else:
                    failures.append({"run": k, "what": "replan", "outcome": f"{end.get('from')} -> {end.get('to')} ({end.get('cause')}): {end.get('reason')}"})
                    progress(f"run {k + 1}/{runs}: replan failed: {end.get('to')} ({end.get('reason')})")
            # --- RTH: silent loss of the ground link (only a mission in flight is returned home)
            time.sleep(0.3)
            last = [x for x in daemon_records(v) if x.get("event") == "transition"][-1:]
            if not last or last[0].get("to") != "MISSION":
                failures.append({"run": k, "what": "rth", "outcome": f"skipped: state {last[0].get('to') if last else '?'}"})
                continue
            t_stop = time.time()
            v.link.pause()
            try:
                lost = wait_record(v, lambda x: x.get("event") == "link_state" and x.get("to") == "lost",
                                   t_stop, 15, f"run {k}: link lost")
                t_lost = float(lost["t"])
                end = wait_record(v, lambda x: x.get("event") == "transition" and x.get("to") in ("RTH", "NAIVE_RTL"),
                                  t_lost - 0.01, 30, f"run {k}: the RTH outcome")
                t_rth = (mission_running_after(v, t_lost - 0.01, 20, f"run {k}: the RTH mission")
                         if end.get("to") == "RTH" else math.nan)
            finally:
                v.link.resume()
            detect.append(t_lost - t_stop)
            if math.isfinite(t_rth):
                rth.append(t_rth - t_lost)
            else:
                failures.append({"run": k, "what": "rth", "outcome": f"{end.get('to')}: {end.get('reason')}"})
            t_resume = time.time()
            wait_record(v, lambda x: x.get("event") == "link_up", t_resume - 0.01, 20, f"run {k}: link up again")
            progress(f"run {k + 1}/{runs}: replan {replan[-1] if replan else math.nan:.2f} s (map push "
                     f"{t_map - t_push:.2f} s), RTH {rth[-1] if rth else math.nan:.2f} s (loss detected after "
                     f"{detect[-1]:.2f} s); failures so far {len(failures)}")
        pid = v.daemon.pid
        kids = [(k, peak_rss_mb(k), cmdline(k)) for k in children(pid)]
        rss = peak_rss_mb(pid)
        worker = max(kids, key=lambda t: t[1]) if kids else (0, math.nan, "")
        rej = [x for x in daemon_records(v) if x.get("event") == "planner_outcome"]
        extra["planner_statuses"] = sorted({str(x.get("status")) for x in rej})
        extra["lpp_ct_max_s"] = max((float(x.get("ct_s", 0.0)) for x in rej), default=math.nan)
    finally:
        if uplink is not None:
            uplink.close()
        procs.stop_all()
    stops = [e for e in _read_jsonl(out_dir / "run" / "sil_events.jsonl") if e.get("event") == "stopped"]
    rtf = (float(stops[-1]["t_sim_s"]) / float(stops[-1]["t_wall_run_s"])) if stops else math.nan
    return {"runs": runs, "speed": speed, "sil_realtime_factor": rtf,
            "rth_reaction_p50_s": pct(rth, 50), "rth_reaction_p95_s": pct(rth, 95), "rth_reaction_max_s": pct(rth, 100),
            "replan_reaction_p50_s": pct(replan, 50), "replan_reaction_p95_s": pct(replan, 95),
            "replan_reaction_max_s": pct(replan, 100),
            "link_loss_detect_p50_s": pct(detect, 50), "link_loss_detect_p95_s": pct(detect, 95),
            "link_loss_detect_max_s": pct(detect, 100),
            "map_push_p95_s": pct(extra.pop("map_push_s", []), 95),
            "idle_cpu_pct": idle_cpu, "idle_cpu_children_pct": idle_cpu_children, "idle_s": idle_s,
            "idle_speed": idle_speed,
            "rss_mb": rss, "worker_rss_mb": worker[1], "rss_total_mb": rss + sum(m for _, m, _ in kids), "worker_cmd": worker[2][:120],
            "children": [{"pid": k, "peak_rss_mb": round(m, 1), "cmd": c[:80]} for k, m, c in kids],
            "samples": {"rth_s": [round(x, 3) for x in rth], "replan_s": [round(x, 3) for x in replan]},
            "replan_ok": len(replan), "rth_ok": len(rth), "failures": failures,
            "targets": TARGETS, "load_avg_1m": os.getloadavg()[0], **extra}


def table(res: dict[str, Any]) -> str:
    rows = [("RTH reaction (lost -> RTH running), s", "rth_reaction", "<= 1.5 (p95)"),
            ("replan reaction (map -> new mission running), s", "replan_reaction", "<= 1.5 (p95)"),
            ("link-loss detection (SIGSTOP -> lost), s", "link_loss_detect", "lease + grace")]
    lines = [f"{'figure':<50} {'p50':>7} {'p95':>7} {'max':>7}  target",
             *(f"{name:<50} {res[k + '_p50_s']:7.2f} {res[k + '_p95_s']:7.2f} {res[k + '_max_s']:7.2f}  {t}"
               for name, k, t in rows),
             f"{'idle CPU, % of one core (daemon main process)':<50} {res['idle_cpu_pct']:7.2f} {'':>7} {'':>7}  <= 3"
             f"  (SIL x{res['idle_speed']:g})",
             f"{'idle CPU, % of one core (its children)':<50} {res['idle_cpu_children_pct']:7.2f}",
             f"{'peak RSS, MB (daemon main process)':<50} {res['rss_mb']:7.1f} {'':>7} {'':>7}  <= 120",
             f"{'peak RSS, MB (LPP worker process)':<50} {res['worker_rss_mb']:7.1f}",
             f"{'peak RSS, MB (daemon + all its children)':<50} {res['rss_total_mb']:7.1f}",
             *([f"{'onboard venv on disk, MB (lean: no pip, setuptools)':<50} {res['venv_lean_mb']:7.1f} "
                f"{'':>7} {'':>7}  <= 200  ({res['venv_lean_mib']:.1f} MiB)"] if "venv_lean_mb" in res else []),
             *([f"{'onboard venv on disk, MB (as pip leaves it)':<50} {res['venv_full_mb']:7.1f}"]
               if "venv_full_mb" in res else []),
             (f"planned replans {res['replan_ok']}/{res['runs']}, planned RTHs {res['rth_ok']}/{res['runs']} "
              f"(percentiles over these; failures: {res['failures']})"),
             (f"runs {res['runs']}, SIL x{res['speed']:g} (achieved x{res['sil_realtime_factor']:.1f}), "
              f"load average {res['load_avg_1m']:.1f}, LPP statuses {res.get('planner_statuses')}, "
              f"LPP CT max {res.get('lpp_ct_max_s', math.nan):.2f} s")]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=30, help="replan + RTH cycles (default 30; 0: idle CPU and "
                                                           "memory only, e.g. with --speed 1)")
    ap.add_argument("--speed", type=float, default=10.0, help="SIL speed factor (default 10)")
    ap.add_argument("--idle-s", type=float, default=10.0, help="idle CPU window, wall s (default 10)")
    ap.add_argument("--idle-speed", type=float, default=1.0,
                    help="SIL speed factor of the idle CPU window (default 1: real time, as on the aircraft)")
    ap.add_argument("--out", type=Path, help="keep the run folder here (default: temporary, deleted)")
    ap.add_argument("--json", action="store_true", help="only the JSON result on stdout")
    venv = ap.add_mutually_exclusive_group()
    venv.add_argument("--onboard-venv", type=Path, metavar="DIR",
                      help="an existing aircraft install to measure and run (default: a fresh lean one)")
    venv.add_argument("--this-venv", action="store_true",
                      help="run this venv's daemon (no install size)")
    a = ap.parse_args(argv)
    if a.runs < 0:
        ap.error("--runs must be >= 0 (0: only idle CPU and memory)")
    out = a.out or Path(tempfile.mkdtemp(prefix="bench-onboard-"))
    say = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    try:
        cmd, install = (None, {}) if a.this_venv else onboard_install(out, a.onboard_venv, say)
        res = {**run_bench(a.runs, a.speed, a.idle_s, out, say, onboard_cmd=cmd, idle_speed=a.idle_speed), **install}
    except (RunError, RuntimeError) as exc:
        print(f"bench/onboard.py: {exc}\nrun folder: {out}", file=sys.stderr)
        return 1
    if a.out is None:
        shutil.rmtree(out, ignore_errors=True)
    if a.json:
        print(json.dumps(res))
    else:
        print(table(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
