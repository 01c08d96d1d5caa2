"""Benchmark of shared.flight: Dubins airplane lengths / sampling, one hour of simulated flight,
and the 5.4.3 helix calibration errors. Prints a table, or a JSON object with --json.

    .venv/bin/python bench/flight.py [--json]

Deterministic inputs (seeded); times are wall-clock best of `--repeat` runs.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from shared.flight import (TWIN_STRATOS_ENVELOPE, dubins_airplane_lengths, dubins_airplane_sample,
                           dubins_path_through, simulate)


def _best_of(fn: Callable[[], object], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.column_stack([rng.uniform(0.0, 10000.0, (n, 2)), rng.uniform(1000.0, 2000.0, n),
                            rng.uniform(0.0, 2.0 * math.pi, n)])


def _helix_poses() -> np.ndarray:
    """5.4.3 / Fig. 5.7: 100 waypoints on a helix (radius 1000 m, 3 turns, 300 m climb)."""
    th = np.linspace(0.0, 6.0 * math.pi, 100)
    return np.stack([1000.0 * np.cos(th), 1000.0 * np.sin(th), 1000.0 + 300.0 * th / th[-1],
                     (-th) % (2.0 * math.pi)], axis=1)


def _helix_errors() -> tuple[float, float, float]:
    poses = _helix_poses()
    ideal = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 1.0)[:, :3]
    wp = dubins_path_through(poses, TWIN_STRATOS_ENVELOPE, 100.0)[:, :3]
    tr = simulate(wp, record_dt_s=0.5)
    p = tr.pos_m
    a, d = p[:-1], np.diff(p, axis=0)
    dd = np.maximum(np.sum(d * d, axis=1), 1e-12)
    err_wp = []
    for q in poses[:, :3]:
        t = np.clip(np.sum((q - a) * d, axis=1) / dd, 0.0, 1.0)
        err_wp.append(float(np.min(np.linalg.norm(a + t[:, None] * d - q, axis=1))))
    err_path, _ = cKDTree(ideal).query(p)
    length = float(np.sum(np.linalg.norm(np.diff(ideal, axis=0), axis=1)))
    return float(np.mean(err_wp)), float(np.mean(err_path)), length


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions (best of)")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    starts, goals = _random_poses(rng, 10_000), _random_poses(rng, 10_000)
    env = TWIN_STRATOS_ENVELOPE
    t_len = _best_of(lambda: dubins_airplane_lengths(starts, goals, env), args.repeat)
    t_smp = _best_of(lambda: dubins_airplane_sample(starts, goals, env, 100.0), args.repeat)
    # one hour of flight: a Dubins path through random poses, local waypoints every 100 m
    wp = dubins_path_through(_random_poses(np.random.default_rng(1), 40), env, 100.0)[:, :3]
    traj = []
    t_sim = _best_of(lambda: traj.append(simulate(wp, t_max_s=3600.0)), max(1, args.repeat - 1))
    flown = traj[-1].ft_s
    e_wp, e_path, helix_len = _helix_errors()
    out = {
        "dubins_lengths_10k_s": round(t_len, 4),
        "dubins_sample_10k_s": round(t_smp, 4),
        "sim_1h_s": round(t_sim * 3600.0 / flown, 3),
        "helix_mean_err_waypoints_m": round(e_wp, 3),
        "helix_mean_err_path_m": round(e_path, 3),
        "helix_path_length_m": round(helix_len, 1),
    }
    if args.json:
        print(json.dumps(out))
        return
    rows = [("Dubins lengths, 1e4 random pairs", out["dubins_lengths_10k_s"], "s", "<= 0.5"),
            ("Dubins sampled every 100 m, 1e4 pairs", out["dubins_sample_10k_s"], "s", "<= 2"),
            (f"simulate 1 h of flight ({flown:.0f} s flown)", out["sim_1h_s"], "s", "<= 10"),
            ("helix: mean distance to waypoints", out["helix_mean_err_waypoints_m"], "m",
             "thesis 3.37"),
            ("helix: mean distance to ideal path", out["helix_mean_err_path_m"], "m",
             "thesis 4.88"),
            ("helix: Dubins path length", out["helix_path_length_m"], "m", "thesis ~18837")]
    for name, val, unit, target in rows:
        print(f"{name:<44} {val:>10} {unit:<2} ({target})")


if __name__ == "__main__":
    main()
