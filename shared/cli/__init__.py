"""Command-line plumbing shared by `stratos-gcs` and `stratos-onboard` (and `stratos-sil`'s habits).

Each command group lives in its own module named ``cmd_<group>.py`` inside the CLI package
(`gcs/cli/`, `onboard/cli/`). A module exposes ``register(subparsers) -> None`` that adds its
sub-parser(s) and sets ``func`` (``(args) -> int``, the exit code) with ``set_defaults``. The
dispatcher discovers the modules, so adding a command never edits a shared file. Modules import
only the standard library and `shared.cli` at import time and in ``register`` (``--help`` must stay
fast and light); everything else is imported inside the command's function.

Exit codes (`EXIT_CODES`, printed by every ``--help``):

* 0 ok;
* 1 rejected by the vehicle, or the validation failed (the command's own verdict);
* 2 bad input: a value, file or configuration (the message names the option or key);
* 3 the vehicle is unreachable or did not answer in time.

Errors: a command raises `CliError` (or `VehicleUnreachableError`); `ValueError` and `OSError`
count as bad input too (every project error names its field in its message). The dispatcher prints
``error: <message>`` on stderr and, when the command line holds ``--json``, also
``{"error": {"code", "field", "message"}}`` on stdout, then exits with the error's code, never
with a traceback. Usage errors (unknown option, a value that fails its check) are bad input named
by the option. ``--version`` prints the installed ``stratos-app`` version.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import re
import sys
from collections.abc import Callable, Iterator, Sequence
from types import ModuleType
from typing import Any

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3

EXIT_CODES = ("exit codes: 0 ok; 1 rejected by the vehicle or validation failed; 2 bad input "
              "(the message names the option or key); 3 vehicle unreachable or timed out")


class CliError(Exception):
    """Bad input (exit 2). ``field`` names the option, argument or key (``--timeout``)."""

    code = "bad_input"
    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class VehicleUnreachableError(CliError):
    """The vehicle did not answer: no Zenoh peer, or no reply within the timeout (exit 3)."""

    code = "unreachable"
    exit_code = EXIT_UNREACHABLE


class UsageError(CliError):
    """The command line does not parse (argparse's message, with the option as the field)."""

    code = "bad_input"

    def __init__(self, message: str, field: str | None, usage: str, prog: str) -> None:
        super().__init__(message, field)
        self.usage, self.prog = usage, prog


# A value such as "-60,19.1,-59,20" or "-3000,0,2700,90" is a value, not an option: argparse only
# knows plain negative numbers ("-60", "-.5").
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")
_ARGUMENT_MSG = re.compile(r"^argument ([^:]+): ")
_REQUIRED_MSG = re.compile(r"^the following arguments are required: ([^,\s]+)")
_FIELD_PREFIX = re.compile(r"^(--?[A-Za-z][\w-]*|[A-Za-z_][\w.\[\]-]*): ")


def _option_name(names: str) -> str:
    """``-o/--output`` -> ``--output``; ``--timeout`` -> ``--timeout``."""
    parts = names.split("/")
    return next((p for p in parts if p.startswith("--")), parts[-1])


class ValuesParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that takes a negative number, or a comma list starting with one,
    as a value (``--home -33.9,151.2,10``), with raw description formatting."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE


class Parser(ValuesParser):
    """The parser of `run`: a `ValuesParser` whose usage errors are raised as `UsageError` (the
    dispatcher formats them). Sub-parsers are of this class too."""

    def error(self, message: str) -> Any:  # argparse's hook; never returns
        m = _ARGUMENT_MSG.match(message) or _REQUIRED_MSG.match(message)
        raise UsageError(message, _option_name(m.group(1)) if m else None, self.format_usage(),
                         self.prog)


class LazyChoices:
    """``choices=`` for argparse computed on first use (``--help`` of the top level stays light).
    Give the argument a ``metavar``: argparse then reads the choices only to check a value or to
    print that command's own help (``%(choices)s``)."""

    def __init__(self, load: Callable[[], Sequence[str]]) -> None:
        self._load = load
        self._values: tuple[str, ...] | None = None

    def _get(self) -> tuple[str, ...]:
        if self._values is None:
            self._values = tuple(self._load())
        return self._values

    def __contains__(self, value: object) -> bool:
        return value in self._get()

    def __iter__(self) -> Iterator[str]:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())


