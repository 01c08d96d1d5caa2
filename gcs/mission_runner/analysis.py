"""The dissertation's metrics (5.2) and success criteria (5.6.5, 5.7) of one flown run.

Inputs are the run's records only: the SIL trajectory (1 row per simulated second) and events,
the daemon's JSON log (planner outcomes with their CT, link transitions) and the missions seen in
its persisted state. Choices (written down here, tested in tests/sil):

- FT: simulated seconds from the autopilot starting the uploaded mission to the end of the last
  mission item (the goal, or home after a link loss).
- LEN / SMOO / EEE of the flown track: the trajectory resampled every 100 m of path (the LPP's
  local waypoint spacing), so SMOO (eq. 5.2) compares like with like; EEE (eqs. 5.5, 5.6) with the
  bundle's wind.
- NCOL (eq. 5.4): planned = waypoints of every mission the daemon uploaded (the GPP's path and each
  LPP path) plus the densely sampled segments between them, against the obstacle map (terrain +
  NFZ with margins) that was active when it was planned; flown = every trajectory sample against
  the map active at that time. ``ncol_flown_no_margin`` counts real contact with terrain / NFZ.
- FT bound: the scenario's (Tabs. 5.18-5.22, or eq. 5.11 over the GPP plan's waypoints), for the
  whole flight, also with a link loss (as the thesis judges 5.7.2 / 5.7.3). The return leg after a
  loss is reported against s_m max(|p - home|, 2 pi R_min) / v_a from the pose where the autopilot
  got the return path (information only: in Kongsvegen's 10-15 m/s wind v_g << v_a).
- Link-loss reaction, in two parts: detection, wall seconds from the silence (SIGSTOP of the link
  holder) to the daemon declaring the link LOST (the link monitor's grace time; the daemon's log);
  reaction, wall seconds from LOST to the return mission *running* on the autopilot: the SIL's
  first mission upload after LOST, once the SIL is in Mission mode (already, or its next
  ``mission_started``); the SIL's event file. Both clocks are the machine's wall clock. Also the
  simulated seconds of the reaction, the wall seconds from the silence to the running return and,
  for a return uploaded in two parts (its first items flown while the rest uploads), LOST -> the
  whole return on the autopilot.
- Success: the end state reached, no crash, FT <= bound, NCOL = 0 planned and flown, every LPP CT
  <= the thesis's 4.55 s and <= our own 1.0 s.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gcs.mission_runner.run import RunRecord, _read_jsonl
from gcs.mission_runner.scenarios import Prepared
from shared.planning import PlannerStatus

OWN_CT_MAX_S = 1.0
VA_MPS = 22.0
R_MIN_M = 469.6                 # Twin Stratos minimum turn radius (Tab. 5.5)


@dataclass
class RunMetrics:
    scenario: str
    seed: int
    success: bool
    failures: list[str]
    end_state: str
    ft_s: float
    ft_bound_s: float
    len_m: float
    smoo: float
    eee_wh: float
    ncol_planned: int
    ncol_flown: int
    ncol_flown_no_margin: int
    lpp_ct_s: list[float]
    lpp_statuses: list[PlannerStatus]
    gpp: dict[str, Any]
    rth_detect_s: float | None = None
    rth_reaction_s: float | None = None       # wall s: LOST -> the return mission running on the autopilot
    rth_reaction_sim_s: float | None = None   # the same in simulated seconds
    wall_s: float = 0.0
    n_missions: int = 0
    error: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def lpp_ct_max_s(self) -> float:
        return max(self.lpp_ct_s) if self.lpp_ct_s else 0.0

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["lpp_ct_max_s"] = self.lpp_ct_max_s
        return d


def not_flown(scenario: str, seed: int, reason: str, gpp: dict[str, Any] | None = None) -> RunMetrics:
    """The metrics of a run that never flew (its first GPP plan failed the MIL validation, or its
    preparation failed): a failure, counted like any other run."""
    nan = math.nan
    return RunMetrics(scenario, seed, False, [reason], "NOT_FLOWN", nan, nan, nan, nan, nan, 0, 0, 0, [], [],
                      dict(gpp or {}), error=reason)


def read_trajectory(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t_s (N,), lat/lon/alt (N, 3)) of the SIL's CSV trajectory log."""
    t, lla = [], []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for row in csv.DictReader(f):
                try:
                    t.append(float(row["t_s"]))
                    lla.append((float(row["lat_deg"]), float(row["lon_deg"]), float(row["alt_amsl_m"])))
                except (KeyError, TypeError, ValueError):
                    continue
    except OSError:
        pass
    return np.asarray(t, dtype=float), np.asarray(lla, dtype=float).reshape(-1, 3)


