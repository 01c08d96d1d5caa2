"""`pso_pockets`: a global PSO swarm, probes of the pockets, then swarms in the best one."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from gcs.gpp.build import build_map, build_problem
from gcs.gpp.optim import Bounds, make_optimizer
from shared.planning import PlannerStatus, Termination
from gcs.gpp.optim.pso_pockets import PsoPockets, PsoPocketsSettings
from gcs.gpp.scenario import parse_scenario


class _TwoPockets:
    """A 4-D objective whose last two coordinates are a 'polygon centre': a broad basin at
    (0, 0) (cost 1) that random starts find, and a narrow pocket at (8, -8) (cost 0) that only
    its centre reveals."""

    def __init__(self) -> None:
        self.asked: list[int] = []

    def polygon_centres(self, k: int) -> np.ndarray:
        self.asked.append(k)
        return np.array([[8.0, -8.0], [-5.0, 5.0]])[:k]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        c = X[:, -2:]
        broad = 1.0 + 0.01 * np.sum(c ** 2, axis=1)
        narrow = 10.0 * np.sum((c - [8.0, -8.0]) ** 2, axis=1)
        route = 0.1 * np.sum((X[:, :2] - 1.0) ** 2, axis=1)
        return np.minimum(broad, np.where(narrow < 1.0, narrow, np.inf)) + route


def _bounds() -> Bounds:
    return Bounds(np.full(4, -10.0), np.full(4, 10.0))


def test_finds_the_narrow_pocket_that_one_swarm_misses() -> None:
    f = _TwoPockets()
    s = PsoPocketsSettings(max_evaluations=6000, global_evaluations=2000, pockets=2,
                           half_width_m=1.0, swarm_size=40, function_tolerance=1e-9)
    r = PsoPockets(s).minimize(f, _bounds(), np.random.default_rng(1), Termination())
    assert f.asked == [2]
    assert np.allclose(r.x[-2:], [8.0, -8.0], atol=0.05) and r.cost < 0.05
    assert r.cfe <= 6000 and r.history[-1, 1] == r.cfe
    # probes larger than what is left are cut to the own budget
    big = PsoPockets(replace(s, probe_evaluations=5000)).minimize(
        f, _bounds(), np.random.default_rng(1), Termination())
    assert big.cfe <= 6000
    assert np.all(np.diff(r.history[:, 2]) <= 0.0)        # best so far never rises
    # the same budget in plain PSO swarms stays in the broad basin
    pso = make_optimizer("pso", {"max_evaluations": 6000, "swarm_size": 40, "swarms": 3})
    assert pso.minimize(f, _bounds(), np.random.default_rng(1), Termination()).cost > 0.9


def test_without_pockets_it_is_pso_on_the_whole_budget() -> None:
    def bowl(X: np.ndarray) -> np.ndarray:
        return np.sum((np.atleast_2d(X) - 3.5) ** 2, axis=1)
    opt = make_optimizer("pso_pockets", {"max_evaluations": 3000, "swarm_size": 30})
    r = opt.minimize(bowl, _bounds(), np.random.default_rng(2), Termination())
    assert r.cost < 0.05 and r.cfe <= 3000


def test_deadline_and_budget_are_honoured() -> None:
    f = _TwoPockets()
    opt = PsoPockets(PsoPocketsSettings(max_evaluations=50_000, global_evaluations=2000,
                                        pockets=2, half_width_m=1.0, swarm_size=40,
                                        function_tolerance=0.0, max_stall=10**6,
                                        max_iterations=10**6))
    r = opt.minimize(f, _bounds(), np.random.default_rng(3), Termination(max_cfe=900))
    assert r.cfe <= 900 and r.stop_reason is PlannerStatus.BUDGET_EXHAUSTED
    t = [0.0]

    def clock() -> float:
        t[0] += 0.01
        return t[0]
    r = opt.minimize(f, _bounds(), np.random.default_rng(3),
                     Termination(deadline_s=0.5, clock=clock))
    assert r.stop_reason is PlannerStatus.TIMEOUT and r.cfe < 50_000


def test_gpp_problem_pockets_are_distinct_refined_and_cached(tiny_doc: dict[str, Any]) -> None:
    """On a real problem the pockets are distinct centres (a lane spacing apart on the 200 m
    grid, then each moved by at most a grid step) within the bounds, best first by the
    centre-only cost, the first at least as good as any point of the 200 m grid; none
    without a polygon."""
    sc = parse_scenario(tiny_doc)
    problem = build_problem(sc, build_map(sc).bundle)
    c = problem.polygon_centres(3)
    lo, hi = problem.bounds.lo[-2:], problem.bounds.hi[-2:]
    assert 1 <= len(c) <= 3 and np.all((c >= lo) & (c <= hi))
    sep = problem.polygon.lane_spacing_m - 2.0 * np.hypot(200.0, 200.0)
    for i in range(len(c)):
        for j in range(i):
            assert np.hypot(*(c[i] - c[j])) >= sep
    gx, gy = (np.arange(lo[i], hi[i] + 1e-9, 200.0) for i in range(2))
    coarse = np.column_stack([v.ravel() for v in np.meshgrid(gx, gy, indexing="ij")])
    score = problem._centre_score(c)
    assert score[0] <= problem._centre_score(coarse).min()
    assert score[0] < problem._centre_score(coarse).min() - 1.0   # tiny: refining gains here
    X = np.array([problem.encode(np.zeros((0, 4)), np.zeros((0, 4)), cc) for cc in c])
    assert problem.polygon_centres(3) is c                 # cached
    assert np.isfinite(problem(X)).all()
    doc = dict(tiny_doc, criteria=dict(tiny_doc["criteria"],
                                       weights=dict(tiny_doc["criteria"]["weights"], pollution=0.0)))
    sc0 = parse_scenario(doc)
    p2p = build_problem(sc0, build_map(sc0).bundle)
    assert p2p.polygon_centres(3).shape == (0, 2)


def _spy(f: Any, calls: list[np.ndarray]) -> Any:
    """``f``, recording every batch it is asked for (its pockets and routing blocks kept)."""
    def spy(X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        calls.append(X.copy())
        return f(X)
    spy.polygon_centres = f.polygon_centres  # type: ignore[attr-defined]
    if hasattr(f, "routing_blocks"):
        spy.routing_blocks = f.routing_blocks  # type: ignore[attr-defined]
    return spy


def test_the_best_probe_gets_the_rest_then_narrow_fresh_swarms() -> None:
    """Every pocket gets a short probe; the lowest one the rest of the budget in its box, and
    what that leaves goes to fresh swarms in the narrower ``zoom_half_width_m`` box."""
    f = _TwoPockets()
    s = PsoPocketsSettings(max_evaluations=6000, global_evaluations=1000, pockets=2,
                           half_width_m=1.0, swarm_size=40, probe_evaluations=600,
                           zoom_half_width_m=0.25, zoom_evaluations=400, function_tolerance=1e-3)
    calls: list[np.ndarray] = []
    r = PsoPockets(s).minimize(_spy(f, calls), _bounds(), np.random.default_rng(5), Termination())
    assert np.allclose(r.x[-2:], [8.0, -8.0], atol=0.05) and r.cost < 0.05
    assert r.cfe == 6000                                   # stalled swarms hand the budget on
    # the centres asked for after the global phase and the probes
    late = np.concatenate(calls[(1000 + 1200) // 40 + 1:])[:, -2:]
    assert len(late) > 2000 and np.all(np.abs(late - [8.0, -8.0]) <= 1.0 + 1e-9)
    narrow = np.all(np.abs(late - [8.0, -8.0]) <= 0.25 + 1e-9, axis=1)
    assert narrow[-400:].all()                             # the budget ends in the zoom box


class _BetweenPockets(_TwoPockets):
    """The best basin (cost 0 at (2, 2)) lies between the pockets the map names, which are
    poor (cost 2): only the global phase finds it."""

    def polygon_centres(self, k: int) -> np.ndarray:
        return np.array([[-8.0, -8.0], [8.0, 8.0]])[:k]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        c = X[:, -2:]
        return np.minimum(0.05 * np.sum((c - 2.0) ** 2, axis=1),
                          2.0 + 0.01 * np.sum((np.abs(c) - 8.0) ** 2, axis=1))


def test_the_global_phases_best_competes_with_the_probes() -> None:
    f = _BetweenPockets()
    s = PsoPocketsSettings(max_evaluations=6000, global_evaluations=2000, pockets=2,
                           half_width_m=1.0, swarm_size=40, probe_evaluations=600,
                           zoom_half_width_m=0.5, zoom_evaluations=600, function_tolerance=1e-6)
    calls: list[np.ndarray] = []
    r = PsoPockets(s).minimize(_spy(f, calls), _bounds(), np.random.default_rng(4), Termination())
    assert np.allclose(r.x[-2:], [2.0, 2.0], atol=0.1) and r.cost < 0.01
    # the rest: around the global best
    late = np.concatenate(calls[(2000 + 1200) // 40 + 1:])[:, -2:]
    assert np.all(np.abs(late - r.x[-2:]) <= 2.0 + 1e-9)


class _Bowl:
    """A 6-D bowl at (1, 1, -1, -1, 5.5, 5.5) with one pocket named at (5, 5) and two
    routing blocks (coordinates 0-1 and 2-3)."""

    def polygon_centres(self, k: int) -> np.ndarray:
        return np.array([[5.0, 5.0]])[:k]

    def routing_blocks(self) -> list[np.ndarray]:
        return [np.array([0, 1]), np.array([2, 3])]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(X)
        return np.sum((X - [1.0, 1.0, -1.0, -1.0, 5.5, 5.5]) ** 2, axis=1)


def test_a_global_best_inside_a_pocket_searches_the_pockets_box_and_blocks_alone() -> None:
    """The global phase (2000 evaluations) beats the one-iteration probe, but its best lies in
    the probed pocket's box: the rest searches that box, not one around the global best. The
    routing-block swarms (their own size, 20) move only their block."""
    s = PsoPocketsSettings(max_evaluations=6000, global_evaluations=2000, pockets=1,
                           half_width_m=1.0, swarm_size=40, probe_evaluations=40,
                           block_evaluations=200, block_swarm_size=20, zoom_half_width_m=0.5,
                           zoom_evaluations=400, function_tolerance=1e-6)
    calls: list[np.ndarray] = []
    r = PsoPockets(s).minimize(_spy(_Bowl(), calls), Bounds(np.full(6, -10.0), np.full(6, 10.0)),
                               np.random.default_rng(6), Termination())
    assert r.cost < 1e-3 and r.cfe == 6000
    late = np.concatenate(calls[(2000 + 40) // 40 + 1:])[:, -2:]
    assert np.all(np.abs(late - 5.0) <= 1.0 + 1e-9) and late.min() < 4.4
    blocks = [X for X in calls if len(X) == 20]
    assert blocks
    for X in blocks:
        fixed = [np.ptp(X[:, j]) == 0.0 for j in range(6)]
        assert fixed in ([False, False, True, True, True, True],
                         [True, True, False, False, True, True])


def test_gpp_problem_routing_blocks_split_the_routing(tiny_doc: dict[str, Any]) -> None:
    """Outbound (W^G, N_G), then inbound (W^S, N_S): together every coordinate but the
    centre's, each once."""
    sc = parse_scenario(tiny_doc)
    problem = build_problem(sc, build_map(sc).bundle)
    out, inb = problem.routing_blocks()
    assert sorted(np.concatenate([out, inb]).tolist()) == list(range(problem.dim - 2))
    assert problem.i_ns + 1 in out and problem.i_ns in inb
    assert set(range(4 * problem.n_s_max)) <= set(inb.tolist())


