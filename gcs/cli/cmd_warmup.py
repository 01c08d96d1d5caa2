"""``stratos-gcs warmup``: compile the GPP's numba kernels ahead of the first plan.

The first GPP run after an install compiles the cost function's kernels (~20 s of CPU, over a
minute on a busy machine); numba caches the machine code in the package's ``__pycache__`` folders
when they are writable, else in the user's cache folder (``~/.cache/numba``; ``$NUMBA_CACHE_DIR``
overrides both), so a read-only install works too: each user then compiles once. ``make demo``
runs this at install. A plan never counts the compilation in its CT (``stratos-gcs plan`` warms
the kernels up in a phase of its own), so this only moves the wait to a convenient moment. Uses
the Żywiec scenario on synthetic terrain (no data needed); every scenario calls the same kernels
with the same types.

``--json`` prints ``{"compiled": [...], "loaded": [...], "seconds", "cache_dirs": [...]}``.
Exit 0, or 2 when numba is not installed (``pip install 'stratos-app[gcs]'``).
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

from shared.cli import CliError, add_json
from shared.cli.progress import Progress

SCENARIO = "zywiec"


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("warmup", help="compile the GPP's numba kernels now (else the first plan does)",
                       description=__doc__, epilog="example:\n  stratos-gcs warmup --json")
    add_json(p, "what was compiled or loaded, and where it is cached")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import importlib.util
    if importlib.util.find_spec("numba") is None:
        raise CliError("numba is not installed: the ground station needs "
                       "`pip install 'stratos-app[gcs]'`", "numba")
    from gcs.cli.cmd_plan import kernels_phase
    from gcs.gpp.build import build_map, build_problem
    from gcs.gpp.scenario import load_scenario
    t0 = time.monotonic()
    with Progress(phases=2) as progress:
        progress.phase(f"map: {SCENARIO} on synthetic terrain")
        sc = load_scenario(SCENARIO)
        built = build_map(sc, None)
        problem = build_problem(sc, built.bundle)
        progress.end()
        report: dict[str, Any] = kernels_phase(progress, problem)
    report["total_s"] = round(time.monotonic() - t0, 3)
    if args.json:
        print(json.dumps(report))
    else:
        print(f"GPP kernels {report['note']}; cache: {', '.join(report['cache_dirs'])}")
    return 0
