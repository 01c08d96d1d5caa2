"""The issue 19 size rule for the onboard core: every file under 300 lines, `MissionCore` under
200 (its units carry the concerns, the core only dispatches and offers primitives)."""

from __future__ import annotations

import ast
from pathlib import Path

import onboard.core

CORE = Path(onboard.core.__file__).parent


def test_every_core_file_is_under_300_lines() -> None:
    big = {str(p.relative_to(CORE)): n for p in sorted(CORE.rglob("*.py"))
           if (n := len(p.read_text().splitlines())) >= 300}
    assert not big, big


def test_mission_core_class_is_under_200_lines() -> None:
    tree = ast.parse((CORE / "mission" / "core.py").read_text())
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "MissionCore"]
    assert cls.end_lineno - cls.lineno + 1 < 200, cls.end_lineno - cls.lineno + 1
