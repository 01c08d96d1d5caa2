"""The three console scripts exist and answer --help."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize("module", ["gcs.cli", "onboard.cli"])
def test_help_exits_zero(module: str) -> None:
    out = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout
