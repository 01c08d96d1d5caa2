"""CLI habits of issue 18 item 3 and issue 15 row 16, on the real commands: --version, --json on
every command, light imports for a fast --help, every value checked with an exit-2 error naming
the option, negative values accepted."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
HEAVY = ("numba", "scipy", "matplotlib", "cma")


@pytest.mark.parametrize("script", ["stratos-gcs", "stratos-onboard", "stratos-sil"])
def test_version_everywhere(script: str) -> None:
    out = subprocess.run([str(BIN / script), "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.split()[0] == script and out.stdout.split()[1][0].isdigit()


@pytest.mark.parametrize("package", ["gcs.cli", "onboard.cli"])
def test_every_command_has_json_and_the_exit_codes_are_in_help(package: str) -> None:
    from shared.cli import EXIT_CODES, build_parser, command_parsers
    parser = build_parser(importlib.import_module(package), "x", "d")
    assert EXIT_CODES in parser.format_help()
    leaves = list(command_parsers(parser))
    assert len(leaves) >= 4
    for leaf in leaves:
        assert "--json" in leaf._option_string_actions, f"{leaf.prog} has no --json"
        assert EXIT_CODES in leaf.format_help(), f"{leaf.prog} --help lacks the exit codes"


_PROBE = """
import importlib, sys
from shared.cli import build_parser, command_parsers
parser = build_parser(importlib.import_module(sys.argv[1]), "x", "d")
parser.format_help()
top = sorted(m for m in sys.modules if m.split(".")[0] in {heavy_and_more})
for leaf in command_parsers(parser):
    leaf.format_help()
print(top, sorted({{m.split(".")[0] for m in sys.modules}} & {heavy}))
"""


@pytest.mark.parametrize("package", ["gcs.cli", "onboard.cli"])
def test_help_imports_nothing_heavy(package: str) -> None:
    """``--help`` stays under 0.5 s (bench/cli.py times it) by importing no heavy module: the top
    level not even numpy, Zenoh or cryptography; no command's help numba, scipy, matplotlib, cma."""
    light = HEAVY + ("numpy", "zenoh", "cryptography", "mavsdk", "ompl", "yaml")
    code = _PROBE.format(heavy_and_more=set(light), heavy=set(HEAVY))
    out = subprocess.run([sys.executable, "-c", code, package], capture_output=True, text=True,
                         timeout=120, check=True)
    top, any_help = out.stdout.strip().split("] [")
    assert top == "[" and any_help == "]", out.stdout


def test_gcs_plan_loads_no_onboard_or_sil_package(tmp_path: Path) -> None:
    """A ground station installed with [gcs] only plans: the plan command needs no MAVSDK, OMPL
    or pymavlink."""
    code = ("import sys; from gcs.cli import main; "
            f"rc = main(['plan', 'zywiec', '--max-cfe', '300', '--no-mil', '-o', {str(tmp_path / 'p.json')!r}]); "
            "print(rc, sorted({m.split('.')[0] for m in sys.modules} & {'mavsdk', 'ompl', 'pymavlink'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.stdout.strip().splitlines()[-1] in ("0 []", "1 []"), out.stdout + out.stderr


# ------------------------------------------------------------------------------ issue 15 row 16
def _gcs(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict]:
    from gcs.cli import main
    rc = main([*argv, "--json"])
    out = capsys.readouterr().out
    return rc, json.loads(out.strip().splitlines()[-1]) if out.strip() else {}


@pytest.mark.parametrize("argv, field, message", [
    (["plan", "zywiec", "-o", "p.json", "--timeout", "-1"], "--timeout", "must be > 0, got -1"),
    (["plan", "zywiec", "-o", "p.json", "--timeout", "nan"], "--timeout", "must be a finite number"),
    (["plan", "zywiec", "-o", "p.json", "--max-cfe", "1e9"], "--max-cfe", "must be an integer"),
    (["plan", "zywiec", "-o", "p.json", "--max-cfe", "1000000000"], "--max-cfe", "must be <= 10000000"),
    (["plan", "zywiec", "-o", "p.json", "--algo", "nope"], "--algo", "invalid choice: 'nope'"),
    (["command", "rth", "--vehicle", "ts1", "--timeout", "-1"], "--timeout", "must be > 0"),
    (["link", "--vehicle", "ts1", "--duration", "inf"], "--duration", "must be a finite number"),
    (["map", "info", "x.stmap", "--at", "91,0"], "--at", "LAT must be <= 90, got 91"),
    (["map", "build", "--box", "49,19,50,20", "--origin", "49.5,19.5,300", "--spacing", "0", "-o", "m"],
     "--spacing", "must be >= 1"),
    (["demo", "--out", "d", "--speed", "1000"], "--speed", "must be <= 100"),
    (["demo", "--out", "d", "--gcs-link", "14550"], "--gcs-link", "must be udpout:HOST:PORT"),
])
def test_bad_cli_values_exit_2_naming_the_option(argv: list[str], field: str, message: str,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    rc, doc = _gcs(argv, capsys)
    assert rc == 2 and doc["error"]["field"] == field and message in doc["error"]["message"], doc


def test_plan_local_budget_and_negative_from(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from onboard.cli import main
    assert main(["plan-local", "--map", "m", "--from", "0,0,1000,0", "--to", "1,1,1000,0",
                 "--budget", "1e9", "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"]["field"] == "--budget"
    # A negative pose is a value: the only complaint left is the missing map.
    assert main(["plan-local", "--map", str(tmp_path / "none.stmap"), "--from", "-3000,0,2700,90",
                 "--to", "-1000,-500,2700,90", "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"]["field"] == "--map"


def test_negative_box_builds_a_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "south.stmap"
    rc, doc = _gcs(["map", "build", "--box", "-60.5,-70,-59.5,-69", "--origin", "-60,-69.5,0",
                    "--synthetic", "1", "--spacing", "500", "-o", str(out)], capsys)
    assert rc == 0 and doc["box_deg"] == [-60.5, -70.0, -59.5, -69.0]
    assert doc["files"] == {"bundle": str(out)} and out.is_file()


def test_sil_takes_negative_coordinates() -> None:
    from sil.cli import build_parser, config_from_args
    args = build_parser().parse_args(["--connect", "udpout:127.0.0.1:14540", "--home", "-33.9,151.2,10",
                                      "--start", "-33.8,151.1,1000,-90"])
    cfg = config_from_args(args)
    assert (cfg.home_lat_deg, cfg.start_lon_deg, cfg.start_heading_deg) == (-33.9, 151.1, -90.0)
