"""Command-line plumbing shared by `stratos-gcs` and `stratos-onboard`.

Each command group lives in its own module named ``cmd_<group>.py`` inside the CLI package
(`gcs/cli/`, `onboard/cli/`). A module exposes ``register(subparsers) -> None`` that adds its
sub-parser(s) and sets ``func`` (``(args) -> int``, the exit code) with ``set_defaults``. The
dispatcher discovers the modules, so adding a command never edits a shared file.

Errors: a command raises ``CliError`` (or any error with a clear message) for bad input; the
dispatcher prints ``error: <message>`` to stderr and exits 2 without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType


class CliError(Exception):
    """Bad input or a failed step, reported as ``error: <message>`` with exit code 2."""


def _command_modules(package: ModuleType) -> list[ModuleType]:
    names = sorted(m.name for m in pkgutil.iter_modules(package.__path__) if m.name.startswith("cmd_"))
    return [importlib.import_module(f"{package.__name__}.{name}") for name in names]


def run(package: ModuleType, prog: str, description: str, argv: Sequence[str] | None = None) -> int:
    """Build the parser from ``package``'s ``cmd_*`` modules, parse ``argv`` and run the command."""
    parser = argparse.ArgumentParser(prog=prog, description=description,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _command_modules(package):
        module.register(sub)
    args = parser.parse_args(argv)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        return int(func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except (CliError, ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
