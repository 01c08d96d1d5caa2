"""Regenerate tests/shared/flight/data/dubins_medium_ref.npz: the medium-altitude solutions
(intermediate-arc turn sigma, psi and the word) of seeded random pose pairs, including edge
cases, as the solver computed them before its speed-up (commit 1cd8dcd: both turn directions
scanned eagerly, every family refined with all six words). Only rerun it on purpose.

    .venv/bin/python tests/shared/flight/make_dubins_medium_ref.py [SOLVER_MODULE_FILE]
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent.parent))

from shared.flight.dubins2d import shortest_words  # noqa: E402

OUTPUTS = ("ok", "sigma", "psi", "word", "t", "p", "q")


def pairs(seed: int = 6) -> tuple[np.ndarray, ...]:
    """Normalised (radius 1) medium problems ``gx, gy, th0, gth, l_req``: goals at 0-4 R
    (close: bounded-curvature length gaps), 4-12 R and 12-40 R, l_req uniform in the medium
    range, plus edge cases (l_req at either end of the range, aligned and opposite headings,
    goal straight ahead or behind, axis-aligned headings)."""
    rng = np.random.default_rng(seed)
    cols: list[list[np.ndarray]] = [[], [], [], [], []]
    for scale, n in ((4.0, 800), (12.0, 600), (40.0, 400)):
        r = rng.uniform(0.05, 1.0, n) * scale
        b = rng.uniform(-np.pi, np.pi, n)
        th0, gth = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
        k = n // 8  # edge headings: aligned with the bearing, opposite, axis-aligned
        th0[:k], gth[:k] = b[:k], b[:k]
        th0[k:2 * k], gth[k:2 * k] = b[k:2 * k], b[k:2 * k] + np.pi
        th0[2 * k:3 * k] = np.round(th0[2 * k:3 * k] / (np.pi / 2)) * (np.pi / 2)
        gth[2 * k:3 * k] = np.round(gth[2 * k:3 * k] / (np.pi / 2)) * (np.pi / 2)
        th0[3 * k:4 * k] = b[3 * k:4 * k] + np.pi  # goal behind
        gx, gy = r * np.cos(b), r * np.sin(b)
        _, t, p, q = shortest_words(np.hypot(gx, gy), th0 - b, gth - b)
        u = rng.uniform(0.0, 1.0, n)
        u[4 * k:5 * k] = 1e-9            # just above the car length (low/medium boundary)
        u[5 * k:6 * k] = 1.0 - 1e-9      # just below car + 2 pi R (medium/high boundary)
        for c, v in zip(cols, (gx, gy, th0, gth, (t + p + q) + u * 2.0 * np.pi)):
            c.append(v)
    out = tuple(np.concatenate(c) for c in cols)
    return out


def main() -> None:
    if len(sys.argv) > 1:  # the solver of another checkout (e.g. `git show 1cd8dcd:...`)
        spec = importlib.util.spec_from_file_location("solver", sys.argv[1])
        assert spec is not None and spec.loader is not None
        mod = importlib.util.module_from_spec(spec)
        sys.modules["solver"] = mod
        spec.loader.exec_module(mod)
        solve = mod._solve_medium
    else:
        from shared.flight.dubins import _solve_medium as solve
    x = pairs()
    res = solve(*x)
    arrays = {k: v for k, v in zip(("gx", "gy", "th0", "gth", "l_req"), x)}
    arrays.update({k: np.asarray(v) for k, v in zip(OUTPUTS, res)})
    (HERE / "data").mkdir(exist_ok=True)
    np.savez_compressed(HERE / "data" / "dubins_medium_ref.npz", **arrays)
    print(f"{x[0].size} pairs, {int(res[0].sum())} with an exact root")


if __name__ == "__main__":
    main()
