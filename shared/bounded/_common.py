"""What every bounded reader does first and last: bound the text, and contain every failure."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager

from pathlib import Path

from shared.bounded.errors import BoundedInputError

SURROGATE = re.compile("[\ud800-\udfff]")


def bounded_text(data: object, max_bytes: int, what: str) -> str:
    """``data`` (bytes: strict UTF-8; str: no lone surrogates) of at most ``max_bytes`` as text."""
    if isinstance(data, (bytes, bytearray, memoryview)):
        if len(data) > max_bytes:
            raise BoundedInputError(f"{what}: {len(data)} bytes, more than the limit of {max_bytes}")
        try:
            return bytes(data).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise BoundedInputError(f"{what}: not UTF-8 (byte {exc.start}: {exc.reason})") from None
    if isinstance(data, str):
        if len(data) > max_bytes:
            raise BoundedInputError(f"{what}: {len(data)} characters, more than the limit of {max_bytes}")
        if SURROGATE.search(data):
            raise BoundedInputError(f"{what}: text holds a lone surrogate (not valid Unicode)")
        return data
    raise BoundedInputError(f"{what}: expected bytes or text, got {type(data).__name__}")


@contextmanager
def contained(what: str, max_depth: int) -> Iterator[None]:
    """Turn every failure inside into a `BoundedInputError` naming ``what`` (the readers' contract)."""
    try:
        yield
    except BoundedInputError:
        raise
    except RecursionError:
        raise BoundedInputError(f"{what}: nested deeper than {max_depth} levels") from None
    except MemoryError:
        raise BoundedInputError(f"{what}: too large to hold in memory") from None
    except Exception as exc:
        raise BoundedInputError(f"{what}: unreadable ({type(exc).__name__}: {str(exc)[:200]})") from None


def read_limited(path: str | os.PathLike[str], max_bytes: int) -> bytes:
    """The bytes of a file of at most ``max_bytes``, never reading more than one byte past the limit.

    `BoundedInputError` when the file is larger; `OSError` when it cannot be read."""
    p = Path(path)
    with open(p, "rb") as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise BoundedInputError(f"{p}: larger than the limit of {max_bytes} bytes")
    return data
