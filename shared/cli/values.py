"""Checked command-line values for argparse's ``type=``.

Each factory returns a parser ``(text) -> value`` that raises `argparse.ArgumentTypeError` with
the rule and the value; `shared.cli.Parser` turns it into a usage error naming the option (exit 2).
Numbers must be finite (``nan``, ``inf`` are refused) and inside their range; comma lists
(``LAT,LON[,ALT]``) check their count and every element's range. Negative values need no ``=``:
``--box -60,...`` parses (see `shared.cli.Parser`).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence

#: (name, lo, hi) of one element of a comma list; None = unbounded.
Element = tuple[str, float | None, float | None]

LAT: Element = ("LAT", -90.0, 90.0)
LON: Element = ("LON", -180.0, 180.0)
ALT_AMSL: Element = ("ALT_AMSL", -500.0, 30000.0)     # metres: the Dead Sea shore to the stratosphere
HDG: Element = ("HDG_DEG", -360.0, 360.0)

#: Upper bound of the seeds we accept: numpy's generators take any non-negative integer, OMPL an
#: unsigned 32-bit one.
SEED_MAX = 2**31 - 1


def _fmt(v: float) -> str:
    return str(v) if isinstance(v, int) else f"{v:g}"


def _check(v: float, name: str, lo: float | None, hi: float | None, lo_open: bool,
           hi_open: bool) -> None:
    if not math.isfinite(float(v)):
        raise argparse.ArgumentTypeError(f"{name}must be a finite number, got {_fmt(v)}")
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise argparse.ArgumentTypeError(f"{name}must be {'>' if lo_open else '>='} {_fmt(lo)}, got {_fmt(v)}")
    if hi is not None and (v >= hi if hi_open else v > hi):
        raise argparse.ArgumentTypeError(f"{name}must be {'<' if hi_open else '<='} {_fmt(hi)}, got {_fmt(v)}")


def number(*, lo: float | None = None, hi: float | None = None, lo_open: bool = False,
           hi_open: bool = False) -> Callable[[str], float]:
    """A finite float in [lo, hi] (``lo_open``: > lo; ``hi_open``: < hi)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        _check(v, "", lo, hi, lo_open, hi_open)
        return v
    parse.__name__ = "number"
    return parse


def integer(*, lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An integer in [lo, hi] (``1e3`` is not an integer: write ``1000``)."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        _check(v, "", lo, hi, False, False)
        return v
    parse.__name__ = "integer"
    return parse


def seed() -> Callable[[str], int]:
    """A random seed, 0 <= seed <= 2**31 - 1."""
    return integer(lo=0, hi=SEED_MAX)


def coords(elements: Sequence[Element], n_min: int | None = None) -> Callable[[str], list[float]]:
    """A comma list of ``n_min..len(elements)`` finite numbers, each in its element's range."""
    n_max = len(elements)
    n_lo = n_max if n_min is None else n_min
    form = ",".join(e[0] for e in elements[:n_lo]) + "".join(f"[,{e[0]}]" for e in elements[n_lo:])

    def parse(text: str) -> list[float]:
        parts = [p.strip() for p in text.split(",")]
        if not n_lo <= len(parts) <= n_max:
            raise argparse.ArgumentTypeError(f"expected {form}, got {text!r}")
        out = []
        for (name, lo, hi), p in zip(elements, parts):
            try:
                v = float(p)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{name} must be a number, got {p!r} in {text!r}") from None
            _check(v, f"{name} ", lo, hi, False, False)
            out.append(v)
        return out
    parse.__name__ = "coords"
    return parse


def lat_lon_box(text: str) -> tuple[float, float, float, float]:
    """``S,W,N,E`` degrees with S < N and W < E."""
    s, w, n, e = coords((("S", -90.0, 90.0), ("W", -180.0, 180.0), ("N", -90.0, 90.0),
                         ("E", -180.0, 180.0)))(text)
    if not (s < n and w < e):
        raise argparse.ArgumentTypeError(f"needs S < N and W < E, got {text!r}")
    return s, w, n, e
