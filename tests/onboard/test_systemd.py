"""sd_notify from the real daemon process (READY, WATCHDOG, STATUS, STOPPING) and the unit file."""

from __future__ import annotations

import configparser
import re
import shutil
import signal
import socket
import subprocess
import time
import uuid
from pathlib import Path

import pytest

from shared.plan import generate_private_key

import sys  # noqa: E402
from pathlib import Path as _Path  # noqa: E402

sys.path.insert(0, str(_Path(__file__).resolve().parent / "services"))
from daemon_proc import start_daemon, write_config

UNIT = Path(__file__).resolve().parents[2] / "deploy" / "systemd" / "stratos-onboard.service"


def _unit() -> configparser.ConfigParser:
    cp = configparser.ConfigParser(strict=False, interpolation=None)
    cp.optionxform = str  # type: ignore[assignment]
    cp.read(UNIT)
    return cp


def _all(key: str) -> list[str]:
    """Every value of a key given on several lines (configparser keeps only the last)."""
    return [ln.split("=", 1)[1].strip() for ln in UNIT.read_text().splitlines()
            if ln.startswith(f"{key}=")]


def test_unit_file() -> None:
    cp = _unit()
    s = cp["Service"]
    assert s["Type"] == "notify" and s["WatchdogSec"]
    assert s["NoNewPrivileges"] == "yes" and s["ProtectSystem"] == "strict"
    assert s["StateDirectory"] == "stratos-onboard"
    assert "stratos-onboard run --config /etc/stratos/onboard.yaml" in s["ExecStart"]
    assert "stratos-onboard check-config /etc/stratos/onboard.yaml" in s["ExecStartPre"]
    assert cp["Install"]["WantedBy"] == "multi-user.target"


def test_unit_hardening_and_restart_policy() -> None:
    """Issue 18 item 4: the field hardening, and a restart policy that never gives up."""
    cp = _unit()
    u, s = cp["Unit"], cp["Service"]
    assert "time-sync.target" in u["After"].split()
    assert u["StartLimitIntervalSec"] == "0" and s["Restart"] == "always"     # never gives up
    assert "@system-service" in _all("SystemCallFilter")
    assert s["ProtectProc"] == "invisible" and s["DevicePolicy"] == "closed"
    assert "char-ttyS rw" in _all("DeviceAllow")                 # the autopilot's serial port
    assert s["MemoryMax"].endswith("M") and int(s["MemoryMax"][:-1]) <= 1024
    assert any(v.startswith("gcs_key.pub.pem:/etc/stratos/keys/") for v in _all("LoadCredential"))
    assert s["CapabilityBoundingSet"] == "" and s["DynamicUser"] == "yes"
    assert cp["Unit"]["Documentation"] == "file:///etc/stratos/README.md"   # install-unit writes it


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze not installed")
def test_systemd_analyze_security_exposure() -> None:
    """The exposure score quoted in deploy/README.md (offline analysis of the unit file)."""
    out = subprocess.run(["systemd-analyze", "security", "--offline=yes", str(UNIT)],
                         capture_output=True, text=True, timeout=60)
    m = re.search(r"Overall exposure level for \S+: ([0-9.]+)", out.stdout)
    assert m, out.stdout + out.stderr
    assert float(m.group(1)) <= 2.0, out.stdout
    assert f"exposure level {m.group(1)}" in (UNIT.parents[1] / "README.md").read_text()


def test_unit_and_example_config_are_package_data() -> None:
    """The wheel carries what deploy/ holds (onboard/data links to it): nothing to copy by hand."""
    from importlib.resources import files
    data = files("onboard.data")
    deploy = UNIT.parents[1]
    assert (data / "stratos-onboard.service").read_text() == UNIT.read_text()
    assert (data / "onboard.example.yaml").read_text() == (deploy / "onboard.example.yaml").read_text()
    assert (data / "README.md").read_text() == (deploy / "README.md").read_text()


def test_ready_watchdog_stopping(tmp_path, tcp_port, udp_port) -> None:
    name = f"@stratos-notify-{uuid.uuid4().hex}"
    rx = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    rx.bind("\0" + name[1:])
    rx.settimeout(0.5)
    cfg = write_config(tmp_path, generate_private_key(), tcp_port, udp_port,
                       {"lat_deg": 49.2, "lon_deg": 19.8, "alt_amsl_m": 1000, "heading_deg": 0})
    t0 = time.monotonic()
    p = start_daemon(cfg, tmp_path / "d.log", {"NOTIFY_SOCKET": name, "WATCHDOG_USEC": "600000"})
    got: list[tuple[float, bytes]] = []
    try:
        end = time.monotonic() + 15
        while time.monotonic() < end:
            try:
                got.append((time.monotonic() - t0, rx.recv(4096)))
            except TimeoutError:
                pass
            if sum(1 for _, m in got if m == b"WATCHDOG=1") >= 4:
                break
        msgs = [m for _, m in got]
        ready = [t for t, m in got if m.startswith(b"READY=1")]
        assert ready, msgs
        assert b"waiting for the autopilot" in next(m for m in msgs if m.startswith(b"READY=1"))
        wd = [t for t, m in got if m == b"WATCHDOG=1"]
        assert len(wd) >= 4
        gaps = [b - a for a, b in zip(wd[1:], wd[2:])]          # the first may sit in the buffer
        assert all(0.15 < g < 0.6 for g in gaps), gaps           # half of WATCHDOG_USEC = 0.3 s
        assert any(m.startswith(b"STATUS=") and b"waiting for autopilot" in m for m in msgs)
        p.send_signal(signal.SIGTERM)
        t_term = time.monotonic()
        assert p.wait(timeout=5) == 0
        assert time.monotonic() - t_term < 5.0
        rest = []
        while True:
            try:
                rest.append(rx.recv(4096))
            except (TimeoutError, BlockingIOError):
                break
        assert any(m.startswith(b"STOPPING=1") for m in rest), rest
        print(f"READY after {ready[0]:.2f} s")
    finally:
        if p.poll() is None:
            p.kill()
        rx.close()
