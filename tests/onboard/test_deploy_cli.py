"""The daemon on a companion computer (issue 18 item 4): check-config, install-unit, a Zenoh port
already in use, and journald priorities of the log."""

from __future__ import annotations

import json
import logging
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from onboard.adapters.journal import JsonLogFormatter, priority_of, stderr_is_journal
from onboard.cli import main
from shared.plan import generate_private_key, save_public_key

sys.path.insert(0, str(Path(__file__).resolve().parent / "services"))
from daemon_proc import write_config  # noqa: E402

DEPLOY = Path(__file__).resolve().parents[2] / "deploy"
HOME = {"lat_deg": 49.2, "lon_deg": 19.8, "alt_amsl_m": 1000, "heading_deg": 0}
BIN = Path(sys.executable).parent


@pytest.fixture
def cfg(tmp_path: Path, tcp_port: int, udp_port: int) -> Path:
    return write_config(tmp_path, generate_private_key(), tcp_port, udp_port, HOME)


@pytest.fixture
def busy_tcp() -> socket.socket:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    yield s
    s.close()


# ------------------------------------------------------------------------------ check-config
def test_check_config_ok(cfg: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-config", str(cfg), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ok"] and doc["vehicle_id"] == "ts1"
    assert [c["check"] for c in doc["checks"]] == ["file", "zenoh.listen", "mavlink.url", "cache_dir"]


