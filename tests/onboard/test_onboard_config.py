"""onboard.config: YAML -> frozen dataclasses; unknown/invalid keys name the key; CLI exits non-zero."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from shared.plan import generate_private_key, key_id_of, save_public_key
from onboard.config import ConfigError, load_config


def write(tmp_path, **over):
    key = generate_private_key()
    save_public_key(key, tmp_path / "gcs.pub")
    d = {"vehicle_id": "ts1", "mavlink": {"url": "udpin://0.0.0.0:14540"},
         "zenoh": {"listen": ["tcp/127.0.0.1:7501"], "lease_ms": 1000}, "link": {"grace_s": 5},
         "security": {"trusted_keys": [{"path": "gcs.pub"}], "replay_window_s": 20},
         "cache_dir": "cache", "home": {"lat_deg": 49.685, "lon_deg": 19.19, "alt_amsl_m": 900, "heading_deg": 270},
         "planner": {"budget_s": 8}, "telemetry": {"rate_hz": 5}}
    for k, v in over.items():
        node = d
        *path, last = k.split("__")
        for p in path:
            node = node[p]
        if v is ...:
            del node[last]
        else:
            node[last] = v
    f = tmp_path / "onboard.yaml"
    f.write_text(yaml.safe_dump(d))
    return f, key


def test_valid_config(tmp_path) -> None:
    f, key = write(tmp_path)
    c = load_config(f)
    assert c.vehicle_id == "ts1" and c.zenoh.listen == ("tcp/127.0.0.1:7501",) and c.grace_s == 5
    assert c.security.trusted_keys[0].key_id == key_id_of(key) and c.security.replay_window_s == 20
    assert c.cache_dir == tmp_path / "cache" and c.planner.budget_s == 8 and c.planner.lookahead_s == 5
    assert c.home.heading_deg == 270 and c.telemetry_rate_hz == 5 and c.map_bundle is None
    assert c.planner.name is None and c.planner.lpp_config().planner.value == "rrtconnect_anytime"
    assert c.mavlink.stream_rate_hz == 4.0          # the default: position at 4 Hz on the companion link
    with pytest.raises(AttributeError):
        c.vehicle_id = "x"  # type: ignore[misc]


@pytest.mark.parametrize("over, key", [
    ({"colour": "red"}, "colour"),
    ({"zenoh__lease": 5}, "zenoh.lease"),
    ({"vehicle_id": ...}, "vehicle_id"),
    ({"vehicle_id": "a b"}, "vehicle_id"),
    ({"mavlink__url": "http://x"}, "mavlink.url"),
    ({"mavlink__stream_rate_hz": -1}, "mavlink.stream_rate_hz"),
    ({"mavlink__stream_rate_hz": 500}, "mavlink.stream_rate_hz"),
    ({"faults": {"frozen_telemetry": {"after_s": 1.0}}}, "faults.frozen_telemetry.after_s"),
    ({"zenoh__listen": ["127.0.0.1:7501"]}, "zenoh.listen[0]"),
    ({"zenoh__lease_ms": 10}, "zenoh.lease_ms"),
    ({"link__grace_s": -1}, "link.grace_s"),
    ({"security__trusted_keys": []}, "security.trusted_keys"),
    ({"security__trusted_keys": [{"path": "missing.pub"}]}, "security.trusted_keys[0].path"),
    ({"security__replay_window_s": 0}, "security.replay_window_s"),
    ({"home__lat_deg": 95}, "home.lat_deg"),
    ({"home__heading_deg": ...}, "home.heading_deg"),
    ({"planner__budget_s": "fast"}, "planner.budget_s"),
    ({"planner__max_attempts": 0}, "planner.max_attempts"),
    ({"planner__name": "astar"}, "planner.name"),
    ({"planner__lpp": {"goal_bias": 7}}, "planner.lpp"),
    ({"planner__lpp": {"colour": 1}}, "planner.lpp"),
    ({"telemetry__rate_hz": 0}, "telemetry.rate_hz"),
    ({"map_bundle": "nope.bundle"}, "map_bundle"),
    ({"log": {"level": "LOUD"}}, "log.level"),
])
def test_invalid_key_named(tmp_path, over, key) -> None:
    f, _ = write(tmp_path, **over)
    with pytest.raises(ConfigError) as err:
        load_config(f)
    assert key in str(err.value), str(err.value)


def test_bad_key_file_and_yaml(tmp_path) -> None:
    f, _ = write(tmp_path)
    (tmp_path / "gcs.pub").write_bytes(b"garbage")
    with pytest.raises(ConfigError, match=r"trusted_keys\[0\].path"):
        load_config(f)
    (tmp_path / "bad.yaml").write_text("a: [")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(tmp_path / "bad.yaml")


def test_cli_exits_nonzero_naming_key(tmp_path) -> None:
    f, _ = write(tmp_path, zenoh__colour="red")
    out = subprocess.run([sys.executable, "-m", "onboard", "run", "--config", str(f)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "zenoh.colour" in out.stderr and "Traceback" not in out.stderr


def test_deploy_sil_config_loads() -> None:
    from pathlib import Path
    c = load_config(Path(__file__).resolve().parents[2] / "deploy" / "onboard.sil.yaml")
    assert c.mavlink.url == "udpin://127.0.0.1:14540" and c.security.trusted_keys
    assert c.zenoh.listen == ("tcp/127.0.0.1:7501",)
