"""Fuzzing of every decoder the daemon exposes and of the ground station's file readers (issue 15.6).

    .venv/bin/python bench/fuzz.py [--runs N] [--targets a,b] [--seed S] [--engine mutate|atheris] [--json]

The targets are `tests/fuzz_targets.py` (the same ones the Hypothesis tests run): the envelope
verifier and its prefilter, signed bodies of every kind (the decoding after authentication),
plan / command / map chunk / map begin decoding, map bundles (raw bytes, and member by member
with a correct zip and checksum), the onboard state files, the bounded JSON reader, ``.npy``
arrays, scenario YAML and airspace GeoJSON. A *crash* is any exception a decoder's contract
does not allow (see `fuzz_targets.Target`); it must be 0.

Engines:

* ``mutate`` (default, deterministic for a ``--seed``): each execution takes a valid seed input
  and applies 1-4 random edits (byte flips, hostile tokens such as 100,000 ``[`` or a 6,000-digit
  number, deletions, duplications, truncation, splicing; `fuzz_targets.mutate`).
* ``atheris`` (coverage-guided, libFuzzer; ``pip install atheris``): one process per target,
  ``-runs=N``, the seeds as its corpus; prints libFuzzer's own statistics and stops at the first
  crash.

Printed per target: executions, crashes, wall time, executions per second and the slowest input
(its time and first bytes). Figures depend on the machine's load: quote ``os.getloadavg()``
(printed) next to them.
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (bench/ must not shadow the packages)

import argparse
import json
import logging
import os
import random
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.append(str(ROOT / "tests"))         # appended: tests/shared must not shadow shared/

from fuzz_targets import Crash, Target, mutate, targets  # noqa: E402


def run_mutate(t: Target, runs: int, seed: int, max_crashes: int = 20) -> dict:
    rng = random.Random(seed)
    crashes: list[str] = []
    t0 = time.perf_counter()
    for s in t.seeds:
        try:
            t.run(s)
        except Crash as exc:
            crashes.append(str(exc))
    while t.runs < runs:
        data = mutate(rng.choice(t.seeds), rng, t.seeds)
        try:
            t.run(data)
        except Crash as exc:
            crashes.append(str(exc))
            if len(crashes) >= max_crashes:
                break
    wall = time.perf_counter() - t0
    return {"target": t.name, "engine": "mutate", "executions": t.runs, "crashes": len(crashes),
            "wall_s": round(wall, 1), "exec_per_s": round(t.runs / wall), "slowest_ms": round(t.slowest_s * 1e3, 1),
            "slowest_input": repr(t.slowest_input[:80]), "first_crashes": crashes[:3]}


_ATHERIS_CHILD = """
import logging, sys, warnings
sys.path.insert(0, {root!r}); sys.path.append({tests!r})
logging.disable(logging.CRITICAL)
warnings.simplefilter("ignore", RuntimeWarning)
import atheris
with atheris.instrument_imports(include=["shared", "onboard", "gcs.gpp.scenario"]):
    import shared.bounded, shared.plan, shared.maps.bundle, shared.maps.airspace, onboard.adapters.store
    import gcs.gpp.scenario
from fuzz_targets import targets
t = targets()[{name!r}]
def one(data):
    t.run(bytes(data))
atheris.Setup(["fuzz", "-runs={runs}", "-seed={seed}", "-rss_limit_mb=2048", "-max_len=1048576", {corpus!r}], one)
atheris.Fuzz()
"""


def run_atheris(t: Target, runs: int, seed: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="fuzz-corpus-") as corpus:
        for i, s in enumerate(t.seeds):
            Path(corpus, f"seed{i}").write_bytes(s)
        code = _ATHERIS_CHILD.format(root=str(ROOT), tests=str(ROOT / "tests"), name=t.name, runs=runs, seed=seed,
                                     corpus=corpus)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        wall = time.perf_counter() - t0
    done = [ln for ln in p.stderr.splitlines() if ln.startswith("#") and ("DONE" in ln or "pulse" in ln)]
    return {"target": t.name, "engine": "atheris", "exit": p.returncode, "crashes": int(p.returncode != 0),
            "wall_s": round(wall, 1), "libfuzzer": done[-1] if done else p.stderr[-500:]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=100_000, help="executions per target (default 100,000)")
    ap.add_argument("--targets", help="comma-separated subset (default: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--engine", choices=("mutate", "atheris"), default="mutate")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    logging.disable(logging.CRITICAL)        # the store logs each corrupt file it moves aside
    warnings.simplefilter("ignore", RuntimeWarning)   # numpy overflow casts of hostile arrays (refused after)
    all_targets = targets()
    names = args.targets.split(",") if args.targets else list(all_targets)
    unknown = sorted(set(names) - set(all_targets))
    if unknown:
        ap.error(f"--targets: unknown {', '.join(unknown)} (known: {', '.join(all_targets)})")
    if args.engine == "atheris":
        try:
            import atheris  # noqa: F401
        except ImportError:
            ap.error("--engine atheris: atheris is not installed (pip install atheris)")
    rows = []
    load0 = os.getloadavg()
    for name in names:
        t = all_targets[name]
        row = run_mutate(t, args.runs, args.seed) if args.engine == "mutate" else run_atheris(t, args.runs, args.seed)
        rows.append(row)
        if not args.json:
            if args.engine == "mutate":
                print(f"{name:15s} {row['executions']:>8d} executions  {row['crashes']} crashes  {row['wall_s']:7.1f} s "
                      f"({row['exec_per_s']:>5d}/s)  slowest {row['slowest_ms']:8.1f} ms on {row['slowest_input'][:60]}",
                      flush=True)
            else:
                print(f"{name:15s} exit {row['exit']}  {row['crashes']} crashes  {row['wall_s']:7.1f} s  "
                      f"{row['libfuzzer']}", flush=True)
            for c in row.get("first_crashes", []):
                print(f"    CRASH {c[:400]}", flush=True)
    total = sum(r["crashes"] for r in rows)
    summary = {"engine": args.engine, "runs_per_target": args.runs, "seed": args.seed, "crashes": total,
               "loadavg_start": [round(x, 2) for x in load0], "loadavg_end": [round(x, 2) for x in os.getloadavg()],
               "targets": rows}
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"total crashes: {total}; load average {summary['loadavg_start']} -> {summary['loadavg_end']}")
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
