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


def _leaf_parsers(parser, prefix=()):
    import argparse
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield prefix, parser
        return
    for name, child in subs[0].choices.items():
        yield from _leaf_parsers(child, prefix + (name,))


@pytest.mark.parametrize("package", ["gcs.cli", "onboard.cli"])
def test_every_command_help_has_an_example(package: str) -> None:
    import argparse
    import importlib

    from shared.cli import _command_modules

    root = argparse.ArgumentParser()
    sub = root.add_subparsers()
    for module in _command_modules(importlib.import_module(package)):
        module.register(sub)
    leaves = list(_leaf_parsers(root))
    assert len(leaves) >= 2
    for path, parser in leaves:
        assert "example" in parser.format_help(), f"{package} {' '.join(path)} --help has no example"
