"""PX4's dataman on disk: the mission, fence and rally lists and the current item, kept across a
restart of the SIL the way PX4 keeps them on its SD card (src/modules/dataman).

The file is JSON (`AutopilotCore.dataman_state()`), replaced atomically (write to a temporary
file in the same folder, then rename), so a process killed mid-write leaves the previous
contents. A missing file is an empty dataman; an unreadable one is an error naming the path.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from shared.sil.errors import SilError


def load_dataman(path: str | Path | None) -> dict[str, Any] | None:
    """The stored state, or None when there is no file (or no path)."""
    if path is None or not Path(path).exists():
        return None
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SilError(f"dataman file {str(path)!r} cannot be read: {exc}") from None
    if not isinstance(data, dict) or data.get("version") != 1:
        raise SilError(f"dataman file {str(path)!r} is not a version 1 SIL dataman")
    return data


def store_dataman(path: str | Path, state: dict[str, Any]) -> None:
    """Replace the file atomically with `state`."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    try:
        tmp.write_text(json.dumps(state), encoding="utf-8")
        os.replace(tmp, p)
    except OSError as exc:
        raise SilError(f"dataman file {str(path)!r} cannot be written: {exc}") from None
