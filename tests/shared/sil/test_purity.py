"""shared/sil is the pure core (issue 19.4): no sockets, threads, processes, event loops or
clocks, and nothing from the I/O package `sil`. Read from the sources' imports."""

from __future__ import annotations

import ast
from pathlib import Path

import shared.sil

FORBIDDEN = {"socket", "select", "threading", "subprocess", "asyncio", "queue", "signal",
             "time", "sil"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_the_core_imports_no_io():
    root = Path(shared.sil.__file__).parent
    bad = {p.name: sorted(_imports(p) & FORBIDDEN) for p in sorted(root.glob("*.py"))}
    assert {k: v for k, v in bad.items() if v} == {}
