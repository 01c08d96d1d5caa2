"""GPP cost function alone: process CPU ms per evaluated candidate on identical PSO populations
(issue 6 target <= 0.2 ms), optionally A/B against the Dubins solver of another git revision.

    .venv/bin/python bench/gpp_cost.py [--pops FILE.npz] [--reps N] [--against REV] [--json]

The populations are the ones PSO evaluates on AlgorithmsComparisonGPP cases 1, 4 and 8 (seed 1,
12,000 candidates each, 300 per call); they are recorded once into ``--pops`` (when the file is
missing) so every revision is timed on the same candidates. ``--against REV`` loads
``shared/flight/dubins.py`` and ``dubins2d.py`` of REV (``git show``) as separate modules and
alternates them with the working tree's per population (the order flips every population), so
both see the same machine load; it prints both figures, their ratio and the largest relative
difference of the costs. Only the Dubins solver is swapped; the rest of the cost function is the
working tree's.

Measured 2026-12-19 on the shared 2-core machine (load average 3.4-5.4), right-way-round
envelope, commit 2619836, populations recorded then: 0.094-0.111 ms per candidate, three runs
of ``--reps 2``; 0.16-0.25 s CPU for the first call per problem. Climbs at 2 deg put most
climbing legs in the closed-form high-altitude case, which is why this is below the inverted
envelope's 0.147-0.156 ms. The speed-up history (on the inverted envelope) is in
docs/gpp-design.md.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import gcs.gpp.problem as gpp_problem  # noqa: E402
import shared.flight.dubins as dubins_now  # noqa: E402
from gcs.gpp.build import build_map, build_problem, for_case  # noqa: E402
from gcs.gpp.pipeline import plan_scenario  # noqa: E402
from gcs.gpp.problem import GppProblem  # noqa: E402
from gcs.gpp.scenario import load_scenario  # noqa: E402
from shared.paths import srtm_dir  # noqa: E402

CASES = (1, 4, 8)
CFE = 12000


def _scenarios() -> tuple[Any, Any]:
    base = load_scenario("algorithms_comparison")
    d = srtm_dir()
    return base, build_map(base, d if (d / "N49E019.hgt").is_file() else None)


def record(path: Path) -> None:
    """Run PSO on the cases and save every population it evaluates."""
    base, built = _scenarios()
    pops: list[np.ndarray] = []
    real = GppProblem.evaluate

    def spy(self: GppProblem, X: np.ndarray) -> Any:
        if np.ndim(X) == 2 and len(X) > 1:
            pops.append(np.array(X, copy=True))
        return real(self, X)

    out: dict[str, np.ndarray] = {}
    GppProblem.evaluate = spy  # type: ignore[method-assign]
    try:
        for k in CASES:
            pops.clear()
            sc = base.with_case(k)
            plan_scenario(sc, built=for_case(built, sc), algorithm="pso", seed=1, max_cfe=CFE,
                          timeout_s=1e4, run_mil=False)
            out[f"c{k}"] = np.concatenate(pops)
            out[f"c{k}_sizes"] = np.array([len(x) for x in pops])
    finally:
        GppProblem.evaluate = real  # type: ignore[method-assign]
    np.savez(path, **out)


def solver_of(rev: str, tmp: Path) -> ModuleType:
    """``shared.flight.dubins`` of git revision ``rev``, importing that revision's dubins2d."""
    def show(p: str) -> str:
        return subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{p}"], check=True,
                              capture_output=True, text=True).stdout

    mods = {}
    for name, p in (("_rev_dubins2d", "shared/flight/dubins2d.py"),
                    ("_rev_dubins", "shared/flight/dubins.py")):
        src = show(p).replace("from shared.flight.dubins2d import", "from _rev_dubins2d import")
        f = tmp / f"{name}.py"
        f.write_text(src)
        spec = importlib.util.spec_from_file_location(name, f)
        assert spec is not None and spec.loader is not None
        mods[name] = importlib.util.module_from_spec(spec)
        sys.modules[name] = mods[name]
        spec.loader.exec_module(mods[name])
    return mods["_rev_dubins"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pops", default=None, help="recorded populations (.npz; made if missing)")
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--against", default=None, help="git revision whose Dubins solver to A/B")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        pops = Path(args.pops) if args.pops else tmp / "pops.npz"
        if not pops.is_file():
            record(pops)
        data = np.load(pops)
        variants = {"now": dubins_now.dubins_airplane_sample}
        if args.against:
            old = solver_of(args.against, tmp).dubins_airplane_sample

            def against(*a: Any, compiled: bool = False, **k: Any) -> Any:
                return old(*a, **k)           # revisions before the kernels take no `compiled`
            variants["against"] = against
        base, built = _scenarios()
        probs = {k: build_problem(base.with_case(k), for_case(built, base.with_case(k)).bundle)
                 for k in CASES}
        # one untimed call per problem: loads the compiled kernels (numba's cache, ~1 s once per
        # process; a one-time cost of the planner process, reported apart)
        c0 = time.process_time()
        for k, p in probs.items():
            p.evaluate(data[f"c{k}"][:int(data[f"c{k}_sizes"][0])])
        first_cpu_s = time.process_time() - c0
        cpu = dict.fromkeys(variants, 0.0)
        n, diff, flip = 0, 0.0, 0
        try:
            for _ in range(args.reps):
                for k, p in probs.items():
                    X, i = data[f"c{k}"], 0
                    for s in data[f"c{k}_sizes"]:
                        order = list(variants)[::-1] if flip % 2 else list(variants)
                        flip += 1
                        tot = {}
                        for v in order:
                            gpp_problem.dubins_airplane_sample = variants[v]  # type: ignore
                            c0 = time.process_time()
                            tot[v] = p.evaluate(X[i:i + s]).total
                            cpu[v] += time.process_time() - c0
                        if "against" in tot:
                            a = tot["against"]
                            diff = max(diff, float(np.max(np.abs(tot["now"] - a)
                                                          / np.maximum(1.0, np.abs(a)))))
                        i += int(s)
                        n += int(s)
        finally:
            gpp_problem.dubins_airplane_sample = dubins_now.dubins_airplane_sample
    ms = {v: 1e3 * c / n for v, c in cpu.items()}
    rep: dict[str, Any] = {"candidates": n // args.reps, "reps": args.reps,
                           "cpu_ms_per_candidate": ms["now"], "target_ok": ms["now"] <= 0.2,
                           "first_calls_cpu_s": first_cpu_s}
    if args.against:
        rep.update({"against": args.against, "against_cpu_ms_per_candidate": ms["against"],
                    "ratio_now_over_against": ms["now"] / ms["against"],
                    "max_rel_cost_diff": diff})
    if args.json:
        print(json.dumps(rep))
        return 0
    print(f"{'GPP cost function':<44}{'measured':>12}{'target':>10}")
    print(f"{'CPU ms per candidate (' + str(rep['candidates']) + ' candidates)':<44}"
          f"{ms['now']:>12.4f}{0.2:>10.2f}  {'yes' if rep['target_ok'] else 'NO'}")
    print(f"{'first call per problem, CPU s (kernel load)':<44}{first_cpu_s:>12.2f}{'-':>10}")
    if args.against:
        print(f"{'against ' + args.against + ', CPU ms per candidate':<44}"
              f"{ms['against']:>12.4f}{'-':>10}")
        print(f"{'largest relative cost difference':<44}{diff:>12.2e}{'-':>10}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