def resample_by_length(pos_m: np.ndarray, step_m: float = 100.0) -> np.ndarray:
    if len(pos_m) < 2:
        return pos_m
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pos_m, axis=0), axis=1))])
    if s[-1] <= step_m:
        return pos_m[[0, -1]]
    q = np.append(np.arange(0.0, s[-1], step_m), s[-1])
    return np.column_stack([np.interp(q, s, pos_m[:, k]) for k in range(3)])


def daemon_log(path: Path) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return out
    for line in lines:
        if line.startswith("{"):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return out


def analyse(prep: Prepared, rec: RunRecord) -> RunMetrics:
    from shared.flight.metrics import eee_path_wh, len_m, smoo
    from shared.maps import MapBundle

    paths = rec.paths()
    bundles = {bid: MapBundle.load(p) for bid, p in prep.bundles.items()}
    maps = {bid: b.obstacle_map() for bid, b in bundles.items()}
    first_bid = next(iter(bundles))
    frame = prep.frame
    events = _read_jsonl(paths["events"])
    log = daemon_log(paths["daemon_log"])
    failures: list[str] = []
    if rec.error and not rec.ok:
        failures.append(rec.error.splitlines()[0])

    # ---- FT: mission start -> the last mission item reached (mission_finished) before the end
    t0 = rec.t_start_sim_s
    t_end = rec.t_end_sim_s
    fin = [float(e["t_sim_s"]) for e in events if e.get("event") == "mission_finished"
           and math.isfinite(t_end) and float(e["t_sim_s"]) <= t_end + 1.0]
    if fin:
        t_end = max(fin)
    ft = (t_end - t0) if math.isfinite(t_end) and math.isfinite(t0) else math.nan

    # ---- a GCS re-plan (5.7.3): the aircraft loitered while the GPP ran (CT x speed of flight at
    # x100, an artefact of the speed-up); that loiter is reported and left out of the judged FT,
    # whose bound is then the flight until the re-plan + eq. (5.11) of the new plan.
    extra: dict[str, Any] = {}
    excluded: list[tuple[float, float]] = []      # flight-time intervals of GCS-ordered loiter
    for a in rec.actions_done:
        if a["kind"] != "gpp_replan":
            continue
        ups = [e for e in events if e.get("event") == "mission_uploaded" and float(e.get("t_wall_s", 0)) >= a["t_wall"]]
        if ups and math.isfinite(ft):
            hold_s = float(ups[0]["t_sim_s"]) - t0 - float(a["t_s"])
            excluded.append((float(a["t_s"]), float(a["t_s"]) + hold_s))
            extra["replan_hold_s"] = hold_s
            extra["ft_total_s"] = ft
            ft -= hold_s
            if prep.ft_bound_s is not None and "gpp_ft_bound_s" in a:
                prep_bound = float(a["t_s"]) + float(a["gpp_ft_bound_s"])
                extra["ft_bound_note"] = "flight until the re-plan + eq. (5.11) of the new plan"
                extra["ft_bound_replan_s"] = prep_bound
        for key in ("gpp_ct_s", "gpp_len_m", "gpp_mil_ft_s"):
            if key in a:
                extra[f"replan_{key}"] = a[key]

    # ---- flown track in the map frame
    t, lla = read_trajectory(paths["trajectory"])
    sel = (t >= t0) & (t <= t_end) if math.isfinite(ft) else np.zeros(len(t), bool)
    pos = frame.map_from_lla(lla[sel, 0], lla[sel, 1], lla[sel, 2]) if sel.any() else np.zeros((0, 3))
    tf = t[sel] - t0
    # the map active along the flight: switches at each accepted map push
    pushes = [(a["t_s"], a.get("bundle_id")) for a in rec.actions_done if a["kind"] == "push_map"]
    ncol_flown = ncol_free = 0
    bare_maps: dict[str, Any] = {}
    wind = bundles[first_bid].wind
    if len(pos) >= 2:
        seg_bid = np.full(len(pos), first_bid, dtype=object)
        for tp, bid in pushes:
            if bid in maps:
                seg_bid[tf >= tp] = bid
        for bid in set(seg_bid):
            m = seg_bid == bid
            om = maps[bid]
            ncol_flown += int(om.count_collisions(pos[m]))
            bare = bare_maps.setdefault(bid, dataclasses.replace(om, margin_h_m=0.0, margin_v_m=0.0))
            ncol_free += int(np.count_nonzero(~bare.is_free(pos[m])))
        keep = np.ones(len(pos), bool)
        for a0, a1 in excluded:
            keep &= ~((tf > a0) & (tf < a1))
        rs = resample_by_length(pos[keep])
        flown_len, flown_smoo = len_m(rs), smoo(rs)
        flown_eee = eee_path_wh(rs, wind=wind)
    else:
        flown_len = flown_smoo = flown_eee = math.nan
        failures.append("no flown track")

    # ---- planned tracks: every mission the daemon uploaded, on the map it was planned on
    ncol_planned = 0
    for m in rec.missions:
        om = maps.get(m.get("map_bundle_id") or first_bid, maps[first_bid])
        pts = np.asarray(m["points"], dtype=float)
        if len(pts) == 0:
            continue
        pm = frame.map_from_lla(pts[:, 0], pts[:, 1], pts[:, 2])
        ncol_planned += int(om.count_collisions(pm))
        if len(pm) >= 2 and om.first_collision(pm, step_m=10.0) is not None:
            ncol_planned += 0 if int(om.count_collisions(pm)) else 1   # a segment crosses an obstacle

    # ---- LPP computation times (the daemon's planner outcomes)
    outcomes = [r for r in log if r.get("event") == "planner_outcome"]
    cts = [float(r["ct_s"]) for r in outcomes if isinstance(r.get("ct_s"), (int, float))
           and math.isfinite(float(r["ct_s"]))]
    statuses = [PlannerStatus(r.get("status")) for r in outcomes]    # the log carries the value

    # ---- link loss: detection and reaction
    detect = react = react_sim = None
    bound = extra.get("ft_bound_replan_s", prep.ft_bound_s)
    if rec.link_loss_wall is not None:
        lost = [r["t"] for r in log if r.get("event") == "link_state" and r.get("to") == "lost"
                and r.get("t", 0) >= rec.link_loss_wall]
        if lost:
            detect = float(lost[0]) - rec.link_loss_wall
        running = return_running(events, float(lost[0])) if lost else None
        up = [running] if running is not None else []
        if running is not None and lost:
            react = float(running["t_wall_s"]) - float(lost[0])
            t_lost_sim = sim_time_at(events, float(lost[0]))
            react_sim = float(running["t_sim_s"]) - t_lost_sim if t_lost_sim is not None else None
            extra["rth_silence_to_running_s"] = float(running["t_wall_s"]) - rec.link_loss_wall
            # a return flown in two parts (`standby`: its first items, then all): when the whole
            # return mission was on the autopilot
            n_rth = len(rec.missions[-1]["points"] or []) if rec.missions and rec.missions[-1]["kind"] == "RTH" else 0
            full = [e for e in events if e.get("event") == "mission_uploaded" and int(e.get("count", -1)) == n_rth
                    and float(e.get("t_wall_s", 0.0)) >= float(running["t_wall_s"])]
            if full:
                extra["rth_whole_return_on_autopilot_s"] = float(full[0]["t_wall_s"]) - float(lost[0])
        else:
            failures.append("no return mission ran on the autopilot after the link was LOST")
        # The return leg on its own, judged like an LPP leg: from the pose where the autopilot got
        # the return path to the end, FT <= s_m |p - home| / v_a.
        if up and len(pos) and math.isfinite(t_end):
            tr = float(up[0]["t_sim_s"]) - t0
            k = int(np.clip(np.searchsorted(tf, tr), 0, len(pos) - 1))
            h = prep.spec.home
            home_m = frame.map_from_lla(h.lat_deg, h.lon_deg, h.alt_amsl_m)[0]
            rth_leg = (t_end - t0) - tr
            # at least one full turn: a return that starts beside home still has to turn onto
            # the approach heading (2 pi R_min = 2.9 km), which |p - home| alone does not allow
            d_m = max(float(np.linalg.norm(pos[k] - home_m)), 2.0 * math.pi * R_MIN_M)
            rth_bound = prep.s_m * d_m / VA_MPS
            extra["rth_leg_s"], extra["rth_leg_bound_s"] = rth_leg, rth_bound
    bound_v = float(bound) if bound is not None else math.nan

    # ---- success criteria
    if rec.crashed:
        failures.append("crashed")
    if not (math.isfinite(ft) and ft <= bound_v):
        failures.append(f"FT {ft:.0f} s > bound {bound_v:.0f} s")
    if ncol_planned:
        failures.append(f"NCOL planned {ncol_planned}")
    if ncol_flown:
        failures.append(f"NCOL flown {ncol_flown}")
    if cts and max(cts) > prep.ct_max_s:
        failures.append(f"LPP CT {max(cts):.2f} s > {prep.ct_max_s:g} s")
    if cts and max(cts) > OWN_CT_MAX_S:
        failures.append(f"LPP CT {max(cts):.2f} s > our {OWN_CT_MAX_S:g} s")
    # A failed request the daemon recovered from (hold + retry) is reported, not a failure: the
    # criteria judge the flight (end state, FT, NCOL, CT).
    extra["lpp_failed_requests"] = [s.value for s in statuses
                                    if not (s.has_path or s is PlannerStatus.CANCELLED)]
    failures = list(dict.fromkeys(failures))
    return RunMetrics(prep.name, prep.spec.seed, not failures, failures, rec.end_state, ft, bound_v,
                      flown_len, flown_smoo, flown_eee, ncol_planned, ncol_flown, ncol_free, cts, statuses,
                      dict(prep.gpp), detect, react, react_sim, rec.wall_s, len(rec.missions),
                      rec.error if not rec.ok else "", extra)


