"""The README's "plan a real mission" walk-through starts from docs/examples: every scenario file
there must load (it once carried the inverted envelope and was refused)."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.gpp.scenario import load_scenario

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "docs" / "examples").rglob("*.yaml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_scenario_loads_on_the_aircraft_profile(path: Path) -> None:
    sc = load_scenario(str(path))
    assert sc.kinematics.gamma_max_deg in (None, 2.0)     # never the inverted 15 deg climb


def test_there_are_examples() -> None:
    assert EXAMPLES