class _WalledPocket:
    """A broad basin (cost >= 1, never colliding) and a pocket at (8, -8) (cost 0) whose route
    (coordinates 0-1) collides unless it lies near (7, -7): one unit of penalty per 0.25 of
    distance, as c_o counts colliding samples. A short probe of the pocket ends colliding."""

    def polygon_centres(self, k: int) -> np.ndarray:
        return np.array([[8.0, -8.0]])[:k]

    def routing_blocks(self) -> list[np.ndarray]:
        return [np.array([0, 1])]

    def _parts(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        X = np.atleast_2d(X)
        c = X[:, -2:]
        d = np.linalg.norm(X[:, :2] - [7.0, -7.0], axis=1)
        inside = np.max(np.abs(c - [8.0, -8.0]), axis=1) <= 1.0
        penalty = np.where(inside, np.ceil(np.maximum(d - 0.25, 0.0) / 0.25), 0.0)
        cost = np.where(inside, 0.5 * np.sum((c - [8.0, -8.0]) ** 2, axis=1) + 0.01 * d ** 2
                        + penalty, 1.0 + 0.01 * np.sum(c ** 2, axis=1))
        return cost, penalty

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self._parts(X)[0]

    def collision_cost(self, X: np.ndarray) -> np.ndarray:
        return self._parts(X)[1]


def test_a_pocket_whose_probe_still_collides_is_judged_without_its_collisions() -> None:
    """The probes' collisions are what the rest of the run resolves (a 2 deg climb out of a
    valley needs the right routing): the choice compares the probes without the collision
    penalty, the routing blocks then search the chosen pocket's own best point, and a run
    that never resolves them still returns the best point of all phases."""
    s = PsoPocketsSettings(max_evaluations=6000, global_evaluations=2000, pockets=1,
                           half_width_m=1.0, swarm_size=40, probe_evaluations=40,
                           probe_retries=1, block_evaluations=400, block_swarm_size=20,
                           zoom_half_width_m=0.5, zoom_evaluations=400, function_tolerance=1e-6)
    f = _WalledPocket()
    r = PsoPockets(s).minimize(f, _bounds(), np.random.default_rng(8), Termination())
    assert np.allclose(r.x[-2:], [8.0, -8.0], atol=0.1) and r.cost < 0.05
    assert f.collision_cost(r.x[None])[0] == 0.0
    assert r.cfe <= 6000 and r.history[-1, 1] == r.cfe     # the penalty queries are counted

    # the same objective without collision_cost (pockets and routing blocks kept): the probe
    # loses to the broad basin, and the run stays there
    plain = PsoPockets(s).minimize(_spy(_WalledPocket(), []), _bounds(),
                                   np.random.default_rng(8), Termination())
    assert plain.cost > 0.9
