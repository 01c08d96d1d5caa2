"""Tables and the planned-vs-flown PNG of flown runs.

`summary_table` prints the demo's table (FT, LEN, SMOO, EEE, NCOL, CT of GPP and LPP, link-loss
reaction); `per_run_table` the per-run rows of Tabs. 5.19, 5.21, 5.23, 5.25/5.26, 5.29;
`aggregate` the per-scenario figures of ``bench/e2e.py --json``. `plot_tracks_png`: top view of the
planned and flown tracks over the hillshaded terrain with the no-fly zones (every map of the run),
and the altitude profile of the flown track over the terrain under it (matplotlib Agg, no pyplot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gcs.mission_runner.analysis import RunMetrics, flown_track_m, mission_tracks_m
from gcs.mission_runner.run import RunRecord
from gcs.mission_runner.scenarios import THESIS_NAMES, Prepared

TABLES = {"adaptive_lpp1": "Tab. 5.19", "adaptive_lpp2": "Tab. 5.21", "adaptive_lpp3": "Tab. 5.23",
          "zywiec": "Tab. 5.25", "zywiec_linkloss": "Tab. 5.26", "kongsvegen": "Tab. 5.29",
          "kongsvegen_thesis": "Tab. 5.28"}


def _f(v: Any, fmt: str = ".1f", none: str = "-") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return none
    return format(v, fmt)


def summary_table(m: RunMetrics) -> str:
    g = m.gpp
    rows = [("FT (flight time)", f"{_f(m.ft_s, '.0f')} s", f"bound {_f(m.ft_bound_s, '.0f')} s",
             f"GPP MIL {_f(g.get('ft_s'), '.0f')} s"),
            ("LEN (flown)", f"{_f(m.len_m / 1e3, '.2f')} km", "", f"GPP plan {_f(g.get('len_m', math.nan) / 1e3, '.2f')} km"),
            ("SMOO (flown)", _f(m.smoo, ".3f"), "", f"GPP plan {_f(g.get('smoo'), '.3f')}"),
            ("EEE (flown)", f"{_f(m.eee_wh, '.1f')} Wh", "", f"GPP plan {_f(g.get('eee_wh'), '.1f')} Wh"),
            ("NCOL planned / flown", f"{m.ncol_planned} / {m.ncol_flown}", "criterion 0",
             f"no margin: {m.ncol_flown_no_margin}"),
            ("CT GPP", f"{_f(g.get('ct_s'), '.2f')} s", "thesis 20-250 s", f"{g.get('algorithm', '-')}"),
            ("CT LPP max", f"{_f(m.lpp_ct_max_s, '.2f')} s", "<= 4.55 s, ours <= 1.0 s",
             f"{len(m.lpp_ct_s)} LPP runs"),
            ("link-loss reaction (LOST -> running)", f"{_f(m.rth_reaction_s, '.2f')} s wall",
             f"{_f(m.rth_reaction_sim_s, '.0f')} s simulated",
             f"LOST {_f(m.rth_detect_s, '.2f')} s after the silence"),
            ("result", "SUCCESS" if m.success else "FAILED", m.end_state, "; ".join(m.failures)[:60])]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = max(len(r[2]) for r in rows)
    out = [f"{'metric':<{w0}}  {'value':<{w1}}  {'criterion / note':<{w2}}  reference",
           "-" * (w0 + w1 + w2 + 30)]
    out += [f"{a:<{w0}}  {b:<{w1}}  {c:<{w2}}  {d}" for a, b, c, d in rows]
    return "\n".join(out)


_COLS = ("seed", "ok", "FT s", "bound s", "LEN km", "SMOO", "EEE Wh", "NCOL p/f", "CT GPP s",
         "CT LPP max s", "n LPP", "RTH react s", "wall s")


def per_run_table(name: str, runs: Sequence[RunMetrics]) -> str:
    head = f"{TABLES.get(name, '')} {THESIS_NAMES.get(name, name)}: {len(runs)} run(s)"
    rows = []
    for m in runs:
        rows.append((str(m.seed), "yes" if m.success else "NO", _f(m.ft_s, ".0f"), _f(m.ft_bound_s, ".0f"),
                     _f(m.len_m / 1e3 if math.isfinite(m.len_m) else math.nan, ".2f"), _f(m.smoo, ".3f"),
                     _f(m.eee_wh, ".1f"), f"{m.ncol_planned}/{m.ncol_flown}", _f(m.gpp.get("ct_s"), ".2f"),
                     _f(m.lpp_ct_max_s, ".2f"), str(len(m.lpp_ct_s)), _f(m.rth_reaction_s, ".2f"),
                     _f(m.wall_s, ".0f")))
    widths = [max(len(c), *(len(r[i]) for r in rows)) if rows else len(c) for i, c in enumerate(_COLS)]
    lines = [head, "  ".join(c.rjust(w) for c, w in zip(_COLS, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in rows]
    for m in runs:
        if not m.success:
            lines.append(f"  seed {m.seed} failed: {'; '.join(m.failures)[:300]}")
    return "\n".join(lines)


def aggregate(runs: Sequence[RunMetrics]) -> dict[str, Any]:
    n = len(runs)
    ok = sum(1 for m in runs if m.success)
    fts = [m.ft_s for m in runs if math.isfinite(m.ft_s)]
    react = [m.rth_reaction_s for m in runs if m.rth_reaction_s is not None]
    detect = [m.rth_detect_s for m in runs if m.rth_detect_s is not None]
    return {"runs": n, "successes": ok, "success_rate": ok / n if n else 0.0,
            "not_flown": sum(1 for m in runs if m.end_state == "NOT_FLOWN"),
            "ft_max_s": max(fts) if fts else None,
            "ncol_total": int(sum(m.ncol_planned + m.ncol_flown for m in runs)),
            "lpp_ct_max_s": max((m.lpp_ct_max_s for m in runs), default=0.0),
            "rth_detect_p95_s": float(np.percentile(detect, 95)) if detect else None,
            "rth_reaction_p95_s": float(np.percentile(react, 95)) if react else None,
            "rth_reaction_max_s": max(react) if react else None}


def plot_tracks_png(prep: Prepared, rec: RunRecord, m: RunMetrics, path: Path, *, title: str = "",
                    dpi: int = 110) -> Path:
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LightSource, ListedColormap, Normalize
    from matplotlib.figure import Figure
    from gcs.adapters.plan_plot import plot_title
    from shared.maps import MapBundle

    bundles = [MapBundle.load(p) for p in prep.bundles.values()]
    b0 = bundles[0]
    t = b0.terrain
    x0, x1, y0, y1 = t.bounds_m
    ext = (x0 / 1e3, x1 / 1e3, y0 / 1e3, y1 / 1e3)
    aspect = (y1 - y0) / (x1 - x0)
    fig = Figure(figsize=(9.0, float(np.clip(7.0 * aspect + 3.2, 5.0, 13.0))), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 1, height_ratios=[max(aspect, 0.4) * 3.0, 1.0])
    ax = fig.add_subplot(gs[0])
    z = t.elev_m.astype(np.float64)
    cmap = ListedColormap(colormaps["terrain"](np.linspace(0.25, 1.0, 256)), name="land")
    norm = Normalize(vmin=float(z.min()), vmax=max(float(z.max()), float(z.min()) + 1.0))
    rgb = LightSource(azdeg=315.0, altdeg=45.0).shade(z, cmap=cmap, norm=norm, blend_mode="soft",
                                                      dx=t.spacing_m[0], dy=t.spacing_m[1])
    ax.imshow(rgb, origin="lower", extent=ext, interpolation="bilinear")
    seen_zones: set[str] = set()
    for b in bundles:
        for zone in (b.airspace.zones if b.airspace is not None else ()):
            if zone.id in seen_zones:
                continue
            seen_zones.add(zone.id)
            poly = np.vstack([zone.polygon_m, zone.polygon_m[:1]]) / 1e3
            ax.fill(poly[:, 0], poly[:, 1], facecolor=(1, 0, 0, 0.15), edgecolor="red", linewidth=1.4)
            ax.annotate(f"{zone.id} {zone.floor_m:g}-{zone.ceiling_m:g} m",
                        (float(poly[:, 0].mean()), float(poly[:, 1].max())), color="darkred", fontsize=7,
                        ha="center", va="bottom")
    if prep.planned_m is not None:
        p = prep.planned_m
        ax.plot(p[:, 0] / 1e3, p[:, 1] / 1e3, "--", color="magenta", linewidth=1.8,
                label="GPP plan (uploaded)")
    colors = ["tab:orange", "tab:purple", "tab:cyan", "tab:olive", "tab:pink", "tab:brown"]
    k = 0
    for label, pm in mission_tracks_m(prep, rec):
        if label.startswith("PLAN") and prep.planned_m is not None:
            continue
        ax.plot(pm[:, 0] / 1e3, pm[:, 1] / 1e3, "-", color=colors[k % len(colors)], linewidth=1.3,
                label=f"planned {label}")
        k += 1
    flown = flown_track_m(prep, rec)
    if len(flown):
        ax.plot(flown[:, 0] / 1e3, flown[:, 1] / 1e3, "k-", linewidth=0.9, label="flown (SIL)")
        ax.plot(flown[0, 0] / 1e3, flown[0, 1] / 1e3, "go", markersize=6, label="start")
    h = prep.spec.home
    hm = prep.frame.map_from_lla(h.lat_deg, h.lon_deg, h.alt_amsl_m)[0]
    ax.plot(hm[0] / 1e3, hm[1] / 1e3, "b^", markersize=8, label="home (RTH goal)")
    if prep.goal_m is not None:
        ax.plot(prep.goal_m[0] / 1e3, prep.goal_m[1] / 1e3, "r*", markersize=10, label="goal")
    if rec.link_loss_sim_s is not None and len(flown):
        tl = rec.link_loss_sim_s - rec.t_start_sim_s
        from gcs.mission_runner.analysis import read_trajectory
        tt, lla = read_trajectory(rec.paths()["trajectory"])
        j = int(np.clip(np.searchsorted(tt, rec.link_loss_sim_s), 0, len(tt) - 1))
        pl = prep.frame.map_from_lla(lla[j, 0], lla[j, 1], lla[j, 2])[0]
        ax.plot(pl[0] / 1e3, pl[1] / 1e3, "rX", markersize=10, label=f"link lost ({tl:.0f} s)")
    # zoom to the tracks (the map box can be much larger than the mission)
    tracks = [a for a in [flown, prep.planned_m, *(pm for _, pm in mission_tracks_m(prep, rec))]
              if a is not None and len(a)]
    if tracks:
        allp = np.vstack([a[:, :2] for a in tracks]) / 1e3
        lo, hi = allp.min(axis=0) - 1.5, allp.max(axis=0) + 1.5
        ax.set_xlim(max(ext[0], lo[0]), min(ext[1], hi[0]))
        ax.set_ylim(max(ext[2], lo[1]), min(ext[3], hi[1]))
    else:
        ax.set_xlim(ext[0], ext[1])
        ax.set_ylim(ext[2], ext[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x east [km]")
    ax.set_ylabel("y north [km]")
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    verdict = "SUCCESS" if m.success else "FAILED"
    head = plot_title(b0, f"{title or THESIS_NAMES.get(prep.name, prep.name)}: planned vs flown "
                          f"({verdict})")
    ax.set_title(f"{head}\n"
                 f"FT {_f(m.ft_s, '.0f')} s, LEN {_f(m.len_m / 1e3, '.1f')} km, NCOL {m.ncol_planned}/"
                 f"{m.ncol_flown}, LPP CT max {m.lpp_ct_max_s:.2f} s", fontsize=9, loc="left")

    ax2 = fig.add_subplot(gs[1])
    tt, lla = read_trajectory_safe(rec)
    if len(tt):
        sel = tt >= rec.t_start_sim_s
        pm = prep.frame.map_from_lla(lla[sel, 0], lla[sel, 1], lla[sel, 2])
        ground = t.elevation_m(pm[:, 0], pm[:, 1])
        tf = tt[sel] - rec.t_start_sim_s
        ax2.fill_between(tf, np.nan_to_num(ground, nan=float(z.min())), float(z.min()) - 50.0,
                         color="saddlebrown", alpha=0.5, label="terrain under the track")
        ax2.plot(tf, ground + b0.margin_v_m, color="saddlebrown", linewidth=0.6, linestyle=":",
                 label=f"terrain + {b0.margin_v_m:g} m margin")
        ax2.plot(tf, pm[:, 2], "k-", linewidth=1.0, label="flown altitude")
        if rec.link_loss_sim_s is not None:
            ax2.axvline(rec.link_loss_sim_s - rec.t_start_sim_s, color="r", linestyle="--", linewidth=1.0,
                        label="link lost")
        for a in rec.actions_done:
            if a["kind"] != "link_loss":
                ax2.axvline(a["t_s"], color="tab:blue", linestyle=":", linewidth=0.8)
    ax2.set_xlabel("flight time [s] (blue: ground actions)")
    ax2.set_ylabel("altitude [m AMSL]")
    ax2.legend(loc="best", fontsize=7)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    return out


def read_trajectory_safe(rec: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    from gcs.mission_runner.analysis import read_trajectory
    return read_trajectory(rec.paths()["trajectory"])
