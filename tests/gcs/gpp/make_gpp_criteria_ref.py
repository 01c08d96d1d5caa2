"""Regenerate tests/gcs/gpp/data/gpp_criteria_ref.npz: the criteria of a fixed set of candidates
on variants of the tiny scenario, computed by the cost function as it was before the speed-ups
of issue 6 (commit e223471). Only rerun it on purpose (a deliberate change of the cost function).

The stored file was made with that commit's code on the right-way-round Twin Stratos envelope
(issue 14: climb <= 2 deg, descent <= 15 deg; e223471 defaulted to the inverted one, so the
envelope is given to it explicitly with ``--explicit-envelope``):

    git archive e223471 | tar -x -C /tmp/gpp_e223471
    PYTHONPATH=/tmp/gpp_e223471 .venv/bin/python tests/gcs/gpp/make_gpp_criteria_ref.py \
        --explicit-envelope

The tiny scenario's planning horizontal margin (160 m) is below its 200 m terrain grid, so the
horizontal terrain margin (`shared.maps.dilation`, which e223471 lacks) changes none of these
criteria; tests/gcs/gpp/test_gpp_problem.py checks it against the obstacle map instead.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent.parent))
sys.path.insert(0, str(HERE))

from conftest import TINY  # noqa: E402

from gcs.gpp.build import build_map, build_problem  # noqa: E402
from gcs.gpp.scenario import parse_scenario  # noqa: E402

FIELDS = ("obstacle", "length", "wind", "energy", "pollution", "total", "n_collisions",
          "length_m", "energy_wh")


def variants() -> dict[str, dict[str, Any]]:
    out = {"base": copy.deepcopy(TINY)}
    d = copy.deepcopy(TINY)
    d["criteria"]["energy_wind_aware"] = False
    d["map"]["wind"] = {"model": "synthetic", "speed_mps": 4.0, "seed": 2, "duration_s": 43200}
    out["synthetic_wind"] = d
    d = copy.deepcopy(TINY)
    d["map"]["wind"] = {"model": "synthetic", "speed_mps": 4.0, "seed": 3, "duration_s": 43200}
    out["synthetic_wind_aware"] = d
    d = copy.deepcopy(TINY)
    d["criteria"]["weights"]["pollution"] = 0.0
    out["point_to_point"] = d
    return out


def candidates(problem: Any, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = problem.bounds.uniform(rng, 120)
    near = problem.template() + rng.normal(0.0, 0.05, (120, problem.dim)) * problem.bounds.span
    return np.vstack([problem.template()[None], x, problem.bounds.clip(near)])


def problem_of(doc: dict[str, Any]) -> Any:
    sc = parse_scenario(doc)
    return build_problem(sc, build_map(sc).bundle)


def main(argv: list[str]) -> None:
    explicit = "--explicit-envelope" in argv
    arrays: dict[str, np.ndarray] = {}
    for i, (name, doc) in enumerate(variants().items()):
        if explicit:        # the Twin Stratos envelope for code that predates the profile
            doc["kinematics"] = {"airspeed_mps": 22.0, "roll_max_deg": 6.0,
                                 "gamma_min_deg": -15.0, "gamma_max_deg": 2.0}
        p = problem_of(doc)
        X = candidates(p, 100 + i)
        c = p.evaluate(X)
        arrays[f"{name}/X"] = X
        for f in FIELDS:
            arrays[f"{name}/{f}"] = np.asarray(getattr(c, f))
    np.savez_compressed(HERE / "data" / "gpp_criteria_ref.npz", **arrays)


if __name__ == "__main__":
    main(sys.argv[1:])
