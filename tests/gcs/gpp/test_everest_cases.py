"""AlgorithmsComparisonGPP on Tab. 5.6's Everest box (gcs/scenarios/algorithms_comparison_everest.yaml):
the SYNTHETIC TERRAIN, the thesis's box and origin, ten cases the GPP can plan."""

from __future__ import annotations

import numpy as np

from gcs.gpp.build import build_map, build_problem, for_case
from gcs.gpp.scenario import load_scenario
from shared.maps.synthetic_everest import TAB_5_6_BOX, TAB_5_6_ORIGIN


def test_everest_box_cases_are_plannable() -> None:
    base = load_scenario("algorithms_comparison_everest")
    assert base.map.box == TAB_5_6_BOX and base.map.origin == TAB_5_6_ORIGIN      # Tab. 5.6
    built = build_map(base)
    assert built.terrain_source == "synthetic_everest" and built.bundle.synthetic_terrain
    assert any("SYNTHETIC TERRAIN" in n for n in built.notes)
    assert float(built.bundle.terrain.elev_m.max()) > 8700.0                       # Everest
    assert len(base.cases) == 10
    for k in range(1, 11):
        sc = base.with_case(k)
        problem = build_problem(sc, for_case(built, sc).bundle)   # raises for a pose in terrain
        assert (problem.bounds.lo < problem.bounds.hi).all()
