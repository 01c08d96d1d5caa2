"""Helpers to run the real `stratos-onboard run` process in tests (config, GCS client, waits)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import yaml

from shared.plan import save_public_key

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "adapters"))
sys.path.insert(0, str(HERE))


def write_config(tmp: Path, key, zenoh_port: int, mav_port: int, home: dict, **extra) -> Path:
    save_public_key(key, tmp / "gcs.pub")
    d = {"vehicle_id": "ts1", "mavlink": {"url": f"udpin://127.0.0.1:{mav_port}", "connect_timeout_s": 2},
         "zenoh": {"listen": [f"tcp/127.0.0.1:{zenoh_port}"], "lease_ms": 1000}, "link": {"grace_s": 30},
         # the SIL's GPS time runs at its --speed: the signed commands carry the wall clock
         "security": {"trusted_keys": [{"path": "gcs.pub"}], "trusted_time": "system"},
         "cache_dir": "cache", "home": home,
         "planner": {"budget_s": 3}, "telemetry": {"rate_hz": 5}, "log": {"level": "INFO"}}
    d.update(extra)
    f = tmp / "onboard.yaml"
    f.write_text(yaml.safe_dump(d))
    return f


def start_daemon(cfg: Path, log_path: Path, env: dict | None = None) -> subprocess.Popen:
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.Popen([sys.executable, "-m", "onboard", "run", "--config", str(cfg)],
                            stdout=open(log_path, "ab"), stderr=subprocess.STDOUT, env=e)


def log_events(log_path: Path) -> list[dict]:
    out = []
    for line in log_path.read_text(errors="replace").splitlines():
        if line.startswith("{"):
            try:
                out.append(json.loads(line))
            except ValueError:
                pass
    return out


def wait_log(log_path: Path, event: str, timeout_s: float = 10.0, after: int = 0) -> dict:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        evs = [e for e in log_events(log_path)[after:] if e.get("event") == event]
        if evs:
            return evs[0]
        time.sleep(0.05)
    raise AssertionError(f"no {event!r} in {log_path} within {timeout_s} s")
