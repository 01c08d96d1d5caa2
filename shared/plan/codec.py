"""JSON codec for the plain (unsigned) messages: `encode`, `decode`, plan files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from shared.plan.errors import PlanError
from shared.plan.schemas import MESSAGE_TYPES, Plan


def encode(message: Any) -> bytes:
    """UTF-8 JSON of a schema object (``to_dict``)."""
    if getattr(type(message), "KIND", None) not in MESSAGE_TYPES:
        raise PlanError(f"message: {type(message).__name__} is not a message type")
    return json.dumps(message.to_dict(), separators=(",", ":"), allow_nan=False).encode("utf-8")


def decode(kind: str, data: bytes | str) -> Any:
    """Decode the JSON of a message of ``kind`` (``plan``, ``command``, ``status``, ``reply``, ...)."""
    cls = MESSAGE_TYPES.get(kind)
    if cls is None:
        raise PlanError(f"kind: {kind!r} is not one of {', '.join(MESSAGE_TYPES)}")
    try:
        obj = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PlanError(f"{kind}: not JSON ({exc})") from None
    return cls.from_dict(obj)


def load_plan_file(path: str | Path) -> Plan:
    """Read a GCS plan file (JSON); errors name the file and the field."""
    p = Path(path)
    try:
        plan: Plan = decode("plan", p.read_bytes())
        return plan
    except PlanError as exc:
        raise PlanError(f"{p}: {exc}") from None


def save_plan_file(plan: Plan, path: str | Path) -> None:
    Path(path).write_text(json.dumps(plan.to_dict(), indent=1, allow_nan=False) + "\n")
