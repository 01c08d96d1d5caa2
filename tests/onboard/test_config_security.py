"""The security settings of the daemon's config (issue 15.2, 15.3, 18.5)."""

from __future__ import annotations

import pytest
import yaml

from shared.plan import generate_private_key, save_public_key
from onboard.config import ConfigError, load_config


def cfg(tmp_path, **top):
    save_public_key(generate_private_key(), tmp_path / "gcs.pub")
    d = {"vehicle_id": "ts1", "mavlink": {"url": "udpin://0.0.0.0:14540"}, "zenoh": {"listen": ["tcp/127.0.0.1:7501"]},
         "security": {"trusted_keys": [{"path": "gcs.pub"}]}, "cache_dir": "cache",
         "home": {"lat_deg": 49.685, "lon_deg": 19.19, "alt_amsl_m": 900, "heading_deg": 270}}
    for k, v in top.items():
        d[k] = {**d[k], **v} if isinstance(v, dict) and isinstance(d.get(k), dict) else v
    f = tmp_path / "onboard.yaml"
    f.write_text(yaml.safe_dump(d))
    return f


def test_defaults_are_the_production_ones(tmp_path) -> None:
    c = load_config(cfg(tmp_path))
    assert (c.presence, c.heartbeat_timeout_s, c.test_config, c.security.trusted_time) == \
        ("signed_heartbeats", 1.5, False, "auto")
    assert c.limits.max_request_bytes["cmd"] == 8192 and c.limits.max_mission_items == 65_535


def test_production_config_refuses_liveliness_presence(tmp_path) -> None:
    with pytest.raises(ConfigError, match="link.presence: liveliness lets any peer"):
        load_config(cfg(tmp_path, link={"presence": "liveliness"}))
    assert load_config(cfg(tmp_path, link={"presence": "liveliness"}, test_config=True)).presence == "liveliness"


@pytest.mark.parametrize("over, words", [
    ({"link": {"presence": "token"}}, "link.presence: 'token' is not one of"),
    ({"security": {"trusted_time": "ntp"}}, "security.trusted_time: 'ntp'"),
    ({"limits": {"max_request_bytes": {"cmd": 10}}}, "limits.max_request_bytes.cmd"),
    ({"limits": {"max_request_bytes": {"telemetry": 10}}}, "limits.max_request_bytes.telemetry: unknown key"),
    ({"limits": {"transfer_timeout_s": -1}}, "limits.transfer_timeout_s"),
    ({"test_config": "yes"}, "test_config: 'yes' is not true/false"),
])
def test_bad_values_name_the_key(tmp_path, over, words) -> None:
    with pytest.raises(ConfigError, match=words):
        load_config(cfg(tmp_path, **over))


def test_the_sil_config_says_it_is_a_test_config() -> None:
    from pathlib import Path
    c = load_config(Path(__file__).resolve().parents[2] / "deploy" / "onboard.sil.yaml")
    assert c.test_config and c.presence == "signed_heartbeats" and c.security.trusted_time == "system"
