"""Strict field readers for decoded JSON objects (internal).

Every reader takes the object, the key and the dotted path of the object (for messages), and
raises `PlanError` naming ``path.key`` and the offending value. Booleans are never accepted as
numbers (JSON ``true`` is not ``1``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

from shared.plan.errors import PlanError

_MISSING = object()
_ID_RE = re.compile(r"^[A-Za-z0-9_.:\-]{1,128}$")


def name(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def obj(value: Any, path: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise PlanError(f"{path or 'message'}: expected a JSON object, got {type(value).__name__} {value!r:.80}")
    for k in value:
        if not isinstance(k, str):
            raise PlanError(f"{path or 'message'}: key {k!r} is not a string")
    return value


def no_unknown(d: Mapping[str, Any], allowed: set[str] | frozenset[str], path: str) -> None:
    extra = sorted(set(d) - set(allowed))
    if extra:
        raise PlanError(f"{name(path, extra[0])}: unknown field (allowed: {', '.join(sorted(allowed))})")


def get(d: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> Any:
    if key not in d:
        if default is _MISSING:
            raise PlanError(f"{name(path, key)}: required field missing")
        return default
    return d[key]


def num(d: Mapping[str, Any], key: str, path: str, *, lo: float | None = None, hi: float | None = None,
        default: Any = _MISSING) -> float:
    v = get(d, key, path, default)
    return check_num(v, name(path, key), lo=lo, hi=hi)


def check_num(v: Any, field: str, *, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise PlanError(f"{field}: expected a number, got {v!r:.80}")
    f = float(v)
    if not math.isfinite(f):
        raise PlanError(f"{field}: must be finite, got {v!r}")
    if lo is not None and f < lo:
        raise PlanError(f"{field}: {v!r} is below the minimum {lo}")
    if hi is not None and f > hi:
        raise PlanError(f"{field}: {v!r} is above the maximum {hi}")
    return f


def integer(d: Mapping[str, Any], key: str, path: str, *, lo: int | None = None, hi: int | None = None,
            default: Any = _MISSING) -> int:
    v = get(d, key, path, default)
    field = name(path, key)
    if isinstance(v, bool) or not isinstance(v, int):
        raise PlanError(f"{field}: expected an integer, got {v!r:.80}")
    if lo is not None and v < lo:
        raise PlanError(f"{field}: {v!r} is below the minimum {lo}")
    if hi is not None and v > hi:
        raise PlanError(f"{field}: {v!r} is above the maximum {hi}")
    return v


def string(d: Mapping[str, Any], key: str, path: str, *, ident: bool = False, choices: tuple[str, ...] = (),
           max_len: int = 4096, default: Any = _MISSING) -> str:
    v = get(d, key, path, default)
    field = name(path, key)
    if not isinstance(v, str):
        raise PlanError(f"{field}: expected a string, got {v!r:.80}")
    if ident and not _ID_RE.match(v):
        raise PlanError(f"{field}: {v!r:.80} is not an identifier (1-128 of A-Z a-z 0-9 _ . : -)")
    if choices and v not in choices:
        raise PlanError(f"{field}: {v!r:.80} is not one of {', '.join(choices)}")
    if len(v) > max_len:
        raise PlanError(f"{field}: longer than {max_len} characters")
    return v


def boolean(d: Mapping[str, Any], key: str, path: str, default: Any = _MISSING) -> bool:
    v = get(d, key, path, default)
    if not isinstance(v, bool):
        raise PlanError(f"{name(path, key)}: expected true/false, got {v!r:.80}")
    return v


def array(d: Mapping[str, Any], key: str, path: str, *, min_len: int = 0, max_len: int = 100_000,
          default: Any = _MISSING) -> list[Any]:
    v = get(d, key, path, default)
    field = name(path, key)
    if not isinstance(v, list):
        raise PlanError(f"{field}: expected a JSON array, got {v!r:.80}")
    if len(v) < min_len:
        raise PlanError(f"{field}: needs at least {min_len} items, got {len(v)}")
    if len(v) > max_len:
        raise PlanError(f"{field}: at most {max_len} items, got {len(v)}")
    return v


def hexdigest(d: Mapping[str, Any], key: str, path: str, *, length: int | None = None,
              default: Any = _MISSING) -> str:
    v = string(d, key, path, default=default, max_len=256)
    field = name(path, key)
    try:
        bytes.fromhex(v)
    except ValueError:
        raise PlanError(f"{field}: {v!r:.80} is not hexadecimal") from None
    if length is not None and len(v) != length:
        raise PlanError(f"{field}: expected {length} hex digits, got {len(v)}")
    return v.lower()


def metrics(d: Mapping[str, Any], key: str, path: str) -> dict[str, float | int | bool | str]:
    """An optional flat object of named scalars (criteria, MIL metrics)."""
    v = get(d, key, path, {})
    field = name(path, key)
    if v is None:
        return {}
    obj(v, field)
    out: dict[str, float | int | bool | str] = {}
    for k, x in v.items():
        if isinstance(x, bool) or isinstance(x, str) or isinstance(x, int):
            out[k] = x
        elif isinstance(x, float):
            if not math.isfinite(x):
                raise PlanError(f"{field}.{k}: must be finite, got {x!r}")
            out[k] = x
        else:
            raise PlanError(f"{field}.{k}: expected a number, string or boolean, got {x!r:.80}")
    return out
