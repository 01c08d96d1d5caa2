"""`load_json`: a JSON reader for untrusted input that refuses with a reason and never raises anything else.

Order of the checks (cheapest first, nothing is parsed before it is bounded):

1. type and size: ``bytes``/``str`` of at most ``max_bytes`` (a ``str`` counts characters; it
   must not hold lone surrogates either);
2. strict UTF-8 decoding (``bytes``);
3. the standard library's C parser with hooks: integers and floats of at most
   ``max_number_chars`` characters (so no 6,000-digit integer is ever converted), floats finite
   (``1e999`` is refused, not turned into ``inf``), no ``NaN`` / ``Infinity`` literals (unless
   ``non_finite``: for formats whose reader checks every number itself and names the field), no
   key given twice in one object. Nesting beyond the interpreter's recursion limit is reported
   as too deep;
4. a walk of the result, only when a cheap upper bound from the raw text cannot exclude a
   violation: nesting depth <= ``max_depth`` (containers; the top level is depth 1), values and
   keys <= ``max_nodes``, strings <= ``max_string_chars``, no lone surrogate (``"\\ud800"``) in a
   key or string.

Every refusal is a `BoundedInputError` whose message starts with ``what`` and names the path of
the offending value when it is known (``$.local_path[3].lat_deg``). Pure; thread safe.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any

from shared.bounded._common import SURROGATE as _SURROGATE
from shared.bounded._common import bounded_text, contained
from shared.bounded.errors import BoundedInputError

_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


@dataclass(frozen=True)
class JsonLimits:
    """Hard limits of one kind of JSON document (all counts inclusive)."""

    max_bytes: int = 1 << 20
    max_depth: int = 32
    max_nodes: int = 200_000
    max_string_chars: int = 1 << 20
    max_number_chars: int = 40
    non_finite: bool = False          # True: NaN / Infinity / 1e999 pass, for the caller to refuse by field

    def __post_init__(self) -> None:
        for name in ("max_bytes", "max_depth", "max_nodes", "max_string_chars", "max_number_chars"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"JsonLimits.{name}: expected an integer >= 1, got {v!r}")


def _path(where: Any) -> str:
    """``$.a[3].b`` from the (parent, key) chain of the walk."""
    keys: list[str | int] = []
    while where is not None:
        where, key = where
        keys.append(key)
    out = "$"
    for k in reversed(keys):
        out += f"[{k}]" if isinstance(k, int) else f".{k}"
    return out


class _Hooks:
    """The parser hooks of one call (numbers, constants, objects)."""

    def __init__(self, limits: JsonLimits, what: str) -> None:
        self.max_chars = limits.max_number_chars
        self.non_finite = limits.non_finite
        self.what = what

    def _length(self, s: str) -> None:
        if len(s) > self.max_chars:
            raise BoundedInputError(f"{self.what}: number {s[:16]}... has {len(s)} characters, more than "
                                    f"{self.max_chars}")

    def parse_int(self, s: str) -> int:
        self._length(s)
        return int(s)

    def parse_float(self, s: str) -> float:
        self._length(s)
        f = float(s)
        if not math.isfinite(f) and not self.non_finite:
            raise BoundedInputError(f"{self.what}: number {s} is not finite")
        return f

    def parse_constant(self, s: str) -> float:
        if self.non_finite:
            return float(s)
        raise BoundedInputError(f"{self.what}: {s} is not a JSON number (NaN and Infinity are refused)")

    def pairs(self, pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        d = dict(pairs)
        if len(d) != len(pairs):
            seen: set[str] = set()
            for k, _ in pairs:
                if k in seen:
                    raise BoundedInputError(f"{self.what}: key {k[:80]!r} is given twice in one object")
                seen.add(k)
        return d


def _walk(value: Any, limits: JsonLimits, what: str, surrogates: bool) -> None:
    max_depth, max_nodes, max_str = limits.max_depth, limits.max_nodes, limits.max_string_chars
    nodes = 1

    def bad_string(s: str, where: Any) -> None:
        if len(s) > max_str:
            raise BoundedInputError(f"{what}: {_path(where)}: string of {len(s)} characters, more than {max_str}")
        if surrogates and _SURROGATE.search(s):
            raise BoundedInputError(f"{what}: {_path(where)}: string holds a lone surrogate (not valid Unicode)")

    stack: list[tuple[Any, int, Any]] = [(value, 1, None)]
    while stack:
        v, depth, where = stack.pop()
        t = type(v)
        if t is str:
            bad_string(v, where)
            continue
        if t is not dict and t is not list:
            continue
        if depth > max_depth:
            raise BoundedInputError(f"{what}: {_path(where)}: nested deeper than {max_depth} levels")
        nodes += len(v) * (2 if t is dict else 1)
        if nodes > max_nodes:
            raise BoundedInputError(f"{what}: more than {max_nodes} values")
        items = v.items() if t is dict else enumerate(v)
        for k, x in items:
            if t is dict:
                bad_string(k, (where, k))
            tx = type(x)
            if tx is dict or tx is list:
                stack.append((x, depth + 1, (where, k)))
            elif tx is str:
                bad_string(x, (where, k))


def _load(data: Any, limits: JsonLimits, what: str) -> Any:
    text = bounded_text(data, limits.max_bytes, what)
    hooks = _Hooks(limits, what)
    try:
        value = json.loads(text, parse_int=hooks.parse_int, parse_float=hooks.parse_float,
                           parse_constant=hooks.parse_constant, object_pairs_hook=hooks.pairs)
    except json.JSONDecodeError as exc:
        raise BoundedInputError(f"{what}: not JSON ({exc.msg}: line {exc.lineno} column {exc.colno})") from None
    except RecursionError:
        raise BoundedInputError(f"{what}: nested deeper than {limits.max_depth} levels") from None
    opens = text.count("[") + text.count("{")
    node_bound = 1 + opens + text.count(",") + text.count(":")
    surrogates = _SURROGATE_ESCAPE.search(text) is not None
    if opens > limits.max_depth or node_bound > limits.max_nodes or len(text) > limits.max_string_chars \
            or surrogates:
        _walk(value, limits, what, surrogates)
    return value


def load_json(data: bytes | bytearray | memoryview | str, limits: JsonLimits | None = None,
              what: str = "JSON") -> Any:
    """Parse untrusted JSON within ``limits``; `BoundedInputError` naming ``what`` is the only error."""
    lim = limits if limits is not None else JsonLimits()
    with contained(what, lim.max_depth):
        return _load(data, lim, what)
