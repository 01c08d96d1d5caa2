"""The aircraft's install (issue 18 item 1): ``stratos-app[onboard]`` alone in a fresh venv runs
``stratos-onboard run`` against the SIL (the SIL and the GCS side from the test venv).

One fresh, lean venv per session (~15-30 s with pip's cache: `gcs.mission_runner.venv`); its size
on disk is a figure of bench/onboard.py, not a test."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs.mission_runner.venv import make_venv
from shared.plan import generate_private_key

sys.path.insert(0, str(Path(__file__).resolve().parent / "services"))
from daemon_proc import log_events, wait_log, write_config  # noqa: E402

pytestmark = pytest.mark.slow
GROUND_ONLY = ("numba", "llvmlite", "matplotlib", "scipy", "cma", "pymavlink", "pytest")


@pytest.fixture(scope="module")
def onboard_bin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_venv(tmp_path_factory.mktemp("aircraft") / "venv", "onboard", lean=True)


def test_onboard_venv_holds_only_the_aircraft_packages(onboard_bin: Path) -> None:
    probe = ("import importlib.util, json; print(json.dumps({m: importlib.util.find_spec(m) is not None "
             f"for m in {GROUND_ONLY + ('mavsdk', 'zenoh', 'ompl', 'yaml', 'cryptography', 'pip')!r}}}))")
    found = json.loads(subprocess.run([str(onboard_bin / "python"), "-c", probe], capture_output=True,
                                      text=True, check=True, timeout=60).stdout)
    assert not any(found[m] for m in GROUND_ONLY), found
    assert all(found[m] for m in ("mavsdk", "zenoh", "ompl", "yaml", "cryptography")), found
    assert not found["pip"]                                   # lean: no install tools on board
    out = subprocess.run([str(onboard_bin / "stratos-onboard"), "--version"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.startswith("stratos-onboard ")
    # The unit, the example config and the README are in the wheel.
    out = subprocess.run([str(onboard_bin / "stratos-onboard"), "install-unit", "--dry-run", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["files"]["unit"] == "/etc/systemd/system/stratos-onboard.service"


def test_onboard_venv_daemon_flies_with_the_sil(onboard_bin: Path, tmp_path: Path, tcp_port: int,
                                                udp_port: int) -> None:
    from gcs.adapters.uplink import UplinkConfig, ZenohUplink
    from shared.plan import Command, Signer
    key = generate_private_key()
    cfg = write_config(tmp_path, key, tcp_port, udp_port, {"lat_deg": 49.2, "lon_deg": 19.8,
                                                           "alt_amsl_m": 1000, "heading_deg": 0})
    sil_bin = Path(sys.executable).parent / "stratos-sil"
    sil = subprocess.Popen([str(sil_bin), "--connect", f"udpout:127.0.0.1:{udp_port}", "--home",
                            "49.2,19.8,400", "--start", "49.2,19.8,1000,0", "--speed", "5"],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = tmp_path / "daemon.log"
    daemon = subprocess.Popen([str(onboard_bin / "stratos-onboard"), "run", "--config", str(cfg)],
                              stdout=open(log, "ab"), stderr=subprocess.STDOUT)
    try:
        wait_log(log, "ready", 60)
        wait_log(log, "autopilot_connected", 60)
        with ZenohUplink(UplinkConfig("ts1", (f"tcp/127.0.0.1:{tcp_port}",), timeout_s=10.0),
                         Signer(key, "ts1")) as uplink:
            assert uplink.wait_connected(10.0)
            reply = uplink.send_command(Command("hold"))          # a signed round trip
            assert reply.reason, reply
            uplink.on_status()
            end = time.monotonic() + 20
            while (uplink.latest_status is None or not uplink.latest_status.autopilot_connected) \
                    and time.monotonic() < end:
                time.sleep(0.1)
            st = uplink.latest_status
            assert st is not None and st.autopilot_connected and st.pose is not None
        daemon.send_signal(signal.SIGTERM)
        assert daemon.wait(20) == 0
        assert not [e for e in log_events(log) if e.get("level") == "ERROR"]
    finally:
        for p in (daemon, sil):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
