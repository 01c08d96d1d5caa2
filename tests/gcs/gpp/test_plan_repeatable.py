"""Repeatable plans (issue 18 item 2): one seed on one input gives one plan file, bit for bit;
a deadline only when asked for; the kernels compiled before, never inside, a plan; a read-only
install keeps its compiled kernels in the user's cache."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from gcs.gpp.build import build_map, build_problem
from gcs.gpp.pipeline import plan_scenario, termination_for
from gcs.gpp.scenario import load_scenario

BIN = Path(sys.executable).parent


def test_no_deadline_unless_asked_for() -> None:
    sc = load_scenario("zywiec")
    assert sc.optimizer.timeout_s is None
    t = termination_for(sc)
    assert t.deadline_s is None and t.max_cfe == sc.optimizer.max_cfe
    assert termination_for(sc, timeout_s=5.0).deadline_s is not None


@pytest.mark.slow
def test_two_processes_write_the_same_plan_file(tmp_path: Path) -> None:
    """The default budget (pso_pockets' 34,000 evaluations), two processes at once on a loaded
    machine: the files are equal byte for byte and hold no run-specific figure."""
    files = [tmp_path / f"plan{k}.json" for k in (1, 2)]
    procs = [subprocess.Popen([str(BIN / "stratos-gcs"), "plan", "zywiec", "--seed", "3", "-o", str(f),
                               "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for f in files]
    outs = [p.communicate(timeout=900) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    a, b = (f.read_bytes() for f in files)
    assert a == b
    doc = json.loads(a)
    assert "ct_s" not in doc["gpp"] and doc["gpp"]["seed"] == 3
    figs = [json.loads(out) for out, _ in outs]
    assert figs[0]["cost"] == figs[1]["cost"] and figs[0]["plan_id"] == figs[1]["plan_id"] == doc["plan_id"]
    assert figs[0]["stop_reason"] in ("ITERATION_LIMIT", "BUDGET_EXHAUSTED", "CONVERGED")   # never the clock
    assert figs[0]["timeout_s"] is None


def test_kernels_compile_before_the_optimizer_runs() -> None:
    """After `plan_scenario`'s warm-up no kernel gains a compiled signature during the solve."""
    pytest.importorskip("numba")
    from gcs.gpp.kernels import dispatchers, warm_up
    from gcs.gpp.pipeline import planner_for
    sc = load_scenario("zywiec")
    built = build_map(sc, None)
    problem = build_problem(sc, built.bundle)
    w = warm_up(problem)
    assert {"gcs.gpp.kernels.leg_segments", "shared.flight.dubins_kernel.solve_medium",
            "shared.maps.wind_kernel.interp_pairs"} <= set(w.compiled) | set(w.loaded)
    before = {n: len(d.signatures) for n, d in dispatchers().items()}
    run = plan_scenario(sc, max_cfe=900, built=built, problem=problem, run_mil=False)
    assert run.result.cfe <= 900
    assert {n: len(d.signatures) for n, d in dispatchers().items()} == before


_WARM = """
import json
from gcs.gpp.build import build_map, build_problem
from gcs.gpp.kernels import warm_up
from gcs.gpp.scenario import load_scenario
sc = load_scenario("zywiec")
print(json.dumps(warm_up(build_problem(sc, build_map(sc, None).bundle)).to_dict()))
"""


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="needs root and setpriv to run as a user who cannot write the package")
def test_read_only_install_caches_kernels_in_the_user_cache() -> None:
    """As ``nobody`` the package's folders are read-only: numba compiles once into the user's
    cache folder and the next process loads from there."""
    home = Path(tempfile.mkdtemp(prefix="stratos-ro-"))
    try:
        home.chmod(0o777)
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env.update(HOME=str(home), XDG_CACHE_HOME=str(home / "cache"))
        cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable, "-c", _WARM]
        runs = []
        for _ in range(2):
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env,
                                 cwd=str(home))
            assert out.returncode == 0, out.stderr
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
        first, second = runs
        assert first["compiled"] and all(d.startswith(str(home / "cache")) for d in first["cache_dirs"])
        entry = {"gcs.gpp.kernels.leg_segments", "shared.flight.dubins_kernel.solve_medium",
                 "shared.flight.dubins_kernel.sample_segments", "shared.maps.wind_kernel.interp_pairs"}
        assert entry <= set(first["compiled"])
        assert second["compiled"] == [] and entry <= set(second["loaded"])     # (callees are inlined)
    finally:
        shutil.rmtree(home, ignore_errors=True)
