"""Progress of a command's phases, on stderr (stdout stays for results and ``--json``).

On a terminal the current phase is one line redrawn in place (at most ten times a second)::

    [2/4] optimizing  [############------------------]  41%  14,280/34,000 CFE  ETA 4.1 s

A phase with a known size shows the bar and an ETA (elapsed time / done fraction x what is left,
once 2 % is done); one without shows its elapsed time. Ending a phase leaves its final line.
Elsewhere (a pipe, a log file, systemd's journal) each phase prints one line when it starts,
prefixed by the time since the command started, and updates print nothing::

    [   0.4 s] [2/4] optimizing (34,000 CFE)

``STRATOS_PROGRESS=bar`` forces the terminal form, ``=lines`` the line form, ``=off`` silence.
Not thread safe: call it from the thread that runs the command.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

BAR_WIDTH = 30
REDRAW_S = 0.1


def eta_s(elapsed_s: float, fraction: float) -> float | None:
    """Seconds left at a constant rate; None before 2 % is done (no honest estimate yet)."""
    if fraction < 0.02 or elapsed_s <= 0.0:
        return None
    return elapsed_s * (1.0 - min(fraction, 1.0)) / fraction


def _count(v: float) -> str:
    return f"{v:,.0f}" if float(v).is_integer() else f"{v:,.2f}"


class Progress:
    """Phases of one command (see the module docstring). ``phases`` is the number of phases
    (shown as ``[k/n]``; None: not numbered)."""

    def __init__(self, phases: int | None = None, stream: TextIO | None = None, *,
                 mode: str | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        self.stream = sys.stderr if stream is None else stream
        mode = mode or os.environ.get("STRATOS_PROGRESS") or (
            "bar" if getattr(self.stream, "isatty", lambda: False)() else "lines")
        if mode not in ("bar", "lines", "off"):
            mode = "lines"
        self.mode = mode
        self.phases = phases
        self.clock = clock
        self.t0 = clock()
        self._k = 0
        self._title = ""
        self._total: float | None = None
        self._unit = ""
        self._phase_t0 = self.t0
        self._last_draw = -1e9
        self._drawn = False
        self._last_done = 0.0
        self._last_note = ""

    # ------------------------------------------------------------------ phases
    def phase(self, title: str, total: float | None = None, unit: str = "") -> None:
        """Start the next phase (ends the one before); ``total`` in ``unit`` if its size is known."""
        self.end()
        self._k += 1
        self._title, self._total, self._unit = title, total, unit
        self._phase_t0 = self.clock()
        if self.mode == "lines":
            size = f" ({_count(total)} {unit})".rstrip() if total else ""
            self._write(f"[{self.clock() - self.t0:6.1f} s] {self._head()}{size}\n")
        elif self.mode == "bar":
            self._draw(0.0, "", force=True)

    def update(self, done: float, total: float | None = None, note: str = "") -> None:
        """Progress within the phase: ``done`` of ``total`` (default: the phase's)."""
        if total is not None:
            self._total = total
        if self.mode == "bar":
            self._draw(done, note)

    def end(self, note: str = "") -> None:
        """End the current phase (a terminal keeps its final line, with ``note``)."""
        if self.mode == "bar" and self._drawn:
            done = self._total if self._total else 0.0
            self._draw(done, note or f"done in {self.clock() - self._phase_t0:.1f} s", force=True)
            self._write("\n")
        self._drawn = False

    def line(self, text: str) -> None:
        """A message between phases (a note, a warning): never mixed into the bar."""
        if self.mode == "off":
            return
        if self.mode == "bar" and self._drawn:
            self._write("\r\033[K")
            self._last_draw = -1e9
        self._write(text + "\n")
        if self.mode == "bar" and self._drawn:
            self._draw(self._last_done, self._last_note, force=True)

    def close(self) -> None:
        self.end()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ------------------------------------------------------------------ callbacks
    def gpp_callback(self) -> Callable[[int, int, float], None]:
        """The GPP's ``progress(iteration, cfe, best)`` for the current phase (total: its budget)."""
        def cb(iteration: int, cfe: int, best: float) -> None:
            self.update(cfe, note=f"best {best:.3f}")
        return cb

    # ------------------------------------------------------------------ drawing
    def _head(self) -> str:
        n = f"[{self._k}/{self.phases}] " if self.phases else ""
        return f"{n}{self._title}"

    def _draw(self, done: float, note: str, force: bool = False) -> None:
        now = self.clock()
        self._last_done, self._last_note = done, note
        if not force and now - self._last_draw < REDRAW_S:
            return
        self._last_draw = now
        elapsed = now - self._phase_t0
        if self._total:
            frac = max(0.0, min(1.0, done / self._total))
            bar = "#" * int(frac * BAR_WIDTH)
            eta = eta_s(elapsed, frac)
            text = (f"{self._head()}  [{bar:<{BAR_WIDTH}}] {100 * frac:3.0f}%  "
                    f"{_count(done)}/{_count(self._total)} {self._unit}  "
                    + (f"ETA {eta:.1f} s" if eta is not None and frac < 1.0 else f"{elapsed:.1f} s"))
        else:
            text = f"{self._head()}  {elapsed:.1f} s"
        if note:
            text += f"  {note}"
        self._write("\r\033[K" + text)
        self._drawn = True

    def _write(self, text: str) -> None:
        self.stream.write(text)
        self.stream.flush()
