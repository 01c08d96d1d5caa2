"""The medium-altitude solver (intermediate arc, Owen et al. 2014) after its speed-up: the same
solutions as the solver before it (eager scan of both turn directions, all six words in every
refinement step; tests/shared/flight/make_dubins_medium_ref.py) on seeded random pairs with
edge cases, and the two facts the speed-up rests on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.flight.dubins import _continuation_problem, _solve_medium, _state_after_arc
from shared.flight.dubins2d import WORD_SIGNS, WORDS, dubins_word, dubins_words

REF = np.load(Path(__file__).resolve().parent / "data" / "dubins_medium_ref.npz")
_IN = ("gx", "gy", "th0", "gth", "l_req")


def test_same_solutions_as_the_eager_solver() -> None:
    ok, sigma, psi, word, t, p, q = _solve_medium(*(REF[k] for k in _IN))
    assert np.array_equal(ok, REF["ok"])
    assert np.array_equal(sigma, REF["sigma"])
    assert np.array_equal(word, REF["word"])
    for name, got in (("psi", psi), ("t", t), ("p", p), ("q", q)):
        np.testing.assert_allclose(got, REF[name], rtol=0.0, atol=1e-9, err_msg=name)
    # exact roots reach l_req: psi + word length
    res = psi + t + p + q - REF["l_req"]
    assert np.max(np.abs(res[ok])) <= 1e-9
    assert np.all(res[~ok] >= -1e-9)


def test_chunks_and_order_do_not_change_the_solutions() -> None:
    x = [REF[k] for k in _IN]
    perm = np.random.default_rng(3).permutation(x[0].size)
    part = _solve_medium(*(v[perm[:300]] for v in x))
    whole = [REF[k][perm[:300]] for k in ("ok", "sigma", "psi", "word")]
    assert np.array_equal(part[0], whole[0]) and np.array_equal(part[1], whole[1])
    assert np.array_equal(part[3], whole[3])
    np.testing.assert_allclose(part[2], whole[2], rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("k", range(6))
def test_one_word_is_its_row_of_all_six_bit_for_bit(k: int) -> None:
    rng = np.random.default_rng(k)
    d = np.concatenate([rng.uniform(0.0, 12.0, 4000), [0.0, 1e-12, 2.0, 4.0, 4.0 + 1e-12]])
    a = np.concatenate([rng.uniform(-7.0, 7.0, 4000), [0.0, np.pi, np.pi / 2, 0.0, np.pi]])
    b = np.concatenate([rng.uniform(-7.0, 7.0, 4000), [0.0, np.pi, np.pi / 2, np.pi, 0.0]])
    all6 = dubins_words(d, a, b)
    one = dubins_word(k, d, a, b)
    for x, y in zip(all6, one):
        assert np.array_equal(x[k], y, equal_nan=True)


@pytest.mark.parametrize("sigma", (1.0, -1.0))
def test_a_word_continuing_the_arc_is_flat_but_for_2pi_jumps(sigma: float) -> None:
    """After a turn psi in direction sigma, a word whose first turn has the same direction stays
    on that circle: psi + its length is constant modulo 2 pi (so its brackets are jumps)."""
    rng = np.random.default_rng(7)
    n = 3000
    box = np.where(np.arange(n) < n // 2, 15.0, 2.0)  # CCC words need goals within 4 R
    gx, gy = rng.uniform(-box, box), rng.uniform(-box, box)
    th0, gth = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    psi = rng.uniform(0.0, 2.0 * np.pi, n)
    z = np.zeros(n)
    d0, a0, b0 = _continuation_problem(z, z, th0, gx, gy, gth)
    xs, ys, ths = _state_after_arc(z, z, th0, sigma, psi)
    d1, a1, b1 = _continuation_problem(xs, ys, ths, gx, gy, gth)
    same = [k for k in range(6) if WORD_SIGNS[k, 0] == sigma]
    assert sorted(WORDS[k] for k in same) == (["LRL", "LSL", "LSR"] if sigma > 0
                                                 else ["RLR", "RSL", "RSR"])
    for k in same:
        f0 = sum(dubins_word(k, d0, a0, b0))
        f1 = psi + sum(dubins_word(k, d1, a1, b1))
        fin = np.isfinite(f0) & np.isfinite(f1)
        assert fin.sum() > 500
        assert np.array_equal(np.isfinite(f0), np.isfinite(f1))
        jumps = (f1[fin] - f0[fin]) / (2.0 * np.pi)
        np.testing.assert_allclose(jumps, np.round(jumps), atol=1e-9)


def test_compiled_kernel_finds_the_same_roots() -> None:
    """`dubins_kernel.solve_medium` (numba, used by the GPP): the same turn, word and exactness
    as the numpy solver's reference, psi to 1e-9. Pairs without a root take the shortest
    fine-grid candidate; several candidates can tie to the last bit (a flat family), so there
    only the excess length must agree."""
    from shared.flight.dubins import _solve_medium_compiled
    ok, sigma, psi, word, t, p, q = _solve_medium_compiled(*(REF[k] for k in _IN))
    assert np.array_equal(ok, REF["ok"])
    assert np.array_equal(sigma[ok], REF["sigma"][ok])
    assert np.array_equal(word[ok], REF["word"][ok])
    for name, got in (("psi", psi), ("t", t), ("p", p), ("q", q)):
        np.testing.assert_allclose(got[ok], REF[name][ok], rtol=0.0, atol=1e-9, err_msg=name)
    excess = psi + t + p + q - REF["l_req"]
    ref_excess = REF["psi"] + REF["t"] + REF["p"] + REF["q"] - REF["l_req"]
    assert np.max(np.abs(excess[ok])) <= 1e-9
    np.testing.assert_allclose(excess[~ok], ref_excess[~ok], rtol=0.0, atol=1e-9)
    assert np.all(excess[~ok] >= -1e-9) and (~ok).sum() > 50