def version() -> str:
    """The installed ``stratos-app`` version (``unknown`` when run from an uninstalled tree)."""
    from importlib import metadata
    try:
        return metadata.version("stratos-app")
    except metadata.PackageNotFoundError:
        return "unknown"


class _Version(argparse.Action):
    """``--version``: ``PROG X.Y.Z`` (the metadata is read only when asked: ~60 ms)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        print(f"{parser.prog} {version()}")
        parser.exit()


def add_json(p: argparse.ArgumentParser, what: str = "the result") -> None:
    """The ``--json`` flag every command has: ``what`` as one JSON document on stdout."""
    p.add_argument("--json", action="store_true",
                   help=f"print {what} as JSON on stdout (errors as {{\"error\": {{...}}}})")


def _command_modules(package: ModuleType) -> list[ModuleType]:
    names = sorted(m.name for m in pkgutil.iter_modules(package.__path__) if m.name.startswith("cmd_"))
    return [importlib.import_module(f"{package.__name__}.{name}") for name in names]


def build_parser(package: ModuleType, prog: str, description: str) -> Parser:
    """The parser of ``package``'s ``cmd_*`` modules (imports them; none may import heavily)."""
    parser = Parser(prog=prog, description=description, epilog=EXIT_CODES)
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _command_modules(package):
        module.register(sub)
    for leaf in command_parsers(parser):
        leaf.epilog = f"{leaf.epilog}\n\n{EXIT_CODES}" if leaf.epilog else EXIT_CODES
    return parser


def command_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """The parsers of the commands (those without sub-commands) below ``parser``."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield parser
    for child in (subs[0].choices.values() if subs else ()):
        yield from command_parsers(child)


def error_document(exc: CliError) -> dict[str, Any]:
    """``{"error": {"code", "field", "message"}}`` of ``--json`` output."""
    return {"error": {"code": exc.code, "field": exc.field, "message": str(exc)}}


def _as_cli_error(exc: BaseException) -> CliError:
    """A project error (``ValueError`` / ``OSError``) as bad input; its ``field: ...`` message
    prefix (the convention of every error in this project) becomes the field."""
    if isinstance(exc, CliError):
        return exc
    if isinstance(exc, OSError) and exc.filename is not None:
        return CliError(f"{exc.filename}: {exc.strerror or exc}", str(exc.filename))
    msg = str(exc)
    m = _FIELD_PREFIX.match(msg)
    return CliError(msg, m.group(1) if m else None)


def report_error(exc: CliError, as_json: bool) -> int:
    """Print ``exc`` (stderr; with ``as_json`` also the JSON document on stdout); its exit code."""
    if isinstance(exc, UsageError) and not as_json:
        sys.stderr.write(exc.usage)
        print(f"{exc.prog}: error: {exc}", file=sys.stderr)
    else:
        print(f"error: {exc}", file=sys.stderr)
    if as_json:
        print(json.dumps(error_document(exc)), flush=True)
    return exc.exit_code


def run(package: ModuleType, prog: str, description: str, argv: Sequence[str] | None = None) -> int:
    """Build the parser from ``package``'s ``cmd_*`` modules, parse ``argv`` and run the command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in argv[:argv.index("--")] if "--" in argv else "--json" in argv
    try:
        parser = build_parser(package, prog, description)
        args = parser.parse_args(argv)
        func = getattr(args, "func", None)
        if func is None:
            parser.print_help()
            return EXIT_BAD_INPUT
        return int(func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except (CliError, ValueError, OSError) as exc:
        return report_error(_as_cli_error(exc), as_json)
