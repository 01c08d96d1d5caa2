"""The one configuration reader: every config, scenario and message parser reads its fields here.

A parser makes a `FieldReader` bound to its own error class (``ConfigError``, ``GppError``,
``PlanError``, ``SilError``, ...) and the words of its format (YAML: a mapping / a list; JSON: a
JSON object / a JSON array), then reads each section with `FieldReader.section` and each value
with a typed method (`number`, `integer`, `string`, `boolean`, `strings`, `array`) or with a
`Field`, the metadata of one field: its kind, default, range and unit. Every refusal is one
error of the parser's class whose message starts with the dotted path of the field
(``planner.budget_s``, ``security.trusted_keys[0].path``) and names the value:

- ``X: expected a mapping, got list [1, 2]``
- ``X.k: unknown key (value 'red'); allowed: a, b``     ``X.k: missing required key``
- ``X: 'fast' is not a finite number``                 ``X: 0.0 must be > 0 s``
- ``X: 2.5 is not an integer``                          ``X: 70000 must be <= 65535``
- ``X: '' is not a non-empty string``                   ``X: 'token' is not one of a, b``
- ``X: 'yes' is not true/false``                        ``X: needs at least 2 items, got 1``

Booleans are never numbers (YAML/JSON ``true`` is not ``1``). Ranges: ``lo`` and ``hi`` are
inclusive, ``gt`` exclusive. A unit, when given, follows the bound in range messages.

`load_config_yaml` is the one way a configuration or scenario file becomes data: size first,
then the bounded YAML reader (`shared.bounded.load_yaml`: depth, node count, no aliases, a key
given twice in one mapping refused instead of silently keeping the last), errors naming the
file and the line. Pure apart from reading that one file.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NoReturn

from shared.bounded import BoundedInputError, YamlLimits, load_yaml, read_limited

#: A field without a default is required.
MISSING: Any = type("Missing", (), {"__repr__": lambda self: "MISSING"})()
IDENT = re.compile(r"^[A-Za-z0-9_.:\-]{1,128}$")
#: Limits of a configuration or scenario file (scenarios raise their own, larger ones).
CONFIG_LIMITS = YamlLimits(max_bytes=1 << 20, max_depth=32, max_nodes=100_000, max_aliases=0)

Kind = Literal["number", "integer", "string", "boolean", "strings"]


def dotted(path: str, key: str | int) -> str:
    """``path.key``, ``path[3]`` for a list index, ``key`` at the top level."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


@dataclass(frozen=True)
class Field:
    """What one field may hold: its kind, its default (`MISSING`: required), range and unit."""

    kind: Kind = "number"
    default: Any = MISSING
    lo: float | None = None            # inclusive minimum
    gt: float | None = None            # exclusive minimum
    hi: float | None = None            # inclusive maximum
    unit: str = ""
    choices: tuple[str, ...] = ()      # strings: the allowed values

    def describe(self) -> str:
        """``number in (0, 600] s``: the field's contract, for help texts and docs."""
        low = f"({self.gt}" if self.gt is not None else (f"[{self.lo}" if self.lo is not None else "(-inf")
        high = f"{self.hi}]" if self.hi is not None else "inf)"
        text = self.kind if self.kind not in ("number", "integer") or (low, high) == ("(-inf", "inf)") \
            else f"{self.kind} in {low}, {high}"
        if self.choices:
            text += f" (one of {', '.join(self.choices)})"
        return f"{text} {self.unit}".rstrip() + ("" if self.default is MISSING else f", default {self.default!r}")


