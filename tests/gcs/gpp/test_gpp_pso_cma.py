"""The GPP optimizer `pso_cma` (PSO swarms, then CMA-ES refinement): optimum, seeds, budgets,
deadline, cancel and the CLI name."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from gcs.gpp.optim import Bounds, make_optimizer
from shared.planning import PlannerStatus, Termination
from gcs.gpp.optim.pso_cma import PsoCma, PsoCmaSettings

D = 6
BOUNDS = Bounds(np.full(D, -5.0), np.full(D, 5.0))
SMALL = {"max_evaluations": 6000, "swarm_size": 50, "swarms": 4}


def sphere(X: np.ndarray) -> np.ndarray:
    return 100.0 * np.sum((X - 1.3) ** 2, axis=1)


BOUNDS2 = Bounds(np.full(2, -5.0), np.full(2, 5.0))


def two_basins(X: np.ndarray) -> np.ndarray:
    """2-D: a broad basin (floor 5) around -3 holding most of the box, and a narrow deeper one
    (floor 0, 3 % of the box below the broad floor) around +3.5."""
    broad = 5.0 + 0.5 * np.sum((X + 3.0) ** 2, axis=1)
    narrow = 5.0 * np.sum((X - 3.5) ** 2, axis=1)
    return np.minimum(broad, narrow)


def test_reaches_the_optimum_of_a_shifted_sphere() -> None:
    r = make_optimizer("pso_cma", SMALL).minimize(sphere, BOUNDS, np.random.default_rng(3),
                                                  Termination())
    assert r.cost < 0.05 and np.allclose(r.x, 1.3, atol=0.03)
    assert r.cfe == 6000 and r.stop_reason is PlannerStatus.ITERATION_LIMIT   # its own budget
    h = r.history
    assert np.all(np.diff(h[:, 2]) <= 1e-12) and np.all(np.diff(h[:, 1]) > 0)
    assert h[-1, 1] == r.cfe and h[-1, 2] == r.cost and h[-1, 0] == r.iterations


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_finds_the_deeper_narrow_basin(seed: int) -> None:
    r = make_optimizer("pso_cma", SMALL).minimize(two_basins, BOUNDS2,
                                                  np.random.default_rng(seed), Termination())
    assert r.cost < 0.05 and np.allclose(r.x, 3.5, atol=0.05), (seed, r.cost)


def test_the_local_phase_improves_on_the_swarms() -> None:
    """The same swarms without a local phase (all budget to PSO) end worse."""
    rng = np.random.default_rng
    hybrid = make_optimizer("pso_cma", SMALL).minimize(sphere, BOUNDS, rng(4), Termination())
    swarms_only = make_optimizer("pso_cma", {**SMALL, "global_fraction": 1.0,
                                             "local_starts": 1, "refine_within": 0.0}
                                 ).minimize(sphere, BOUNDS, rng(4), Termination(max_cfe=4500))
    assert hybrid.cost < swarms_only.cost


def test_same_seed_same_run() -> None:
    opt = make_optimizer("pso_cma", SMALL)
    a = opt.minimize(sphere, BOUNDS, np.random.default_rng(7), Termination())
    b = opt.minimize(sphere, BOUNDS, np.random.default_rng(7), Termination())
    c = opt.minimize(sphere, BOUNDS, np.random.default_rng(8), Termination())
    assert a.cost == b.cost and np.array_equal(a.x, b.x) and a.cfe == b.cfe
    assert np.array_equal(a.history, b.history)
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("max_cfe", [1, 120, 2500, 5999])
def test_the_callers_budget_is_never_exceeded(max_cfe: int) -> None:
    r = make_optimizer("pso_cma", SMALL).minimize(sphere, BOUNDS, np.random.default_rng(1),
                                                  Termination(max_cfe=max_cfe))
    assert r.cfe == max_cfe and r.stop_reason is PlannerStatus.BUDGET_EXHAUSTED


def test_every_swarm_gets_its_starting_points() -> None:
    """(Cancel, the caller's budget and a single x0 are checked in test_gpp_optimizers.)"""
    opt = make_optimizer("pso_cma", SMALL)
    x0 = np.tile(np.full(D, 1.3), (opt.starting_points, 1))  # type: ignore[attr-defined]
    r = opt.minimize(sphere, BOUNDS, np.random.default_rng(2), Termination(), x0=x0)
    assert r.cost == 0.0


def test_cancel_from_another_thread_mid_run() -> None:
    ev = threading.Event()
    calls = [0]

    def f(X: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] == 30:          # in the second swarm
            ev.set()
        return sphere(X)

    r = make_optimizer("pso_cma", SMALL).minimize(f, BOUNDS, np.random.default_rng(1),
                                                  Termination(event=ev))
    assert r.stop_reason is PlannerStatus.CANCELLED and calls[0] == 30


@pytest.mark.parametrize("deadline", [5.0, 40.0, 100.0])
def test_deadline_with_an_injected_clock(deadline: float) -> None:
    """One clock tick per objective call: the run stops at the first poll past the deadline,
    in the swarms (5, 40) or in the local phase (100: the 4 swarms make ~90 calls)."""
    now = [0.0]
    term = Termination(deadline_s=deadline, clock=lambda: now[0])

    def f(X: np.ndarray) -> np.ndarray:
        now[0] += 1.0
        return sphere(X)

    r = make_optimizer("pso_cma", SMALL).minimize(f, BOUNDS, np.random.default_rng(1), term)
    assert r.stop_reason is PlannerStatus.TIMEOUT
    assert now[0] == deadline       # polled after every call: no call after the deadline
    assert r.cfe < 6000


def test_settings_are_declared_and_checked() -> None:
    s = PsoCmaSettings()
    assert s.max_evaluations == 24_000 and 0.0 < s.global_fraction < 1.0
    with pytest.raises(Exception, match=r"pso_cma\]\.sigma: unknown key"):
        make_optimizer("pso_cma", {"sigma": 0.1})


def test_cli_algo_name(tmp_path: Path, tiny_doc: dict[str, Any],
                       capsys: pytest.CaptureFixture[str]) -> None:
    from gcs.cli import main
    sc = tmp_path / "tiny.yaml"
    sc.write_text(yaml.safe_dump(tiny_doc))
    plan = tmp_path / "plan.json"
    rc = main(["plan", str(sc), "--algo", "pso_cma", "--seed", "3", "--max-cfe", "1500",
               "--timeout", "1000", "-o", str(plan), "--json"])   # the budget ends it, not load
    out = capsys.readouterr().out
    assert rc == 0, out
    fig = json.loads(out.strip().splitlines()[-1])
    assert fig["cfe"] == 1500 and fig["ncol"] == 0
    doc = json.loads(plan.read_text())
    assert doc["gpp"]["algorithm"] == "pso_cma" and doc["gpp"]["seed"] == 3
    h = doc["gpp"]["history"]
    assert h[-1][1] == 1500 and all(a[2] >= b[2] for a, b in zip(h[:-1], h[1:]))
