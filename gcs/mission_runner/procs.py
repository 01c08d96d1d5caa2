"""Child processes of a mission run: started with their output in log files, always reaped.

`Child` wraps one `subprocess.Popen` started in its own session (so a Ctrl-C of the operator's
terminal reaches only the orchestrator, which then stops the children in order). stdout and
stderr go to ``<run>/<name>.out`` / ``<name>.err``; `Child.wait_for` tails those files for a
line. `Child.stop` is idempotent: SIGCONT (a silenced link process may be stopped), SIGTERM to
the child's process group, wait, SIGKILL to the group. `ProcessSet` stops every child it started
in reverse order, in ``finally`` / ``__exit__``, so no run leaves orphans behind. Because the
children have their own sessions, a SIGTERM to the orchestrator alone (``kill``, systemd, a CI
timeout) would skip those ``finally`` blocks; orchestrators call `exit_on_sigterm` first, which
turns it into ``SystemExit`` so the children are stopped as on Ctrl-C.

Blocking: every method blocks the calling thread for at most its timeout.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any


def exit_on_sigterm() -> None:
    """Make SIGTERM raise ``SystemExit(143)`` in the main thread (``finally`` blocks then run)."""
    def _raise(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, _raise)


class RunError(RuntimeError):
    """A step of a mission run failed; the message names the step and where its log is."""


class Child:
    """One child process with its stdout/stderr captured to files in the run folder."""

    def __init__(self, name: str, argv: Sequence[str], run_dir: Path, *,
                 env: dict[str, str] | None = None, stdin_pipe: bool = False) -> None:
        self.name = name
        self.argv = [str(a) for a in argv]
        self.out_path = run_dir / f"{name}.out"
        self.err_path = run_dir / f"{name}.err"
        self._env = env
        self._stdin_pipe = stdin_pipe
        self.proc: subprocess.Popen[str] | None = None
        self._files: list[IO[Any]] = []
        self.stopped_signal = False

    @property
    def pid(self) -> int:
        if self.proc is None:
            raise RunError(f"{self.name}: not started")
        return self.proc.pid

    def start(self) -> Child:
        env = dict(os.environ if self._env is None else self._env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        out = open(self.out_path, "w", encoding="utf-8")
        err = open(self.err_path, "w", encoding="utf-8")
        self._files = [out, err]
        self.proc = subprocess.Popen(self.argv, stdout=out, stderr=err, text=True, env=env,
                                     stdin=subprocess.PIPE if self._stdin_pipe else subprocess.DEVNULL,
                                     start_new_session=True)
        return self

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def send_line(self, line: str) -> None:
        if self.proc is None or self.proc.stdin is None or not self.alive():
            raise RunError(f"{self.name}: not running (see {self.err_path})")
        self.proc.stdin.write(line.strip() + "\n")
        self.proc.stdin.flush()

    def read(self, which: str = "out") -> str:
        p = self.out_path if which == "out" else self.err_path
        try:
            return p.read_text(encoding="utf-8", errors="replace")
        except OSError:
            return ""

    def wait_for(self, predicate: Callable[[str], bool], timeout_s: float, what: str,
                 which: str = "both") -> str:
        """The first line of stdout/stderr satisfying ``predicate``; RunError on exit/timeout."""
        deadline = time.monotonic() + timeout_s
        while True:
            for src in (("out", "err") if which == "both" else (which,)):
                for line in self.read(src).splitlines():
                    if predicate(line):
                        return line
            if not self.alive():
                raise RunError(f"{self.name} exited with {self.returncode()} before {what}; "
                               f"log: {self.err_path}\n{self.tail()}")
            if time.monotonic() > deadline:
                raise RunError(f"{self.name}: no {what} within {timeout_s:g} s; log: {self.err_path}\n"
                               f"{self.tail()}")
            time.sleep(0.05)

    def returncode(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def signal_group(self, sig: int) -> None:
        if self.proc is not None and self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass

    def pause(self) -> None:
        """SIGSTOP: the process (e.g. the link holder) goes silent with its sockets open."""
        self.signal_group(signal.SIGSTOP)
        self.stopped_signal = True

    def resume(self) -> None:
        self.signal_group(signal.SIGCONT)
        self.stopped_signal = False

    def stop(self, timeout_s: float = 8.0) -> int | None:
        """SIGTERM the group, wait, SIGKILL. Idempotent; closes the log files."""
        p = self.proc
        if p is not None and p.poll() is None:
            if self.stopped_signal:
                self.resume()
            self.signal_group(signal.SIGTERM)
            try:
                p.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.signal_group(signal.SIGKILL)
                p.wait()
        if p is not None:
            # The daemon's worker process shares the group: make sure nothing of it survives.
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            if p.stdin is not None and not p.stdin.closed:
                try:
                    p.stdin.close()
                except OSError:
                    pass
        for f in self._files:
            if not f.closed:
                f.close()
        return None if p is None else p.returncode

    def tail(self, n: int = 15) -> str:
        lines = (self.read("out").splitlines() + self.read("err").splitlines())[-n:]
        return "\n".join(f"  {self.name}| {ln}" for ln in lines)


class ProcessSet:
    """The children of one run; ``__exit__`` stops them all (last started first), after running
    what was registered with ``on_stop`` (last registered first: sessions observing the children,
    a child that must stop before the others)."""

    def __init__(self) -> None:
        self.children: list[Child] = []
        self._closers: list[Callable[[], object]] = []

    def start(self, child: Child) -> Child:
        self.children.append(child)
        return child.start()

    def on_stop(self, close: Callable[[], object]) -> None:
        """Run ``close`` first in ``stop_all`` (failures are reported, the others still run)."""
        self._closers.append(close)

    def stop_all(self) -> None:
        closers, self._closers = self._closers, []
        for close in reversed(closers):
            try:
                close()
            except Exception as exc:  # noqa: BLE001 - keep stopping the others
                print(f"warning: closing {close!r} failed: {exc!r}", file=sys.stderr)
        for c in reversed(self.children):
            try:
                c.stop()
            except Exception as exc:  # noqa: BLE001 - keep stopping the others
                print(f"warning: stopping {c.name} failed: {exc!r}", file=sys.stderr)

    def __enter__(self) -> ProcessSet:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop_all()


def python_cli(module: str) -> list[str]:
    """``[python, -m, module]`` with the interpreter of this process (the project's venv)."""
    return [sys.executable, "-m", module]