class FieldReader:
    """Typed, range-checked reads of decoded documents, raising ``error`` with the dotted path."""

    def __init__(self, error: type[Exception], *, mapping: str = "a mapping", sequence: str = "a list",
                 top: str = "config", empty_strings: bool = False) -> None:
        """``mapping`` / ``sequence``: the format's words for them; ``top``: the name of the document
        in messages about its top level; ``empty_strings``: whether `string` accepts ``""``."""
        self.error, self.mapping_word, self.sequence_word, self.top = error, mapping, sequence, top
        self.empty_strings = empty_strings

    def fail(self, name: str, message: str) -> NoReturn:
        raise self.error(f"{name or self.top}: {message}")

    # ------------------------------------------------------------------ containers
    def mapping(self, value: Any, path: str) -> Mapping[str, Any]:
        """``value`` as a mapping with string keys."""
        if not isinstance(value, Mapping):
            self.fail(path, f"expected {self.mapping_word}, got {type(value).__name__} {value!r:.80}")
        for k in value:
            if not isinstance(k, str):
                self.fail(path, f"key {k!r:.80} is not a string")
        return value

    def section(self, value: Any, path: str, allowed: set[str] | frozenset[str] | Mapping[str, Any] = frozenset(),
                required: set[str] | frozenset[str] = frozenset()) -> Mapping[str, Any]:
        """A mapping holding every ``required`` key and otherwise only ``allowed`` ones (first of each
        sorted is reported: unknown keys before missing ones)."""
        d = self.mapping(value, path)
        self.no_unknown(d, set(allowed) | set(required), path)
        for k in sorted(required):
            if k not in d:
                self.fail(dotted(path, k), "missing required key")
        return d

    def no_unknown(self, d: Mapping[str, Any], allowed: set[str] | frozenset[str] | Mapping[str, Any],
                   path: str) -> None:
        extra = sorted(set(d) - set(allowed))
        if extra:
            self.fail(dotted(path, extra[0]), f"unknown key (value {d[extra[0]]!r:.60}); allowed: "
                                              f"{', '.join(sorted(allowed))}")

    def get(self, d: Mapping[str, Any], key: str, path: str, default: Any = MISSING) -> Any:
        if key not in d:
            if default is MISSING:
                self.fail(dotted(path, key), "missing required key")
            return default
        return d[key]

    def array(self, d: Mapping[str, Any], key: str, path: str, *, min_len: int = 0, max_len: int = 100_000,
              default: Any = MISSING) -> list[Any]:
        v = self.get(d, key, path, default)
        name = dotted(path, key)
        if not isinstance(v, list):
            self.fail(name, f"{v!r:.80} is not {self.sequence_word}")
        if len(v) < min_len:
            self.fail(name, f"needs at least {min_len} items, got {len(v)}")
        if len(v) > max_len:
            self.fail(name, f"at most {max_len} items, got {len(v)}")
        return v

    # ------------------------------------------------------------------ scalars
    def check_number(self, v: Any, name: str, *, lo: float | None = None, gt: float | None = None,
                     hi: float | None = None, unit: str = "") -> float:
        """A finite number (not a boolean) within the range, as a float."""
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(name, f"{v!r:.80} is not a finite number")
        self.check_range(float(v), name, lo=lo, gt=gt, hi=hi, unit=unit)
        return float(v)

    def check_range(self, v: float, name: str, *, lo: float | None = None, gt: float | None = None,
                    hi: float | None = None, unit: str = "") -> None:
        u = f" {unit}" if unit else ""
        if lo is not None and v < lo:
            self.fail(name, f"{v!r} must be >= {lo}{u}")
        if gt is not None and not v > gt:
            self.fail(name, f"{v!r} must be > {gt}{u}")
        if hi is not None and v > hi:
            self.fail(name, f"{v!r} must be <= {hi}{u}")

    def number(self, d: Mapping[str, Any], key: str, path: str, *, default: Any = MISSING,
               lo: float | None = None, gt: float | None = None, hi: float | None = None, unit: str = "") -> float:
        return self.check_number(self.get(d, key, path, default), dotted(path, key), lo=lo, gt=gt, hi=hi, unit=unit)

    def check_integer(self, v: Any, name: str, *, lo: int | None = None, hi: int | None = None,
                      unit: str = "") -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(name, f"{v!r:.80} is not an integer")
        self.check_range(v, name, lo=lo, hi=hi, unit=unit)
        return v

    def integer(self, d: Mapping[str, Any], key: str, path: str, *, default: Any = MISSING,
                lo: int | None = None, hi: int | None = None, unit: str = "") -> int:
        return self.check_integer(self.get(d, key, path, default), dotted(path, key), lo=lo, hi=hi, unit=unit)

    def string(self, d: Mapping[str, Any], key: str, path: str, *, default: Any = MISSING,
               choices: tuple[str, ...] = (), ident: bool = False, empty: bool | None = None,
               max_len: int = 4096) -> str:
        """A string (non-empty unless ``empty``, default the reader's ``empty_strings``), one of
        ``choices``, an identifier if ``ident``, at most ``max_len`` characters."""
        v = self.get(d, key, path, default)
        name = dotted(path, key)
        empty = self.empty_strings if empty is None else empty
        if not isinstance(v, str) or not (v or empty):
            self.fail(name, f"{v!r:.80} is not {'a' if empty else 'a non-empty'} string")
        if ident and not IDENT.match(v):
            self.fail(name, f"{v!r:.80} is not an identifier (1-128 of A-Z a-z 0-9 _ . : -)")
        if choices and v not in choices:
            self.fail(name, f"{v!r:.80} is not one of {', '.join(choices)}")
        if len(v) > max_len:
            self.fail(name, f"longer than {max_len} characters")
        return v

    def boolean(self, d: Mapping[str, Any], key: str, path: str, *, default: Any = MISSING) -> bool:
        v = self.get(d, key, path, default)
        if not isinstance(v, bool):
            self.fail(dotted(path, key), f"{v!r:.80} is not true/false")
        return v

    def strings(self, d: Mapping[str, Any], key: str, path: str, *, default: Any = MISSING) -> tuple[str, ...]:
        """A list of non-empty strings (a single string is a list of one)."""
        v = self.get(d, key, path, default)
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) and x for x in v):
            self.fail(dotted(path, key), f"{v!r:.80} is not {self.sequence_word} of strings")
        return tuple(v)

    # ------------------------------------------------------------------ field metadata
    def field(self, d: Mapping[str, Any], key: str, path: str, spec: Field) -> Any:
        """The value of ``key`` as ``spec`` describes it."""
        if spec.kind == "number":
            return self.number(d, key, path, default=spec.default, lo=spec.lo, gt=spec.gt, hi=spec.hi,
                               unit=spec.unit)
        if spec.kind == "integer":
            lo = None if spec.lo is None else int(spec.lo)
            hi = None if spec.hi is None else int(spec.hi)
            return self.integer(d, key, path, default=spec.default, lo=lo, hi=hi, unit=spec.unit)
        if spec.kind == "string":
            return self.string(d, key, path, default=spec.default, choices=spec.choices)
        if spec.kind == "boolean":
            return self.boolean(d, key, path, default=spec.default)
        return self.strings(d, key, path, default=spec.default)

    def fields(self, value: Any, path: str, specs: Mapping[str, Field],
               extra: frozenset[str] = frozenset()) -> dict[str, Any]:
        """A section read field by field: unknown keys refused (``extra``: read by the caller)."""
        d = self.section(value, path, set(specs) | set(extra))
        return {k: self.field(d, k, path, f) for k, f in specs.items()}


def load_config_yaml(path: str | Path, error: type[Exception], limits: YamlLimits = CONFIG_LIMITS,
                     what: str | None = None) -> Any:
    """The document of a YAML configuration or scenario file, bounded; ``error`` names the file
    (``what``, default the path)."""
    p = Path(path)
    name = str(p) if what is None else what
    try:
        return load_yaml(read_limited(p, limits.max_bytes), limits, name)
    except OSError as exc:
        raise error(f"{name}: cannot read ({exc.strerror or exc})") from None
    except BoundedInputError as exc:
        raise error(str(exc)) from None
