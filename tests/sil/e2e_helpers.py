"""Helpers of the end-to-end tests (imported by name: tests/sil is on sys.path)."""

from __future__ import annotations

from gcs.mission_runner.analysis import RunMetrics
from gcs.mission_runner.run import RunRecord


def explain(m: RunMetrics, rec: RunRecord) -> str:
    return (f"{m.scenario} seed {m.seed}: failures {m.failures}\nrun folder {rec.run_dir}\n"
            f"{rec.error}\nstates {rec.states}\nactions {rec.actions_done}")
