"""The three console scripts are installed and answer --help with every command group listed."""

import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


@pytest.mark.parametrize("script, expected", [
    ("stratos-gcs", ["map", "plan", "scenario", "validate", "keys", "upload", "command", "link", "demo"]),
    ("stratos-onboard", ["run", "plan-local"]),
    ("stratos-sil", ["--connect", "--listen", "--home", "--start"]),
])
def test_console_script_help(script: str, expected: list[str]) -> None:
    out = subprocess.run([str(BIN / script), "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout
    for word in expected:
        assert word in out.stdout, f"{script} --help does not mention {word}"
