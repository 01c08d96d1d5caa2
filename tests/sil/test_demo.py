"""``stratos-gcs demo`` (``make demo``) as the operator runs it: a subprocess, default synthetic
terrain, no data, everything on loopback, under 4 minutes; prints progress (stderr), the summary
table with the GPP COST and the files written, and writes the map and planned-vs-flown PNGs."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mavsdk_gcs import GcsListener

from gcs.mission_runner.run import free_port

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


def test_demo_end_to_end(tmp_path: Path) -> None:
    exe = Path(sys.executable).parent / "stratos-gcs"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-c", "import sys; from gcs.cli import main; sys.exit(main())"]
    out = tmp_path / "demo-out"
    port = free_port()
    t0 = time.monotonic()
    # a MAVSDK ground station on the SIL's second link sees the daemon's STATUSTEXT (issue 16.7)
    with GcsListener(port, autopilot_timeout_s=240, wait=False) as gcs:
        res = subprocess.run([*cmd, "demo", "--out", str(out), "--gcs-link", f"udpout:127.0.0.1:{port}"],
                             capture_output=True, text=True, timeout=290)
    wall = time.monotonic() - t0
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-4000:]
    assert wall < 240.0
    # the return home on link loss: the standby return flown at once, or (none ready) one planned
    # then; either way the aircraft gets home
    texts = set(gcs.daemon_texts())
    assert gcs.error is None and "TS: home: finished" in texts and (
        "TS: RTH: link lost" in texts or {"TS: RTH planning: link lost", "TS: RTH: planned"} <= texts), gcs.texts
    for needle in ("[1/3]", "[2/3]", "[3/3]", "ground link silenced", "RTH", "HOME"):   # progress: stderr
        assert needle in res.stderr, needle
    for needle in ("FT (flight time)", "LEN", "SMOO", "EEE", "NCOL planned / flown", "CT GPP", "CT LPP max",
                   "link-loss reaction", "GPP COST", "wrote:", "zywiec.plan.json", "SUCCESS"):
        assert needle in res.stdout, needle
    assert (out / "zywiec_map.png").stat().st_size > 10_000
    assert (out / "zywiec_tracks.png").stat().st_size > 20_000
    summary = json.loads((out / "summary.json").read_text())
    assert f"GPP COST {summary['gpp_cost']:.6f}" in res.stdout
    assert summary["success"] and summary["ncol_flown"] == 0 and summary["ncol_planned"] == 0
    assert summary["rth_reaction_s"] < 10.0 and summary["lpp_ct_max_s"] <= 1.0
    for log in ("sil.err", "daemon.err", "link.err", "trajectory.csv", "sil_events.jsonl"):
        assert (out / "run" / log).is_file(), log
