"""The plan messages' binding of the one field reader (`shared.config_reader`), and two checks
only plan messages have: hex digests and flat metric objects (internal).

Every reader takes the object, the key and the dotted path of the object (for messages), and
raises `PlanError` naming ``path.key`` and the offending value. Booleans are never accepted as
numbers (JSON ``true`` is not ``1``); strings may be empty unless a check says otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from shared.config_reader import MISSING, FieldReader, dotted
from shared.plan.errors import PlanError

_R = FieldReader(PlanError, mapping="a JSON object", sequence="a JSON array", top="message", empty_strings=True)

name = dotted
obj = _R.mapping
no_unknown = _R.no_unknown
get = _R.get
num = _R.number
check_num = _R.check_number
integer = _R.integer
string = _R.string
boolean = _R.boolean
array = _R.array


def hexdigest(d: Mapping[str, Any], key: str, path: str, *, length: int | None = None,
              default: Any = MISSING) -> str:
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
