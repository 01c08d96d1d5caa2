"""sd_notify from the real daemon process (READY, WATCHDOG, STATUS, STOPPING) and the unit file."""

from __future__ import annotations

import configparser
import signal
import socket
import time
import uuid
from pathlib import Path

from shared.plan import generate_private_key

import sys  # noqa: E402
from pathlib import Path as _Path  # noqa: E402

sys.path.insert(0, str(_Path(__file__).resolve().parent / "services"))
from daemon_proc import start_daemon, write_config

UNIT = Path(__file__).resolve().parents[2] / "deploy" / "systemd" / "stratos-onboard.service"


def test_unit_file() -> None:
    cp = configparser.ConfigParser(strict=False, interpolation=None)
    cp.optionxform = str  # type: ignore[assignment]
    cp.read(UNIT)
    s = cp["Service"]
    assert s["Type"] == "notify" and s["Restart"] == "on-failure" and s["WatchdogSec"]
    assert s["NoNewPrivileges"] == "yes" and s["ProtectSystem"] == "strict"
    assert "/var/lib/stratos-onboard" in s["ReadWritePaths"]
    assert "stratos-onboard run --config" in s["ExecStart"]
    assert cp["Install"]["WantedBy"] == "multi-user.target"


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
