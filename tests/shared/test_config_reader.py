"""The one configuration reader: dotted-path errors naming field and value, field metadata, and
bounded YAML loading that refuses a key given twice (for every parser that uses it)."""

from __future__ import annotations

from pathlib import Path

import pytest

from shared.bounded import YamlLimits
from shared.config_reader import Field, FieldReader, load_config_yaml


class Bad(ValueError):
    pass


R = FieldReader(Bad)


@pytest.mark.parametrize("call, words", [
    (lambda: R.section([1, 2], "planner", {"a"}), "planner: expected a mapping, got list [1, 2]"),
    (lambda: R.section({"colour": "red"}, "scenario", {"a", "b"}),
     "scenario.colour: unknown key (value 'red'); allowed: a, b"),
    (lambda: R.section({}, "map", {"wind"}, required={"box"}), "map.box: missing required key"),
    (lambda: R.number({"budget_s": "fast"}, "budget_s", "planner"), "planner.budget_s: 'fast' is not a finite number"),
    (lambda: R.number({"budget_s": True}, "budget_s", "planner"), "planner.budget_s: True is not a finite number"),
    (lambda: R.number({"budget_s": 0}, "budget_s", "planner", gt=0, unit="s"), "planner.budget_s: 0.0 must be > 0 s"),
    (lambda: R.number({"x": 700}, "x", "p", hi=600), "p.x: 700.0 must be <= 600"),
    (lambda: R.integer({"n": 2.5}, "n", "limits"), "limits.n: 2.5 is not an integer"),
    (lambda: R.integer({"n": 1}, "n", "limits", lo=2), "limits.n: 1 must be >= 2"),
    (lambda: R.string({"s": ""}, "s", "log"), "log.s: '' is not a non-empty string"),
    (lambda: R.string({"s": "token"}, "s", "link", choices=("a", "b")), "link.s: 'token' is not one of a, b"),
    (lambda: R.boolean({"t": "yes"}, "t", ""), "t: 'yes' is not true/false"),
    (lambda: R.strings({"l": [1]}, "l", "zenoh"), "zenoh.l: [1] is not a list of strings"),
    (lambda: R.array({"k": [1]}, "k", "security", min_len=2), "security.k: needs at least 2 items, got 1"),
    (lambda: R.field({"a": [{"b": 0}]}["a"][0], "b", "a[0]", Field("number", gt=0, unit="m")),
     "a[0].b: 0.0 must be > 0 m"),
])
def test_errors_name_the_dotted_field_and_the_value(call, words: str) -> None:
    with pytest.raises(Bad) as err:
        call()
    assert str(err.value) == words


def test_defaults_fields_and_their_description() -> None:
    specs = {"budget_s": Field("number", 10.0, gt=0, hi=600, unit="s"), "name": Field("string", "rrt"),
             "n": Field("integer", 3, lo=1)}
    assert R.fields({"n": 5}, "planner", specs) == {"budget_s": 10.0, "name": "rrt", "n": 5}
    assert specs["budget_s"].describe() == "number in (0, 600] s, default 10.0"
    with pytest.raises(Bad, match=r"planner.other: unknown key"):
        R.fields({"other": 1}, "planner", specs)
    json = FieldReader(Bad, mapping="a JSON object", top="message", empty_strings=True)
    assert json.string({"s": ""}, "s", "") == ""
    with pytest.raises(Bad, match="message: expected a JSON object, got str"):
        json.mapping("x", "")


def test_yaml_files_are_bounded_and_refuse_a_key_given_twice(tmp_path: Path) -> None:
    f = tmp_path / "c.yaml"
    f.write_text("planner:\n  budget_s: 5\n  budget_s: 50\n")
    with pytest.raises(Bad, match=r"c.yaml: line 3: key 'budget_s' is given twice"):
        load_config_yaml(f, Bad)
    f.write_text("a: &x [1, 2]\nb: *x\n")
    with pytest.raises(Bad, match="alias"):
        load_config_yaml(f, Bad)
    f.write_text("a: " + "[" * 40 + "]" * 40 + "\n")
    with pytest.raises(Bad, match="nested deeper"):
        load_config_yaml(f, Bad)
    f.write_text("a: 1\n" * 100)
    with pytest.raises(Bad, match="limit of 64 bytes"):
        load_config_yaml(f, Bad, YamlLimits(max_bytes=64))
    with pytest.raises(Bad, match="cannot read"):
        load_config_yaml(tmp_path / "missing.yaml", Bad)
    f.write_text("a: {b: 1}\n")
    assert load_config_yaml(f, Bad) == {"a": {"b": 1}}


def test_every_parser_refuses_a_duplicate_key(tmp_path: Path) -> None:
    """The onboard config, a GPP scenario and an ED-269 file: a key given twice is an error naming
    the file and the key (yaml.safe_load and json.loads silently kept the last one)."""
    from gcs.gpp.errors import GppError
    from gcs.gpp.scenario import load_scenario
    from gcs.importers.ed269 import read_ed269
    from onboard.config import ConfigError, load_config
    from shared.maps import MapError

    cfg = tmp_path / "onboard.yaml"
    cfg.write_text("vehicle_id: ts1\nvehicle_id: ts2\n")
    with pytest.raises(ConfigError, match=r"onboard.yaml: line 2: key 'vehicle_id' is given twice"):
        load_config(cfg)
    sc = tmp_path / "s.yaml"
    sc.write_text("version: 1\nid: a\nid: b\n")
    with pytest.raises(GppError, match=r"s.yaml.*line 3: key 'id' is given twice"):
        load_scenario(str(sc))
    ed = tmp_path / "z.json"
    ed.write_text('{"UASZoneList": [], "UASZoneList": []}')
    with pytest.raises(MapError, match=r"z.json: not valid JSON.*twice"):
        read_ed269(ed, frame=None)


def test_lpp_scenarios_read_through_the_reader() -> None:
    """The packaged LPP scenarios parse; a bad one names the file and the dotted field."""
    from shared.scenarios import ScenarioError, local
    for name in local.names():
        assert local.load(name).pairs
    good = {"name": "x", "frame": {"lat0_deg": 49.2, "lon0_deg": 19.9}, "box_deg": [49.1, 19.7, 49.3, 20.1],
            "pairs": [{"start": [0, 0, 1500, "pi/4"], "goal": [100, 0, 1500, 0]}], "budget_s": 2}
    sc = local.parse(good, "a.yaml")
    assert sc.extra == {"budget_s": 2} and sc.alt0_m == 0.0 and abs(sc.pairs[0][0][3] - 0.7853981) < 1e-6
    for edit, words in [
        (lambda d: d["frame"].update(lon0_deg="e"), "a.yaml: frame.lon0_deg: 'e' is not a finite number"),
        (lambda d: d.pop("box_deg"), "a.yaml: box_deg: missing required key"),
        (lambda d: d["pairs"][0].update(goal=[1, 2, 3]), r"a.yaml: pairs\[0\].goal: expected 4 finite numbers"),
        (lambda d: d.update(nfz=[{"id": "A", "polygon_m": [[0, 0]], "floor_m": 0, "ceiling_m": 1}]),
         r"a.yaml: nfz\[0\].polygon_m: needs at least 3 items, got 1"),
    ]:
        import copy
        d = copy.deepcopy(good)
        edit(d)
        with pytest.raises(ScenarioError, match=words):
            local.parse(d, "a.yaml")
