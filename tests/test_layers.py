"""The layer rules of docs/architecture.md, read from the imports (ast) of every module.

Every ``import`` / ``from ... import`` counts, wherever it is (module level, inside a function,
under ``TYPE_CHECKING``): a lazy import is still a dependency. Exceptions that exist today are
listed in `EXCEPTIONS` with the reason; each must still be needed (a stale one fails too), so the
list shrinks as the code is cleaned up.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("shared", "onboard", "gcs", "sil")
IO_MODULES = ("asyncio", "socket", "threading", "subprocess", "multiprocessing", "selectors")
ADAPTER_LIBS = ("mavsdk", "zenoh")

#: (rule, importing module, imported module) -> why it is allowed for now
EXCEPTIONS: dict[tuple[str, str, str], str] = {
    ("shared-pure", "shared.plan.signing", "threading"):
        "a lock makes the replay table's check-and-commit atomic when the onboard intake verifies in a "
        "worker thread; shared starts no thread and does no I/O",
    ("yaml-only-bounded", "gcs.mission_runner.run", "yaml"):
        "writes the daemon's configuration file (yaml.safe_dump); it parses no YAML",
}

#: The configuration, scenario and message parsers: each reads its fields with the one reader.
CONFIG_PARSERS = ("onboard.config", "gcs.gpp.scenario", "gcs.gpp.optim.base", "shared.plan._check",
                  "shared.sil.config", "shared.scenarios.local", "onboard.lpp.config")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(package: str, node: ast.ImportFrom) -> str:
    """The absolute name of ``from ... import`` in a module of ``package``."""
    if not node.level:
        return node.module or ""
    base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


@cache
def imports() -> tuple[tuple[str, str, int], ...]:
    """(importing module, imported module, line) for every import in the packages."""
    out: list[tuple[str, str, int]] = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            mod = module_name(path)
            package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
                if isinstance(node, ast.Import):
                    out += [(mod, a.name, node.lineno) for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    out.append((mod, _resolve(package, node), node.lineno))
    return tuple(out)


def within(name: str, *prefixes: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _rules() -> dict[str, tuple[str, Callable[[str, str], bool]]]:
    """rule -> (what it says, predicate(importer, imported) that is True for a violation)."""
    return {
        "shared-not-onboard-gcs": ("shared imports neither onboard nor gcs",
                                   lambda a, b: within(a, "shared") and within(b, "onboard", "gcs")),
        "sil-apart": ("the SIL's I/O half (sil/) imports only shared; nothing imports sil/",
                      lambda a, b: (within(a, "sil") and within(b, "onboard", "gcs"))
                      or (within(b, "sil") and not within(a, "sil"))),
        "onboard-not-gcs": ("onboard never imports gcs", lambda a, b: within(a, "onboard") and within(b, "gcs")),
        "gcs-not-onboard": ("gcs never imports onboard", lambda a, b: within(a, "gcs") and within(b, "onboard")),
        "shared-pure": ("shared does no I/O (no asyncio, sockets, threads, processes, MAVSDK, Zenoh)",
                        lambda a, b: within(a, "shared") and within(b, *IO_MODULES, *ADAPTER_LIBS)),
        "core-sans-io": ("onboard/core imports no asyncio, I/O, mavsdk, zenoh, ompl, pymavlink",
                         lambda a, b: within(a, "onboard.core")
                         and within(b, *IO_MODULES, *ADAPTER_LIBS, "ompl", "pymavlink")),
        "core-inward": ("onboard/core imports from onboard only onboard/core",
                        lambda a, b: within(a, "onboard.core") and within(b, "onboard")
                        and not within(b, "onboard.core")),
        "lpp-inward": ("onboard/lpp imports no other onboard layer (core, adapters, services, supervisor, cli)",
                       lambda a, b: within(a, "onboard.lpp")
                       and within(b, "onboard.core", "onboard.adapters", "onboard.services", "onboard.supervisor",
                                  "onboard.cli")),
        "adapters-below-services": ("onboard/adapters import no services, supervisor or cli",
                                    lambda a, b: within(a, "onboard.adapters")
                                    and within(b, "onboard.services", "onboard.supervisor", "onboard.cli")),
        "services-below-supervisor": ("onboard/services import no supervisor, cli or lpp (the planner is an adapter)",
                                      lambda a, b: within(a, "onboard.services")
                                      and within(b, "onboard.supervisor", "onboard.cli", "onboard.lpp")),
        "ompl-only-lpp": ("only onboard/lpp imports ompl", lambda a, b: within(b, "ompl") and not within(a, "onboard.lpp")),
        "adapters-only": ("only adapters import mavsdk / zenoh",
                          lambda a, b: within(b, *ADAPTER_LIBS) and not within(a, "onboard.adapters", "gcs.adapters")),
        "pymavlink-only-sil": ("only the SIL autopilot (shared/sil, sil/) imports pymavlink",
                               lambda a, b: within(b, "pymavlink") and not within(a, "shared.sil", "sil")),
        "yaml-only-bounded": ("YAML is parsed only by the bounded reader (shared/bounded, through "
                              "shared.config_reader.load_config_yaml)",
                              lambda a, b: within(b, "yaml") and not within(a, "shared.bounded")),
        "config-reader-pure": ("shared.config_reader imports of the project only shared.bounded",
                               lambda a, b: a == "shared.config_reader" and within(b, *PACKAGES)
                               and not within(b, "shared.bounded")),
        "errors-leaf": ("onboard.errors imports nothing of the project (the root every layer may import)",
                        lambda a, b: a == "onboard.errors" and within(b, *PACKAGES)),
        "errors-not-core-lpp": ("the mission core and the LPP raise no adapter errors (the core replies; "
                                "the LPP has LppError, turned into PlannerError by its adapter)",
                                lambda a, b: within(a, "onboard.core", "onboard.lpp") and within(b, "onboard.errors")),
    }


RULES = _rules()


@pytest.mark.parametrize("rule", sorted(RULES))
def test_layer_rule(rule: str) -> None:
    text, violates = RULES[rule]
    bad = [f"{a}:{line} imports {b}" for a, b, line in imports()
           if violates(a, b) and (rule, a, b) not in EXCEPTIONS]
    assert not bad, f"{text}:\n" + "\n".join(bad)


def test_every_exception_is_still_needed() -> None:
    used = {(rule, a, b) for rule, (_, violates) in RULES.items() for a, b, _ in imports() if violates(a, b)}
    stale = sorted(set(EXCEPTIONS) - used)
    assert not stale, f"exceptions no longer needed (remove them): {stale}"


def test_the_scan_sees_the_imports() -> None:
    """The scan itself: it finds known imports, lazy ones inside functions included."""
    found = {(a, b) for a, b, _ in imports()}
    assert ("onboard.adapters.zenoh_link", "zenoh") in found
    assert ("onboard.supervisor", "onboard.adapters.mavsdk_autopilot") in found     # inside real_adapters()
    assert ("onboard.core.mission.core", "onboard.core.mission.policy") in found
    assert len(found) > 300


def test_every_parser_uses_the_one_config_reader() -> None:
    found = {(a, b) for a, b, _ in imports()}
    missing = [m for m in CONFIG_PARSERS if (m, "shared.config_reader") not in found]
    assert not missing, f"parsers not reading through shared.config_reader: {missing}"


def _classes(path: Path) -> list[tuple[str, list[str], int]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    return [(n.name, [ast.unparse(b) for b in n.bases], n.lineno) for n in ast.walk(tree) if isinstance(n, ast.ClassDef)]


def test_onboard_errors_have_one_root() -> None:
    """Every error class of the daemon (outside the LPP worker) is defined in onboard/errors.py,
    and each derives from StratosError there."""
    stray = [f"{p.relative_to(ROOT)}:{line} {name}" for p in sorted((ROOT / "onboard").rglob("*.py"))
             if p != ROOT / "onboard/errors.py" and not p.is_relative_to(ROOT / "onboard/lpp")
             for name, _, line in _classes(p) if name.endswith("Error")]
    assert not stray, "define onboard errors in onboard/errors.py, under StratosError:\n" + "\n".join(stray)
    import onboard.errors as errors
    classes = [c for c in vars(errors).values() if isinstance(c, type) and issubclass(c, Exception)]
    assert len(classes) >= 7 and all(issubclass(c, errors.StratosError) for c in classes)
    for name in ("AutopilotError", "LinkClosedError", "StoreError", "PlannerError"):
        assert issubclass(getattr(errors, name), errors.AdapterError), name
