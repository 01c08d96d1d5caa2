"""The experiment scenarios of chapter 5, in one place both sides may import.

`shared.scenarios.local`: the Local Path Planner's (the Tatra random pairs of 5.6.1 and
AdaptiveLPP1/2/3 of 5.6.5), YAML files of this package: ``load(name)``, ``names()``, the parsed
`Scenario` (map frame, box, margins, no-fly zones, start/goal pairs, events) and its
``build_bundle()``. The onboard LPP's tests and `bench/lpp.py` plan on them; the end-to-end runner
(`gcs.mission_runner`) flies them. (The GPP's mission scenarios are `gcs.gpp.scenario` files in
`gcs/scenarios`.)
"""

from shared.scenarios.errors import ScenarioError
from shared.scenarios.local import Scenario, generate_pairs, load, names, parse

__all__ = ["Scenario", "ScenarioError", "generate_pairs", "load", "names", "parse"]
