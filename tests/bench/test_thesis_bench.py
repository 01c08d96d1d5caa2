"""bench/thesis.py: tables it cannot measure say so; thesis-rule judging of an e2e run."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench" / "thesis.py"


@pytest.fixture(scope="module")
def thesis() -> object:
    spec = importlib.util.spec_from_file_location("bench_thesis_under_test", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_nothing_measured_is_printed_as_not_measured(thesis: object, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    doc = tmp_path / "cmp.md"
    args = ["--quick", "--cases", "0", "--everest-cases", "0", "--lpp-seeds", "0",
            "--zywiec-seeds", "0", "--kongsvegen-seeds", "0", "--json", "--doc", str(doc)]
    assert thesis.main(args) == 0                                  # type: ignore[attr-defined]
    rep = json.loads(capsys.readouterr().out)
    assert set(rep["skipped"]) == {"gpp", "gpp_everest", "lpp", "zywiec", "kongsvegen", "e2e"}
    text = doc.read_text()
    for tab in ("5.10", "5.16", "5.25", "5.28", "5.19", "5.29"):
        assert f"Tab. {tab}" in text
    assert "Everest rows not measured" in text
    assert text.count("not measured") >= 5
    assert "load average" in text and "Run size" in text          # the run is stated
    assert "24/30" in text and "19 of 30" in text                  # the thesis's columns


def test_thesis_judgement_first_attempt_and_table_bound(thesis: object) -> None:
    judge = thesis.thesis_judgement                                # type: ignore[attr-defined]
    ok = SimpleNamespace(failures=[], ft_s=2500.0, gpp={"seed": 3})
    assert judge("zywiec_linkloss", ok, 3) == []
    # FT within our eq. (5.11) bound but above Tab. 5.24's 2964 s; our own 1 s LPP CT not judged
    late = SimpleNamespace(failures=["LPP CT 1.20 s > our 1 s"], ft_s=3000.0, gpp={"seed": 3})
    assert judge("zywiec_linkloss", late, 3) == ["FT 3000 s > thesis bound 2964 s"]
    retried = SimpleNamespace(failures=[], ft_s=2000.0, gpp={"seed": 4})
    assert "re-planned" in judge("zywiec_linkloss", retried, 3)[0]
    lpp = SimpleNamespace(failures=["NCOL flown 3", "FT 1100 s > bound 1024 s"], ft_s=1100.0, gpp={})
    assert judge("adaptive_lpp1", lpp, 1) == ["NCOL flown 3", "FT 1100 s > thesis bound 1024 s"]
