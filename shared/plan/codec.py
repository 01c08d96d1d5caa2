"""JSON codec for the plain (unsigned) messages: `encode`, `decode`, and the one plan-file codec.

Plan files (the GCS writes them, ``validate``, the uplink and the e2e harness read them) are
written by `save_plan_file` only: sorted keys, so the same plan gives the same bytes, written
atomically and durably (`shared.files.atomic_write`: temporary file, fsync, rename, fsync of the
folder), so a reader never sees half a plan and a failed write keeps the previous file.

Decoding goes through the bounded JSON reader (`shared.bounded.load_json`) with
`DOCUMENT_LIMITS`, so a plan file or a reply of any content gives a `PlanError` naming the
problem, never a traceback (100,000-deep nesting, 6,000-digit numbers, ``1e999``, duplicate keys).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from shared.bounded import BoundedInputError, JsonLimits, load_json, read_limited
from shared.files import atomic_write
from shared.plan.errors import PlanError
from shared.plan.schemas import MESSAGE_TYPES, Plan

MAX_PLAN_FILE_BYTES = 64 * 1024 * 1024
DOCUMENT_LIMITS = JsonLimits(max_bytes=MAX_PLAN_FILE_BYTES, max_depth=16, max_nodes=2_000_000,
                             max_string_chars=1 << 20, max_number_chars=40)


def encode(message: Any) -> bytes:
    """UTF-8 JSON of a schema object (``to_dict``)."""
    if getattr(type(message), "KIND", None) not in MESSAGE_TYPES:
        raise PlanError(f"message: {type(message).__name__} is not a message type")
    return json.dumps(message.to_dict(), separators=(",", ":"), allow_nan=False).encode("utf-8")


def decode(kind: str, data: bytes | str, limits: JsonLimits = DOCUMENT_LIMITS) -> Any:
    """Decode the JSON of a message of ``kind`` (``plan``, ``command``, ``status``, ``reply``, ...)."""
    cls = MESSAGE_TYPES.get(kind)
    if cls is None:
        raise PlanError(f"kind: {kind!r} is not one of {', '.join(MESSAGE_TYPES)}")
    try:
        obj = load_json(data, limits, kind)
    except BoundedInputError as exc:
        raise PlanError(str(exc)) from None
    return cls.from_dict(obj)


def load_plan_file(path: str | Path) -> Plan:
    """Read a GCS plan file (JSON); errors name the file and the field."""
    p = Path(path)
    try:
        plan: Plan = decode("plan", read_limited(p, MAX_PLAN_FILE_BYTES))
        return plan
    except BoundedInputError as exc:
        raise PlanError(str(exc)) from None
    except OSError as exc:
        raise PlanError(f"{p}: cannot read ({exc.strerror or exc})") from None
    except PlanError as exc:
        raise PlanError(f"{p}: {exc}") from None


def save_plan_file(plan: Plan, path: str | Path) -> Path:
    """Write a plan file atomically (creating its folder); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(plan.to_dict(), indent=1, sort_keys=True, allow_nan=False)
    return atomic_write(p, (text + "\n").encode("utf-8"))
