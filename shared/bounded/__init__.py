"""Bounded readers for untrusted bytes: JSON, YAML and ``.npy`` headers (pure, no I/O).

Everything the daemon receives from the network and everything the ground station reads from a
file a user handed it goes through one of these before any other code sees it. Each reader
checks the size first, then parses with hard limits (nesting depth, node count, string length,
number length and finiteness, duplicate keys, valid UTF-8 without lone surrogates) and raises
only `BoundedInputError` (a `ValueError`) whose message names the input, the field and the
reason: malformed or hostile input never raises anything else (no `RecursionError`,
`OverflowError`, `UnicodeError` or `MemoryError` escapes).
"""

from shared.bounded._common import read_limited
from shared.bounded.errors import BoundedInputError
from shared.bounded.json_reader import JsonLimits, load_json
from shared.bounded.npy_reader import NPY_HEAD_BYTES, NpyLimits, check_npy_header, load_npy
from shared.bounded.yaml_reader import YamlLimits, load_yaml

__all__ = ["NPY_HEAD_BYTES", "BoundedInputError", "JsonLimits", "NpyLimits", "YamlLimits", "check_npy_header",
           "load_json", "load_npy", "load_yaml", "read_limited"]
