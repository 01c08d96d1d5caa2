"""ProcessSet with exit_on_sigterm: a SIGTERM to the orchestrator stops its children too (they
run in their own sessions, so nothing else would)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ORCHESTRATOR = r"""
import sys, time
from pathlib import Path
from gcs.mission_runner.procs import Child, ProcessSet, exit_on_sigterm
exit_on_sigterm()
run = Path(sys.argv[1])
with ProcessSet() as procs:
    c = procs.start(Child("sleeper", [sys.executable, "-c", "import time; time.sleep(600)"], run))
    (run / "child.pid").write_text(str(c.pid))
    time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not alive; the orchestrator reaps, but be robust to the reaper's timing
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_sigterm_to_orchestrator_stops_children(tmp_path: Path) -> None:
    orch = subprocess.Popen([sys.executable, "-c", ORCHESTRATOR, str(tmp_path)])
    pid_file = tmp_path / "child.pid"
    deadline = time.monotonic() + 30
    while not pid_file.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    child = int(pid_file.read_text())
    assert _alive(child)
    orch.send_signal(signal.SIGTERM)
    assert orch.wait(timeout=20) == 128 + signal.SIGTERM
    deadline = time.monotonic() + 10
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child), "the child outlived its orchestrator"
