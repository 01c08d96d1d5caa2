"""The five optimizers on test functions: convergence, seeding, stopping rules, budgets."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from gcs.gpp.errors import GppError
from gcs.gpp.optim import ALGORITHMS, Bounds, make_optimizer
from shared.planning import PlannerStatus, Termination

D = 6
BOUNDS = Bounds(np.full(D, -5.0), np.full(D, 5.0))
# PSO with one swarm: the stall rule of Tab. 5.7 as such (restarts are tested on their own)
FAST = {"aco_r": {}, "pso": {"swarm_size": 100, "swarms": 1}, "ga": {"population_size": 200},
        "igwo": {"search_agents": 50}, "cmaes": {},
        "pso_cma": {"max_evaluations": 6000, "swarm_size": 50, "swarms": 4},
        "pso_pockets": {"max_evaluations": 6000, "global_evaluations": 2000, "swarm_size": 50}}


def sphere(X: np.ndarray) -> np.ndarray:
    return 100.0 * np.sum((X - 1.3) ** 2, axis=1)


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_converges_on_a_shifted_sphere(algo: str) -> None:
    opt = make_optimizer(algo, {**FAST[algo], "function_tolerance": 1e-6})
    r = opt.minimize(sphere, BOUNDS, np.random.default_rng(3), Termination(max_cfe=40000))
    assert r.cost < 1.0, (algo, r.cost)
    assert np.allclose(r.x, 1.3, atol=0.1)
    assert r.cfe <= 40000
    h = r.history
    assert np.all(np.diff(h[:, 2]) <= 1e-12)          # best-so-far never gets worse
    assert h[-1, 1] == r.cfe


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_same_seed_same_run(algo: str) -> None:
    opt = make_optimizer(algo, FAST[algo])
    a = opt.minimize(sphere, BOUNDS, np.random.default_rng(7), Termination(max_cfe=3000))
    b = opt.minimize(sphere, BOUNDS, np.random.default_rng(7), Termination(max_cfe=3000))
    c = opt.minimize(sphere, BOUNDS, np.random.default_rng(8), Termination(max_cfe=3000))
    assert a.cost == b.cost and np.array_equal(a.x, b.x) and a.cfe == b.cfe
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_stalls_on_a_flat_function(algo: str) -> None:
    opt = make_optimizer(algo, FAST[algo])
    r = opt.minimize(lambda X: np.zeros(len(X)), BOUNDS, np.random.default_rng(1), Termination())
    if algo == "pso_cma":                  # stalled swarms restart until its own budget is spent
        assert r.stop_reason is PlannerStatus.ITERATION_LIMIT and r.cfe == 6000
        return
    assert r.stop_reason is PlannerStatus.CONVERGED
    if algo != "cmaes":                    # cma's own flat-fitness rule stops it sooner
        assert r.iterations == opt.settings.max_stall  # type: ignore[attr-defined]


def test_pso_restarts_after_each_stall_and_keeps_the_best() -> None:
    opt = make_optimizer("pso", {"swarm_size": 50, "swarms": 3, "max_stall": 5})
    r = opt.minimize(lambda X: np.zeros(len(X)), BOUNDS, np.random.default_rng(1), Termination())
    assert r.stop_reason is PlannerStatus.CONVERGED and r.iterations == 3 * 5
    assert r.cfe == 3 * 50 * 6                    # each swarm: initial population + 5 iterations
    # the own evaluation budget ends the run as a stop rule, and the seeds start the swarms
    opt = make_optimizer("pso", {"swarm_size": 50, "swarms": 4, "max_evaluations": 1000,
                                 "seeded_fraction": 0.1})
    x0 = np.tile(np.full(D, 1.3), (opt.starting_points, 1))  # type: ignore[attr-defined]
    r = opt.minimize(sphere, BOUNDS, np.random.default_rng(2), Termination(), x0=x0)
    assert r.cfe <= 1000 and r.stop_reason in (PlannerStatus.ITERATION_LIMIT, PlannerStatus.CONVERGED)
    assert r.cost == 0.0


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_budget_cancel_and_x0(algo: str) -> None:
    opt = make_optimizer(algo, FAST[algo])
    ev = threading.Event()
    ev.set()
    r = opt.minimize(sphere, BOUNDS, np.random.default_rng(1), Termination(event=ev))
    assert r.stop_reason is PlannerStatus.CANCELLED and r.iterations == 1
    r = opt.minimize(sphere, BOUNDS, np.random.default_rng(1), Termination(max_cfe=1),
                     x0=np.full(D, 1.3))
    assert r.stop_reason is PlannerStatus.BUDGET_EXHAUSTED
    assert r.cost == pytest.approx(0.0, abs=1e-9)     # the seeded point is kept


def test_deadline_with_an_injected_clock() -> None:
    now = [0.0]
    term = Termination(deadline_s=5.0, clock=lambda: now[0])

    def f(X: np.ndarray) -> np.ndarray:
        now[0] += 1.0
        return sphere(X)

    r = make_optimizer("aco_r").minimize(f, BOUNDS, np.random.default_rng(1), term)
    assert r.stop_reason is PlannerStatus.TIMEOUT and r.iterations == 4


def test_bad_settings_and_names_are_named() -> None:
    with pytest.raises(GppError, match="optimizer.algorithm: 'sa'"):
        make_optimizer("sa")
    with pytest.raises(GppError, match=r"aco_r\]\.archive: unknown key"):
        make_optimizer("aco_r", {"archive": 3})
    with pytest.raises(GppError, match=r"sample_size: -3"):
        make_optimizer("aco_r", {"sample_size": -3})
    with pytest.raises(GppError, match=r"bounds\[1\]: hi"):
        Bounds(np.zeros(2), np.array([1.0, 0.0]))
