"""End-to-end runs: real `stratos-sil`, `stratos-onboard run` and GCS processes on loopback.

`fly(name, seed)` prepares a scenario (`gcs.mission_runner.scenarios`), flies it with
`MissionRunner` in the test's folder and returns (prepared, record, metrics); on a failed run the
assertion message carries the tail of every process log and the run folder.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from gcs.mission_runner.analysis import RunMetrics, analyse
from gcs.mission_runner.run import MissionRunner, RunRecord
from gcs.mission_runner.scenarios import Prepared, prepare


@pytest.fixture
def fly(tmp_path: Path) -> Callable[..., tuple[Prepared, RunRecord, RunMetrics]]:
    def _fly(name: str, seed: int = 1, srtm_dir: Path | None = None,
             **overrides: Any) -> tuple[Prepared, RunRecord, RunMetrics]:
        from dataclasses import replace
        prep = prepare(name, tmp_path / "prep", srtm_dir=srtm_dir, seed=seed)
        if overrides:
            prep.spec = replace(prep.spec, **overrides)
        lines: list[str] = []
        rec = MissionRunner(progress=lines.append).run(prep.spec, tmp_path / "run")
        m = analyse(prep, rec)
        (tmp_path / "progress.txt").write_text("\n".join(lines) + "\n")
        return prep, rec, m
    return _fly
