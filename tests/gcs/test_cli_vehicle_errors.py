"""Vehicle commands fail clearly, with a non-zero exit, when nothing can be sent."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs.cli import main


@pytest.fixture
def key_dir(tmp_path: Path) -> Path:
    assert main(["keys", "generate", "--out", str(tmp_path)]) == 0
    return tmp_path


def test_keys_generate_refuses_to_overwrite(key_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["keys", "generate", "--out", str(key_dir)]) == 2
    assert "exists" in capsys.readouterr().err
    assert (key_dir / "gcs_key.pem").stat().st_mode & 0o777 == 0o600


def test_unreachable_endpoint_names_vehicle_and_endpoint(key_dir: Path, tcp_port: int,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["command", "rth", "--vehicle", "ts1", "--key", str(key_dir / "gcs_key.pem"),
               "--connect", f"tcp/127.0.0.1:{tcp_port}", "--timeout", "1"])
    assert rc == 3                                 # unreachable: exit 3, not bad input
    err = capsys.readouterr().err
    assert "'ts1' unreachable" in err and str(tcp_port) in err


def test_missing_key_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["command", "hold", "--vehicle", "ts1", "--key", str(tmp_path / "nope.pem")])
    assert rc == 2 and "nope.pem not found" in capsys.readouterr().err


def test_tampered_plan_file_is_rejected_before_sending(key_dir: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "p.json"
    bad.write_text('{"version": 1, "scenario_id": "x", "local_path": []}')
    rc = main(["upload", str(bad), "--vehicle", "ts1", "--key", str(key_dir / "gcs_key.pem")])
    assert rc == 2 and "p.json" in capsys.readouterr().err


def test_goto_without_target(key_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["command", "goto", "--vehicle", "ts1", "--key", str(key_dir / "gcs_key.pem")])
    assert rc == 2 and "goto needs LAT,LON,ALT,HDG" in capsys.readouterr().err