def return_running(events: list[dict[str, Any]], t_lost_wall: float) -> dict[str, Any] | None:
    """The SIL event at which the first mission uploaded after ``t_lost_wall`` runs: the upload
    itself when the SIL was in Mission mode then (a new mission replaces the flown one at once),
    else the next ``mission_started``. None when none ran."""
    mode = ""
    up: dict[str, Any] | None = None
    for e in events:
        kind = e.get("event")
        if up is None and kind in ("started", "mode_changed"):
            mode = str(e.get("mode", ""))
        if up is None and kind == "mission_uploaded" and e.get("mission_type", "mission") == "mission" \
                and float(e.get("t_wall_s", 0.0)) >= t_lost_wall:
            up = e
            if mode == "AUTO.MISSION":
                return e
        elif up is not None and kind == "mission_started":
            return e
    return None


def sim_time_at(events: list[dict[str, Any]], t_wall: float) -> float | None:
    """The SIL's simulated time at wall time ``t_wall``, interpolated between its events."""
    pts = [(float(e["t_wall_s"]), float(e["t_sim_s"])) for e in events if "t_wall_s" in e and "t_sim_s" in e]
    if len(pts) < 2 or not pts[0][0] <= t_wall <= pts[-1][0]:
        return None
    w, t = np.array(pts).T
    return float(np.interp(t_wall, w, t))


def flown_track_m(prep: Prepared, rec: RunRecord) -> np.ndarray:
    t, lla = read_trajectory(rec.paths()["trajectory"])
    if not len(t):
        return np.zeros((0, 3))
    sel = t >= (rec.t_start_sim_s if math.isfinite(rec.t_start_sim_s) else 0.0)
    return prep.frame.map_from_lla(lla[sel, 0], lla[sel, 1], lla[sel, 2])


def mission_tracks_m(prep: Prepared, rec: RunRecord) -> list[tuple[str, np.ndarray]]:
    out = []
    for m in rec.missions:
        pts = np.asarray(m["points"], dtype=float)
        if len(pts):
            out.append((f"{m['kind']} @ {m['t_s']:.0f} s",
                        prep.frame.map_from_lla(pts[:, 0], pts[:, 1], pts[:, 2])))
    return out
