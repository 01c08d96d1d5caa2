"""`stratos-gcs plan --rules thesis`: Tab. 5.7 settings, ACO_R, no deadline (thesis_rules)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from gcs.cli import main
from tests.gcs.test_cli_plan import TINY


def test_plan_under_thesis_rules(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = dict(TINY, optimizer={"algorithm": "pso_pockets", "seed": 1, "timeout_s": 3.0})
    sc = tmp_path / "tiny.yaml"
    sc.write_text(yaml.safe_dump(doc))
    out = tmp_path / "p.json"
    main(["plan", str(sc), "--rules", "thesis", "-o", str(out), "--json"])
    rep = json.loads(capsys.readouterr().out)
    assert rep["algorithm"] == "aco_r"                    # not one of the thesis's four -> ACO_R
    assert rep["stop_reason"] != "TIMEOUT" and rep["timeout_s"] is None
    assert out.is_file()
    assert main(["plan", str(sc), "--rules", "thesis", "--timeout", "5", "-o", str(out)]) == 2
    assert "--timeout: 5.0: the thesis's rules have no deadline" in capsys.readouterr().err
    assert main(["plan", str(sc), "--rules", "thesis", "--algo", "pso_pockets", "-o", str(out)]) == 2
    assert "--algo: 'pso_pockets' is not one of the thesis's algorithms" in capsys.readouterr().err
