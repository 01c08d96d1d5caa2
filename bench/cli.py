"""Command-line start-up benchmark (issue 18 item 3): wall time and peak memory of ``--help``.

    .venv/bin/python bench/cli.py [--repeat 10] [--json]

Runs each console script of this venv (``stratos-gcs --help``, ``stratos-gcs plan --help``,
``stratos-onboard --help``, ``stratos-sil --help``) ``--repeat`` times as a fresh process and prints
the median and best wall time and the peak RSS (each child's own ``ru_maxrss``). The import check that
keeps it fast is tests/test_cli_habits.py (no heavy module on ``--help``); the figure lives here.

Target: ``stratos-gcs --help`` median <= 0.5 s (it was 5.6 s and 165 MB, issue 18).
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (first: keep bench/ off the import path)

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

BIN = Path(sys.executable).parent
COMMANDS = (("stratos-gcs", "--help"), ("stratos-gcs", "plan", "--help"), ("stratos-onboard", "--help"),
            ("stratos-sil", "--help"))
TARGET_S = 0.5


def measure(argv: tuple[str, ...], repeat: int) -> dict[str, Any]:
    walls, rss = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        p = subprocess.Popen([str(BIN / argv[0]), *argv[1:]], stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(p.pid, 0)          # this child's own peak RSS
        walls.append(time.perf_counter() - t0)
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {p.returncode}")
        rss.append(usage.ru_maxrss / 1024.0)
    return {"command": " ".join(argv), "median_s": round(statistics.median(walls), 3),
            "best_s": round(min(walls), 3), "peak_rss_mb": round(max(rss), 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    rows = [measure(c, max(1, a.repeat)) for c in COMMANDS]
    res = {"rows": rows, "target_s": TARGET_S, "load_avg_1m": round(os.getloadavg()[0], 2),
           "gcs_help_ok": rows[0]["median_s"] <= TARGET_S}
    if a.json:
        print(json.dumps(res))
        return 0
    print(f"{'command':<30} {'median s':>9} {'best s':>8} {'peak RSS MB':>12}")
    for r in rows:
        print(f"{r['command']:<30} {r['median_s']:9.3f} {r['best_s']:8.3f} {r['peak_rss_mb']:12.1f}")
    print(f"target: stratos-gcs --help median <= {TARGET_S} s: {'met' if res['gcs_help_ok'] else 'NOT met'} "
          f"(load average {res['load_avg_1m']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
