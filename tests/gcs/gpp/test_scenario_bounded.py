"""The ground station's file readers are bounded (issue 15 rows 13 and 15): a clear error, no traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gcs.gpp.errors import GppError
from gcs.gpp.scenario import load_scenario, shipped_scenarios
from shared.maps.airspace import Airspace
from shared.maps.errors import MapError
from shared.plan.codec import load_plan_file
from shared.plan.errors import PlanError
from shared.geo import LocalFrame

pytestmark = pytest.mark.timeout(120)

LAUGHS = "\n".join(['lol0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]'] +
                   [f"lol{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]) + "\n"


def test_duplicate_key_in_a_scenario_is_refused(tmp_path: Path) -> None:
    """Row 15: margins 200/100 then 0/0: refused, naming the line and the key (it used to say "validated")."""
    text = shipped_scenarios()["zywiec"].read_text()
    line = "margins: {horizontal_m: 200.0, vertical_m: 100.0, planning_buffer_v_m: 0.0}"
    assert line in text
    p = tmp_path / "twice.yaml"
    p.write_text(text.replace(line, line + "\nmargins: {horizontal_m: 0.0, vertical_m: 0.0, planning_buffer_v_m: 0.0}"))
    with pytest.raises(GppError, match=r"twice.yaml.*line \d+: key 'margins' is given twice"):
        load_scenario(str(p))
    assert load_scenario("zywiec").id == "APPLowEmissionZywiec"           # the shipped one still loads


def test_billion_laughs_scenario_refused(tmp_path: Path) -> None:
    p = tmp_path / "laughs.yaml"
    p.write_text(LAUGHS)
    with pytest.raises(GppError, match="YAML alias .* refused"):
        load_scenario(str(p))


@pytest.mark.parametrize("content, words", [(b"version: " + b"[" * 100_000, "nested deeper"),
                                            (b"a: .nan\n", "not a finite number"),
                                            (b"\x00\xff", "not UTF-8")])
def test_hostile_scenarios_refused(tmp_path: Path, content: bytes, words: str) -> None:
    p = tmp_path / "bad.yaml"
    p.write_bytes(content)
    with pytest.raises(GppError, match=words):
        load_scenario(str(p))


@pytest.mark.parametrize("content, words", [(b"[" * 100_000, "nested deeper"),
                                            (b'{"version": ' + b"9" * 6000 + b"}", "6000 characters"),
                                            (b'{"version": 1, "version": 2}', "given twice")])
def test_hostile_plan_files_refused(tmp_path: Path, content: bytes, words: str) -> None:
    p = tmp_path / "plan.json"
    p.write_bytes(content)
    with pytest.raises(PlanError, match=words) as e:
        load_plan_file(p)
    assert str(p) in str(e.value)


def test_hostile_geojson_refused(tmp_path: Path) -> None:
    p = tmp_path / "zones.geojson"
    p.write_bytes(b'{"type": "FeatureCollection", "features": ' + b"[" * 100_000)
    with pytest.raises(MapError, match="nested deeper") as e:
        Airspace.from_geojson(p, LocalFrame(49.0, 19.0, 0.0))
    assert str(p) in str(e.value)
    p.write_bytes(json.dumps({"type": "FeatureCollection", "features": [], "type2": 1}).encode()
                  .replace(b'"type2"', b'"type"'))
    with pytest.raises(MapError, match="given twice"):
        Airspace.from_geojson(p, LocalFrame(49.0, 19.0, 0.0))


def test_cli_validate_deep_plan_is_a_clear_error(tmp_path: Path) -> None:
    """Row 13 through the command line: exit 2 and one line naming the file, no traceback."""
    p = tmp_path / "deep.plan.json"
    p.write_bytes(b"[" * 100_000)
    r = subprocess.run([sys.executable, "-c", "import sys; from gcs.cli import main; sys.exit(main())",
                        "validate", str(p)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr and "nested deeper" in r.stderr and str(p) in r.stderr
