"""Map building choices: wind-safe planning radius, planning buffers, cases sharing a map."""

from __future__ import annotations

import math
from typing import Any

import pytest

from gcs.gpp.build import build_map, build_problem, envelope_of, for_case, planning_envelope
from gcs.gpp.scenario import load_scenario, parse_scenario


def test_planning_turn_radius_grows_with_the_wind(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["map"]["wind"] = {"model": "none"}
    sc = parse_scenario(tiny_doc)
    still = envelope_of(sc)
    assert still.r_min_m == pytest.approx(22.0 ** 2 / (9.80665 * math.tan(math.pi / 30)))
    assert planning_envelope(sc, build_map(sc).bundle.wind).r_min_m == pytest.approx(still.r_min_m)
    tiny_doc["map"]["wind"] = {"model": "constant", "speed_mps": 6.0, "from_deg": 0.0}
    sc = parse_scenario(tiny_doc)
    env = planning_envelope(sc, build_map(sc).bundle.wind)
    assert env.r_min_m == pytest.approx(28.0 ** 2 / (9.80665 * math.tan(math.pi / 30)))
    assert env.gamma_min_rad == still.gamma_min_rad and env.gamma_max_rad == still.gamma_max_rad


def test_planning_margins_include_the_buffers(tiny_doc: dict[str, Any]) -> None:
    tiny_doc["margins"].update(planning_buffer_h_m=40.0, planning_buffer_v_m=10.0)
    sc = parse_scenario(tiny_doc)
    built = build_map(sc)
    p = build_problem(sc, built.bundle)
    assert (p.margin_h_m, p.margin_v_m) == (140.0, 110.0)
    assert built.bundle.margins_m == (100.0, 100.0)          # the MIL check keeps the scenario's


def test_cases_share_the_map_but_not_the_pollution() -> None:
    base = load_scenario("algorithms_comparison")
    built = build_map(base)              # synthetic fallback is enough here
    b3 = for_case(built, base.with_case(3))
    assert b3.bundle.terrain is built.bundle.terrain
    assert tuple(b3.bundle.pollution.center_m[:2]) == (10000.0, 7000.0)
    assert b3.bundle.checksum != built.bundle.checksum
