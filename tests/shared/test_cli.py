"""The command-line plumbing (`shared.cli`): checked values, negative values, exit codes, JSON
errors, progress output."""

from __future__ import annotations

import argparse
import io
import json
import sys
from types import ModuleType

import pytest

from shared.cli import (EXIT_BAD_INPUT, EXIT_UNREACHABLE, CliError, Parser, VehicleUnreachableError,
                        add_json, run)
from shared.cli.progress import Progress, eta_s
from shared.cli.values import ALT_AMSL, LAT, LON, coords, integer, lat_lon_box, number, seed


# ------------------------------------------------------------------------------ values
@pytest.mark.parametrize("parse, text, message", [
    (number(lo=0.0, lo_open=True), "-1", "must be > 0, got -1"),
    (number(lo=0.0, lo_open=True), "nan", "must be a finite number, got nan"),
    (number(lo=0.0, lo_open=True), "inf", "must be a finite number"),
    (number(hi=600.0), "1e9", "must be <= 600, got 1e+09"),
    (number(), "x", "must be a number, got 'x'"),
    (integer(lo=1), "1e3", "must be an integer, got '1e3'"),
    (integer(lo=1), "0", "must be >= 1, got 0"),
    (seed(), "-1", "must be >= 0"),
    (coords((LAT, LON, ALT_AMSL), n_min=2), "91,0", "LAT must be <= 90, got 91"),
    (coords((LAT, LON, ALT_AMSL), n_min=2), "1,2,3,4", "expected LAT,LON[,ALT_AMSL]"),
    (coords((LAT, LON, ALT_AMSL), n_min=2), "1,x", "LON must be a number, got 'x'"),
    (lat_lon_box, "49.8,19.1,49.7,19.2", "needs S < N and W < E"),
])
def test_bad_values_name_the_rule_and_the_value(parse, text: str, message: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match=message.replace("+", r"\+").replace("[", r"\[")):
        parse(text)


def test_good_values() -> None:
    assert number(lo=0.0, lo_open=True)("2.5") == 2.5
    assert integer(lo=1, hi=10)("10") == 10
    assert coords((LAT, LON, ALT_AMSL), n_min=2)("-60.5, -70") == [-60.5, -70.0]
    assert lat_lon_box("-60.5,-70,-59.5,-68") == (-60.5, -70.0, -59.5, -68.0)


# ------------------------------------------------------------------------------ parser + dispatcher
def _cli(tmp_func) -> ModuleType:
    """A CLI package of one command ``go`` (the dispatcher discovers ``cmd_*`` modules)."""
    mod = ModuleType("fakecli.cmd_go")

    def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
        p = sub.add_parser("go", epilog="example:\n  fake go --box -60,-70,-59,-68")
        p.add_argument("--box", type=lat_lon_box)
        p.add_argument("--from", dest="from_", type=coords((("E", None, None), ("N", None, None))))
        p.add_argument("--timeout", type=number(lo=0.0, lo_open=True))
        add_json(p)
        p.set_defaults(func=tmp_func)
    mod.register = register  # type: ignore[attr-defined]
    pkg = ModuleType("fakecli")
    pkg.__path__ = []  # type: ignore[attr-defined]
    sys.modules["fakecli"], sys.modules["fakecli.cmd_go"] = pkg, mod
    return pkg


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch):
    import shared.cli as cli
    monkeypatch.setattr(cli, "_command_modules", lambda package: [sys.modules["fakecli.cmd_go"]])
    yield
    sys.modules.pop("fakecli", None)
    sys.modules.pop("fakecli.cmd_go", None)


def test_negative_values_are_values_not_options(fake, capsys: pytest.CaptureFixture[str]) -> None:
    seen = {}

    def go(args: argparse.Namespace) -> int:
        seen.update(box=args.box, frm=args.from_)
        return 0
    assert run(_cli(go), "fake", "d", ["go", "--box", "-60,-70,-59,-68", "--from", "-3000,0"]) == 0
    assert seen == {"box": (-60.0, -70.0, -59.0, -68.0), "frm": [-3000.0, 0.0]}


