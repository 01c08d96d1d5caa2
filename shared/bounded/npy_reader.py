"""`.npy` arrays from untrusted bytes: the header is checked before anything is allocated.

`check_npy_header` reads only the magic and the header (numpy's own header reader, which
evaluates the header as a literal of at most 10,000 characters), then requires: format version
1.0 or 2.0; a plain dtype (bool, integer, float or unicode string: never object, structured or
void, so ``allow_pickle`` is never needed); at most ``max_ndim`` dimensions of non-negative size;
at most ``max_elements`` elements and ``max_bytes`` bytes of data; and exactly that many data bytes
after the header (a file that claims 10^12 elements but holds 100 bytes is refused without
allocating anything). `load_npy` then builds the array. Errors: `BoundedInputError` only.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.lib import format as npy_format

from shared.bounded.errors import BoundedInputError

_KINDS = frozenset("biufU")


@dataclass(frozen=True)
class NpyLimits:
    max_elements: int = 50_000_000
    max_bytes: int = 256 * 1024 * 1024
    max_ndim: int = 6


@dataclass(frozen=True)
class NpyHeader:
    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    fortran_order: bool
    data_offset: int

    @property
    def n_elements(self) -> int:
        return math.prod(self.shape)


#: enough leading bytes of any ``.npy`` to hold its header (numpy's own limit is 10,000 characters)
NPY_HEAD_BYTES = 10_000 + 64


def check_npy_header(data: bytes, limits: NpyLimits | None = None, what: str = "array",
                     data_len: int | None = None) -> NpyHeader:
    """The validated header of ``.npy`` bytes (nothing of the data is read or allocated).

    ``data`` may be only the first `NPY_HEAD_BYTES` of the file when ``data_len`` gives the
    length of the whole file (e.g. a zip member's declared size)."""
    lim = limits if limits is not None else NpyLimits()
    fp = io.BytesIO(data)
    try:
        version = npy_format.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = npy_format.read_array_header_1_0(fp)
        elif version == (2, 0):
            shape, fortran, dtype = npy_format.read_array_header_2_0(fp)
        else:
            raise BoundedInputError(f"{what}: .npy format version {version} is not 1.0 or 2.0")
    except BoundedInputError:
        raise
    except Exception as exc:   # numpy raises ValueError / SyntaxError / OverflowError on bad headers
        raise BoundedInputError(f"{what}: not a valid .npy header ({type(exc).__name__}: {str(exc)[:200]})") from None
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None or dtype.kind not in _KINDS:
        raise BoundedInputError(f"{what}: dtype {dtype.str!r} is not a plain bool/int/float/unicode dtype")
    if not isinstance(shape, tuple) or len(shape) > lim.max_ndim or \
            not all(isinstance(n, int) and n >= 0 for n in shape):
        raise BoundedInputError(f"{what}: shape {shape!r:.80} is not up to {lim.max_ndim} sizes >= 0")
    n = math.prod(shape)
    if n > lim.max_elements:
        raise BoundedInputError(f"{what}: shape {shape} holds {n} elements, more than {lim.max_elements}")
    nbytes = n * dtype.itemsize
    if nbytes > lim.max_bytes:
        raise BoundedInputError(f"{what}: {nbytes} bytes of data, more than {lim.max_bytes}")
    offset = fp.tell()
    total = len(data) if data_len is None else data_len
    if total - offset != nbytes:
        raise BoundedInputError(f"{what}: header says {nbytes} bytes of data ({shape} {dtype.str}), "
                                f"the file holds {total - offset}")
    return NpyHeader(shape, dtype, bool(fortran), offset)


def load_npy(data: bytes, limits: NpyLimits | None = None, what: str = "array") -> np.ndarray:
    """The array of checked ``.npy`` bytes (a writable copy, C or Fortran order as stored)."""
    h = check_npy_header(data, limits, what)
    flat = np.frombuffer(data, dtype=h.dtype, count=h.n_elements, offset=h.data_offset)
    if h.fortran_order:
        return flat.reshape(h.shape[::-1]).T.copy(order="F")
    return flat.reshape(h.shape).copy()
