"""Scenario files: shipped ones load; bad input names the key and the value."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml

from gcs.gpp.build import build_map, build_problem
from gcs.gpp.errors import GppError
from gcs.gpp.scenario import load_scenario, parse_scenario, shipped_scenarios


def test_shipped_scenarios_load() -> None:
    names = set(shipped_scenarios())
    assert {"zywiec", "kongsvegen", "algorithms_comparison"} <= names
    z = load_scenario("zywiec")
    assert z.id == "APPLowEmissionZywiec"
    assert z.map.box == (49.65, 19.13, 49.82, 19.28)
    assert z.margins.horizontal_m == 200.0 and z.margins.vertical_m == 100.0
    ac = load_scenario("algorithms_comparison:4")
    assert len(ac.cases) == 10 and ac.case == 4 and ac.full_id == "AlgorithmsComparisonGPP:4"
    assert ac.criteria.weights == {k: 0.2 for k in ac.criteria.weights}


def test_file_and_case_selection(tmp_path: Path, tiny_doc: dict[str, Any]) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(tiny_doc))
    sc = load_scenario(str(p))
    assert sc.id == "TinySynthetic" and sc.case is None
    with pytest.raises(GppError, match=r"case: 2 given but scenario 'TinySynthetic' has no cases"):
        load_scenario(f"{p}:2")
    with pytest.raises(GppError, match=r"case: 11 is not in \[1, 10\]"):
        load_scenario("algorithms_comparison:11")
    with pytest.raises(GppError, match=r"scenario: 'nope' is neither"):
        load_scenario("nope")


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(colour="red"), r"scenario.colour: unknown key \(value 'red'\)"),
    (lambda d: d["measurement"].update(sides=6), r"measurement.sides: unknown key \(value 6\)"),
    (lambda d: d.pop("goal"), r"scenario.goal: missing required key"),
    (lambda d: d["measurement"].pop("radius_m"), r"measurement.radius_m: missing required key"),
    (lambda d: d["start"].update(heading_deg="north"), r"start.heading_deg: 'north' is not a finite"),
    (lambda d: d["criteria"].update(weights={"obstacle": 0.0, "length": 0.0}),
     r"criteria.weights.obstacle: 0.0 must be > 0"),
    (lambda d: d["criteria"].update(weights={k: 0 for k in d["criteria"]["weights"]}),
     r"criteria.weights.obstacle: 0.0 must be > 0"),
    (lambda d: d["criteria"]["scaling"].update(energy=0.0), r"criteria.scaling.energy: 0.0 must be >"),
    (lambda d: d["optimizer"].update(algorithm="sa"), r"optimizer.algorithm: 'sa' is not one of"),
    (lambda d: d["optimizer"].update(settings={"pso": {"swarm": 3}}),
     r"optimizer.settings\[pso\].swarm: unknown key"),
    (lambda d: d["map"]["terrain"].update(source="lidar"), r"map.terrain.source: 'lidar' is not one of"),
    (lambda d: d["map"]["box"].update(north_deg=49.0), r"map.box.north_deg: 49.0 must exceed"),
    (lambda d: d.update(version=2), r"scenario.version: 2 is not supported"),
])
def test_bad_documents_name_key_and_value(tiny_doc: dict[str, Any], edit: Any, message: str) -> None:
    edit(tiny_doc)
    with pytest.raises(GppError, match=message):
        parse_scenario(tiny_doc)


def test_all_weights_zero_is_rejected(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["criteria"]["weights"] = {"obstacle": 0.0, "length": 0.0, "wind": 0.0,
                                       "energy": 0.0, "pollution": 0.0}
    with pytest.raises(GppError, match=r"criteria.weights.obstacle: 0.0"):
        parse_scenario(tiny_doc)


def _problem(doc: dict[str, Any]) -> Any:
    sc = parse_scenario(doc)
    return build_problem(sc, build_map(sc).bundle)


def test_start_inside_terrain_is_rejected(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["start"]["alt_amsl_m"] = 320.0
    with pytest.raises(GppError, match=r"start.alt_amsl_m: 320.0 is inside terrain \+ margins \(ground \d+ m, highest within 100 m \d+ m, \+ 100 m\)"):
        _problem(tiny_doc)


def test_goal_inside_an_nfz_is_rejected(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["goal"].update(x_m=3700.0, y_m=3700.0, alt_amsl_m=1500.0)
    with pytest.raises(GppError, match=r"goal: pose \(3700, 3700, 1500\) m is inside no-fly zone NFZ-T"):
        _problem(tiny_doc)


def test_start_outside_the_box_is_rejected(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["start"].update(x_m=-90000.0)
    with pytest.raises(GppError, match=r"start: position \(-90000, -200\) m is outside the map box"):
        _problem(tiny_doc)


def test_polygon_that_cannot_fit_the_turn_radius(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["measurement"]["lane_spacing_m"] = 600.0
    with pytest.raises(GppError, match=r"measurement.lane_spacing_m: 600.0 is below 2 x the minimum turn"):
        _problem(tiny_doc)
    tiny_doc["measurement"].update(lane_spacing_m=1000.0, radius_m=700.0)
    with pytest.raises(GppError, match=r"measurement.radius_m: 700.0 is too small"):
        _problem(tiny_doc)
    tiny_doc["measurement"].update(radius_m=30000.0)
    with pytest.raises(GppError, match=r"measurement.radius_m: 30000.0 .* does not fit the map box"):
        _problem(tiny_doc)


def test_srtm_scenario_without_tiles_falls_back_and_says_so() -> None:
    built = build_map(load_scenario("zywiec"), None)
    assert built.terrain_source == "synthetic"
    assert "using synthetic terrain" in built.notes[0]


def test_kinematics_default_to_the_aircraft_profile(tiny_doc: dict[str, Any]) -> None:
    """Without a ``kinematics`` block every value is the profile's (one source); the shipped
    scenarios carry none."""
    from shared.flight import TWIN_STRATOS, TWIN_STRATOS_ENVELOPE
    sc = parse_scenario(tiny_doc)
    assert sc.kinematics.params() is TWIN_STRATOS
    assert sc.kinematics.envelope() == TWIN_STRATOS_ENVELOPE
    for name in ("zywiec", "kongsvegen", "algorithms_comparison"):
        assert load_scenario(name).kinematics.params() is TWIN_STRATOS


def test_kinematics_override_the_profile_explicitly(tiny_doc: dict[str, Any]) -> None:
    import math

    from shared.flight import TWIN_STRATOS
    tiny_doc["kinematics"] = {"gamma_max_deg": 3.0, "airspeed_mps": 24.0}
    k = parse_scenario(tiny_doc).kinematics
    p = k.params()
    assert p.gamma_max_rad == pytest.approx(math.radians(3.0))
    assert p.va_cmd_mps == 24.0
    assert (p.gamma_min_rad, p.phi_max_rad) == (TWIN_STRATOS.gamma_min_rad, TWIN_STRATOS.phi_max_rad)
    env = k.envelope()
    assert env.gamma_max_rad == p.gamma_max_rad and env.r_min_m == pytest.approx(p.r_min_m)
    # the right-way-round pair written out is accepted
    tiny_doc["kinematics"] = {"gamma_min_deg": -15.0, "gamma_max_deg": 2.0}
    p = parse_scenario(tiny_doc).kinematics.params()
    assert p.gamma_min_rad == pytest.approx(-math.pi / 12)
    assert p.gamma_max_rad == pytest.approx(math.pi / 90)


def test_the_inverted_envelope_is_rejected_with_the_reason(tiny_doc: dict[str, Any]) -> None:
    """A file written for the inverted envelope (climb 15 deg, descend 2 deg) must not plan."""
    tiny_doc["kinematics"] = {"airspeed_mps": 22.0, "roll_max_deg": 6.0, "gamma_min_deg": -2.0,
                              "gamma_max_deg": 15.0}
    with pytest.raises(GppError) as ei:
        parse_scenario(tiny_doc, source="old.yaml")
    msg = str(ei.value)
    assert msg.startswith("old.yaml: kinematics.gamma_min_deg / gamma_max_deg: (-2, 15)")
    assert "inverted" in msg and "climbs at most 2 deg and descends at most 15 deg" in msg
    assert "(-15, 2)" in msg
    # the old pair as integers is the same pair
    tiny_doc["kinematics"] = {"gamma_min_deg": -2, "gamma_max_deg": 15}
    with pytest.raises(GppError, match="inverted"):
        parse_scenario(tiny_doc)


def test_bad_kinematics_name_key_and_value(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["kinematics"] = {"gamma_max_deg": -3.0}
    with pytest.raises(GppError, match=r"kinematics.gamma_max_deg: -3.0 must be >= 0.1"):
        parse_scenario(tiny_doc)
    tiny_doc["kinematics"] = {"climb_deg": 3.0}
    with pytest.raises(GppError, match=r"kinematics.climb_deg: unknown key"):
        parse_scenario(tiny_doc)
