"""The bounded readers refuse hostile input with a reason, fast, and never raise anything else."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from shared.bounded import (BoundedInputError, JsonLimits, NpyLimits, YamlLimits, check_npy_header, load_json,
                            load_npy, load_yaml)

BILLION_LAUGHS = "\n".join(
    [f'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]'] +
    [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]) + "\n"

pytestmark = pytest.mark.timeout(60)      # a hang guard; speed is measured in bench/fuzz.py


def refused(fn, *args, **kw) -> str:
    with pytest.raises(BoundedInputError) as e:
        fn(*args, **kw)
    return str(e.value)


@pytest.mark.parametrize("data, words", [
    (b"[" * 100_000 + b"]" * 100_000, "nested deeper"),
    (b"[" * 100_000, "nested deeper"),
    (b'{"seq": ' + b"7" * 6000 + b"}", "6000 characters"),
    (b'{"a": "\\ud800"}', "$.a: string holds a lone surrogate"),
    (b'{"\\udc00": 1}', "lone surrogate"),
    (b'{"current_seq": 1e999}', "1e999 is not finite"),
    (b"[NaN]", "NaN"),
    (b"[-Infinity]", "Infinity"),
    (b'{"a": 1, "a": 2}', "key 'a' is given twice"),
    (b"\xff\xfe{}", "not UTF-8"),
    (b"", "not JSON"),
    (b'{"a": [1, 2', "not JSON"),
    (b'{"a": 1} x', "not JSON"),
])
def test_json_hostile_inputs_refused(data: bytes, words: str) -> None:
    assert words in refused(load_json, data, what="state.json"), data[:40]


def test_json_limits_depth_nodes_strings_size() -> None:
    lim = JsonLimits(max_bytes=1000, max_depth=3, max_nodes=10, max_string_chars=5)
    assert load_json(b'{"a": [1, {"b": "abcde"}]}', lim) == {"a": [1, {"b": "abcde"}]}
    assert "$.a[1].b: nested deeper than 3" in refused(load_json, b'{"a": [1, {"b": [1]}]}', lim)
    assert "more than 10 values" in refused(load_json, b"[" + b",".join([b"1"] * 20) + b"]", lim)
    assert "$[0]: string of 6 characters" in refused(load_json, b'["abcdef"]', lim)
    assert "1001 bytes, more than the limit of 1000" in refused(load_json, b" " * 1001, lim)
    assert "expected bytes or text" in refused(load_json, 12, lim)


def test_json_valid_unicode_and_numbers_kept() -> None:
    assert load_json('{"e": "\\ud83d\\ude00", "x": -1.5e-300, "n": 12345678901234567890}') == \
        {"e": "\U0001F600", "x": -1.5e-300, "n": 12345678901234567890}
    assert "lone surrogate" in refused(load_json, "[\"\ud800\"]")        # a str holding one already


def test_json_big_flat_document_read() -> None:
    doc = {"local_path": [{"lat_deg": 49.0 + i * 1e-6, "lon_deg": 19.0, "alt_amsl_m": 1000.0} for i in range(65_535)]}
    data = json.dumps(doc).encode()
    assert load_json(data, JsonLimits(max_bytes=len(data), max_nodes=500_000)) == doc


def test_yaml_billion_laughs_refused() -> None:
    assert "YAML alias *a0 refused" in refused(load_yaml, BILLION_LAUGHS, what="scenario")
    msg = refused(load_yaml, BILLION_LAUGHS, YamlLimits(max_aliases=100))
    assert "more than 100000 values (aliases count what they expand to)" in msg


@pytest.mark.parametrize("text, words", [
    ("margins:\n  h_m: 200\n  v_m: 100\nmargins:\n  h_m: 0\n  v_m: 0\n", "line 4: key 'margins' is given twice"),
    ("a: {b: 1, b: 2}\n", "key 'b' is given twice"),
    ("a: .inf\n", ".inf is not a finite number"),
    ("a: .nan\n", "not a finite number"),
    ("a: " + "9" * 500 + "\n", "500 characters"),
    ("[" * 50_000, "nested deeper than 32"),
    ("a: b: c\n", "not valid YAML"),
    ("a: 1\n---\nb: 2\n", "not valid YAML"),
    (b"\xff\xfe", "not UTF-8"),
])
def test_yaml_hostile_inputs_refused(text, words: str) -> None:
    assert words in refused(load_yaml, text, what="zywiec.yaml")


def test_yaml_plain_documents_unchanged() -> None:
    text = "name: z\nmap: {box: [49.6, 19.1, 49.8, 19.3], spacing_m: 90}\nlist:\n  - 1\n  - 2.5\n  - x\nflag: true\n"
    assert load_yaml(text) == {"name": "z", "map": {"box": [49.6, 19.1, 49.8, 19.3], "spacing_m": 90},
                               "list": [1, 2.5, "x"], "flag": True}
    assert load_yaml("a: &x 1\n") == {"a": 1}          # an anchor alone is harmless


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=True)
    return buf.getvalue()


def test_npy_header_checked_before_allocation() -> None:
    good = _npy(np.arange(12, dtype=np.float32).reshape(3, 4))
    assert np.array_equal(load_npy(good), np.arange(12, dtype=np.float32).reshape(3, 4))
    huge = good.replace(b"(3, 4)", b"(1000000, 1000000)")
    assert "holds 1000000000000 elements" in refused(check_npy_header, huge, what="terrain/elev_m")
    lying = _npy(np.zeros(10, np.float64)).replace(b"(10,)", b"(11,)")
    assert "header says 88 bytes of data" in refused(check_npy_header, lying)
    assert "dtype '|O'" in refused(check_npy_header, _npy(np.array([{"a": 1}], dtype=object)))
    assert "not a valid .npy header" in refused(check_npy_header, b"\x93NUMPY\x01\x00garbage")
    assert "more than 100" in refused(check_npy_header, _npy(np.zeros(200)), NpyLimits(max_elements=100))
    f = load_npy(_npy(np.asfortranarray(np.arange(6).reshape(2, 3))))
    assert f.tolist() == [[0, 1, 2], [3, 4, 5]] and f.flags.writeable


@pytest.mark.parametrize("text, words", [(BILLION_LAUGHS, "alias *a0 refused"), ("a: 1\na: 2\n", "given twice"),
                                         ("[" * 5000, "nested deeper than 32"), ("a: .inf\n", "not a finite")])
def test_yaml_without_libyaml_same_refusals(monkeypatch, text: str, words: str) -> None:
    import shared.bounded.yaml_reader as yr
    monkeypatch.setattr(yr, "_LIBYAML", False)
    assert words in refused(load_yaml, text)
    assert load_yaml("a: [1, {b: x}]\n") == {"a": [1, {"b": "x"}]}


def test_yaml_keys_must_be_strings() -> None:
    """Found by bench/fuzz.py: a float key in a scenario crashed its schema reader (sorted() of mixed keys)."""
    assert "line 2: key 1.5 is not a string" in refused(load_yaml, "a:\n  1.5: x\n  y: 2\n")
    assert load_yaml("1.5: x\n", YamlLimits(string_keys=False)) == {1.5: "x"}
