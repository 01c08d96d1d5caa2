"""Run records: JSON-lines events and the trajectory log (CSV or NPZ by file extension).

Event lines: ``{"t_sim_s": ..., "t_wall_s": ..., "event": "mode_changed", ...}``; `t_wall_s` is
Unix time. Each line is flushed at once so another process can tail the file.
Trajectory columns: t_s, lat_deg, lon_deg, alt_amsl_m, airspeed_mps, groundspeed_mps, mode.
CSV rows are written as they come; NPZ arrays are written by `close()`.

Threading: not thread safe; the SIL loop owns both. `close()` is idempotent.
"""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from shared.sil.errors import SilError

TRAJECTORY_COLUMNS = ("t_s", "lat_deg", "lon_deg", "alt_amsl_m", "airspeed_mps",
                      "groundspeed_mps", "mode")


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


class EventLog:
    """Append JSON lines to `path` (None: keep in memory only)."""

    def __init__(self, path: str | Path | None) -> None:
        self._fh: TextIO | None = None
        if path is not None:
            try:
                self._fh = open(path, "w", encoding="utf-8")
            except OSError as exc:
                raise SilError(f"events file {str(path)!r} cannot be opened: {exc}") from None

    def write(self, record: dict[str, Any]) -> None:
        if self._fh is not None:
            self._fh.write(json.dumps({k: _jsonable(v) for k, v in record.items()}) + "\n")
            self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


class TrajectoryLog:
    """Trajectory samples to `path` (.csv streamed, .npz written at close)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.kind = self.path.suffix.lower()
        if self.kind not in (".csv", ".npz"):
            raise SilError(f"log file must end in .csv or .npz, got {str(path)!r}")
        self._rows: list[tuple[float, float, float, float, float, float, str]] = []
        self._fh: TextIO | None = None
        self._writer: Any = None
        try:
            if self.kind == ".csv":
                self._fh = open(self.path, "w", encoding="utf-8", newline="")
                self._writer = csv.writer(self._fh)
                self._writer.writerow(TRAJECTORY_COLUMNS)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.path.touch()
        except OSError as exc:
            raise SilError(f"log file {str(path)!r} cannot be opened: {exc}") from None
        self._closed = False
        self._flushed = 0.0

    def append(self, t_s: float, lat_deg: float, lon_deg: float, alt_amsl_m: float,
               airspeed_mps: float, groundspeed_mps: float, mode: str) -> None:
        row = (t_s, lat_deg, lon_deg, alt_amsl_m, airspeed_mps, groundspeed_mps, mode)
        if self._writer is not None:
            self._writer.writerow([f"{t_s:.3f}", f"{lat_deg:.8f}", f"{lon_deg:.8f}",
                                   f"{alt_amsl_m:.2f}", f"{airspeed_mps:.2f}",
                                   f"{groundspeed_mps:.2f}", mode])
            # Streamed: flushed at least every 0.2 s of wall time so a test or the mission runner
            # can read the track while the SIL flies (at most 5 writes a second at any speed).
            now = time.monotonic()
            if self._fh is not None and now - self._flushed >= 0.2:
                self._fh.flush()
                self._flushed = now
        else:
            self._rows.append(row)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._fh is not None:
            self._fh.close()
        if self.kind == ".npz":
            cols = list(zip(*self._rows)) if self._rows else [()] * len(TRAJECTORY_COLUMNS)
            arrays = {name: np.asarray(col, dtype=float)
                      for name, col in zip(TRAJECTORY_COLUMNS[:-1], cols[:-1])}
            arrays["mode"] = np.asarray(cols[-1], dtype=str)
            np.savez(self.path, **arrays)  # type: ignore[arg-type]  # numpy stub quirk