def test_check_config_shipped_sil_config(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-config", str(DEPLOY / "onboard.sil.yaml"), "--no-ports"]) == 0
    assert "OK" in capsys.readouterr().out


def test_check_config_bad_key_is_named(cfg: Path, capsys: pytest.CaptureFixture[str]) -> None:
    d = yaml.safe_load(cfg.read_text())
    d["link"]["grace_s"] = -1
    cfg.write_text(yaml.safe_dump(d))
    assert main(["check-config", str(cfg), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]
    assert err["code"] == "bad_input" and "link.grace_s" in err["message"]


def test_check_config_port_in_use_names_the_key(tmp_path: Path, busy_tcp: socket.socket, udp_port: int,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    cfg = write_config(tmp_path, generate_private_key(), busy_tcp.getsockname()[1], udp_port, HOME)
    assert main(["check-config", str(cfg)]) == 2
    out = capsys.readouterr().out
    assert "ERROR zenoh.listen" in out and "zenoh.listen[0]" in out and "already in use" in out
    assert main(["check-config", str(cfg), "--no-ports"]) == 0          # while the daemon runs


def test_check_config_example_with_credentials(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """The aircraft's example config reads its key from systemd's credentials folder; the serial
    port it names does not exist here, which check-config reports by its key."""
    creds = tmp_path / "creds"
    creds.mkdir()
    save_public_key(generate_private_key(), creds / "gcs_key.pub.pem")
    d = yaml.safe_load((DEPLOY / "onboard.example.yaml").read_text())
    d["cache_dir"] = str(tmp_path / "cache")
    d["zenoh"]["listen"] = ["tcp/127.0.0.1:0"]
    d["mavlink"]["url"] = "serial:///dev/ttyS-nonexistent:921600"
    f = tmp_path / "onboard.yaml"
    f.write_text(yaml.safe_dump(d))
    monkeypatch.delenv("CREDENTIALS_DIRECTORY", raising=False)
    assert main(["check-config", str(f)]) == 2
    assert "needs $CREDENTIALS_DIRECTORY" in capsys.readouterr().err
    monkeypatch.setenv("CREDENTIALS_DIRECTORY", str(creds))
    assert main(["check-config", str(f), "--json"]) == 2
    doc = json.loads(capsys.readouterr().out)
    bad = [c for c in doc["checks"] if not c["ok"]]
    assert [c["check"] for c in bad] == ["mavlink.url"] and "does not exist" in bad[0]["message"]


# ------------------------------------------------------------------------------ run: port in use
def test_run_with_the_zenoh_port_in_use_is_a_clear_exit_2(tmp_path: Path, busy_tcp: socket.socket,
                                                           udp_port: int) -> None:
    cfg = write_config(tmp_path, generate_private_key(), busy_tcp.getsockname()[1], udp_port, HOME)
    out = subprocess.run([sys.executable, "-m", "onboard", "run", "--config", str(cfg), "--json"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    err = json.loads(out.stdout)["error"]
    assert err["field"] == "zenoh.listen[0]" and "already in use" in err["message"]


# ------------------------------------------------------------------------------ install-unit
def test_install_unit_writes_unit_config_readme_and_keeps_a_config(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    units, etc = tmp_path / "units", tmp_path / "etc"
    argv = ["install-unit", "--unit-dir", str(units), "--config-dir", str(etc), "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    unit = (units / "stratos-onboard.service").read_text()
    assert f"ExecStart={sys.prefix}/bin/stratos-onboard run --config {etc}/onboard.yaml" in unit
    assert f"ExecStartPre={sys.prefix}/bin/stratos-onboard check-config {etc}/onboard.yaml" in unit
    assert f"Documentation=file://{etc}/README.md" in unit and "/opt/stratos" not in unit
    assert (etc / "onboard.yaml").read_text() == (DEPLOY / "onboard.example.yaml").read_text()
    assert (etc / "README.md").is_file() and (etc / "keys").stat().st_mode & 0o777 == 0o700
    assert set(doc["files"]) == {"unit", "readme", "config", "keys"} and doc["kept"] == []
    (etc / "onboard.yaml").write_text("vehicle_id: mine\n")
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["kept"] == [str(etc / "onboard.yaml")]
    assert (etc / "onboard.yaml").read_text() == "vehicle_id: mine\n"       # never overwritten


# ------------------------------------------------------------------------------ journald
def test_priorities_of_levels() -> None:
    assert [priority_of(lv) for lv in (logging.DEBUG, logging.INFO, logging.WARNING, logging.ERROR,
                                       logging.CRITICAL, 25)] == [7, 6, 4, 3, 2, 6]
    rec = logging.LogRecord("onboard", logging.WARNING, __file__, 1, "link %s", ("lost",), None)
    line = JsonLogFormatter(journal=True).format(rec)
    assert line.startswith("<4>{") and json.loads(line[3:])["msg"] == "link lost"
    assert JsonLogFormatter().format(rec).startswith("{")


def test_journal_stream_detection(tmp_path: Path) -> None:
    with open(tmp_path / "log", "w") as f, open(tmp_path / "other", "w") as g:
        st = os.fstat(f.fileno())
        env = {"JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino}"}
        assert stderr_is_journal(env, f)
        assert not stderr_is_journal(env, g)            # a redirected stderr is not the journal
        assert not stderr_is_journal({}, f) and not stderr_is_journal({"JOURNAL_STREAM": "x"}, f)


def test_daemon_lines_carry_priorities_under_journald(cfg: Path, tmp_path: Path) -> None:
    """The real daemon, its stderr the 'journal stream' named by $JOURNAL_STREAM."""
    log = tmp_path / "journal"
    with open(log, "wb") as f:
        st = os.fstat(f.fileno())
        env = {**os.environ, "JOURNAL_STREAM": f"{st.st_dev}:{st.st_ino}"}
        p = subprocess.Popen([sys.executable, "-m", "onboard", "run", "--config", str(cfg)],
                             stdout=subprocess.DEVNULL, stderr=f, env=env)
        try:
            t0 = time.monotonic()
            while time.monotonic() - t0 < 60.0 and '"event": "ready"' not in log.read_text():
                time.sleep(0.1)
        finally:
            p.terminate()
            p.wait(20)
    lines = [ln for ln in log.read_text().splitlines() if ln.strip()]
    assert lines and all(ln[:3] in ("<6>", "<4>", "<3>", "<7>", "<2>") for ln in lines), lines[:5]
    ready = next(ln for ln in lines if '"event": "ready"' in ln)
    assert ready.startswith("<6>{") and json.loads(ready[3:])["level"] == "INFO"


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze not installed")
def test_installed_unit_parses(tmp_path: Path) -> None:
    """The unit install-unit writes is valid for systemd (`systemd-analyze verify` on it)."""
    assert main(["install-unit", "--unit-dir", str(tmp_path), "--config-dir", str(tmp_path / "etc")]) == 0
    out = subprocess.run(["systemd-analyze", "verify", str(tmp_path / "stratos-onboard.service")],
                         capture_output=True, text=True, timeout=60)
    problems = [ln for ln in (out.stdout + out.stderr).splitlines()
                if any(w in ln for w in ("Unknown", "Invalid", "Failed to parse", "ignoring"))]
    assert not problems, out.stdout + out.stderr