@pytest.mark.parametrize("raised, code, field, exit_code", [
    (CliError("--key: nope", "--key"), "bad_input", "--key", EXIT_BAD_INPUT),
    (VehicleUnreachableError("no peer", "--connect"), "unreachable", "--connect", EXIT_UNREACHABLE),
    (ValueError("optimizer.algorithm: 'x' is not one of a, b"), "bad_input", "optimizer.algorithm",
     EXIT_BAD_INPUT),
    (FileNotFoundError(2, "No such file or directory", "/no/such"), "bad_input", "/no/such", EXIT_BAD_INPUT),
])
def test_errors_under_json_are_a_document_on_stdout(fake, capsys: pytest.CaptureFixture[str], raised,
                                                     code: str, field: str, exit_code: int) -> None:
    def go(args: argparse.Namespace) -> int:
        raise raised
    assert run(_cli(go), "fake", "d", ["go", "--json"]) == exit_code
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc == {"error": {"code": code, "field": field, "message": doc["error"]["message"]}}
    assert doc["error"]["message"] and "error:" in err and "Traceback" not in err


def test_usage_errors_name_the_option_with_exit_2(fake, capsys: pytest.CaptureFixture[str]) -> None:
    pkg = _cli(lambda a: 0)
    assert run(pkg, "fake", "d", ["go", "--timeout", "-1", "--json"]) == EXIT_BAD_INPUT
    doc = json.loads(capsys.readouterr().out)["error"]
    assert doc["field"] == "--timeout" and "must be > 0, got -1" in doc["message"]
    assert run(pkg, "fake", "d", ["go", "--timeout", "nan"]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == "" and "usage: fake go" in err and "--timeout: must be a finite number" in err
    assert run(pkg, "fake", "d", ["go", "--nope", "--json"]) == EXIT_BAD_INPUT
    assert "unrecognized arguments: --nope" in json.loads(capsys.readouterr().out)["error"]["message"]


def test_version(fake, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        run(_cli(lambda a: 0), "fake", "d", ["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.startswith("fake ")


def test_parser_class_propagates_to_subparsers() -> None:
    p = Parser(prog="x")
    sub = p.add_subparsers()
    assert isinstance(sub.add_parser("y"), Parser)


# ------------------------------------------------------------------------------ progress
class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_progress_lines_mode_prints_one_line_per_phase() -> None:
    buf, clock = io.StringIO(), _Clock()
    p = Progress(phases=2, stream=buf, mode="lines", clock=clock)
    p.phase("optimizing", total=34000, unit="CFE")
    for k in range(100):
        clock.t += 0.1
        p.update(340 * k)
    p.phase("MIL validation", total=433, unit="waypoints")
    p.line("note: something")
    p.close()
    assert buf.getvalue().splitlines() == ["[   0.0 s] [1/2] optimizing (34,000 CFE)",
                                           "[  10.0 s] [2/2] MIL validation (433 waypoints)",
                                           "note: something"]


def test_progress_bar_mode_redraws_with_eta() -> None:
    buf, clock = io.StringIO(), _Clock()
    p = Progress(phases=1, stream=buf, mode="bar", clock=clock)
    p.phase("optimizing", total=1000, unit="CFE")
    clock.t = 4.0
    p.update(400, note="best 1.5")
    clock.t = 10.0
    p.end()
    frames = buf.getvalue().split("\r")
    assert any("40%" in f and "400/1,000 CFE" in f and "ETA 6.0 s" in f and "best 1.5" in f for f in frames)
    assert frames[-1].rstrip().endswith("done in 10.0 s") and buf.getvalue().endswith("\n")


def test_progress_off_is_silent_and_eta_needs_a_start() -> None:
    buf = io.StringIO()
    p = Progress(stream=buf, mode="off")
    p.phase("x", total=10)
    p.update(5)
    p.line("y")
    p.close()
    assert buf.getvalue() == ""
    assert eta_s(10.0, 0.01) is None and eta_s(10.0, 0.5) == 10.0
