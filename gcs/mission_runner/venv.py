"""A fresh virtual environment holding one extra of this project, as a machine installs it.

`make_venv(dest, "onboard")` copies the project's sources (what a wheel is built from) to a scratch
folder beside ``dest``, creates ``dest`` with ``python -m venv`` and installs ``.[onboard]`` from
the copy with pip: a regular (not editable) install of the wheel, as on the aircraft, through the
index and cache pip is configured with (~15 s when the cache holds the dependencies). ``lean``
then uninstalls pip and setuptools, which nothing needs at run time (26 MB, the last step of the
aircraft's install in deploy/README.md). Building from a copy leaves the checkout untouched (no
``build/`` or ``*.egg-info`` in it) and works from a read-only one. `disk_usage_mb` is the venv's
size on disk (allocated blocks, links not followed).
Used by ``tests/onboard/test_onboard_install.py`` and ``bench/onboard.py``. Blocking.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

#: What the wheel is built from (pyproject.toml's packages, the README it names, deploy/ for the
#: files `onboard/data` links to).
PROJECT_FILES = ("pyproject.toml", "README.md", "shared", "onboard", "gcs", "deploy")


def project_root() -> Path:
    """The checkout this module belongs to (RuntimeError in an installed copy without sources)."""
    root = Path(__file__).resolve().parents[2]
    if not (root / "pyproject.toml").is_file():
        raise RuntimeError(f"{root} holds no pyproject.toml: run from a source checkout")
    return root


#: Installed by ``python -m venv`` for pip's sake, not used by the project at run time.
INSTALL_TOOLS = ("pip", "setuptools")


def make_venv(dest: Path, extra: str, *, lean: bool = False, python: str = sys.executable,
              timeout_s: float = 900.0) -> Path:
    """Create ``dest`` with ``stratos-app[extra]`` installed (``lean``: without pip and
    setuptools afterwards); returns its ``bin`` folder."""
    root = project_root()
    src = dest.parent / f"{dest.name}.src"
    shutil.rmtree(src, ignore_errors=True)
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "build", "*.pyc")
    for name in PROJECT_FILES:
        p = root / name
        if p.is_dir():
            shutil.copytree(p, src / name, symlinks=True, ignore=ignore)
        else:
            shutil.copy2(p, src / name)
    try:
        subprocess.run([python, "-m", "venv", str(dest)], check=True, timeout=timeout_s)
        pip = [str(dest / "bin" / "python"), "-m", "pip", "--disable-pip-version-check"]
        subprocess.run([*pip, "install", "--quiet", f"{src}[{extra}]"],
                       check=True, timeout=timeout_s, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"installing stratos-app[{extra}] into {dest} failed:\n{exc.stderr}") from None
    finally:
        shutil.rmtree(src, ignore_errors=True)
    if lean:
        remove_install_tools(dest, timeout_s=timeout_s)
    return dest / "bin"


def remove_install_tools(dest: Path, *, timeout_s: float = 300.0) -> None:
    """Uninstall pip and setuptools from the venv ``dest`` (pip removes itself last)."""
    subprocess.run([str(dest / "bin" / "python"), "-m", "pip", "uninstall", "--quiet", "--yes",
                    *INSTALL_TOOLS], check=True, timeout=timeout_s, capture_output=True, text=True)


def disk_usage_mb(path: Path) -> float:
    """Allocated size of everything under ``path`` in MB (10^6 bytes), as ``du -s``."""
    total = 0
    for d, _, names in os.walk(path):
        for n in names:
            try:
                total += os.lstat(os.path.join(d, n)).st_blocks * 512
            except OSError:
                pass
    return total / 1e6
